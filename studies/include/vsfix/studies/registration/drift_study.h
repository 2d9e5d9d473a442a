// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The registration study (003 section II-B): a stereo pair whose focal length and principal point
// drift, a tracked tool tip wandering through the workspace; static DLT (calibrated on the first
// seconds) vs LMS (003 eq. 1) vs the Ceres sliding window of the whole 3x4 matrix vs the Ceres
// window of the intrinsics alone (fixed extrinsics, drifting K, radial distortion), each
// predicting a-priori against the simulation's truth (noise-free pixels, the true tip) that no
// method sees.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "vsfix/core/config.h"
#include "vsfix/core/schema.h"
#include "vsfix/registration/adaptive.h"
#include "vsfix/registration/dlt.h"
#include "vsfix/registration/drift_simulation.h"
#include "vsfix/studies/statistics.h"

namespace vsfix::studies {

/// scenarios/registration.yaml.
struct RegistrationStudyConfig {
  unsigned seed = 7;
  double duration_s = 90.0;
  double rate_hz = 30.0;
  double calibration_s = 30.0;
  double report_window_s = 10.0;
  double pixel_noise_px = 0.3;
  double tracker_noise_m = 5e-6;
  /// The stereo pair: both cameras alike, each turned stereo_half_angle_deg about the vertical
  /// axis and looking at the tip's centre from distance_m; Finalize() places them in `cameras`.
  double f_px = 2000.0;
  Eigen::Vector2d c_px = Eigen::Vector2d(512.0, 384.0);
  double k1 = -0.1;
  double distance_m = 0.1;
  double stereo_half_angle_deg = 6.0;
  double f_scale_per_s = 0.0005;
  Eigen::Vector2d c_shift_px_per_s = Eigen::Vector2d(0.0667, 0.05);
  std::array<registration::DriftingCamera, 2> cameras;  ///< left, right (made by Finalize)
  registration::TipTrajectory tip;
  registration::DltConfig dlt;
  double lms_eta = 0.01;
  registration::CeresWindowConfig ceres;
  registration::CeresIntrinsicsConfig intrinsics;

  /// The keys of scenarios/registration.yaml (core/schema.h).
  template <class Archive>
  void Serialize(Archive& a) {
    [[maybe_unused]] static constexpr std::initializer_list<core::Choice<registration::RobustLoss>>
        kLosses = {{"none", registration::RobustLoss::kNone},
                   {"huber", registration::RobustLoss::kHuber},
                   {"cauchy", registration::RobustLoss::kCauchy}};
    a.Field("seed", seed, core::NonNegative(), "noise seed");
    a.Field("duration_s", duration_s, core::AboveUpTo(0.0, 3600.0), "simulated run (s)");
    a.Field("rate_hz", rate_hz, core::AboveUpTo(0.0, 1000.0), "stereo frame rate (Hz)");
    a.Field("calibration_s", calibration_s, core::Positive(),
            "the DLT calibrates on the first this many seconds (< duration_s)");
    a.Field("report_window_s", report_window_s, core::Positive(), "errors per window of (s)");
    a.Field("pixel_noise_px", pixel_noise_px, core::In(0.0, 100.0),
            "image noise per axis, both cameras (px)");
    a.Field("tracker_noise_m", tracker_noise_m, core::In(0.0, 0.01),
            "3D tip measurement noise per axis (m)");
    a.Section("camera", [&](auto& c) {
      c.Field("f_px", f_px, core::Positive(), "focal length at t = 0 (px)");
      c.Field("c_px", c_px, core::Finite(), "principal point at t = 0 (px)");
      c.Field("k1", k1, core::In(-1.0, 1.0), "radial distortion on normalised coordinates");
      c.Field("distance_m", distance_m, core::Positive(), "camera to workspace centre (m)");
      c.Field("stereo_half_angle_deg", stereo_half_angle_deg, core::In(0.5, 45.0),
              "each camera turned this much about the vertical axis (deg)");
    });
    a.Section("drift", [&](auto& c) {
      c.Field("f_scale_per_s", f_scale_per_s, core::In(-0.1, 0.1),
              "f(t) = f (1 + this t), both cameras (1/s)");
      c.Field("c_shift_px_per_s", c_shift_px_per_s, core::Finite(),
              "c(t) = c + this t, both cameras (px/s)");
    });
    a.Section("tip", [&](auto& c) {
      c.Field("centre_m", tip.centre_W, core::Finite(), "P(t) = centre + ... (m)");
      c.Field("half_extent_m", tip.half_extent_m, core::NonNegative(),
              "... + half_extent .* sin(2 pi t / period + phase) (m)");
      c.Field("period_s", tip.period_s, core::Positive(), "(s)");
      c.Field("phase_rad", tip.phase_rad, core::Finite(), "(rad)");
    });
    a.Section("dlt", [&](auto& c) {
      c.Field("refine", dlt.refine, "Ceres refinement of the reprojection error after the DLT");
      c.Field("loss", dlt.loss, kLosses, "robust loss of the refinement");
      c.Field("loss_scale_px", dlt.loss_scale_px, core::Positive(), "(px)");
    });
    a.Section("lms", [&](auto& c) {
      c.Field("eta", lms_eta, core::AboveUpTo(0.0, 1.0),
              "LMS step (003 eq. 1), in Hartley-normalised coordinates");
    });
    // The keys both Ceres windows have; `fewest` samples a window must hold (the 3x4 matrix's 11
    // parameters need 6 tips, the intrinsics' at most 7 need 3).
    auto window_keys = [&](auto& c, auto& w, int fewest) {
      c.Field("window_length", w.window_length, core::In(fewest, 1000000), "samples kept");
      c.Field("loss", w.loss, kLosses, "robust loss");
      c.Field("loss_scale_px", w.loss_scale_px, core::Positive(), "(px)");
      c.Field("forgetting_factor_per_s", w.forgetting_factor_per_s, core::AboveUpTo(0.0, 1.0),
              "weight of a sample this old, per second (1 = all equal)");
      c.Field("resolve_every", w.resolve_every, core::In(1, 1000000), "updates between solves");
      c.Field("min_samples", w.min_samples, core::In(fewest, 1000000),
              "no solve before this many (<= window_length)");
      c.Field("max_iterations", w.max_iterations, core::In(1, 10000),
              "Levenberg-Marquardt iterations per solve");
    };
    a.Section("ceres", [&](auto& c) { window_keys(c, ceres, 6); });
    a.Section("intrinsics", [&](auto& c) {
      registration::CeresIntrinsicsConfig& k = intrinsics;
      window_keys(c, k, 3);
      c.Field("estimate_distortion", k.estimate_distortion,
              "estimate k1 (radial, on normalised coordinates); false keeps it 0");
      c.Field("estimate_rates", k.estimate_rates, "f, cx, cy linear in time over the window");
      c.Field("pixel_sigma_px", k.pixel_sigma_px, core::Positive(),
              "measurement noise the priors are weighed against (px)");
      c.Field("prior_focal_px", k.prior_focal_px, core::Positive(),
              "prior sigma of f about the last estimate (px)");
      c.Field("prior_principal_px", k.prior_principal_px, core::Positive(),
              "prior sigma of cx, cy about the last estimate (px)");
      c.Field("prior_k1", k.prior_k1, core::Positive(),
              "prior sigma of k1 about the last estimate");
      c.Field("prior_rate_px_per_s", k.prior_rate_px_per_s, core::Positive(),
              "prior sigma of each rate about the last estimate (px/s)");
    });
  }

  /// Checks the ranges, places the cameras and checks each part. Throws core::InputError.
  void Finalize();
};

/// scenarios/registration.yaml (or `path`) with `overrides` (--set) applied, finalized.
RegistrationStudyConfig LoadRegistrationStudyFile(const std::string& path,
                                                  const std::vector<std::string>& overrides);

/// One method's a-priori errors per report window; index `windows` is the whole run.
struct RegistrationMethodErrors {
  std::vector<ErrorStats> reproj_px;  ///< reprojection of the true tip, both cameras (px)
  std::vector<ErrorStats> tip_m;      ///< the measured tip triangulated through the pair (m)
};

struct RegistrationStudy {
  RegistrationStudyConfig config;
  std::size_t frames = 0;
  std::size_t windows = 0;
  std::array<double, 2> dlt_reprojection_rms_px{};  ///< in-sample, left / right
  /// static (the calibration DLT), lms, ceres, intrinsics.
  std::array<RegistrationMethodErrors, 4> methods;
  int failed_triangulations = 0;
};
inline constexpr std::array<const char*, 4> kRegistrationMethods = {"static", "lms", "ceres",
                                                                    "intrinsics"};

/// Runs the study. Throws core::InputError naming `file` when the calibration DLT fails.
RegistrationStudy RunRegistrationStudy(const RegistrationStudyConfig& config,
                                       const std::string& file);

}  // namespace vsfix::studies
