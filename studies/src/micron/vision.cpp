// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/micron/vision.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "vsfix/core/error.h"

namespace vsfix::studies {

namespace {

constexpr int kCurveSamples = 200;  // samples of each vein curve scored against the truth

}  // namespace

const char* RegistrationName(MicronRegistration method) {
  switch (method) {
    case MicronRegistration::kStatic:
      return "static";
    case MicronRegistration::kLms:
      return "lms";
    case MicronRegistration::kCeres:
      return "ceres";
    case MicronRegistration::kIntrinsics:
      return "intrinsics";
  }
  return "?";
}

void MicronVisionConfig::Validate() const {
  auto positive = [](double v, const char* field) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      std::ostringstream msg;
      msg << "micron.vision." << field << " must be > 0, got " << v;
      throw core::InputError(msg.str());
    }
  };
  positive(camera_rate_hz, "camera_rate_hz");
  positive(vein_rate_hz, "vein_rate_hz");
  if (vein_rate_hz > camera_rate_hz) {
    throw core::InputError("micron.vision.vein_rate_hz must be <= camera_rate_hz");
  }
  if (!(vein_latency_s >= 0.0) || !std::isfinite(vein_latency_s)) {
    throw core::InputError("micron.vision.vein_latency_s must be >= 0");
  }
  if (!(record_duration_s >= 0.0)) {
    throw core::InputError("micron.vision.record_duration_s must be >= 0");
  }
  positive(calibration_s, "calibration_s");
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(calibration_centre_m[i])) {
      core::FailField("micron.vision.calibration_centre_m", "finite", calibration_centre_m[i]);
    }
    positive(calibration_half_extent_m[i], "calibration_half_extent_m");
  }
  if (!(lms_eta > 0.0) || lms_eta > 1.0)
    core::FailField("micron.vision.lms_eta", "in (0, 1]", lms_eta);
  if (!(registration_latency_s > 0.0) || registration_latency_s > 1.0) {
    core::FailField("micron.vision.registration_latency_s", "in (0, 1]", registration_latency_s);
  }
  ceres.Validate("micron.vision.ceres.");  // not settable: the defaults
  intrinsics.Validate("vision.intrinsics_");
  if (intrinsics.estimate_distortion) {
    // No scenario key sets it (MicronVisionConfig fixes it false): the trackers triangulate with
    // M() alone, without undistorting their pixels.
    throw std::logic_error("MicronVisionConfig: intrinsics.estimate_distortion must be false");
  }
  vein.Validate();
  tip.Validate();
}

void MicronVisionStats::Merge(const MicronVisionStats& o) {
  vein_sum2 += o.vein_sum2;
  vein_max = std::max(vein_max, o.vein_max);
  vein_samples += o.vein_samples;
  filled_sum2 += o.filled_sum2;
  filled_max = std::max(filled_max, o.filled_max);
  filled_samples += o.filled_samples;
  vein_updates += o.vein_updates;
  vein_filled += o.vein_filled;
  vein_failed += o.vein_failed;
  vein_seconds += o.vein_seconds;
  tip_sum2 += o.tip_sum2;
  tip_max = std::max(tip_max, o.tip_max);
  tip_frames += o.tip_frames;
  tip_found += o.tip_found;
  frames += o.frames;
  render_seconds += o.render_seconds;
  camera_px.Merge(o.camera_px);
  registration_updates += o.registration_updates;
  residual_px.Merge(o.residual_px);
}

double MicronVisionStats::VeinRms() const {
  return vein_samples ? std::sqrt(vein_sum2 / vein_samples) : 0.0;
}
double MicronVisionStats::FilledRms() const {
  return filled_samples ? std::sqrt(filled_sum2 / filled_samples) : 0.0;
}
double MicronVisionStats::TipRms() const {
  return tip_found ? std::sqrt(tip_sum2 / tip_found) : 0.0;
}

void MicronVisionStats::AddCameraError(const registration::CameraMatrix& M_L,
                                       const registration::CameraMatrix& M_R,
                                       const registration::CameraMatrix& true_L,
                                       const registration::CameraMatrix& true_R,
                                       const std::vector<Eigen::Vector3d>& points_W) {
  for (const Eigen::Vector3d& P : points_W) {
    camera_px.Add((registration::Project(M_L, P) - registration::Project(true_L, P)).norm());
    camera_px.Add((registration::Project(M_R, P) - registration::Project(true_R, P)).norm());
  }
}

double DistanceToPolyline(const std::vector<Eigen::Vector3d>& line, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Eigen::Vector3d ab = line[i + 1] - line[i];
    const double w =
        std::clamp((p - line[i]).dot(ab) / std::max(1e-30, ab.squaredNorm()), 0.0, 1.0);
    best = std::min(best, (p - line[i] - w * ab).squaredNorm());
  }
  return std::sqrt(best);
}

datasets::DatasetInfo MicronDatasetInfo(const sim::StereoMicroscope& scope,
                                        const MicronVisionConfig& config, std::uint64_t seed) {
  Eigen::Matrix3d K_L, K_R;
  Eigen::Isometry3d X_WL, X_WR;
  registration::DecomposeCameraMatrix(scope.CameraMatrixLeft(), K_L, X_WL);
  registration::DecomposeCameraMatrix(scope.CameraMatrixRight(), K_R, X_WR);
  datasets::DatasetInfo info;
  info.name = "micron_vein";
  info.scenario = "micron";
  info.seed = seed;
  datasets::CameraInfo left;
  left.name = "left";
  left.width_px = scope.config().width_px;
  left.height_px = scope.config().height_px;
  left.K = K_L;
  // The lens (both cameras'): replay undistorts with it, as the trial's vision nodes did.
  if (scope.config().HasDistortion()) {
    const auto& k = scope.config().distortion;
    left.distortion.assign(k.data(), k.data() + k.size());
  }
  left.stereo = true;
  left.X_LR = X_WL.inverse() * X_WR;
  datasets::CameraInfo right = left;
  right.name = "right";
  right.K = K_R;
  right.stereo = false;
  right.X_LR.reset();
  info.cameras = {left, right};
  info.rates_hz = {{"camera", config.camera_rate_hz},
                   {"vein", config.vein_rate_hz},
                   {"ground_truth", config.camera_rate_hz}};
  datasets::ObjectInfo tip{
      "tip", Eigen::Isometry3d::Identity(), {{"radius_m", scope.config().tip_radius_m}}};
  datasets::ObjectInfo vein{"vein",
                            Eigen::Isometry3d::Identity(),
                            {{"standoff_m", config.standoff_m},
                             {"width_m", scope.config().vein_width_m},
                             {"vein_latency_s", config.vein_latency_s}}};
  datasets::ObjectInfo camera{"camera_left", X_WL, {}};
  info.objects = {tip, vein, camera};
  return info;
}

void MicronVisionStats::AddVeinResult(const perception::VeinResult& result,
                                      const std::vector<Eigen::Vector3d>& vein_truth_W) {
  ++vein_updates;
  vein_seconds += result.seconds;
  if (!result.curve_W) {
    ++vein_failed;
    return;
  }
  if (result.filled) ++vein_filled;
  const fixtures::BSplineCurve& c = *result.curve_W;
  for (int i = 0; i < kCurveSamples; ++i) {
    const double u =
        c.MinParameter() + (c.MaxParameter() - c.MinParameter()) * i / (kCurveSamples - 1);
    const double d = DistanceToPolyline(vein_truth_W, c.Evaluate(u));
    vein_sum2 += d * d;
    vein_max = std::max(vein_max, d);
    ++vein_samples;
    if (result.filled) {
      filled_sum2 += d * d;
      filled_max = std::max(filled_max, d);
      ++filled_samples;
    }
  }
}

}  // namespace vsfix::studies
