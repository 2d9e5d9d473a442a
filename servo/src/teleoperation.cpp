// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/servo/teleoperation.h"

#include <cmath>
#include <sstream>
#include <string>

#include "vsfix/core/error.h"

namespace vsfix::servo {

namespace {

bool Positive(double v) { return v > 0.0 && std::isfinite(v); }

}  // namespace

void ImpedanceGains::Validate(const char* field) const {
  for (int i = 0; i < 6; ++i) {
    if (!(stiffness[i] >= 0.0) || !std::isfinite(stiffness[i])) {
      core::FailField(std::string(field) + ".stiffness[" + std::to_string(i) + "]", ">= 0",
                      stiffness[i]);
    }
    if (!(damping[i] >= 0.0) || !std::isfinite(damping[i])) {
      core::FailField(std::string(field) + ".damping[" + std::to_string(i) + "]", ">= 0",
                      damping[i]);
    }
  }
}

ImpedanceGains DesignImpedance(double mass_kg, const Eigen::Vector3d& inertia_kg_m2,
                               double rot_stiffness_nm_per_rad, double stiffness_n_per_m,
                               double zeta) {
  if (!Positive(mass_kg)) core::FailField("impedance.mass_kg", "> 0", mass_kg);
  for (int i = 0; i < 3; ++i) {
    if (!Positive(inertia_kg_m2[i]))
      core::FailField("impedance.inertia_kg_m2", "> 0", inertia_kg_m2[i]);
  }
  if (!Positive(rot_stiffness_nm_per_rad)) {
    core::FailField("impedance.rot_stiffness_nm_per_rad", "> 0", rot_stiffness_nm_per_rad);
  }
  if (!Positive(stiffness_n_per_m))
    core::FailField("impedance.stiffness_n_per_m", "> 0", stiffness_n_per_m);
  if (!Positive(zeta)) core::FailField("impedance.zeta", "> 0", zeta);
  ImpedanceGains g;
  for (int i = 0; i < 3; ++i) {
    g.stiffness[i] = rot_stiffness_nm_per_rad;
    g.damping[i] = 2.0 * zeta * std::sqrt(rot_stiffness_nm_per_rad * inertia_kg_m2[i]);
    g.stiffness[3 + i] = stiffness_n_per_m;
    g.damping[3 + i] = 2.0 * zeta * std::sqrt(stiffness_n_per_m * mass_kg);
  }
  return g;
}

core::Vector6d PoseError_T(const core::Isometry3d& X_WT, const core::Isometry3d& X_WTdes) {
  core::Vector6d e;
  const Eigen::Matrix3d R_TW = X_WT.linear().transpose();
  e.head<3>() = core::LogSO3(R_TW * X_WTdes.linear());
  e.tail<3>() = R_TW * (X_WTdes.translation() - X_WT.translation());
  return e;
}

core::Vector6d ImpedanceWrench_T(const ImpedanceGains& gains, const core::Isometry3d& X_WT,
                                 const core::Vector6d& V_WT_T, const core::Isometry3d& X_WTdes,
                                 const core::Vector6d& V_WTdes_W) {
  const Eigen::Matrix3d R_TW = X_WT.linear().transpose();
  core::Vector6d V_des_T;
  V_des_T.head<3>() = R_TW * V_WTdes_W.head<3>();
  V_des_T.tail<3>() = R_TW * V_WTdes_W.tail<3>();
  return gains.stiffness.cwiseProduct(PoseError_T(X_WT, X_WTdes)) +
         gains.damping.cwiseProduct(V_des_T - V_WT_T);
}

void TeleoperationConfig::Validate() const {
  if (!Positive(motion_scale) || motion_scale > 10.0) {
    core::FailField("teleoperation.motion_scale", "in (0, 10]", motion_scale);
  }
  if (!(force_feedback_scale >= 0.0) || !std::isfinite(force_feedback_scale)) {
    core::FailField("teleoperation.force_feedback_scale", ">= 0", force_feedback_scale);
  }
  if (!core::IsRotation(R_WI, 1e-6)) {
    core::FailField("teleoperation.R_WI", "a rotation (orthonormality error <= 1e-6)",
                    core::OrthonormalityError(R_WI));
  }
  gains.Validate("teleoperation.gains");
}

TeleoperationCoupling::TeleoperationCoupling(const TeleoperationConfig& config)
    : config_((config.Validate(), config)) {}

void TeleoperationCoupling::Reset(const core::Isometry3d& X_IH, const core::Isometry3d& X_WT) {
  X_IH0_ = X_IH;
  X_WT0_ = X_WT;
  was_indexing_ = false;
  out_ = TeleoperationOutput{};
  out_.X_WTdes = X_WT;
}

const TeleoperationOutput& TeleoperationCoupling::Update(const TeleoperationInput& in) {
  const double alpha = config_.motion_scale;
  const double alpha_r = config_.scale_rotation ? alpha : 1.0;
  const Eigen::Matrix3d& R_WI = config_.R_WI;

  if (in.index_held) {
    // The remote holds the pose commanded at the press; the device moves freely.
    out_.V_WTdes_W.setZero();
    was_indexing_ = true;
  } else {
    if (was_indexing_) {
      // Re-anchor: the current device pose now corresponds to the held remote command.
      X_IH0_ = in.X_IH;
      X_WT0_ = out_.X_WTdes;
      was_indexing_ = false;
    }
    const Eigen::Vector3d dp_W = R_WI * (in.X_IH.translation() - X_IH0_.translation());
    const Eigen::Vector3d dr_W =
        R_WI * core::LogSO3(in.X_IH.linear() * X_IH0_.linear().transpose());
    out_.X_WTdes.linear() = core::ExpSO3(alpha_r * dr_W) * X_WT0_.linear();
    out_.X_WTdes.translation() = X_WT0_.translation() + alpha * dp_W;
    out_.V_WTdes_W.head<3>() = alpha_r * (R_WI * in.V_IH_I.head<3>());
    out_.V_WTdes_W.tail<3>() = alpha * (R_WI * in.V_IH_I.tail<3>());
  }
  out_.indexing = in.index_held;

  // eq. (2): the spring-damper between the scaled device and the remote, plus the fixture.
  out_.w_coupling_T =
      ImpedanceWrench_T(config_.gains, in.X_WT, in.V_WT_T, out_.X_WTdes, out_.V_WTdes_W);
  out_.w_remote_T = out_.w_coupling_T + in.w_VF_T;

  // eq. (3): the coupling's reaction, carried from T's axes to H's (the adjoint between the two
  // corresponding points is a pure rotation), scaled by the feedback factor.
  if (in.index_held) {
    out_.w_input_H.setZero();
  } else {
    const Eigen::Matrix3d R_HT = in.X_IH.linear().transpose() * R_WI.transpose() * in.X_WT.linear();
    out_.w_input_H.head<3>() = -config_.force_feedback_scale * (R_HT * out_.w_coupling_T.head<3>());
    out_.w_input_H.tail<3>() = -config_.force_feedback_scale * (R_HT * out_.w_coupling_T.tail<3>());
  }
  return out_;
}

}  // namespace vsfix::servo
