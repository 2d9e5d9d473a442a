# The Micron study of paper 003 (section IV) in simulation: 4 tasks x 4 conditions x trials.
# Every parameter is physical, from the paper, or from the human-motor literature; none is fitted to
# the paper's Table I. Any key can be overridden with `--set key.path=value`.

trials: 7            # per task and condition (003: seven trials)
seed: 1              # trial i of every task and condition uses seed + i
threads: 2           # trials run in parallel; results do not depend on it

tool:                          # the Micron-like handheld micromanipulator (003 section II)
  rate_hz: 2000                # ASAP sensing and control rate
  range_m: [1.0e-3, 1.0e-3, 0.5e-3]   # tip travel relative to the handle (1 x 1 x 0.5 mm)
  sensor_noise_m: 5.0e-6       # per axis, white; 8.7 um in 3D (003: < 10 um RMS)
  latency_s: 0.003             # position-controller latency (003 section II-C)
  actuator_time_constant_s: 0.0005
  feedforward: true            # Kalman velocity feedforward (003 section II-C, ref. [16])
  kalman_jerk_psd: 50.0        # m^2/s^5: 10 Hz tremor of 40 um has a jerk of ~10 m/s^3 RMS

operator:                      # human-motor parameters
  tremor_rms_m: 40.0e-6        # per axis, the median person; ~110 um peak-to-peak (003 [1]: over 100 um); a typical
                               # subject holding still, braced, 45 / 63 / 5 um RMS in x / y / z (Becker et al. 2008)
  tremor_low_hz: 8.0           # physiological tremor band (003: 8-12 Hz)
  tremor_high_hz: 12.0
  tremor_rolloff_hz: 20.0      # limb / muscle low-pass above the tremor band
  drift_velocity_rms_m_per_s: 60.0e-6  # slow drift of gross hand position
  drift_time_constant_s: 2.0
  visual_rate_hz: 30.0         # camera / display rate
  visual_delay_s: 0.318        # hand reaction time in simulated microsurgery: 318 +- 51 ms, 47 people (Pfister et al. 2014)
  visual_gain_per_s: 2.0       # correction rate of a seen error
  lateral_perception_noise_m: 10.0e-6  # what one can resolve in x-y through the microscope
  depth_perception_noise_m: 40.0e-6    # depth is judged poorly through a microscope (003 sec. I)
  aim_error_m: 60.0e-6         # first aim off by this much per axis (corrected from vision)

participants:                  # how the operators differ (issue 14 item 9; docs/participants.md): log-normal
  people: 3                    # factors of median 1 with these CVs. 003: three surgeons, seven sets (trial i: person i mod 3)
  spread_scale: 1              # x every between-person CV (0 = every person the mean operator above)
  tremor_rms_cv: 0.7           # 97 normal subjects' tremor spans 0.0015-0.035 g (Wade, Gresty and Findley 1982): a 23x
                               # range, about +-2.5 log-SD over 97 people, log-SD 0.63, CV 0.7; Becker et al. 2008 report
                               # 96.6 +- 84.5 um RMS over 5 people x 3 conditions (CV 0.87, conditions included)
  drift_cv: 0.7                # estimate: no between-person figure found; taken as the tremor's
  visual_delay_cv: 0.16        # 318 +- 51 ms (Pfister et al. 2014)
  trial_scale: 1               # x every trial-to-trial CV (0 = a person the same in every trial)
  trial_tremor_rms_cv: 0.2     # estimate: no within-person figure found
  trial_drift_cv: 0.2          # estimate

control:
  shelving:                    # the shelving-filter condition (003 ref. [2]); the paper gives no
    cutoff_hz: 2.0             # numbers: a 2 Hz corner keeps intended motion (< 1 Hz) and
    high_frequency_gain: 0.2   # scales tremor by 1/5 (-14 dB)
  fixture_filter:              # F_T of eq. (4)/(5) in the fixture conditions
    kind: lowpass
    cutoff_hz: 2.0
  soft_lambda: 0.2             # 003: soft fixtures, lambda = 1/5
  hard_lambda: 0.0             # 003: hard fixtures, lambda = 0

tasks:                         # 003 section IV-A
  standoff_m: 500.0e-6
  hold_still_s: 30.0
  circle_diameter_m: 500.0e-6
  circle_turns: 2
  circle_speed_m_per_s: 250.0e-6
  square_side_m: 600.0e-6
  wall_height_m: 3.0e-3
  reach_s: 1.5
  corner_hold_s: 2.0
  sphere_diameter_m: 42.0e-3
  vein_length_m: 10.0e-3
  vein_speed_m_per_s: 1.0e-3

vein_fixture:                  # task vein: a B-spline fitted to noisy samples of the true vein
  samples: 40                  # (also the error reference of both vein tasks)
  sample_noise_m: 20.0e-6
  control_points: 12
  smoothness: 1.0e-3

stereo_microscope:             # the simulated microscope over the eye phantom (1024 x 768, f 6000 px)
  distortion: [0, 0, 0, 0, 0]  # lens k1 k2 p1 p2 k3 (OpenCV's model), both cameras; drawn through,
                               # declared in --record's dataset.yaml, undistorted before tracking
  noise_sigma: 3.0             # sensor noise per channel (8-bit grey levels)

vision:                        # task vein_vision: the vein fixture from the stereo microscope
  enabled: true                # (003 sections II-B, IV-B): stereo frames rendered with the tip
  camera_rate_hz: 30.0         # where the simulation has it; video 30 Hz (tip tracking)
  vein_rate_hz: 2.0            # full depth + spline (003: >= 2 Hz): VeinTracker, ICP fill
  vein_latency_s: 0.1          # frame exposure -> new fixture in force
  trials: 0                    # trials per condition of vein_vision; 0 = `trials`
  all_conditions: true         # also unaided and shelving (no fixture in their loop; false: skip)
  record_duration_s: 0         # --record: frames after this trial time are not recorded (0 = all)
  # Registration (003 II-B): before each session the tip moves through a box in the field of view
  # while filmed; a DLT per camera of the tracked tip against the tool's sensed tip, then updates.
  registration: lms            # static (the DLT) | lms (003 eq. 1) | ceres (window, 3x4) | intrinsics
  calibration: ""              # a stereo DLT pair (vsfix calibrate micron --out F): no motion
  calibration_s: 4.0           # calibration motion (s)
  calibration_centre_m: [0.0, 0.0, 2.5e-3]
  calibration_half_extent_m: [4.0e-3, 3.0e-3, 1.5e-3]   # 3D: the DLT needs depth
  calibration_min_spread: 0.1  # flatter point sets (the vein task alone) are refused
  lms_eta: 0.01                # in the DLT's normalised units
  registration_latency_s: 0.001
