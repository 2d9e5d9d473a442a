// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/micron/vision.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "vsfix/core/error.h"

namespace vsfix::studies {

namespace {

constexpr int kCurveSamples = 200;  // samples of each vein curve scored against the truth

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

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

MicronVisionSource::MicronVisionSource(const sim::StereoMicroscope& scope,
                                       std::vector<Eigen::Vector3d> vein_truth_W,
                                       const MicronVisionConfig& config, std::uint64_t seed,
                                       datasets::DatasetWriter* recorder)
    : scope_(scope),
      vein_truth_W_(std::move(vein_truth_W)),
      config_(config),
      seed_(seed),
      recorder_(recorder),
      vein_(scope.CameraMatrixLeft(), scope.CameraMatrixRight(), config.vein),
      tip_(scope.CameraMatrixLeft(), scope.CameraMatrixRight(), config.tip) {
  config_.Validate();
  frames_per_vein_ =
      std::max(1, static_cast<int>(std::lround(config_.camera_rate_hz / config_.vein_rate_hz)));
  if (recorder_) {
    // The true vein: one ground-truth row per polyline point at stamp 0 (position = the point).
    for (const Eigen::Vector3d& p : vein_truth_W_) {
      datasets::GroundTruthSample g;
      g.stamp = core::Stamp{};
      g.object = "vein";
      g.X_FO = Eigen::Isometry3d::Identity();
      g.X_FO.translation() = p;
      recorder_->AddGroundTruth(g);
    }
  }
}

fixtures::CompoundFixture MicronVisionSource::Raised(const fixtures::BSplineCurve& curve_W) const {
  std::vector<Eigen::Vector3d> points = curve_W.ControlPoints();
  for (Eigen::Vector3d& p : points) p.z() += config_.standoff_m;
  return fixtures::CompoundFixture(
      {fixtures::BSplineCurve(std::move(points), curve_W.Degree(), curve_W.Knots())});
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

void MicronVisionSource::Score(const perception::VeinResult& result) {
  stats_.AddVeinResult(result, vein_truth_W_);
}

fixtures::CompoundFixture MicronVisionSource::Initial() {
  if (!initial_) {
    // 003: the initial unoccluded view of the vein, before the tool enters the field.
    const Eigen::Vector3d no_tool = Eigen::Vector3d::Constant(std::nan(""));
    const sim::StereoFrame frame = scope_.Render(no_tool, seed_ * 1000003 + 999983);
    const perception::VeinResult result = vein_.Update(frame.left, frame.right);
    if (!result.curve_W) {
      throw std::runtime_error("micron vision: no vein in the unoccluded view (" +
                               perception::Describe(result.status) + ")");
    }
    Score(result);
    initial_ = *result.curve_W;
    if (recorder_) {
      // Frame 0 of a recording is this unoccluded view (no tip ground truth): replay starts its
      // tracker from it as the trial did.
      core::ImageFrame image;
      image.stamp = core::Stamp{};
      image.index = 0;
      image.left = frame.left;
      image.right = frame.right;
      recorder_->AddFrame(image);
    }
  }
  return Raised(*initial_);
}

std::optional<fixtures::CompoundFixture> MicronVisionSource::OnCamera(
    double t_s, const Eigen::Vector3d& tip_true_W) {
  const auto t0 = std::chrono::steady_clock::now();
  const sim::StereoFrame frame =
      scope_.Render(tip_true_W, seed_ * 1000003 + static_cast<std::uint64_t>(frame_));
  stats_.render_seconds += Seconds(t0);
  ++stats_.frames;

  const perception::TipResult tip = tip_.Update(frame.left, frame.right);
  ++stats_.tip_frames;
  if (tip.ok()) {
    const double e = (tip.tip_W - tip_true_W).norm();
    stats_.tip_sum2 += e * e;
    stats_.tip_max = std::max(stats_.tip_max, e);
    ++stats_.tip_found;
  }

  if (frame_ % frames_per_vein_ == 0) {
    const perception::VeinResult result = vein_.Update(frame.left, frame.right);
    Score(result);
    if (result.curve_W) pending_.push_back({t_s + config_.vein_latency_s, *result.curve_W});
  }

  if (recorder_ && (config_.record_duration_s <= 0.0 || t_s <= config_.record_duration_s + 1e-9)) {
    // Trial time t is recorded at stamp t + one camera period (frame 0 is the unoccluded view).
    const core::Stamp stamp = core::Stamp::FromSeconds(t_s + camera_period_s());
    core::ImageFrame image;
    image.stamp = stamp;
    image.index = frame_ + 1;
    image.camera = 0;
    image.left = frame.left;
    image.right = frame.right;
    recorder_->AddFrame(image);
    datasets::GroundTruthSample g;
    g.stamp = stamp;
    g.object = "tip";
    g.X_FO = Eigen::Isometry3d::Identity();
    g.X_FO.translation() = tip_true_W;
    recorder_->AddGroundTruth(g);
  }
  ++frame_;

  std::optional<fixtures::CompoundFixture> ready;
  while (!pending_.empty() && pending_.front().ready_s <= t_s + 1e-9) {
    ready = Raised(pending_.front().curve_W);
    pending_.pop_front();
  }
  return ready;
}

}  // namespace vsfix::studies
