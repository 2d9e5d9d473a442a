// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <memory>
#include <vector>

#include "vsfix/core/stamp.h"
#include "vsfix/registration/camera.h"

namespace vsfix::registration {

/// Keeps a camera matrix up to date from a stream of tip correspondences (2D tip in the image,
/// 3D tip from the tracker), after an initial calibration (003 II-B). One Update per camera frame.
class AdaptiveRegistration {
 public:
  virtual ~AdaptiveRegistration() = default;
  /// Starts from the calibration M (world m -> px), forgetting all samples.
  virtual void Reset(const CameraMatrix& M) = 0;
  /// One correspondence: p_px seen at time t for the world point P_W (m).
  virtual void Update(const Eigen::Vector2d& p_px, const Eigen::Vector3d& P_W, core::Stamp t) = 0;
  /// The current estimate (world m -> px), any scale.
  virtual const CameraMatrix& M() const = 0;
};

/// The paper's LMS rule (003 eq. 1, restated in DESIGN.md section 6): M <- M + eta (p - M P) P^T.
///
/// Normalisation chosen here: the rule runs on M_n = T2 M T3^-1 in the Hartley coordinates of the
/// calibration (`normalisation`, e.g. DltResult::normalisation), with M_n scaled at Reset so that
/// the depth row gives 1 at the workspace centroid (M_n(2,3) = 1). M_n P_n is divided by its third
/// component, so p - M P is the normalised 2D error with a zero third entry: the depth row stays as
/// calibrated and only the rows that carry focal length and principal point (the focus drift)
/// adapt. Near the centroid (third component ~ 1) this is the gradient step of the squared error.
/// In these units ||P_n||^2 ~ 4, so LMS is stable for eta < ~0.5 and eta is dimensionless; the
/// paper's eta ~ 1e-6 belongs to raw units (px and mm, ||P||^2 ~ 1e3-1e4) and corresponds to
/// eta ~ 1e-3 - 1e-2 here.
struct LmsConfig {
  double eta = 0.01;
  HartleyNormalisation normalisation;  ///< identity = raw units (then eta must be tiny)
  /// Throws core::InputError naming the field: eta in (0, 1], scales > 0 and finite.
  void Validate() const;
};

/// 003 eq. 1. Update() is fixed-size arithmetic: no allocation, no throw.
class LmsRegistration final : public AdaptiveRegistration {
 public:
  /// Validates the config (throws core::InputError).
  explicit LmsRegistration(const LmsConfig& config);
  void Reset(const CameraMatrix& M) override;
  void Update(const Eigen::Vector2d& p_px, const Eigen::Vector3d& P_W, core::Stamp t) override;
  const CameraMatrix& M() const override { return M_; }

 private:
  LmsConfig config_;
  Eigen::Matrix3d T2_inv_;
  Eigen::Matrix4d T3_;
  CameraMatrix M_n_;
  CameraMatrix M_;
};

/// Ceres sliding-window refinement: keeps the last `window_length` samples and, every
/// `resolve_every` updates, minimises sum_i w_i rho(|Project(M, P_i) - p_i|^2) over M (on the unit
/// sphere of Hartley-normalised matrices, starting from the current M), with
/// w_i = forgetting_factor_per_s ^ (t_newest - t_i) and rho the robust loss (scale in px).
struct CeresWindowConfig {
  int window_length = 300;  ///< samples (10 s at 30 Hz)
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale_px = 1.0;
  double forgetting_factor_per_s = 0.8;  ///< in (0, 1]; 1 = all samples in the window equal
  int resolve_every = 30;                ///< updates between solves
  int min_samples =
      150;  ///< no solve before the window holds this many (11 parameters need spread)
  int max_iterations = 10;             ///< Levenberg-Marquardt iterations per solve
  HartleyNormalisation normalisation;  ///< conditioning of the solve (e.g. the DLT's)
  /// Throws core::InputError naming the field when a value is out of range.
  void Validate() const;
};

class CeresWindowRegistration final : public AdaptiveRegistration {
 public:
  /// Validates the config (throws core::InputError). Allocates the window once.
  explicit CeresWindowRegistration(const CeresWindowConfig& config);
  void Reset(const CameraMatrix& M) override;
  /// Stores the sample; every resolve_every updates runs a solve (allocates: not for a 2 kHz tick).
  void Update(const Eigen::Vector2d& p_px, const Eigen::Vector3d& P_W, core::Stamp t) override;
  const CameraMatrix& M() const override { return M_; }

  /// Runs the window solve now (used by Update; public for benchmarks). False when skipped or
  /// when Ceres reports failure (M is then kept).
  bool Solve();
  int solves() const { return solves_; }

 private:
  struct Sample {
    Eigen::Vector2d p_px;
    Eigen::Vector3d P_W;
    core::Stamp t;
  };
  CeresWindowConfig config_;
  std::vector<Sample> window_;  // ring buffer of capacity window_length
  std::size_t next_ = 0;
  std::size_t count_ = 0;
  int since_solve_ = 0;
  int solves_ = 0;
  CameraMatrix M_;
};

}  // namespace vsfix::registration
