// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The Visual Servoing Fixture's alternative through ViSP (issue 3): image-based visual servoing
// (vpServo, eye-in-hand) on the four corners of the target connector B, its camera twist turned
// into a guidance wrench through a damping matrix, behind the same interface as
// fixtures::VisualServoingFixture (000 section IV-B): same robot inputs (X_WT, V_WT_W, X_TS), and
// instead of the tracked pose X_WB the image features themselves (current and desired corner
// pixels and their depths). ViSP stays in the .cpp (compiled as C++17).
//
// Law (one Update):
//   s, s*  = K^-1 [u v 1]^T of the current / desired corners (normalised image coordinates),
//   V_C    = -lambda L^+ (s - s*)          (vpServo EYEINHAND_CAMERA, L = L(s) or (L(s) +
//   L(s*))/2), V_T    = Adjoint(X_TC) V_C             (the same rigid motion, about T's origin, in
//   T), V_T   <- [0, 0, w_z, v_x, v_y, 0]      (the DOF the paper's VS fixture controls:
//   translation in
//                                           the tool XY plane and rotation about the tool z axis),
//   w_T    = D V_T,  D = diag(D_r, D_r, D_r, D_l, D_l, D_l).
// For small errors this is a spring of stiffness D * lambda at the image feature level, so the
// defaults (lambda = 5 /s, D_l = 800 N s/m, D_r = 10 N m s/rad) match the VS fixture's default
// 4000 N/m and 50 N m/rad. The tool twist V_WT_W is not fed back (the law is a velocity command;
// the robot's impedance supplies the damping of the actual motion).

#include <Eigen/Core>
#include <array>
#include <memory>

#include "vsfix/core/transform.h"
#include "vsfix/fixtures/arbitrator.h"

namespace vsfix::servo {

namespace internal {
class VispServoLaw;
}  // namespace internal

/// Which interaction matrix vpServo uses: L(s) at the current features, or the mean of L(s) and
/// L(s*) (vpServo::CURRENT / vpServo::MEAN).
enum class InteractionMatrix { kCurrent, kMean };

/// The four corners of a connector in one image, in the connector frame's order (-x,-y), (+x,-y),
/// (+x,+y), (-x,+y) (as sim::CubesatGroundTruth::target_corners_px and
/// perception::ConnectorDetection::corners_px), with the depth of each corner.
struct CornerFeatures {
  std::array<Eigen::Vector2d, 4> corners_px{};        ///< (u, v) pixels
  std::array<double, 4> depth_m{1.0, 1.0, 1.0, 1.0};  ///< z of each corner in C (m), > 0
};

/// Corners of a width_m x height_m connector at X_CB (x along the width, in B's z = 0 plane)
/// projected by the pinhole K (no distortion), with their depths in C.
CornerFeatures ProjectConnectorCorners(const Eigen::Matrix3d& K, const core::Isometry3d& X_CB,
                                       double width_m, double height_m);

/// The desired features: where the target connector's corners appear when it is aligned with the
/// in-hand connector S, i.e. B at X_SB = Translation(0, 0, approach_distance_m) (0: mated; the
/// current approach distance keeps the depth error, which the fixture does not control, out of
/// s - s*). X_CB* = X_TC^-1 * X_TS * X_SB.
CornerFeatures DesiredConnectorCorners(const Eigen::Matrix3d& K, const core::Isometry3d& X_TC,
                                       const core::Isometry3d& X_TS, double width_m,
                                       double height_m, double approach_distance_m = 0.0);

/// Configuration (aggregate with defaults; the camera defaults are sim::PinholeCamera's and the
/// hand-eye X_TC is identity).
struct VispServoFixtureConfig {
  /// Pinhole intrinsics of the in-hand camera (fx, fy > 0, finite, last row 0 0 1).
  Eigen::Matrix3d K =
      (Eigen::Matrix3d() << 500.0, 0.0, 511.5, 0.0, 500.0, 383.5, 0.0, 0.0, 1.0).finished();
  core::Isometry3d X_TC = core::Isometry3d::Identity();  ///< hand-eye: camera C on tool T
  double gain_per_s = 5.0;                               ///< lambda of vpServo (1/s), > 0
  InteractionMatrix interaction = InteractionMatrix::kCurrent;
  double damping_n_s_per_m = 800.0;               ///< D_l, translational damping, > 0
  double rotational_damping_nm_s_per_rad = 10.0;  ///< D_r, rotational damping, > 0

  /// Throws core::InputError naming the field ("servo.visp.gain_per_s must be > 0 and finite, got
  /// 0"), also for a bad K or a non-rigid X_TC.
  void Validate() const;
};

/// Inputs of one tick: the robot part is fixtures::VisualServoingInput's, the target is given as
/// image features instead of a pose.
struct VispServoInput {
  core::Isometry3d X_WT = core::Isometry3d::Identity();  ///< tool pose (robot kinematics)
  core::Vector6d V_WT_W = core::Vector6d::Zero();  ///< tool twist [w; v] in W (checked, not used)
  core::Isometry3d X_TS = core::Isometry3d::Identity();  ///< in-hand subsystem connector offset
  CornerFeatures current;     ///< target corners in the current image, depths estimated (e.g. X_CB)
  CornerFeatures desired;     ///< DesiredConnectorCorners(K, X_TC, X_TS, ...)
  bool target_valid = false;  ///< false when the target is not found / not tracked
};

enum class VispServoStatus {
  kOk,
  kTargetInvalid,  ///< target_valid false, non-finite input or a depth <= 0: zero wrench
  kServoFailed,    ///< vpServo threw (e.g. degenerate features): zero wrench
};

/// One tick of the ViSP-based fixture.
struct VispServoOutput {
  VispServoStatus status = VispServoStatus::kTargetInvalid;
  /// Wrench [tau; f] about T's origin, in T (N m; N): tau_x = tau_y = f_z = 0.
  core::Vector6d w_T = core::Vector6d::Zero();
  /// The same wrench about S's origin, in S (core::TransformWrench(X_TS^-1, w_T)), the frame of
  /// fixtures::VisualServoingOutput::w_S.
  core::Vector6d w_S = core::Vector6d::Zero();
  core::Vector6d V_C = core::Vector6d::Zero();  ///< vpServo's camera twist [w; v], about C in C
  core::Vector6d V_T = core::Vector6d::Zero();  ///< restricted twist [w; v] about T in T (w_T / D)
  Eigen::Matrix<double, 8, 1> feature_error = Eigen::Matrix<double, 8, 1>::Zero();  ///< s - s*
};

/// The fixture. Holds a vpServo task and its 4 + 4 point features, updated in place on each call.
/// Update never throws. It is NOT allocation-free: vpServo::computeControlLaw builds its
/// interaction matrix, pseudo-inverse (SVD) and result as heap-allocated vpMatrix / vpColVector
/// temporaries (malloc / realloc) on every call: 182 (CURRENT) and 228 (MEAN) allocations per
/// Update with Debian 12's ViSP 3.5, steady from call to call (tests/servo/visp_servo_fixture_test
/// .cpp, bench/visp_servo_bench.cpp). Keep it off the hard real-time path or accept that.
class VispServoFixture {
 public:
  /// Throws core::InputError when config.Validate() does.
  explicit VispServoFixture(const VispServoFixtureConfig& config);
  ~VispServoFixture();
  VispServoFixture(VispServoFixture&&) noexcept;
  VispServoFixture& operator=(VispServoFixture&&) noexcept;

  /// Non-const: the vpServo task is updated in place.
  VispServoOutput Update(const VispServoInput& input);
  const VispServoFixtureConfig& config() const { return config_; }

 private:
  VispServoFixtureConfig config_;
  Eigen::Matrix3d K_inv_;
  std::unique_ptr<internal::VispServoLaw> law_;
};

/// VispServoFixture as the visual-servoing leg of fixtures::MultiModalFixture (000's arbitration
/// with vpServo IBVS in place of eq. 5): each tick, the corners of the tracked target as seen from
/// the current camera pose (the latency-compensated target re-projected, with their depths; the
/// last image's raw corners go stale as the camera moves), the desired ones at the same approach
/// distance, and d = the target's distance along S's z. Not allocation-free (vpServo allocates).
class VispServoLeg final : public fixtures::VisualServoingLeg {
 public:
  /// `config.X_TC`: the camera on the tool frame the multi-modal input's X_WT is in. Throws
  /// core::InputError for a bad config or a non-positive connector size.
  VispServoLeg(const VispServoFixtureConfig& config, double connector_width_m,
               double connector_height_m);
  fixtures::VisualServoingLegOutput Update(const fixtures::MultiModalInput& input) override;

 private:
  VispServoFixture fixture_;
  double width_m_, height_m_;
};

}  // namespace vsfix::servo
