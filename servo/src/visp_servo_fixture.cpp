// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/servo/visp_servo_fixture.h"

#include <cmath>
#include <sstream>
#include <string>

#include "visp_servo_law.h"
#include "vsfix/core/error.h"

namespace vsfix::servo {
namespace {

void CheckPositive(const char* field, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    std::ostringstream msg;
    msg << "servo.visp." << field << " must be > 0 and finite, got " << value;
    throw core::InputError(msg.str());
  }
}

bool FeaturesValid(const CornerFeatures& f) {
  for (std::size_t i = 0; i < 4; ++i) {
    if (!f.corners_px[i].allFinite() || !(f.depth_m[i] > 0.0) || !std::isfinite(f.depth_m[i])) {
      return false;
    }
  }
  return true;
}

// Normalised image coordinates K^-1 [u v 1]^T, interleaved (x0, y0, x1, y1, ...).
std::array<double, 8> Normalise(const Eigen::Matrix3d& K_inv, const CornerFeatures& f) {
  std::array<double, 8> xy{};
  for (std::size_t i = 0; i < 4; ++i) {
    const Eigen::Vector3d m = K_inv * f.corners_px[i].homogeneous();
    xy[2 * i] = m.x() / m.z();
    xy[2 * i + 1] = m.y() / m.z();
  }
  return xy;
}

}  // namespace

CornerFeatures ProjectConnectorCorners(const Eigen::Matrix3d& K, const core::Isometry3d& X_CB,
                                       double width_m, double height_m) {
  const double hx = 0.5 * width_m;
  const double hy = 0.5 * height_m;
  const std::array<Eigen::Vector3d, 4> p_B = {
      Eigen::Vector3d(-hx, -hy, 0.0), Eigen::Vector3d(hx, -hy, 0.0), Eigen::Vector3d(hx, hy, 0.0),
      Eigen::Vector3d(-hx, hy, 0.0)};
  CornerFeatures f;
  for (std::size_t i = 0; i < 4; ++i) {
    const Eigen::Vector3d p_C = X_CB * p_B[i];
    const Eigen::Vector3d m = K * p_C;
    f.corners_px[i] = m.head<2>() / m.z();
    f.depth_m[i] = p_C.z();
  }
  return f;
}

CornerFeatures DesiredConnectorCorners(const Eigen::Matrix3d& K, const core::Isometry3d& X_TC,
                                       const core::Isometry3d& X_TS, double width_m,
                                       double height_m, double approach_distance_m) {
  core::Isometry3d X_SB = core::Isometry3d::Identity();
  X_SB.translation().z() = approach_distance_m;
  const core::Isometry3d X_CB = X_TC.inverse(Eigen::Isometry) * X_TS * X_SB;
  return ProjectConnectorCorners(K, X_CB, width_m, height_m);
}

void VispServoFixtureConfig::Validate() const {
  CheckPositive("gain_per_s", gain_per_s);
  CheckPositive("damping_n_s_per_m", damping_n_s_per_m);
  CheckPositive("rotational_damping_nm_s_per_rad", rotational_damping_nm_s_per_rad);
  CheckPositive("K(0,0) (fx_px)", K(0, 0));
  CheckPositive("K(1,1) (fy_px)", K(1, 1));
  if (!K.allFinite() || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0 || K(1, 0) != 0.0) {
    throw core::InputError(
        "servo.visp.K must be a finite upper-triangular pinhole matrix with last row 0 0 1");
  }
  if (!X_TC.matrix().allFinite() || !core::IsRotation(X_TC.linear())) {
    throw core::InputError("servo.visp.X_TC must be finite with an orthonormal rotation");
  }
}

VispServoFixture::VispServoFixture(const VispServoFixtureConfig& config)
    : config_((config.Validate(), config)),
      K_inv_(config.K.inverse()),
      law_(std::make_unique<internal::VispServoLaw>(
          config.gain_per_s, config.interaction == InteractionMatrix::kMean)) {}

VispServoFixture::~VispServoFixture() = default;
VispServoFixture::VispServoFixture(VispServoFixture&&) noexcept = default;
VispServoFixture& VispServoFixture::operator=(VispServoFixture&&) noexcept = default;

VispServoOutput VispServoFixture::Update(const VispServoInput& input) {
  VispServoOutput out;
  if (!input.target_valid || !input.X_WT.matrix().allFinite() || !input.X_TS.matrix().allFinite() ||
      !input.V_WT_W.allFinite() || !FeaturesValid(input.current) || !FeaturesValid(input.desired)) {
    out.status = VispServoStatus::kTargetInvalid;
    return out;
  }
  const std::array<double, 8> s_xy = Normalise(K_inv_, input.current);
  const std::array<double, 8> sd_xy = Normalise(K_inv_, input.desired);
  for (int i = 0; i < 8; ++i) out.feature_error(i) = s_xy[i] - sd_xy[i];

  std::array<double, 6> v_visp{};
  if (!law_->Compute(s_xy, input.current.depth_m, sd_xy, input.desired.depth_m, v_visp)) {
    out.status = VispServoStatus::kServoFailed;
    out.feature_error.setZero();
    return out;
  }
  // ViSP orders a twist (v, w); ours is [w; v].
  out.V_C << v_visp[3], v_visp[4], v_visp[5], v_visp[0], v_visp[1], v_visp[2];
  out.V_T = core::TransformTwist(config_.X_TC, out.V_C);
  // Keep the DOF of 000's VS fixture: rotation about the tool z and translation in its XY plane.
  out.V_T(0) = 0.0;
  out.V_T(1) = 0.0;
  out.V_T(5) = 0.0;
  out.w_T(2) = config_.rotational_damping_nm_s_per_rad * out.V_T(2);
  out.w_T(3) = config_.damping_n_s_per_m * out.V_T(3);
  out.w_T(4) = config_.damping_n_s_per_m * out.V_T(4);
  out.w_S = core::TransformWrench(input.X_TS.inverse(Eigen::Isometry), out.w_T);
  out.status = VispServoStatus::kOk;
  return out;
}

VispServoLeg::VispServoLeg(const VispServoFixtureConfig& config, double connector_width_m,
                           double connector_height_m)
    : fixture_(config), width_m_(connector_width_m), height_m_(connector_height_m) {
  if (!(width_m_ > 0.0) || !(height_m_ > 0.0) || !std::isfinite(width_m_) ||
      !std::isfinite(height_m_)) {
    std::ostringstream msg;
    msg << "servo.visp connector width_m and height_m must be > 0, got " << width_m_ << ", "
        << height_m_;
    throw core::InputError(msg.str());
  }
}

fixtures::VisualServoingLegOutput VispServoLeg::Update(const fixtures::MultiModalInput& input) {
  const Eigen::Matrix3d& K = fixture_.config().K;
  const core::Isometry3d& X_TC = fixture_.config().X_TC;
  VispServoInput vi;
  vi.X_WT = input.X_WT;
  vi.V_WT_W = input.V_WT_W;
  vi.X_TS = input.X_TS;
  if (input.target_valid) {
    const core::Isometry3d X_CB = (input.X_WT * X_TC).inverse() * input.X_WB;
    vi.current = ProjectConnectorCorners(K, X_CB, width_m_, height_m_);
    const core::Isometry3d X_SB = input.X_TS.inverse() * X_TC * X_CB;
    vi.desired =
        DesiredConnectorCorners(K, X_TC, input.X_TS, width_m_, height_m_, X_SB.translation().z());
  }
  vi.target_valid = input.target_valid;
  const VispServoOutput vo = fixture_.Update(vi);
  fixtures::VisualServoingLegOutput out;
  out.found = vo.status == VispServoStatus::kOk;
  out.w_S = vo.w_S;
  if (out.found) {
    const core::Isometry3d X_SB = (input.X_WT * input.X_TS).inverse() * input.X_WB;
    out.d_m = std::abs(X_SB.translation().z());
  }
  return out;
}

}  // namespace vsfix::servo
