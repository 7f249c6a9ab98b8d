# hover: the built-in `amfce run hover` as a file (`amfce run scenarios/hover.yaml` flies the same).
# Step responses of the free-flight controller (NDO + NFTSM, eq 47) without a branch in the way.
# Format: docs/scenarios.md. Frames: earth E is North-East-Down (z down, so a height h is z = -h),
# body B is Forward-Right-Down. Lengths in m, times in s, angles in degrees (yaw_deg).
name: hover
description: "take off to 2 m, hold, 0.5 m steps in x, y, z and a 30 deg yaw step, land"

# CoM on the ground: the landing gear holds it 0.35 m above z = 0 (ground.*, vehicle.gear_half_extent).
start:
  position: [0.0, 0.0, -0.35]  # m, E
  yaw_deg: 0.0                 # deg, nose north

# Parameter changes of the scenario (the same tree as `amfce params`; applied after the preset,
# before --config and --set).
params:
  branch:
    present: false  # nothing to cut: free flight only

mission:
  # Climb straight up to 2 m (z = -2 m in E) on a quintic (rest to rest) in 5 s.
  - type: takeoff
    altitude: 2.0   # m above the ground
    duration: 5.0   # s
  # Let the take-off transient settle.
  - type: hold
    duration: 5.0   # s
  # Steps of the reference (not smoothed, for rise time and overshoot), each held 6 s.
  # offset is added to the current reference position, in E.
  - type: step
    offset: [0.5, 0.0, 0.0]  # m, 0.5 m north (x channel)
    duration: 6.0            # s held after the step
  - type: step
    offset: [0.0, 0.5, 0.0]  # m, 0.5 m east (y channel)
    duration: 6.0
  - type: step
    offset: [0.0, 0.0, -0.5] # m, 0.5 m up (z is down in E: height channel)
    duration: 6.0
  # A yaw step: yaw_deg is added to the current yaw reference (about Z_E, positive nose-right).
  - type: step
    yaw_deg: 30.0            # deg
    duration: 6.0
  # Descend to the ground below the current point in 5 s (plus 1 s to settle on the gear).
  - type: land
    duration: 5.0   # s
