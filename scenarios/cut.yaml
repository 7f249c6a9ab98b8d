# cut: the built-in `amfce run cut` as a file (`amfce run scenarios/cut.yaml` flies the same): the
# cut as a vehicle flies it outdoors with its own sensors and no perfect contact sensor (docs/control.md, "Contact detection" and "Cutting-mode options"):
# - sensing: RTK-GNSS, heading, IMU and ESCs fused by the Kalman filter (sensing.profile rtk);
# - the mission and the controller switch modes on the contact detector (detection.method signals);
# - the approach creeps along the heading until the detector fires (approach: creep);
# - the cutting mode pushes with the force feed, keeps its altitude and roll loops live and holds
#   the pitch reference of the contact instant (controller.cut_pitch hold) with a pitch observer
#   about the tip 1.5 times as fast as the idealised cut's (controller.cut_observer_gain 6),
#   gives the ducts, which push the feed force, all of the yaw torque they can
#   (controller.gamma_cut 0), and lets the main rotors' yaw drive none of them beyond 90 % of
#   their speed limit (controller.cut_yaw_speed_limit 0.9);
# - the kerf holds the blade only out of its plane (contact.kerf_model physical), the blade meets
#   the branch anywhere on its front rim (contact.contact_point rim) and a blade that meets the bark
#   beside its kerf starts a new one (contact.recut).
# scenarios/cut_ideal.yaml is the paper's idealised setting. The rest as there:
# The outdoor tree-cutting experiment of Section 4.4 (Figures 11-14): free flight from 0 to 29 s
# (take off, approach the branch), cutting from about 30 to 34 s, then recovery of attitude and
# position. The branch is fixed on the ground (Figure 11), here the default one: a 3 cm vertical
# branch at (6, 0) m in E, 3 m tall (branch.* in `amfce params`).
# Format: docs/scenarios.md. Frames: earth E is North-East-Down (z down, so a height h is z = -h),
# body B is Forward-Right-Down. Lengths in m, times in s, angles in degrees (yaw_deg).
name: cut
description: "outdoor cutting experiment (Section 4.4) with the vehicle's own sensors: creep to the branch, contact detected near 30 s, cut ~4 s, recover, land"

# CoM on the ground at the origin, nose north towards the branch; the landing gear holds the CoM
# 0.35 m above z = 0.
start:
  position: [0.0, 0.0, -0.35]  # m, E
  yaw_deg: 0.0                 # deg

params:
  sensing:
    profile: rtk
  detection:
    method: signals
  controller:
    feed_control: force
    cut_hold: false
    cut_pitch: hold
    gamma_cut: 0.0
    cut_observer_gain: 6.0
    cut_yaw_speed_limit: 0.9
  contact:
    kerf_model: physical
    contact_point: rim
    recut: true
  # A saw the controller's model does not include (Section 3.2, problem 1): the simulated vehicle
  # has +4 % mass, +8 % inertia and its CoM 2 cm forward, 1 cm down (in B). The controller keeps
  # the nominal values; the disturbance observer (eq 36-37) has to find the difference.
  uncertainty:
    mass_scale: 1.04                 # -
    inertia_scale: [1.08, 1.08, 1.08] # -, per B axis
    com_shift: [0.02, 0.0, 0.01]     # m, in B

mission:
  # 0-6 s: climb to a CoM height of 2.1 m, so the saw tip (0.1 m below X_B) is 2.0 m up.
  - type: takeoff
    altitude: 2.1   # m above the ground
    duration: 6.0   # s
  # 6-8 s
  - type: hold
    duration: 2.0   # s
  # 8-22 s: fly towards the branch, to 0.385 m between the saw tip (2.0 m ahead of the CoM) and
  # the bark. Free flight pitches the body to move horizontally (Section 4.4, eq 47).
  - type: goto
    position: [3.6, 0.0, -2.1]  # m, E (absolute)
    yaw_deg: 0.0                # deg, absolute yaw: nose at the branch
    duration: 14.0              # s
  # 22-23 s
  - type: hold
    duration: 1.0   # s
  # 23 s: start the saw (takes no time itself).
  - type: saw
    on: true
  # 23-25 s: let the blade spin up to its speed (saw.speed_ref, ~1.7 s from rest).
  - type: hold
    duration: 2.0   # s
  # 25 s on: the cut. Approach: a quintic of approach_duration along the heading to `standoff`
  # short of the nominal bark (aimed at the branch axis), then a creep at creep_speed until the
  # contact detector fires (the `detection` parameters: the push along the feed felt by the IMU);
  # the saw meets the bark near 30 s and the controller switches to cutting mode (eq 46). A creep
  # that finds nothing within search_distance backs off to its start and tries again, `retries`
  # times. Feed: push along the heading at diameter / (feed_factor * expected cut time), the
  # expected time being K kerf (pi D^2 / 4) / P_c (eq 28), about 3.9 s for the 3 cm branch; the
  # speed ramps in over ramp / 4 s. Release: when the detector says the push is gone (about 34 s)
  # the reference stops smoothly within stop_duration and the controller returns to free flight;
  # a release before half the expected cut time is a lost kerf: back off backoff_distance and
  # creep again. No release within timeout of the contact fails the mission.
  - type: cut
    approach: creep         # aim | creep
    approach_duration: 3.0  # s
    standoff: 0.08          # m
    creep_speed: 0.04       # m/s
    search_distance: 0.15   # m
    retries: 4
    sweep_step: 0.025       # m
    backoff_distance: 0.02  # m
    feed_factor: 0.8        # -, planned feed time / expected cut time (< 1 keeps the blade pressed)
    timeout: 20.0           # s
    stop_duration: 0.5      # s
    ramp: 4.0               # s (the feed speed ramps in over ramp / 4 = 1 s)
  # Recovery: hold still after the release (the first 5 s after it count as the recovery phase).
  - type: hold
    duration: 2.0   # s
  - type: saw
    on: false
  # Back off 1 m from the stump.
  - type: goto
    position: [2.6, 0.0, -2.1]  # m, E
    yaw_deg: 0.0                # deg
    duration: 4.0               # s
  - type: hold
    duration: 2.0   # s
  # Descend in 6 s (plus 1 s to settle on the gear).
  - type: land
    duration: 6.0   # s
