# Drifting-focus registration experiment (003 section II-B): a stereo microscope watches a painted
# tip that a tracker also measures in 3D. The first calibration_s seconds calibrate each camera with
# the DLT; from then on static / LMS (003 eq. 1) / Ceres sliding window of the 3x4 matrix / Ceres
# window of the intrinsics (extrinsics as calibrated) are compared while the focus drifts (focal
# length and principal point change slowly) and the lens distorts.
# Run: vsfix experiment registration [--set key=value] [--json FILE]
seed: 7
duration_s: 90.0
rate_hz: 30.0
calibration_s: 30.0
report_window_s: 10.0
pixel_noise_px: 0.3          # per axis, both cameras
tracker_noise_m: 5.0e-6      # per axis, 3D tip measurement (ASAP: < 10 um RMS)

camera:
  f_px: 2000.0
  c_px: [512.0, 384.0]
  k1: -0.1                   # radial distortion on normalised coordinates
  distance_m: 0.1            # from each camera to the workspace centre
  stereo_half_angle_deg: 6.0 # each camera turned this much about the vertical axis

drift:                       # the same for both cameras: f(t) = f (1 + f_scale_per_s t)
  f_scale_per_s: 0.0005      # 3 % over 60 s
  c_shift_px_per_s: [0.0667, 0.05]  # 5 px over 60 s

tip:                         # P(t) = centre + half_extent .* sin(2 pi t / period + phase)
  centre_m: [0.0, 0.0, 0.0]
  half_extent_m: [0.01, 0.01, 0.005]
  period_s: [7.3, 11.9, 4.7]
  phase_rad: [0.0, 1.0, 2.0]

dlt:
  refine: true
  loss: none                 # none | huber | cauchy
  loss_scale_px: 1.0

lms:
  eta: 0.01                  # in Hartley-normalised coordinates (see registration/adaptive.h)

ceres:
  window_length: 300
  loss: huber
  loss_scale_px: 1.0
  forgetting_factor_per_s: 0.8
  resolve_every: 30
  min_samples: 150
  max_iterations: 10

intrinsics:                  # the extrinsics stay as calibrated; f, cx, cy (and k1) drift
  window_length: 150         # 5 s at 30 Hz
  loss: huber
  loss_scale_px: 1.0
  forgetting_factor_per_s: 0.8
  resolve_every: 1
  min_samples: 10
  max_iterations: 10
  estimate_distortion: true  # k1 on normalised coordinates
  estimate_rates: true       # f, cx, cy linear in time over the window
  pixel_sigma_px: 0.3        # the priors are weighed against this pixel noise
  prior_focal_px: 1.0        # prior sigmas about the previous solve's estimate
  prior_principal_px: 1.0
  prior_k1: 0.05
  prior_rate_px_per_s: 0.5
