// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The registration study (003 section II-B): a stereo pair whose focal length and principal point
// drift, a tracked tool tip wandering through the workspace; static DLT (calibrated on the first
// seconds) vs LMS (003 eq. 1) vs the Ceres sliding window, each predicting a-priori against the
// simulation's truth (noise-free pixels, the true tip) that no method sees.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "vsfix/core/config.h"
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
  std::array<registration::DriftingCamera, 2> cameras;  // left, right
  registration::TipTrajectory tip;
  registration::DltConfig dlt;
  double lms_eta = 0.01;
  registration::CeresWindowConfig ceres;
};

/// Reads the study (`file` names it in errors). Throws core::InputError `FILE:LINE: KEY ...`.
RegistrationStudyConfig LoadRegistrationStudy(const core::Config& cfg, const std::string& file);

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
  /// static (the calibration DLT), lms, ceres.
  std::array<RegistrationMethodErrors, 3> methods;
  int failed_triangulations = 0;
};
inline constexpr std::array<const char*, 3> kRegistrationMethods = {"static", "lms", "ceres"};

/// Runs the study. Throws core::InputError naming `file` when the calibration DLT fails.
RegistrationStudy RunRegistrationStudy(const RegistrationStudyConfig& config,
                                       const std::string& file);

}  // namespace vsfix::studies
