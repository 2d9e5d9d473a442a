// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/registration/drift_study.h"

#include <cmath>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>

#include "vsfix/core/error.h"
#include "vsfix/registration/triangulation.h"

namespace vsfix::studies {
namespace {

using registration::CameraMatrix;

Eigen::Vector2d Get2(const core::Config& c, const std::string& key) {
  const std::vector<double> v = c.GetDoubles(key);
  if (v.size() != 2) c.Fail(key, "must have 2 numbers, got " + std::to_string(v.size()));
  return {v[0], v[1]};
}
Eigen::Vector3d Get3(const core::Config& c, const std::string& key) {
  const std::vector<double> v = c.GetDoubles(key);
  if (v.size() != 3) c.Fail(key, "must have 3 numbers, got " + std::to_string(v.size()));
  return {v[0], v[1], v[2]};
}
double GetPositive(const core::Config& c, const std::string& key) {
  const double v = c.GetDouble(key);
  if (!(v > 0.0) || !std::isfinite(v)) {
    std::ostringstream s;
    s << "must be > 0, got " << v;
    c.Fail(key, s.str());
  }
  return v;
}
registration::RobustLoss GetLoss(const core::Config& c, const std::string& key) {
  const std::string name = c.GetString(key);
  if (name == "none") return registration::RobustLoss::kNone;
  if (name == "huber") return registration::RobustLoss::kHuber;
  if (name == "cauchy") return registration::RobustLoss::kCauchy;
  c.Fail(key, "must be none, huber or cauchy, got '" + name + "'");
}

}  // namespace

RegistrationStudyConfig LoadRegistrationStudy(const core::Config& cfg, const std::string& file) {
  RegistrationStudyConfig s;
  const std::int64_t seed = cfg.GetInt("seed");
  if (seed < 0) cfg.Fail("seed", "must be >= 0");
  s.seed = static_cast<unsigned>(seed);
  s.duration_s = GetPositive(cfg, "duration_s");
  s.rate_hz = GetPositive(cfg, "rate_hz");
  s.calibration_s = GetPositive(cfg, "calibration_s");
  if (s.calibration_s >= s.duration_s) cfg.Fail("calibration_s", "must be < duration_s");
  s.report_window_s = GetPositive(cfg, "report_window_s");
  s.pixel_noise_px = cfg.GetDoubleIn("pixel_noise_px", 0.0, 100.0, 0.3);
  s.tracker_noise_m = cfg.GetDoubleIn("tracker_noise_m", 0.0, 0.01, 5e-6);

  const core::Config cam = cfg.Section("camera");
  const core::Config drift = cfg.Section("drift");
  const core::Config tip = cfg.Section("tip");
  s.tip.centre_W = Get3(tip, "centre_m");
  s.tip.half_extent_m = Get3(tip, "half_extent_m");
  s.tip.period_s = Get3(tip, "period_s");
  s.tip.phase_rad = Get3(tip, "phase_rad");
  if (!(s.tip.period_s.minCoeff() > 0.0)) tip.Fail("period_s", "must be > 0");
  const double distance_m = GetPositive(cam, "distance_m");
  const double half_angle =
      cam.GetDoubleIn("stereo_half_angle_deg", 0.5, 45.0, 6.0) * std::numbers::pi / 180.0;
  for (int k = 0; k < 2; ++k) {
    registration::DriftingCamera& c = s.cameras[k];
    c.f_px = GetPositive(cam, "f_px");
    c.c_px = Get2(cam, "c_px");
    c.k1 = cam.GetDoubleIn("k1", -1.0, 1.0, 0.0);
    c.f_scale_per_s = drift.GetDoubleIn("f_scale_per_s", -0.1, 0.1, 0.0);
    c.c_shift_px_per_s = Get2(drift, "c_shift_px_per_s");
    const double a = (k == 0 ? -1.0 : 1.0) * half_angle;
    const Eigen::Vector3d eye =
        s.tip.centre_W + distance_m * Eigen::Vector3d(std::sin(a), 0.0, std::cos(a));
    c.X_WC = registration::LookAt(eye, s.tip.centre_W, Eigen::Vector3d::UnitY());
  }

  const core::Config dlt = cfg.Section("dlt");
  s.dlt.refine = dlt.GetBool("refine");
  s.dlt.loss = GetLoss(dlt, "loss");
  s.dlt.loss_scale_px = GetPositive(dlt, "loss_scale_px");
  s.lms_eta = cfg.Section("lms").GetDouble("eta");
  const core::Config ceres = cfg.Section("ceres");
  s.ceres.window_length = static_cast<int>(ceres.GetInt("window_length"));
  s.ceres.loss = GetLoss(ceres, "loss");
  s.ceres.loss_scale_px = ceres.GetDouble("loss_scale_px");
  s.ceres.forgetting_factor_per_s = ceres.GetDouble("forgetting_factor_per_s");
  s.ceres.resolve_every = static_cast<int>(ceres.GetInt("resolve_every"));
  s.ceres.min_samples = static_cast<int>(ceres.GetInt("min_samples"));
  s.ceres.max_iterations = static_cast<int>(ceres.GetInt("max_iterations"));
  cfg.RejectUnknownKeys();
  try {
    s.dlt.Validate();
    registration::LmsConfig lms;
    lms.eta = s.lms_eta;
    lms.Validate();
    s.ceres.Validate();
  } catch (const core::InputError& e) {
    throw core::InputError(file + ": " + e.what());
  }
  return s;
}

namespace {

struct Frame {
  double t_s;
  Eigen::Vector3d P_true, P_meas;
  std::array<Eigen::Vector2d, 2> p_true, p_meas;
};

std::vector<Frame> Simulate(const RegistrationStudyConfig& s) {
  std::mt19937 rng(s.seed);
  std::normal_distribution<double> px(0.0, 1.0), tracker(0.0, 1.0);
  std::vector<Frame> frames;
  const int n = static_cast<int>(std::floor(s.duration_s * s.rate_hz));
  frames.reserve(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    Frame f;
    f.t_s = k / s.rate_hz;
    f.P_true = s.tip.At(f.t_s);
    f.P_meas =
        f.P_true + s.tracker_noise_m * Eigen::Vector3d(tracker(rng), tracker(rng), tracker(rng));
    for (int c = 0; c < 2; ++c) {
      f.p_true[c] = s.cameras[c].Project(f.P_true, f.t_s);
      f.p_meas[c] = f.p_true[c] + s.pixel_noise_px * Eigen::Vector2d(px(rng), px(rng));
    }
    frames.push_back(f);
  }
  return frames;
}

}  // namespace

RegistrationStudy RunRegistrationStudy(const RegistrationStudyConfig& config,
                                       const std::string& file) {
  const RegistrationStudyConfig& s = config;
  const std::vector<Frame> frames = Simulate(s);

  // Calibration: the DLT of each camera on the first calibration_s seconds.
  std::array<registration::DltResult, 2> dlt;
  for (int c = 0; c < 2; ++c) {
    std::vector<Eigen::Vector2d> p;
    std::vector<Eigen::Vector3d> P;
    for (const Frame& f : frames) {
      if (f.t_s >= s.calibration_s) break;
      p.push_back(f.p_meas[c]);
      P.push_back(f.P_meas);
    }
    dlt[c] = registration::EstimateDlt(p, P, s.dlt);
    if (dlt[c].status != registration::DltStatus::kOk) {
      throw core::InputError(file + ": calibration of the " + (c == 0 ? "left" : "right") +
                             " camera failed: " + dlt[c].message);
    }
  }

  // Methods 0 static, 1 LMS, 2 Ceres; one registration per camera each.
  std::array<std::array<std::unique_ptr<registration::AdaptiveRegistration>, 2>, 2> adaptive;
  for (int c = 0; c < 2; ++c) {
    registration::LmsConfig lms;
    lms.eta = s.lms_eta;
    lms.normalisation = dlt[c].normalisation;
    registration::CeresWindowConfig ceres = s.ceres;
    ceres.normalisation = dlt[c].normalisation;
    adaptive[0][c] = std::make_unique<registration::LmsRegistration>(lms);
    adaptive[1][c] = std::make_unique<registration::CeresWindowRegistration>(ceres);
    for (auto& method : adaptive) method[c]->Reset(dlt[c].M);
  }
  auto matrix = [&](int method, int c) -> const CameraMatrix& {
    return method == 0 ? dlt[c].M : adaptive[method - 1][c]->M();
  };

  const std::size_t windows = static_cast<std::size_t>(
      std::ceil((s.duration_s - s.calibration_s) / s.report_window_s - 1e-9));
  RegistrationStudy out;
  out.config = s;
  out.frames = frames.size();
  out.windows = windows;
  for (RegistrationMethodErrors& e : out.methods) {
    // Index `windows` holds the overall figures.
    e.reproj_px.assign(windows + 1, ErrorStats{});
    e.tip_m.assign(windows + 1, ErrorStats{});
  }
  int& failed_triangulations = out.failed_triangulations;
  for (const Frame& f : frames) {
    if (f.t_s < s.calibration_s) continue;
    const std::size_t w = std::min(
        windows - 1, static_cast<std::size_t>((f.t_s - s.calibration_s) / s.report_window_s));
    // A-priori figures: each method predicts with what it knew before this frame, against the
    // simulation's truth (noise-free pixels, true tip), which no method sees.
    for (int m = 0; m < 3; ++m) {
      for (std::size_t slot : {w, windows}) {
        for (int c = 0; c < 2; ++c) {
          out.methods[m].reproj_px[slot].Add(
              (registration::Project(matrix(m, c), f.P_true) - f.p_true[c]).norm());
        }
      }
      const registration::TriangulationResult tri =
          registration::Triangulate(matrix(m, 0), matrix(m, 1), f.p_meas[0], f.p_meas[1]);
      if (!tri.ok) {
        ++failed_triangulations;
        continue;
      }
      for (std::size_t slot : {w, windows}) {
        out.methods[m].tip_m[slot].Add((tri.P_W - f.P_true).norm());
      }
    }
    const core::Stamp t = core::Stamp::FromSeconds(f.t_s);
    for (auto& method : adaptive) {
      for (int c = 0; c < 2; ++c) method[c]->Update(f.p_meas[c], f.P_meas, t);
    }
  }

  out.dlt_reprojection_rms_px = {dlt[0].reprojection_rms_px, dlt[1].reprojection_rms_px};
  return out;
}

}  // namespace vsfix::studies
