// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// A 4-DOF hydraulic manipulator like the Kodiak 1000 of paper 004 (section 2, Figs. 1-2): arm
// (rotation about the vertical axis), shoulder, main elbow and extended elbow (pitch joints), the
// tool kept horizontal by the extended elbow (eq. 4). Closed-form kinematics of eq. (1)-(4)
// (DESIGN.md section 6), joint limits of Table 1, and the hydraulic joints: a proportional valve
// with a spool lag and a deadband, flow saturation (joint speed limits), a nonlinear PI joint
// controller and Hall-effect angle sensors with resolution and noise. Written from physical
// parameters; nothing here is fitted to a figure of 004.
//
// Frames: O is the base (x forward, z up); angles in rad, lengths in m. Home (all angles 0) has
// the shoulder, main elbow and extended elbow links horizontal (004 Table 1's reference).

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <random>
#include <string>

#include "vsfix/core/schema.h"

namespace vsfix::sim {

/// Link lengths and joint limits. The Kodiak's dimensions are not in 004; these give a 1.35 m
/// reach (the size of such an arm) and, with Table 1's limits and the tool horizontal, a task box
/// of x 0.85-1.05 m, y 0.00-0.20 m, z 0.50-0.70 m from the base that the whole of is reachable
/// (tests/sim/hydraulic_arm_test.cpp): the limits leave only a crescent of the links' plane, whose
/// widest part this is. l1 from the arm axis to the shoulder, l2 shoulder to main elbow, l3 main
/// elbow to extended elbow, l4 the horizontal tool.
struct KodiakGeometry {
  double l1_m = 0.10;
  double l2_m = 0.60;
  double l3_m = 0.50;
  double l4_m = 0.15;
  /// 004 Table 1 (signs lost in extraction; DESIGN.md section 6's reading), rad.
  std::array<double, 4> lower_rad = {-12.0 * kDeg, 0.0, -48.0 * kDeg, -90.0 * kDeg};
  std::array<double, 4> upper_rad = {43.0 * kDeg, 90.0 * kDeg, 180.0 * kDeg, 30.0 * kDeg};
  static constexpr double kDeg = 3.14159265358979323846 / 180.0;
  /// Throws core::InputError naming the field: lengths > 0, lower < upper.
  void Validate() const;
};

/// 004's joint names, for messages: "arm", "shoulder", "main elbow", "extended elbow".
const char* KodiakJointName(int joint);

using JointVector4 = Eigen::Vector4d;

/// Forward kinematics: the tool tip (end-effector) in O for joint angles q (rad).
Eigen::Vector3d KodiakForward(const KodiakGeometry& g, const JointVector4& q);

enum class IkStatus { kOk, kUnreachable, kOutsideLimits, kNonFinite };

struct IkResult {
  IkStatus status = IkStatus::kOk;
  JointVector4 q = JointVector4::Zero();
  /// kOutsideLimits: the first joint outside its limit (0-3) in the branch closest to the limits,
  /// with its angle and the limit it passes; kUnreachable: -1.
  int joint = -1;
  double angle_rad = 0.0;
  double limit_rad = 0.0;
  bool ok() const { return status == IkStatus::kOk; }
};
/// One line: "ok", "unreachable: ...", "main elbow -50.2 deg is below its limit -48.0 deg".
std::string Describe(const IkResult& r);

/// Closed-form inverse kinematics of 004 eq. (1)-(4): theta1 = atan2(y, x), the planar two-link
/// solution for (k1, k2) (two branches), theta4 = -(theta2 + theta3) keeps the tool horizontal.
/// Of the branches inside the joint limits: the one nearest `near` when given (a command stream
/// must not jump between elbow branches where both are reachable: up to ~100 deg at once), else
/// the elbow-up one. Allocation-free, never throws.
IkResult KodiakInverse(const KodiakGeometry& g, const Eigen::Vector3d& p_O,
                       const JointVector4* near = nullptr);

/// One hydraulic joint's physical parameters (all joints alike unless set per joint).
struct HydraulicJointConfig {
  /// Valve: the normalised command u in [-1, 1] opens the spool after a first-order lag; inside
  /// the deadband (overlap of a proportional valve's spool, typically 5-15 % of the stroke) no
  /// oil flows; beyond it the flow, and the joint speed, rise linearly to the saturation speed.
  double valve_time_constant_s = 0.03;
  double deadband = 0.08;            ///< of the command range
  double max_speed_rad_per_s = 0.6;  ///< flow saturation at full spool opening
  /// Nonlinear PI (004 ref. [25]: gains that grow with the error): u = Kp (1 + |e| / e_knee) e
  /// + Ki integral(e), the integral frozen while the valve saturates (anti-windup).
  double kp_per_rad = 6.0;
  double error_knee_rad = 0.2;
  double ki_per_rad_s = 2.0;
  /// Deadband compensation (the usual remedy for a proportional valve's overlap): the controller
  /// adds this share of the deadband to its command, ramped in over |u| < ramp so that sensor
  /// noise at rest does not chatter the spool across it. 0 = none (the integral alone must wind
  /// through the overlap, and the joint hunts around its target).
  double deadband_compensation = 1.0;
  double compensation_ramp = 0.02;
  /// Hall-effect angle sensor: quantised to its resolution, with white noise.
  double sensor_resolution_rad = 0.002;
  double sensor_noise_rad = 0.0005;
  /// Throws core::InputError naming the field.
  void Validate() const;
};

struct HydraulicArmConfig {
  double rate_hz = 1000.0;  ///< joint control and simulation rate
  KodiakGeometry geometry;
  HydraulicJointConfig joint;
  void Validate() const;

  template <class Archive>
  void Serialize(Archive& a) {
    a.Section("geometry", [&](auto& s) {
      s.Field("l1_m", geometry.l1_m, core::Positive(), "arm axis to shoulder (m)");
      s.Field("l2_m", geometry.l2_m, core::Positive(), "shoulder to main elbow (m)");
      s.Field("l3_m", geometry.l3_m, core::Positive(), "main elbow to extended elbow (m)");
      s.Field("l4_m", geometry.l4_m, core::Positive(), "horizontal tool (m)");
    });
    a.Section("joint", [&](auto& s) {
      auto& j = joint;
      s.Field("valve_time_constant_s", j.valve_time_constant_s, core::Positive(), "spool lag (s)");
      s.Field("deadband", j.deadband, core::FromBelow(0.0, 0.9),
              "valve overlap, of the command range");
      s.Field("max_speed_rad_per_s", j.max_speed_rad_per_s, core::Positive(),
              "flow saturation: joint speed at full opening (rad/s)");
      s.Field("kp_per_rad", j.kp_per_rad, core::Positive(), "NPI proportional gain (1/rad)");
      s.Field("error_knee_rad", j.error_knee_rad, core::Positive(),
              "NPI gain doubles at this error (rad)");
      s.Field("ki_per_rad_s", j.ki_per_rad_s, core::NonNegative(), "NPI integral gain (1/(rad s))");
      s.Field("deadband_compensation", j.deadband_compensation, core::In(0.0, 1.5),
              "share of the deadband the controller adds back");
      s.Field("compensation_ramp", j.compensation_ramp, core::AboveUpTo(0.0, 1.0),
              "command over which that compensation ramps in");
      s.Field("sensor_resolution_rad", j.sensor_resolution_rad, core::NonNegative(),
              "Hall-effect sensor quantisation (rad)");
      s.Field("sensor_noise_rad", j.sensor_noise_rad, core::NonNegative(),
              "sensor white noise (rad RMS)");
    });
  }
};

/// The arm and its joint controllers. Step() is allocation-free and never throws.
class HydraulicArm {
 public:
  /// Throws core::InputError for an invalid config.
  HydraulicArm(const HydraulicArmConfig& config, std::uint64_t seed);
  /// At rest at q (no integral, valves closed).
  void Reset(const JointVector4& q);
  /// One control period toward the desired joint angles.
  void Step(const JointVector4& q_desired);

  const JointVector4& q() const { return q_; }                ///< true angles
  const JointVector4& q_measured() const { return q_meas_; }  ///< Hall-effect sensors
  /// The end-effector as the controller knows it: FK of the measured angles (004: "obtained by
  /// substituting actual joint angular displacements, measured by Hall Effect sensors").
  Eigen::Vector3d TipMeasured() const { return KodiakForward(config_.geometry, q_meas_); }
  Eigen::Vector3d TipTrue() const { return KodiakForward(config_.geometry, q_); }
  const HydraulicArmConfig& config() const { return config_; }

 private:
  double Measure(double q);
  HydraulicArmConfig config_;
  double dt_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_;
  JointVector4 q_ = JointVector4::Zero();
  JointVector4 q_meas_ = JointVector4::Zero();
  JointVector4 spool_ = JointVector4::Zero();  ///< valve opening in [-1, 1]
  JointVector4 integral_ = JointVector4::Zero();
};

}  // namespace vsfix::sim
