// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/sim/impedance_arm.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "vsfix/core/error.h"

namespace vsfix::sim {

namespace {

bool Positive(double v) { return v > 0.0 && std::isfinite(v); }

}  // namespace

void ImpedanceArmConfig::Validate() const {
  if (!Positive(rate_hz)) core::FailField("arm.rate_hz", "> 0", rate_hz);
  if (!Positive(mass_kg)) core::FailField("arm.mass_kg", "> 0", mass_kg);
  for (int i = 0; i < 3; ++i) {
    if (!Positive(inertia_kg_m2[i]))
      core::FailField("arm.inertia_kg_m2", "> 0 on every axis", inertia_kg_m2[i]);
  }
  gains.Validate("arm.gains");
  if (!core::IsRotation(X_TC.linear())) core::FailField("arm.X_TC", "a rigid transform", 0.0);
  if (!core::IsRotation(X_TS.linear())) core::FailField("arm.X_TS", "a rigid transform", 0.0);
}

ImpedanceArm::ImpedanceArm(const ImpedanceArmConfig& config)
    : config_((config.Validate(), config)), dt_(1.0 / config.rate_hz) {}

void ImpedanceArm::Reset(const core::Isometry3d& X_WT, const core::Vector6d& V_WT_T) {
  state_ = ArmState{};
  state_.X_WT = X_WT;
  state_.V_WT_T = V_WT_T;
}

const ArmState& ImpedanceArm::Step(const ArmCommand& command, const core::Vector6d& w_ext_T) {
  state_.w_controller_T = servo::ImpedanceWrench_T(config_.gains, state_.X_WT, state_.V_WT_T,
                                                   command.X_WTdes, command.V_WTdes_W);
  const core::Vector6d w_T = state_.w_controller_T + command.w_ff_T + w_ext_T;

  // Newton-Euler at the centre of mass (gravity is compensated), semi-implicit: momenta first
  // (linear momentum and angular momentum in world axes, so the velocity-product terms of the
  // body-frame equations need no explicit Euler step, which would feed energy in), then the pose
  // with the new velocities.
  const Eigen::Matrix3d R_WT = state_.X_WT.linear();
  const Eigen::Vector3d& I = config_.inertia_kg_m2;
  const Eigen::Vector3d v_W =
      R_WT * state_.V_WT_T.tail<3>() + dt_ / config_.mass_kg * (R_WT * w_T.tail<3>());
  const Eigen::Vector3d L_W =
      R_WT * (I.cwiseProduct(state_.V_WT_T.head<3>()) + dt_ * w_T.head<3>());
  const Eigen::Vector3d w_T_new = (R_WT.transpose() * L_W).cwiseQuotient(I);
  // Body rotation increment by the SO(3) exponential; the translation moves straight.
  state_.X_WT.linear() = R_WT * core::ExpSO3(dt_ * w_T_new);
  state_.X_WT.translation() += dt_ * v_W;
  // Keep the rotation orthonormal against rounding drift over long runs.
  const Eigen::Quaterniond q(state_.X_WT.linear());
  state_.X_WT.linear() = q.normalized().toRotationMatrix();
  const Eigen::Matrix3d R_new = state_.X_WT.linear();
  state_.V_WT_T.head<3>() = (R_new.transpose() * L_W).cwiseQuotient(I);
  state_.V_WT_T.tail<3>() = R_new.transpose() * v_W;
  state_.time_s += dt_;
  return state_;
}

double ImpedanceArm::Energy(const core::Isometry3d& X_WTdes) const {
  const Eigen::Vector3d w = state_.V_WT_T.head<3>();
  const Eigen::Vector3d v = state_.V_WT_T.tail<3>();
  const core::Vector6d e = servo::PoseError_T(state_.X_WT, X_WTdes);
  return 0.5 * w.dot(config_.inertia_kg_m2.cwiseProduct(w)) + 0.5 * config_.mass_kg * v.dot(v) +
         0.5 * e.dot(config_.gains.stiffness.cwiseProduct(e));
}

void MatingConfig::Validate() const {
  if (!Positive(max_lateral_m)) core::FailField("mating.max_lateral_m", "> 0", max_lateral_m);
  if (!Positive(max_angle_short_axis_rad)) {
    core::FailField("mating.max_angle_short_axis_rad", "> 0", max_angle_short_axis_rad);
  }
  if (!Positive(max_angle_long_axis_rad)) {
    core::FailField("mating.max_angle_long_axis_rad", "> 0", max_angle_long_axis_rad);
  }
  if (!Positive(max_yaw_rad)) core::FailField("mating.max_yaw_rad", "> 0", max_yaw_rad);
  if (!Positive(insertion_force_n))
    core::FailField("mating.insertion_force_n", "> 0", insertion_force_n);
  if (!Positive(contact_stiffness_n_per_m)) {
    core::FailField("mating.contact_stiffness_n_per_m", "> 0", contact_stiffness_n_per_m);
  }
  if (!(friction_coefficient >= 0.0) || !std::isfinite(friction_coefficient)) {
    core::FailField("mating.friction_coefficient", ">= 0", friction_coefficient);
  }
  if (!Positive(friction_slip_m_per_s)) {
    core::FailField("mating.friction_slip_m_per_s", "> 0", friction_slip_m_per_s);
  }
  if (!(contact_damping_n_s_per_m >= 0.0)) {
    core::FailField("mating.contact_damping_n_s_per_m", ">= 0", contact_damping_n_s_per_m);
  }
}

ConnectorMating::ConnectorMating(const MatingConfig& config)
    : config_((config.Validate(), config)) {}

void ConnectorMating::Reset() { state_ = MatingState{}; }

bool ConnectorMating::Aligned(double lateral_m, const Eigen::Vector3d& angle_rad) const {
  return lateral_m < config_.max_lateral_m &&
         std::abs(angle_rad.x()) < config_.max_angle_long_axis_rad &&
         std::abs(angle_rad.y()) < config_.max_angle_short_axis_rad &&
         std::abs(angle_rad.z()) < config_.max_yaw_rad;
}

const MatingState& ConnectorMating::Update(const core::Isometry3d& X_WT,
                                           const core::Vector6d& V_WT_T,
                                           const core::Isometry3d& X_TS,
                                           const core::Isometry3d& X_WB) {
  const core::Isometry3d X_BS = X_WB.inverse() * X_WT * X_TS;
  const Eigen::Vector3d p_BS = X_BS.translation();
  state_.height_m = p_BS.z();
  state_.lateral_error_m = p_BS.head<2>().norm();
  state_.angle_error_rad = core::LogSO3(X_BS.linear());
  state_.aligned = Aligned(state_.lateral_error_m, state_.angle_error_rad);
  state_.w_contact_T.setZero();
  state_.contact_force_n = 0.0;
  state_.touching = !state_.engaged && state_.height_m <= 0.0;
  if (!state_.touching) return state_;

  // Velocity of S's origin along B's z, from the tool's body twist.
  const Eigen::Vector3d p_TS = X_TS.translation();
  const Eigen::Vector3d v_S_T = V_WT_T.tail<3>() + V_WT_T.head<3>().cross(p_TS);
  const Eigen::Vector3d n_W = X_WB.linear().col(2);
  const Eigen::Vector3d n_T = X_WT.linear().transpose() * n_W;
  const double penetration_m = -state_.height_m;
  const double f_n = std::max(0.0, config_.contact_stiffness_n_per_m * penetration_m -
                                       config_.contact_damping_n_s_per_m * v_S_T.dot(n_T));
  state_.contact_force_n = f_n;
  if (state_.aligned && f_n >= config_.insertion_force_n) {
    // The connector yields: mated.
    state_.engaged = true;
    state_.touching = false;
    return state_;
  }
  // Friction against the sliding of S in the face plane.
  const Eigen::Vector3d v_t_T = v_S_T - v_S_T.dot(n_T) * n_T;
  const double slip = v_t_T.norm();
  const Eigen::Vector3d friction_T =
      -config_.friction_coefficient * f_n * v_t_T / std::max(slip, config_.friction_slip_m_per_s);
  const Eigen::Vector3d f_T = f_n * n_T + friction_T;
  state_.w_contact_T.head<3>() = p_TS.cross(f_T);
  state_.w_contact_T.tail<3>() = f_T;
  return state_;
}

}  // namespace vsfix::sim
