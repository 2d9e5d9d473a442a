# Task board study (paper 001 sections IV-V): a simulated teleoperator runs the 5-step sequence
# (press the blue button, remove the plug, insert it in the second port, open the hinged door,
# press the red button) through a leader-follower pair over a delayed channel, with and without
# the CAD-derived fixtures of `vsfix design` (taskboard_fixtures.json), placed in the robot frame
# through the board's pose from a scene camera's AprilTag.
# Run: vsfix experiment taskboard [--trials N] [--set key=value] [--json FILE] [--out DIR]
# Every key with its range: vsfix keys taskboard (docs/scenario-keys.md).
trials: 8                     # 001: eight participants
seed: 1
threads: 2
round_trips_ms: [0.0, 100.0, 250.0]
teleop:
  rate_hz: 1000.0
  leader_mass_kg: 2.0
  leader_damping_n_s_per_m: 5.0
  hand_stiffness_n_per_m: 400.0
  hand_damping_n_s_per_m: 20.0
  follower_mass_kg: 2.0
  follower_stiffness_n_per_m: 3000.0
  follower_damping_ratio: 1.0
  drift_compensation_per_s: 2.0   # see vsfix experiment passivity
  passivity:
    mode: tdpa_er
board:
  surface_stiffness_n_per_m: 20000.0
  button_preload_n: 1.5
  button_stiffness_n_per_m: 1000.0
  button_travel_m: 0.002
  button_click_m: 0.0015
  grasp_radius_m: 0.006
  retention_n: 4.0
  insertion_friction_n: 1.5
  jam_mu: 0.5
  grip_max_n: 15.0
board_position_m: [0.40, -0.10, 0.0]
board_yaw_rad: 0.03
camera:
  eye_m: [0.55, -0.35, 0.45]
  look_at_m: [0.55, 0.0, 0.0]
  tag_size_m: 0.05
  tag_centre_B_m: [0.26, 0.035, 0.0]
fixtures_file: taskboard_fixtures.json
operator:
  speed_m_per_s: 0.08
  reaction_s: 0.25
  video_latency_s: 0.05
  see_noise_m: 0.001
  depth_noise_m: 0.002
  tolerance_m: 0.003
  insert_tolerance_m: 0.001
  grasp_noise_m: 0.002
  grasp_compensation: 0.7
  task_timeout_s: 60.0
  participant_spread: 0.2
start_m: [0.50, 0.0, 0.12]

run:                           # `vsfix run taskboard [--record DIR]`: one trial
  with_fixtures: true
  round_trip_ms: 250.0
  participant: 0
