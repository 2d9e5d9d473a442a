// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/sim/cubesat_world.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "vsfix/core/clock.h"
#include "vsfix/core/error.h"

namespace vsfix::sim {

namespace {

bool Positive(double v) { return v > 0.0 && std::isfinite(v); }

double RotationScale(const servo::TeleoperationConfig& c) {
  return c.scale_rotation ? c.motion_scale : 1.0;
}

}  // namespace

void CubesatLoopConfig::Validate() const {
  if (!Positive(rate_hz)) core::FailField("cubesat.rate_hz", "> 0", rate_hz);
  const auto same_rate = [&](const char* field, double r) {
    if (r != rate_hz) core::FailField(field, "equal to cubesat.rate_hz", r);
  };
  same_rate("cubesat.arm.rate_hz", arm.rate_hz);
  same_rate("cubesat.device.rate_hz", device.rate_hz);
  same_rate("cubesat.op.rate_hz", op.rate_hz);
  arm.Validate();
  coupling.Validate();
  mating.Validate();
  device.Validate();
  op.Validate();
  if (!std::isfinite(perturbation_m) || std::abs(perturbation_m) > 0.05) {
    core::FailField("cubesat.perturbation_m", "in [-0.05, 0.05]", perturbation_m);
  }
  if (!std::isfinite(perturbation_yaw_rad) || std::abs(perturbation_yaw_rad) > 0.5) {
    core::FailField("cubesat.perturbation_yaw_rad", "in [-0.5, 0.5]", perturbation_yaw_rad);
  }
  if (!(start_offset_B.z() > completion_start_height_m)) {
    core::FailField("cubesat.start_offset_B.z", "> completion_start_height_m", start_offset_B.z());
  }
  // Bounded: the trace and the graph's logs are allocated for the whole trial up front.
  if (!Positive(timeout_s) || timeout_s > 3600.0) {
    core::FailField("cubesat.timeout_s", "in (0, 3600]", timeout_s);
  }
  if (!Positive(completion_start_height_m)) {
    core::FailField("cubesat.completion_start_height_m", "> 0", completion_start_height_m);
  }
  if (!Positive(trace_period_s)) core::FailField("cubesat.trace_period_s", "> 0", trace_period_s);
}

CubesatWorld::CubesatWorld(const CubesatLoopConfig& config)
    : config_((config.Validate(), config)),
      arm_(config_.arm),
      mating_(config_.mating),
      device_(config_.device),
      operator_(config_.op, config_.coupling.motion_scale, RotationScale(config_.coupling),
                config_.seed),
      dt_(1.0 / config_.rate_hz) {
  trace_every_ = std::max<std::int64_t>(1, std::llround(config_.trace_period_s * config_.rate_hz));
  Reset(config_.seed);
}

void CubesatWorld::Reset(std::uint64_t seed) {
  core::Isometry3d perturb = core::Isometry3d::Identity();
  perturb.translation().y() = config_.perturbation_m;
  perturb.linear() =
      Eigen::AngleAxisd(config_.perturbation_yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X_WB_true_ = config_.X_WB_twin * perturb;

  core::Isometry3d X_BS_start = core::Isometry3d::Identity();
  X_BS_start.translation() = config_.start_offset_B;
  X_BS_start.linear() =
      Eigen::AngleAxisd(config_.start_yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const core::Isometry3d X_WT_start = config_.X_WB_twin * X_BS_start * config_.arm.X_TS.inverse();
  const core::Isometry3d X_IH_start = core::Isometry3d::Identity();

  arm_.Reset(X_WT_start);
  device_.Reset(X_IH_start);
  mating_.Reset();
  operator_ = TeleopOperator(config_.op, config_.coupling.motion_scale,
                             RotationScale(config_.coupling), seed);
  operator_.Reset(X_IH_start, X_WT_start, config_.arm.X_TS, config_.X_WB_twin);

  tick_ = 0;
  running_ = true;
  timing_ = false;
  completion_start_s_ = 0.0;
  force_sum_ = torque_sum_ = feedback_sum_ = 0.0;
  result_ = TrialResult{};
  result_.trace.reserve(static_cast<std::size_t>(config_.timeout_s * config_.rate_hz /
                                                 static_cast<double>(trace_every_)) +
                        2);
  Sense();
}

void CubesatWorld::Sense() {
  const ArmState& arm = arm_.state();
  sensors_.time_s = static_cast<double>(tick_) * dt_;
  sensors_.X_WT = arm.X_WT;
  sensors_.V_WT_T = arm.V_WT_T;
  sensors_.X_IH = device_.X_IH();
  sensors_.V_IH_I = device_.V_IH_I();
}

WorldCommand CubesatWorld::HoldCommand() const {
  WorldCommand c;
  c.X_WTdes = arm_.state().X_WT;
  return c;
}

bool CubesatWorld::Step(const WorldCommand& command) {
  if (!running_) return false;
  const double t = static_cast<double>(tick_) * dt_;
  const ArmState& arm = arm_.state();

  // Contact first: it is a function of the present state.
  const MatingState& mate = mating_.Update(arm.X_WT, arm.V_WT_T, config_.arm.X_TS, X_WB_true_);

  OperatorView view;
  view.X_WS = arm_.X_WS();
  view.X_WB = X_WB_true_;
  view.engaged = mate.engaged;
  const core::Isometry3d X_IH = device_.X_IH();
  const core::Vector6d& w_hand_I = operator_.Step(view, X_IH, device_.V_IH_I());

  device_.Step(w_hand_I, command.w_feedback_H);
  ArmCommand cmd;
  cmd.X_WTdes = command.X_WTdes;
  cmd.V_WTdes_W = command.V_WTdes_W;
  cmd.w_ff_T = command.w_ff_T;
  arm_.Step(cmd, mate.w_contact_T);

  // Metrics.
  const double f = w_hand_I.tail<3>().norm();
  const double tau = w_hand_I.head<3>().norm();
  const Eigen::Vector3d f_fb_I = X_IH.linear() * command.w_feedback_H.tail<3>();
  force_sum_ += f;
  torque_sum_ += tau;
  feedback_sum_ += f_fb_I.norm();
  result_.force_peak_n = std::max(result_.force_peak_n, f);
  result_.torque_peak_nm = std::max(result_.torque_peak_nm, tau);
  // The manipulation phase starts 2 cm above (000 section V-C): when the connector gets there, or
  // when the operator ends its reach at what it takes for 2 cm (its hover may sit a little above,
  // and timing from its descent would leave out the lining up).
  if (!timing_ && (mate.height_m <= config_.completion_start_height_m ||
                   operator_.phase() != OperatorPhase::kReach)) {
    timing_ = true;
    completion_start_s_ = t;
  }
  if (tick_ % trace_every_ == 0 && result_.trace.size() < result_.trace.capacity()) {
    TraceSample s;
    s.time_s = t;
    s.f_hand_I = w_hand_I.tail<3>();
    s.f_feedback_I = f_fb_I;
    s.torque_hand_nm = tau;
    s.height_m = mate.height_m;
    s.lateral_error_m = mate.lateral_error_m;
    s.phase = operator_.phase();
    result_.trace.push_back(s);
  }
  ++tick_;
  Sense();
  const double t_next = static_cast<double>(tick_) * dt_;
  const bool timed_out = t_next >= config_.timeout_s;
  if (mate.engaged || timed_out) {
    running_ = false;
    result_.success = mate.engaged;
    result_.timed_out = !mate.engaged;
    result_.lateral_error_m = mate.lateral_error_m;
    result_.angle_error_rad = mate.angle_error_rad;
    result_.angular_error_rad = mate.angle_error_rad.norm();
    result_.duration_s = t_next;
    result_.completion_time_s = timing_ ? t_next - completion_start_s_ : 0.0;
    const double n = static_cast<double>(tick_);
    result_.force_mean_n = force_sum_ / n;
    result_.torque_mean_nm = torque_sum_ / n;
    result_.feedback_force_mean_n = feedback_sum_ / n;
    result_.attempts = operator_.attempts();
  }
  return running_;
}

namespace {

// One impedance: the coupling's spring-damper is the arm's controller.
servo::TeleoperationConfig CouplingOf(const CubesatLoopConfig& config) {
  config.Validate();
  servo::TeleoperationConfig c = config.coupling;
  c.gains = config.arm.gains;
  return c;
}

}  // namespace

CubesatController::CubesatController(const CubesatLoopConfig& config)
    : coupling_(CouplingOf(config)) {}

void CubesatController::Reset(const WorldSensors& sensors) {
  coupling_.Reset(sensors.X_IH, sensors.X_WT);
  command_ = WorldCommand{};
  command_.X_WTdes = sensors.X_WT;
}

const WorldCommand& CubesatController::Update(const WorldSensors& sensors,
                                              const core::Vector6d& w_VF_T) {
  servo::TeleoperationInput in;
  in.X_IH = sensors.X_IH;
  in.V_IH_I = sensors.V_IH_I;
  in.X_WT = sensors.X_WT;
  in.V_WT_T = sensors.V_WT_T;
  in.w_VF_T = w_VF_T;
  in.index_held = false;
  const servo::TeleoperationOutput& out = coupling_.Update(in);
  command_.X_WTdes = out.X_WTdes;
  command_.V_WTdes_W = out.V_WTdes_W;
  command_.w_ff_T = w_VF_T;
  command_.w_feedback_H = out.w_input_H;
  return command_;
}

}  // namespace vsfix::sim
