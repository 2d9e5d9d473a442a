// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The remote arm of paper 000 (a DLR LWR holding the CubeSat subsystem in a centring gripper),
// simulated as one 6-DOF rigid body at the tool frame T (T sits at the tool's centre of mass, as
// in 000 section III-A), gravity compensated, under a Cartesian impedance controller at 1 kHz;
// and the contact / mating model of the subsystem connector S with the target connector B.
//
// Frames: W world, T tool, C in-hand camera (X_TC calibrated), S in-hand subsystem connector
// (X_TS from the grasp), B target connector on the backplane (z out of the backplane, towards the
// approaching connector; x along the connector's long axis). Spatial vectors [rot; trans].

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vsfix/core/transform.h"
#include "vsfix/servo/teleoperation.h"

namespace vsfix::sim {

/// Physical parameters of the remote arm and its controller.
struct ImpedanceArmConfig {
  double rate_hz = 1000.0;  ///< controller and integration rate (000: 1 kHz)
  /// Apparent Cartesian mass at the tool: LWR end-effector inertia seen at the flange is a few kg
  /// (an estimate; 000 gives none) plus gripper and PCB.
  double mass_kg = 2.0;
  Eigen::Vector3d inertia_kg_m2 = Eigen::Vector3d(0.01, 0.01, 0.008);  ///< diagonal, in T
  /// Controller gains: 2000 N/m and 60 N m/rad are within the LWR Cartesian impedance range;
  /// damping from DesignImpedance for a damping ratio of 0.7 (about 4.6 % step overshoot).
  /// Written for the default mass and inertia: recompute with DesignImpedance when changing them.
  servo::ImpedanceGains gains =
      servo::DesignImpedance(2.0, Eigen::Vector3d(0.01, 0.01, 0.008), 60.0, 2000.0, 0.7);
  /// Calibrated in-hand camera pose: 6 cm beside the gripper, looking down the tool's -z towards
  /// the connector (camera z forward, 000 Fig. 2), i.e. rotated by pi about T's x. Metres.
  core::Isometry3d X_TC =
      core::Isometry3d(Eigen::Translation3d(0.06, 0.0, -0.02) *
                       Eigen::AngleAxisd(3.141592653589793, Eigen::Vector3d::UnitX()));
  /// The grasped subsystem connector, 12 cm below the tool origin (along T's -z), axes as T's:
  /// mated when X_BS = identity.
  core::Isometry3d X_TS = core::Isometry3d(Eigen::Translation3d(0.0, 0.0, -0.12));

  /// Throws core::InputError naming the field.
  void Validate() const;
};

/// Command for one tick: the impedance set point and a feed-forward wrench (fixtures).
struct ArmCommand {
  core::Isometry3d X_WTdes = core::Isometry3d::Identity();
  core::Vector6d V_WTdes_W = core::Vector6d::Zero();  ///< world-aligned [w; v]
  core::Vector6d w_ff_T = core::Vector6d::Zero();     ///< feed-forward wrench, in T
};

/// State of the body.
struct ArmState {
  core::Isometry3d X_WT = core::Isometry3d::Identity();
  core::Vector6d V_WT_T = core::Vector6d::Zero();          ///< body twist [w_T; v_T] (rad/s; m/s)
  core::Vector6d w_controller_T = core::Vector6d::Zero();  ///< last impedance wrench
  double time_s = 0.0;
};

/// The arm. Step() integrates one tick: w = K (X_des ominus X) + D (V_des - V) + w_ff + w_ext,
/// Newton-Euler at T (the centre of mass), semi-implicit (symplectic) Euler on SE(3): the momenta
/// first (p_W <- p_W + dt f_W, L_W <- L_W + dt tau_W, so the gyroscopic and Coriolis terms are
/// exact), then the pose with the new velocity: R <- R ExpSO3(dt w_T), p <- p + dt v_W.
/// Allocation-free, never throws.
class ImpedanceArm {
 public:
  /// Throws core::InputError for an invalid config.
  explicit ImpedanceArm(const ImpedanceArmConfig& config);

  void Reset(const core::Isometry3d& X_WT, const core::Vector6d& V_WT_T = core::Vector6d::Zero());
  /// `w_ext_T`: external wrenches on the tool (contact), about T's origin in T axes.
  const ArmState& Step(const ArmCommand& command, const core::Vector6d& w_ext_T);

  /// Kinetic energy plus the controller's spring energy about `X_WTdes` (J); for passivity checks.
  double Energy(const core::Isometry3d& X_WTdes) const;

  const ArmState& state() const { return state_; }
  const ImpedanceArmConfig& config() const { return config_; }
  core::Isometry3d X_WC() const { return state_.X_WT * config_.X_TC; }
  core::Isometry3d X_WS() const { return state_.X_WT * config_.X_TS; }

 private:
  ImpedanceArmConfig config_;
  double dt_;
  ArmState state_;
};

/// Connector mating (000 section V-A): success when, as the connectors engage, the lateral error
/// is < 0.7 mm and the angular error < 4 deg about the short axis and < 2 deg about the long axis,
/// and the push along the insertion axis reaches about 25 N.
struct MatingConfig {
  double max_lateral_m = 0.7e-3;                                 ///< 000 section V-A
  double max_angle_short_axis_rad = 4.0 * 0.017453292519943295;  ///< tilt about B's y (000)
  double max_angle_long_axis_rad = 2.0 * 0.017453292519943295;   ///< tilt about B's x (000)
  /// Yaw about the insertion axis: 000 gives no figure; the 2 deg of the long axis is used (a
  /// 20 mm connector yawed by 2 deg moves its ends by 0.35 mm, half the lateral tolerance).
  double max_yaw_rad = 2.0 * 0.017453292519943295;
  double insertion_force_n = 25.0;  ///< 000 section V-A
  /// Face-to-face contact stiffness and damping along B's z before engagement (plastic housings on
  /// a compliant backplane mount: an estimate).
  double contact_stiffness_n_per_m = 2.0e4;
  double contact_damping_n_s_per_m = 40.0;
  /// Coulomb friction of the faces while touching (plastic on plastic, an estimate), regularised
  /// below `friction_slip_m_per_s` (a viscous law there, stable at 1 kHz with the arm's mass).
  double friction_coefficient = 0.3;
  double friction_slip_m_per_s = 0.01;

  void Validate() const;  ///< throws core::InputError naming the field
};

/// What the mating model reports each tick.
struct MatingState {
  bool touching = false;         ///< the connector faces are in contact (S at or below B's face)
  bool engaged = false;          ///< aligned and pushed through: the connectors are mated
  double height_m = 0.0;         ///< S's origin along B's z (positive above the face)
  double lateral_error_m = 0.0;  ///< |xy| of S's origin in B
  Eigen::Vector3d angle_error_rad = Eigen::Vector3d::Zero();  ///< LogSO3(R_BS): long, short, yaw
  double contact_force_n = 0.0;                               ///< normal force along B's z (>= 0)
  bool aligned = false;                                       ///< within all tolerances now
  core::Vector6d w_contact_T = core::Vector6d::Zero();        ///< contact wrench on the tool, in T
};

/// The connector contact: a one-sided spring-damper along B's z acting at S while S is at or below
/// B's face, with Coulomb friction in the face plane; it yields (the connectors engage, and stay
/// mated) only when the alignment is within tolerance and the normal force reaches
/// insertion_force_n. Allocation-free, never throws.
class ConnectorMating {
 public:
  explicit ConnectorMating(const MatingConfig& config);  ///< throws core::InputError
  void Reset();
  /// `V_WT_T` is the tool's body twist (for the contact damping); X_TS the in-hand connector.
  const MatingState& Update(const core::Isometry3d& X_WT, const core::Vector6d& V_WT_T,
                            const core::Isometry3d& X_TS, const core::Isometry3d& X_WB);
  const MatingState& state() const { return state_; }
  /// The alignment part of the test, on its own (lateral m, angles [long, short, yaw] rad).
  bool Aligned(double lateral_m, const Eigen::Vector3d& angle_rad) const;

 private:
  MatingConfig config_;
  MatingState state_;
};

}  // namespace vsfix::sim
