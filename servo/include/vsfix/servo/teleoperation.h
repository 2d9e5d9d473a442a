// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Bilateral teleoperation coupling of paper 000 section III-B: the haptic input device H and the
// remote tool T are coupled by a virtual spring-damper, with motion scale alpha and indexing.
//
// Frames: W is the remote world, I the base of the input device, H the device handle, T the
// remote tool frame (at the tool's centre of mass). R_WI maps device-base directions to the world
// (the operator's view of the scene). Spatial vectors are [rotational; translational] (core).

#include <Eigen/Core>

#include "vsfix/core/transform.h"

namespace vsfix::servo {

/// Diagonal Cartesian impedance, in the tool frame T: stiffness [N m/rad x3; N/m x3] and damping
/// [N m s/rad x3; N s/m x3].
struct ImpedanceGains {
  core::Vector6d stiffness = (core::Vector6d() << 60, 60, 60, 2000, 2000, 2000).finished();
  core::Vector6d damping = (core::Vector6d() << 1.08, 1.08, 1.08, 88.5, 88.5, 88.5).finished();

  /// Throws core::InputError naming `field` when an entry is negative or not finite.
  void Validate(const char* field) const;
};

/// Gains for a desired damping ratio zeta on each axis of a body of mass `mass_kg` and diagonal
/// inertia `inertia_kg_m2` (in T): D = 2 zeta sqrt(K M). Throws core::InputError for
/// non-positive mass, inertia, stiffness or zeta.
ImpedanceGains DesignImpedance(double mass_kg, const Eigen::Vector3d& inertia_kg_m2,
                               double rot_stiffness_nm_per_rad, double stiffness_n_per_m,
                               double zeta);

/// Pose error X_des ominus X in the tool frame T: [LogSO3(R_WT^T R_WTdes); R_WT^T (p_des - p)]
/// (rad; m). Rotation and translation are decoupled (no SE(3) screw coupling).
core::Vector6d PoseError_T(const core::Isometry3d& X_WT, const core::Isometry3d& X_WTdes);

/// The Cartesian impedance law w_T = K (X_des ominus X) + D (V_des - V), all in T; `V_WTdes_W` is
/// the desired twist with world-aligned components [w_W; v_W] (at T's origin), `V_WT_T` the
/// measured body twist. Wrench about T's origin, in T axes [N m; N].
core::Vector6d ImpedanceWrench_T(const ImpedanceGains& gains, const core::Isometry3d& X_WT,
                                 const core::Vector6d& V_WT_T, const core::Isometry3d& X_WTdes,
                                 const core::Vector6d& V_WTdes_W);

/// Coupling parameters. 000 section III-B: alpha = 0.7 scales "the movements (translations and
/// rotations)" of the remote to 70 % of those of the input device, and eq. (3) scales the
/// feedback by the same alpha (power-consistent: the coupling creates no energy).
struct TeleoperationConfig {
  double motion_scale = 0.7;          ///< alpha, translations (000 section III-B)
  bool scale_rotation = true;         ///< also scale rotations by alpha (000 says so)
  double force_feedback_scale = 0.7;  ///< factor of eq. (3) on the reflected wrench
  Eigen::Matrix3d R_WI = Eigen::Matrix3d::Identity();  ///< device-base axes in the world
  ImpedanceGains gains;  ///< K, D of eq. (2) (the remote impedance controller)

  /// Throws core::InputError naming the field (e.g. "teleoperation.motion_scale must be in
  /// (0, 10], got 0").
  void Validate() const;
};

/// What the coupling reads at each tick.
struct TeleoperationInput {
  core::Isometry3d X_IH = core::Isometry3d::Identity();  ///< device handle pose
  core::Vector6d V_IH_I = core::Vector6d::Zero();        ///< handle twist, device-base axes [w; v]
  core::Isometry3d X_WT = core::Isometry3d::Identity();  ///< measured remote tool pose
  core::Vector6d V_WT_T = core::Vector6d::Zero();        ///< measured remote body twist
  core::Vector6d w_VF_T = core::Vector6d::Zero();        ///< fixture wrench on the tool, in T
  bool index_held = false;  ///< the index (clutch) button: remote held still, device free
};

/// What the coupling commands.
struct TeleoperationOutput {
  core::Isometry3d X_WTdes = core::Isometry3d::Identity();  ///< pose for the remote controller
  core::Vector6d V_WTdes_W = core::Vector6d::Zero();        ///< its twist, world-aligned [w; v]
  core::Vector6d w_coupling_T = core::Vector6d::Zero();     ///< alpha-scaled spring-damper, in T
  core::Vector6d w_remote_T = core::Vector6d::Zero();       ///< eq. (2): coupling + fixture, in T
  /// eq. (3): wrench the device applies to the operator's hand, about H's origin in H axes. It is
  /// the reaction of the coupling spring (through which the fixture wrench reaches the hand:
  /// in steady state the coupling balances the fixture), scaled by force_feedback_scale; zero
  /// while indexing (the device is free).
  core::Vector6d w_input_H = core::Vector6d::Zero();
  bool indexing = false;
};

/// The coupling. Reset() anchors device and remote; Update() once per tick (allocation-free,
/// never throws).
///
/// Mapping (000 eq. (2)-(3)), with anchors X_IH0, X_WT0 taken at Reset and at every index release:
///   p_WTdes = p_WT0 + alpha R_WI (p_IH - p_IH0)
///   R_WTdes = ExpSO3(alpha_r R_WI LogSO3(R_IH R_IH0^T)) R_WT0   (alpha_r = alpha or 1)
/// The spring-damper is ImpedanceWrench_T with the configured gains; the position gain acts on
/// alpha times the device displacement, which is eq. (2)'s alpha (K dx + D dx').
class TeleoperationCoupling {
 public:
  /// Throws core::InputError for an invalid config.
  explicit TeleoperationCoupling(const TeleoperationConfig& config);

  /// Anchors the device pose X_IH to the remote pose X_WT (no motion at the first tick).
  void Reset(const core::Isometry3d& X_IH, const core::Isometry3d& X_WT);
  /// One tick. While `index_held` the commanded pose stays where it was at the press; on release
  /// the anchors are re-taken so the commanded pose does not jump.
  const TeleoperationOutput& Update(const TeleoperationInput& input);

  const TeleoperationOutput& output() const { return out_; }
  const TeleoperationConfig& config() const { return config_; }

 private:
  TeleoperationConfig config_;
  core::Isometry3d X_IH0_ = core::Isometry3d::Identity();
  core::Isometry3d X_WT0_ = core::Isometry3d::Identity();
  bool was_indexing_ = false;
  TeleoperationOutput out_;
};

}  // namespace vsfix::servo
