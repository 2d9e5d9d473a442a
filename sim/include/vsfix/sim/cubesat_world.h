// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The world of the CubeSat teleoperation (paper 000 section V) in simulated time at 1 kHz: the
// operator's hand on the haptic device H, the impedance-controlled arm carrying the in-hand
// connector, and the connector mating with the true target. It is split from its controller (the
// coupling of eq. 2-3 plus a fixture) the way a real rig is: the world reports what its sensors
// measure (WorldSensors) and acts on the last command it received (WorldCommand); the controller
// computes the next command from the sensors. A graph joins the two with a one-tick delay on the
// command edge, which is what a 1 kHz loop that senses, computes and then actuates has.
//
// Frames: W world, T tool, S in-hand connector, B target connector (true pose), I/H device.

#include <cstdint>
#include <vector>

#include "vsfix/core/transform.h"
#include "vsfix/servo/teleoperation.h"
#include "vsfix/sim/impedance_arm.h"
#include "vsfix/sim/teleop_operator.h"

namespace vsfix::sim {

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

/// What the world's sensors measure at a tick: the controller's whole view of it.
struct WorldSensors {
  double time_s = 0.0;
  core::Isometry3d X_WT = core::Isometry3d::Identity();  ///< measured tool pose
  core::Vector6d V_WT_T = core::Vector6d::Zero();        ///< tool body twist [w; v]
  core::Isometry3d X_IH = core::Isometry3d::Identity();  ///< haptic device pose
  core::Vector6d V_IH_I = core::Vector6d::Zero();        ///< its twist, I axes [w; v]
};

/// What the controller sends the world: the arm's set-point and feed-forward (the fixture) and the
/// wrench the haptic device renders to the hand.
struct WorldCommand {
  core::Isometry3d X_WTdes = core::Isometry3d::Identity();
  core::Vector6d V_WTdes_W = core::Vector6d::Zero();     ///< world-aligned [w; v]
  core::Vector6d w_ff_T = core::Vector6d::Zero();        ///< feed-forward wrench on the tool, T
  core::Vector6d w_feedback_H = core::Vector6d::Zero();  ///< eq. (3), about H's origin, H axes
};

/// The world: arm, mating, haptic device and operator, with the trial's metrics. Step() advances
/// 1 ms (allocation-free, never throws).
class CubesatWorld {
 public:
  /// Throws core::InputError for an invalid config. The coupling's gains are not used here.
  explicit CubesatWorld(const CubesatLoopConfig& config);

  /// Puts the arm at the start pose and the device at rest; a new operator drawn from `seed`.
  void Reset(std::uint64_t seed);
  /// One tick under `command`; returns false once the trial is over (engaged or timed out).
  bool Step(const WorldCommand& command);
  bool running() const { return running_; }

  const WorldSensors& sensors() const { return sensors_; }
  /// What the arm does before any command has arrived: hold the start pose, render nothing.
  WorldCommand HoldCommand() const;

  const ImpedanceArm& arm() const { return arm_; }
  const HapticDevice& device() const { return device_; }
  const TeleopOperator& op() const { return operator_; }
  const ConnectorMating& mating() const { return mating_; }
  const core::Isometry3d& X_WB_true() const { return X_WB_true_; }
  /// The result so far (final once Step() returned false); wall-clock fields are the caller's.
  const TrialResult& result() const { return result_; }
  const CubesatLoopConfig& config() const { return config_; }

 private:
  void Sense();
  CubesatLoopConfig config_;
  ImpedanceArm arm_;
  ConnectorMating mating_;
  HapticDevice device_;
  TeleopOperator operator_;
  core::Isometry3d X_WB_true_ = core::Isometry3d::Identity();
  WorldSensors sensors_;
  double dt_;
  std::int64_t tick_ = 0;
  std::int64_t trace_every_ = 10;
  bool running_ = false;
  bool timing_ = false;
  double completion_start_s_ = 0.0;
  double force_sum_ = 0.0, torque_sum_ = 0.0, feedback_sum_ = 0.0;
  TrialResult result_;
};

/// The controller of the world: the teleoperation coupling (000 eq. 2-3) with the arm's impedance
/// as its spring-damper, and the fixture wrench as the arm's feed-forward. Allocation-free.
class CubesatController {
 public:
  /// Throws core::InputError for an invalid config.
  explicit CubesatController(const CubesatLoopConfig& config);
  /// Anchors the device and the arm at their present poses.
  void Reset(const WorldSensors& sensors);
  /// The next command from the sensors and the fixture's wrench on the tool (T).
  const WorldCommand& Update(const WorldSensors& sensors, const core::Vector6d& w_VF_T);

 private:
  servo::TeleoperationCoupling coupling_;
  WorldCommand command_;
};

}  // namespace vsfix::sim
