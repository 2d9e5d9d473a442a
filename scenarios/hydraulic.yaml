# Hydraulic telemanipulator study (paper 004 section 4): a simulated operator traces four
# maintenance paths with a 3-DOF haptic master in coordinated mode while a 4-DOF hydraulic arm
# follows through the closed-form IK; the master renders the path fixture alone (vf), the
# augmented fixture (avf, eq. 9-10) or the fixture with the conventional slave-referenced force.
# Run: vsfix experiment hydraulic [--trials N] [--set key=value] [--json FILE] [--out DIR]
# Every key with its range: vsfix keys hydraulic (docs/scenario-keys.md).
trials: 5                     # simulated participants, each in every path x mode
seed: 1
threads: 2
rate_hz: 1000.0
scale: 2.0                    # k_s: slave motion per master motion (eq. 5)
slave_home_m: [0.95, 0.10, 0.60]   # the master's origin maps here (inside the arm's task box)

paths:                        # master side; the slave traces k_s times these
  line_m: 0.08                # Task A, pulling a cotter pin
  circle_m: 0.075             # Tasks B (horizontal, a nut) and D (vertical, tie wire): diameters
  square_m: 0.05              # Task C, a ball-and-socket joint

master:                       # a PHANToM Desktop-like device (160 x 120 x 120 mm, 7.9 N peak)
  mass_kg: 0.3                # device + hand at the stylus
  damping_n_s_per_m: 1.0
  max_force_n: 7.9
  workspace_m: [0.16, 0.12, 0.12]   # its workspace box about the origin; mechanical stops beyond
  stop_stiffness_n_per_m: 5000.0
  stop_damping_n_s_per_m: 20.0

arm:
  geometry:                   # a 1.35 m reach (the Kodiak's dimensions are not in 004)
    l1_m: 0.10
    l2_m: 0.60
    l3_m: 0.50
    l4_m: 0.15
  joint:
    valve_time_constant_s: 0.03
    deadband: 0.08            # spool overlap of a proportional valve
    max_speed_rad_per_s: 0.6  # flow saturation
    kp_per_rad: 6.0           # nonlinear PI (004 ref. 25)
    error_knee_rad: 0.2
    ki_per_rad_s: 2.0
    deadband_compensation: 1.0   # the controller adds the overlap back (ramped in)
    compensation_ramp: 0.02
    sensor_resolution_rad: 0.002   # Hall-effect sensor
    sensor_noise_rad: 0.0005

operator:
  speed_m_per_s: 0.02         # intended stylus speed along the path
  hand_stiffness_n_per_m: 300.0
  hand_damping_n_s_per_m: 15.0
  yield_force_n: 0.3          # a force this large against the motion halves the speed
  reaction_time_constant_s: 0.25
  aim_wander_rms_m: 0.003
  aim_wander_time_constant_s: 0.5
  max_lead_m: 0.005
  end_tolerance_m: 0.002
  participant_spread: 0.2     # log-sd of speed and yield force between participants

fixture:                      # 004 section 4.1
  g_vf_n_per_m: 1500.0
  g_au_n_per_m: 150.0
  q_vf: 0.5                   # with the augmentation (the fixture alone: q_vf = 1, q_au = 0)
  q_au: 0.5
  threshold_m: [1.54e-3, 1.06e-3, 2.07e-3]   # 004's slave steady-state error
  fade_speed_m_per_s: 0.005    # F_AU fades to 0 below this stylus speed (continuity at rest)

max_duration_s: 120.0
trace_every_ticks: 20
speed_study_m_per_s: [0.008, 0.011, 0.018, 0.027]   # 004 section 3.1's four speeds (circle)

run:                          # `vsfix run hydraulic [--record DIR]`: one trial
  path: horizontal_circle     # line | horizontal_circle | square | vertical_circle
  mode: avf                   # vf | avf | conventional
  participant: 0              # the study's trial i's simulated participant
