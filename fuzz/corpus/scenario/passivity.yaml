# Contact under delay for the task board's leader-follower teleoperator (paper 001 section IV-C:
# velocity to the follower, the force-torque sensor's wrench back, round trip 0 / 100 / 250 ms,
# TDPA-ER of its ref. [15]). The operator's hand pushes the follower into a stiff wall, holds,
# retracts and rests; without passivity control, with TDPA and with TDPA + energy reflection.
# Run: vsfix experiment passivity [--set key=value] [--json FILE] [--out DIR]
# Every key with its range: vsfix keys passivity (docs/scenario-keys.md).
teleop:
  rate_hz: 1000.0             # 001: one 1 kHz loop for both arms
  leader_mass_kg: 2.0         # a hand-guided arm's apparent Cartesian mass
  leader_damping_n_s_per_m: 5.0
  hand_stiffness_n_per_m: 400.0   # arm endpoint stiffness in posture (a few hundred N/m)
  hand_damping_n_s_per_m: 20.0
  follower_mass_kg: 2.0
  follower_stiffness_n_per_m: 3000.0
  follower_damping_ratio: 1.0
  sensor_noise_n: 0.0
  drift_compensation_per_s: 0.0   # textbook TDPA in the main grid; see compensated_gain_per_s
  passivity:
    er_reserve_j: 0.0         # TDPA-ER reflects every unused joule
wall:
  point_m: [0.02, 0.0, 0.0]
  normal: [-1.0, 0.0, 0.0]    # out of the wall: the follower pushes along +x
  stiffness_n_per_m: 20000.0  # a rigid board through a compliant gripper and sensor
  damping_n_s_per_m: 20.0
hand:
  approach_gap_m: 0.01
  push_depth_m: 0.02
  move_s: 0.5
  hold_s: 3.0
  rest_s: 1.5
  pushes: 3
  press_force_n: 4.0          # in the hold the hand presses for 4 N felt (0: it holds its aim)
  press_gain_m_per_s_per_n: 0.002
  press_speed_m_per_s: 0.01
round_trips_ms: [0.0, 100.0, 250.0]
trace_every_ticks: 10
compensated_gain_per_s: 2.0   # extra TDPA / TDPA-ER runs at the largest delay with this gain
