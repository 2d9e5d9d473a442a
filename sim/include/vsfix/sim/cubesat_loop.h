// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The closed loop of the CubeSat teleoperation (paper 000 section V) in simulated time at 1 kHz:
// operator -> haptic device H -> coupling (eq. 2-3) -> impedance arm -> connector mating, with a
// pluggable fixture wrench (perception and fixtures are plugged in by the integrator).
//
// Frames: W world, T tool, S in-hand connector, B target connector (true pose), I/H device.

#include <cstdint>
#include <functional>
#include <vector>

#include "vsfix/core/transform.h"
#include "vsfix/servo/teleoperation.h"
#include "vsfix/sim/impedance_arm.h"
#include "vsfix/sim/teleop_operator.h"

namespace vsfix::sim {

/// What a fixture sees at each tick.
struct FixtureQuery {
  double time_s = 0.0;
  core::Isometry3d X_WT = core::Isometry3d::Identity();  ///< measured tool pose
  core::Vector6d V_WT_T = core::Vector6d::Zero();        ///< tool body twist
  core::Isometry3d X_WS = core::Isometry3d::Identity();  ///< in-hand connector pose
};

/// A fixture's wrench on the tool, in one of two frames.
struct FixtureWrench {
  enum class Frame {
    kTool,   ///< about T's origin, T axes (w_T)
    kWorld,  ///< about W's origin, W axes (w_W); converted with core::TransformWrench
  };
  core::Vector6d w = core::Vector6d::Zero();  ///< [N m; N]
  Frame frame = Frame::kTool;
};

/// The pluggable fixture: called once per 1 kHz tick; must not allocate or throw. An empty
/// function means no fixture.
using FixtureFunction = std::function<FixtureWrench(const FixtureQuery&)>;

/// The scene and the trial.
struct CubesatLoopConfig {
  double rate_hz = 1000.0;  ///< 000: 1 kHz control
  ImpedanceArmConfig arm;
  servo::TeleoperationConfig coupling;  ///< its gains are replaced by the arm's
  MatingConfig mating;
  HapticDeviceConfig device;
  TeleopOperatorConfig op;
  /// The target connector as the digital twin has it (B's z out of the backplane).
  core::Isometry3d X_WB_twin = core::Isometry3d(Eigen::Translation3d(0.6, 0.0, 0.05));
  /// True target = twin * Translation(0, perturbation_m, 0) * RotZ(perturbation_yaw_rad):
  /// 000: +-5 mm along the rails (B's y here) or +-6 deg about z.
  double perturbation_m = 0.0;
  double perturbation_yaw_rad = 0.0;
  /// Start: the in-hand connector at this offset from the twin target (in B), yawed by start_yaw.
  Eigen::Vector3d start_offset_B = Eigen::Vector3d(0.05, -0.04, 0.15);
  double start_yaw_rad = 0.1;
  double timeout_s = 60.0;
  /// Completion time counts from 2 cm above (000): from the first tick at or below this height,
  /// or the end of the operator's reach to its 2 cm hover, whichever comes first.
  double completion_start_height_m = 0.02;
  double trace_period_s = 0.01;  ///< decimation of the force trace
  std::uint64_t seed = 1;

  void Validate() const;  ///< throws core::InputError naming the field
};

/// One decimated sample of the trial.
struct TraceSample {
  double time_s = 0.0;
  Eigen::Vector3d f_hand_I = Eigen::Vector3d::Zero();      ///< hand force on the device (N)
  Eigen::Vector3d f_feedback_I = Eigen::Vector3d::Zero();  ///< eq. (3) force, in I axes (N)
  double torque_hand_nm = 0.0;                             ///< |hand torque|
  double height_m = 0.0;                                   ///< S above B's face
  double lateral_error_m = 0.0;
  OperatorPhase phase = OperatorPhase::kReach;
};

/// The outcome of a trial.
struct TrialResult {
  bool success = false;  ///< mated within the tolerances before the timeout
  bool timed_out = false;
  double lateral_error_m = 0.0;                               ///< at engagement (or at the timeout)
  Eigen::Vector3d angle_error_rad = Eigen::Vector3d::Zero();  ///< [long, short, yaw] likewise
  double angular_error_rad = 0.0;                             ///< |angle_error_rad|
  double completion_time_s = 0.0;  ///< from 2 cm above B until engagement (or the end)
  double duration_s = 0.0;         ///< simulated time of the whole trial
  double force_mean_n = 0.0;       ///< mean |hand force| over the trial
  double force_peak_n = 0.0;
  double torque_mean_nm = 0.0;  ///< mean |hand torque|
  double torque_peak_nm = 0.0;
  double feedback_force_mean_n = 0.0;  ///< mean |eq. (3) force| (rendered by the device)
  int attempts = 0;                    ///< pushes the operator made
  double wall_time_s = 0.0;
  double speed_x_realtime = 0.0;  ///< duration_s / wall_time_s
  std::vector<TraceSample> trace;
};

/// The loop. Reset() prepares a trial (allocates the trace), Tick() advances 1 ms (allocation-free,
/// never throws), Run() = Reset + ticks until engaged or timeout, timed on a steady clock.
class CubesatLoop {
 public:
  /// Throws core::InputError for an invalid config.
  CubesatLoop(const CubesatLoopConfig& config, FixtureFunction fixture = {});

  void Reset(std::uint64_t seed);
  /// One tick; returns false once the trial is over.
  bool Tick();
  TrialResult Run(std::uint64_t seed);

  const ImpedanceArm& arm() const { return arm_; }
  const HapticDevice& device() const { return device_; }
  const TeleopOperator& op() const { return operator_; }
  const servo::TeleoperationCoupling& coupling() const { return coupling_; }
  const ConnectorMating& mating() const { return mating_; }
  const core::Isometry3d& X_WB_true() const { return X_WB_true_; }
  /// The result so far (final after Tick() returned false).
  const TrialResult& result() const { return result_; }

 private:
  static CubesatLoopConfig WithArmGains(CubesatLoopConfig config);
  CubesatLoopConfig config_;
  FixtureFunction fixture_;
  ImpedanceArm arm_;
  servo::TeleoperationCoupling coupling_;
  ConnectorMating mating_;
  HapticDevice device_;
  TeleopOperator operator_;
  core::Isometry3d X_WB_true_ = core::Isometry3d::Identity();
  double dt_;
  std::int64_t tick_ = 0;
  std::int64_t trace_every_ = 10;
  bool running_ = false;
  bool timing_ = false;
  double completion_start_s_ = 0.0;
  double force_sum_ = 0.0, torque_sum_ = 0.0, feedback_sum_ = 0.0;
  TrialResult result_;
};

}  // namespace vsfix::sim
