# circle_ideal: the built-in `amfce run circle_ideal` as a file: the circle of scenarios/circle.yaml
# with the controller reading the true state (the paper's idealised setting).
# The free-flight experiment of Section 4.3: the robot flies around a tree that is the centre of
# a circular trajectory (Figures 7-10). The paper gives neither radius nor speed; 4 m at 0.6 m/s,
# 3 m above the ground, is this project's choice (docs/scenarios.md).
# Format: docs/scenarios.md. Frames: earth E is North-East-Down (z down, so a height h is z = -h),
# body B is Forward-Right-Down. Lengths in m, times in s, angles in degrees (yaw_deg).
name: circle_ideal
description: "the circle with the true state (the paper's idealised setting)"

# On the ground 4 m south of the tree, nose north at the tree (on the circle, so the lap starts
# without a jump). The landing gear holds the CoM 0.35 m above z = 0.
start:
  position: [-4.0, 0.0, -0.35]  # m, E
  yaw_deg: 0.0                  # deg

params:
  # The tree at the centre of the circle: a 0.3 m trunk, 6 m tall, standing at the origin of E.
  # (Free flight only: no cut segment, so the saw never engages it.)
  branch:
    base: [0.0, 0.0, 0.0]  # m, E, foot of the trunk axis
    diameter: 0.3          # m
    height: 6.0            # m

mission:
  # Climb to 3 m (z = -3 m in E) in 6 s on a quintic.
  - type: takeoff
    altitude: 3.0   # m above the ground
    duration: 6.0   # s
  - type: hold
    duration: 3.0   # s
  # One lap around the tree at constant height. The circle starts at the current reference
  # position (its angle about the centre is taken from there); the yaw reference keeps the nose
  # at the centre; the tangential speed ramps up over `ramp` s and down over the last `ramp` s
  # (smoothstep, so acceleration is continuous). Lap time 2 pi r laps / speed + ramp = 45.9 s.
  - type: circle
    center: [0.0, 0.0, 0.0]  # m, E (only x and y are used: the height is the current one)
    radius: 4.0              # m
    speed: 0.6               # m/s along the circle
    laps: 1.0                # -
    ramp: 4.0                # s
  - type: hold
    duration: 3.0   # s
  # Back down to the ground below the end point in 6 s (plus 1 s to settle).
  - type: land
    duration: 6.0   # s
