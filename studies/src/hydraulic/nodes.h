// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The nodes of the hydraulic study's graph (study.cpp builds the closed-loop trial, recording.cpp
// the same fixture, coordinator and monitor fed by a recording) and the paths' master-side
// placement. Private to studies/src/hydraulic.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <vector>

#include "vsfix/core/graph.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/studies/hydraulic/study.h"

namespace vsfix::studies::hydraulic_internal {

inline constexpr int kPathPoints = 800;  // the operator's plan; Finalize checks the same points

// The scenario's size of path p (the line's length, the circles' diameter, the square's side),
// as a reference into `s` (const or not).
template <class Scenario>
auto& PathSizeOf(Scenario& s, fixtures::MaintenancePath p) {
  return p == fixtures::MaintenancePath::kLine     ? s.line_m
         : p == fixtures::MaintenancePath::kSquare ? s.square_m
                                                   : s.circle_m;
}
inline double PathSize(const HydraulicScenario& s, fixtures::MaintenancePath p) {
  return PathSizeOf(s, p);
}

// The master-side start: each path centred on the master's origin.
inline Eigen::Vector3d PathStart(const HydraulicScenario& s, fixtures::MaintenancePath p) {
  const double size = PathSize(s, p);
  return -0.5 * size *
         Eigen::Vector3d(1.0, p == fixtures::MaintenancePath::kSquare ? 1.0 : 0.0, 0.0);
}

using core::Duration;
using core::InputPort;
using core::OutputPort;
using core::TickContext;

struct Implement {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  ///< master frame (m)
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
};
struct SlaveCommand {
  Eigen::Vector3d p_desired = Eigen::Vector3d::Zero();  ///< P_sd (m, base)
  sim::JointVector4 q_desired = sim::JointVector4::Zero();
  bool ik_ok = true;
};
struct SlaveState {
  Eigen::Vector3d tip_measured = Eigen::Vector3d::Zero();  ///< FK of the Hall sensors
  Eigen::Vector3d tip_true = Eigen::Vector3d::Zero();
  sim::JointVector4 q_measured = sim::JointVector4::Zero();  ///< the Hall sensors
};
struct MasterForce {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  ///< what the device applies (N)
  Eigen::Vector3d f_au = Eigen::Vector3d::Zero();
  Eigen::Vector3d e_master = Eigen::Vector3d::Zero();
  bool augmenting = false;
};

// The operator's hand on the stylus.
class OperatorNode final : public core::Node {
 public:
  OperatorNode(const sim::PathOperatorConfig& config, std::vector<Eigen::Vector3d> path,
               std::uint64_t seed)
      : Node("operator"),
        implement(DeclareInput<Implement>("implement")),
        felt(DeclareInput<MasterForce>("felt")),
        hand(DeclareOutput<Eigen::Vector3d>("hand")),
        done(DeclareOutput<bool>("done")),
        op_(config, std::move(path), seed) {
    RunPeriodically(core::PeriodOfRate(config.rate_hz));
  }
  void Process(const TickContext&) override {
    const Implement m =
        implement.has_value() ? implement.value() : Implement{start_, Eigen::Vector3d::Zero()};
    const Eigen::Vector3d f = felt.has_value() ? felt.value().force : Eigen::Vector3d::Zero();
    hand.Send(op_.Step(m.p, m.v, f));
    done.Send(op_.done());
  }
  void SetStart(const Eigen::Vector3d& p) { start_ = p; }

  InputPort<Implement>& implement;
  InputPort<MasterForce>& felt;
  OutputPort<Eigen::Vector3d>& hand;
  OutputPort<bool>& done;  ///< the stylus has reached the path's end

 private:
  sim::PathOperator op_;
  Eigen::Vector3d start_ = Eigen::Vector3d::Zero();
};

// The haptic master (translations of the shared HapticDevice), its force saturated.
class MasterNode final : public core::Node {
 public:
  MasterNode(const HydraulicScenario& s, const Eigen::Vector3d& start)
      : Node("master"),
        hand(DeclareInput<Eigen::Vector3d>("hand")),
        fixture(DeclareInput<MasterForce>("fixture")),
        implement(DeclareOutput<Implement>("implement")),
        device_(DeviceConfig(s)),
        start_(start),
        max_force_(s.device_max_force_n),
        half_workspace_(0.5 * s.device_workspace_m),
        stop_stiffness_(s.device_stop_stiffness_n_per_m),
        stop_damping_(s.device_stop_damping_n_s_per_m) {
    RunPeriodically(core::PeriodOfRate(s.rate_hz));
  }
  void Start() override {
    core::Isometry3d X = core::Isometry3d::Identity();
    X.translation() = start_;
    device_.Reset(X);
  }
  void Process(const TickContext&) override {
    core::Vector6d w_hand = core::Vector6d::Zero(), w_device = core::Vector6d::Zero();
    w_hand.tail<3>() = hand.value();
    if (fixture.has_value()) {
      Eigen::Vector3d f = fixture.value().force;
      if (f.norm() > max_force_) f *= max_force_ / f.norm();
      w_device.tail<3>() = f;  // H axes = I axes: the stylus does not turn here
    }
    // The workspace's mechanical stops (a box about the master's origin): a stiff, damped wall
    // on each axis the stylus is past, beside the motors' (saturated) force.
    const Eigen::Vector3d p = device_.X_IH().translation();
    const Eigen::Vector3d v = device_.V_IH_I().tail<3>();
    for (int i = 0; i < 3; ++i) {
      const double past = std::abs(p[i]) - half_workspace_[i];
      if (past > 0.0) {
        const double outward = p[i] > 0.0 ? 1.0 : -1.0;
        w_device[3 + i] -=
            outward * (stop_stiffness_ * past + stop_damping_ * std::max(0.0, outward * v[i]));
      }
    }
    device_.Step(w_hand, w_device);
    implement.Send({device_.X_IH().translation(), device_.V_IH_I().tail<3>()});
  }

  InputPort<Eigen::Vector3d>& hand;
  InputPort<MasterForce>& fixture;
  OutputPort<Implement>& implement;

 private:
  static sim::HapticDeviceConfig DeviceConfig(const HydraulicScenario& s) {
    sim::HapticDeviceConfig c;
    c.rate_hz = s.rate_hz;
    c.mass_kg = s.device_mass_kg;
    c.damping_n_s_per_m = s.device_damping_n_s_per_m;
    return c;
  }
  sim::HapticDevice device_;
  Eigen::Vector3d start_;
  double max_force_;
  Eigen::Vector3d half_workspace_;
  double stop_stiffness_, stop_damping_;
};

// Coordinated mode (eq. 5 about the home pose) and the closed-form IK; a command outside the
// arm's limits keeps the last reachable one (and is counted).
class CoordinatorNode final : public core::Node {
 public:
  explicit CoordinatorNode(const HydraulicScenario& s)
      : Node("coordinator"),
        implement(DeclareInput<Implement>("implement")),
        command(DeclareOutput<SlaveCommand>("command")),
        geometry_(s.arm.geometry),
        home_(s.slave_home_m),
        scale_(s.scale) {
    RunPeriodically(core::PeriodOfRate(s.rate_hz));
    last_ = sim::KodiakInverse(geometry_, home_).q;
  }
  void Process(const TickContext&) override {
    SlaveCommand c;
    c.p_desired = home_ + scale_ * implement.value().p;
    const sim::IkResult r = sim::KodiakInverse(geometry_, c.p_desired, &last_);
    c.ik_ok = r.ok();
    if (r.ok()) last_ = r.q;
    c.q_desired = last_;
    command.Send(c);
  }

  InputPort<Implement>& implement;
  OutputPort<SlaveCommand>& command;

 private:
  sim::KodiakGeometry geometry_;
  Eigen::Vector3d home_;
  double scale_;
  sim::JointVector4 last_ = sim::JointVector4::Zero();
};

class ArmNode final : public core::Node {
 public:
  ArmNode(const HydraulicScenario& s, const sim::JointVector4& q0, std::uint64_t seed)
      : Node("arm"),
        command(DeclareInput<SlaveCommand>("command")),
        state(DeclareOutput<SlaveState>("state")),
        arm_(s.arm, seed),
        q0_(q0) {
    RunPeriodically(core::PeriodOfRate(s.rate_hz));
  }
  void Start() override { arm_.Reset(q0_); }
  void Process(const TickContext&) override {
    arm_.Step(command.value().q_desired);
    state.Send({arm_.TipMeasured(), arm_.TipTrue(), arm_.q_measured()});
  }

  InputPort<SlaveCommand>& command;
  OutputPort<SlaveState>& state;

 private:
  sim::HydraulicArm arm_;
  sim::JointVector4 q0_;
};

// The master's fixture: eq. (7)-(10) with E_s from the measured slave (eq. 6).
class FixtureNode final : public core::Node {
 public:
  FixtureNode(const HydraulicScenario& s, fixtures::CompoundFixture path,
              fixtures::AugmentedMode mode)
      : Node("fixture"),
        implement(DeclareInput<Implement>("implement")),
        command(DeclareInput<SlaveCommand>("command")),
        slave(DeclareInput<SlaveState>("slave")),
        force(DeclareOutput<MasterForce>("force")),
        fixture_(std::move(path), mode, s.fixture) {
    RunPeriodically(core::PeriodOfRate(s.rate_hz));
  }
  void Start() override { fixture_.Reset(); }
  void Process(const TickContext&) override {
    const Implement& m = implement.value();
    const Eigen::Vector3d e_slave = slave.value().tip_measured - command.value().p_desired;
    const fixtures::AugmentedFixtureOutput o = fixture_.Update(m.p, m.v, e_slave);
    force.Send({o.force_n, o.f_au_n, o.e_master_m, o.augmenting});
  }

  InputPort<Implement>& implement;
  InputPort<SlaveCommand>& command;
  InputPort<SlaveState>& slave;
  OutputPort<MasterForce>& force;

 private:
  fixtures::AugmentedFixture fixture_;
};

// 004's measures, against the truth: the implement's distance to the path, the true slave tip's
// distance to its command and to the scaled path.
class MonitorNode final : public core::Node {
 public:
  MonitorNode(const HydraulicScenario& s, const fixtures::CompoundFixture& path)
      : Node("monitor"),
        operator_done(DeclareInput<bool>("operator_done")),
        command(DeclareInput<SlaveCommand>("command")),
        slave(DeclareInput<SlaveState>("slave")),
        force(DeclareInput<MasterForce>("force")),
        path_(path),
        scenario_(s),
        dt_(1.0 / s.rate_hz) {
    RunPeriodically(core::PeriodOfRate(s.rate_hz));
  }
  void Start() override {
    // The traces hold at most 100 k samples (the plots need far fewer; a longer trial keeps its
    // first ones), so no --set value makes this allocation unbounded.
    const auto n = std::min<std::size_t>(
        100000, static_cast<std::size_t>(scenario_.max_duration_s * scenario_.rate_hz /
                                         scenario_.trace_every_ticks) +
                    2);
    r_ = HydraulicTrialResult{};
    for (auto* v : {&r_.slave_desired, &r_.slave_actual}) v->reserve(n);
    for (auto* v : {&r_.force_trace_n, &r_.force_au_trace_n, &r_.t_trace_s}) v->reserve(n);
  }
  void Process(const TickContext&) override {
    if (finished_) return;
    const double t = static_cast<double>(k_) * dt_;
    const MasterForce& f = force.value();
    const Eigen::Vector3d& desired = command.value().p_desired;
    const Eigen::Vector3d& actual = slave.value().tip_true;
    const double e_m = f.e_master.norm();
    const double e_s = (actual - desired).norm();
    const Eigen::Vector3d on_master = (actual - scenario_.slave_home_m) / scenario_.scale;
    const double e_path = scenario_.scale * path_.Update(on_master).projection.distance;
    sum_m_ += e_m;
    sum_s_ += e_s;
    sum_path_ += e_path;
    sum_f_ += f.force.norm();
    r_.master_error_max_m = std::max(r_.master_error_max_m, e_m);
    r_.slave_error_max_m = std::max(r_.slave_error_max_m, e_s);
    r_.force_max_n = std::max(r_.force_max_n, f.force.norm());
    if (k_ > 0) r_.force_step_max_n = std::max(r_.force_step_max_n, (f.force - last_f_).norm());
    last_f_ = f.force;
    augmenting_ += f.augmenting ? 1 : 0;
    r_.ik_failures += command.value().ik_ok ? 0 : 1;
    if (k_ % static_cast<std::size_t>(scenario_.trace_every_ticks) == 0 &&
        r_.t_trace_s.size() < r_.t_trace_s.capacity()) {
      r_.slave_desired.push_back(desired.cast<float>());
      r_.slave_actual.push_back(actual.cast<float>());
      r_.force_trace_n.push_back(static_cast<float>(f.force.norm()));
      r_.force_au_trace_n.push_back(static_cast<float>(f.f_au.norm()));
      r_.t_trace_s.push_back(static_cast<float>(t));
    }
    ++k_;
    if (operator_done.has_value() && operator_done.value()) {
      finished_ = true;
      r_.completed = true;
    }
  }
  bool finished() const { return finished_; }
  HydraulicTrialResult Finish() const {
    HydraulicTrialResult out = r_;
    const double n = static_cast<double>(std::max<std::size_t>(1, k_));
    out.master_error_mean_m = sum_m_ / n;
    out.slave_error_mean_m = sum_s_ / n;
    out.slave_path_error_mean_m = sum_path_ / n;
    out.force_mean_n = sum_f_ / n;
    out.augmenting_fraction = static_cast<double>(augmenting_) / n;
    out.time_s = static_cast<double>(k_) * dt_;
    return out;
  }

  InputPort<bool>& operator_done;
  InputPort<SlaveCommand>& command;
  InputPort<SlaveState>& slave;
  InputPort<MasterForce>& force;

 private:
  fixtures::CompoundFixture path_;
  const HydraulicScenario& scenario_;
  double dt_;
  HydraulicTrialResult r_;
  double sum_m_ = 0, sum_s_ = 0, sum_path_ = 0, sum_f_ = 0;
  std::size_t k_ = 0, augmenting_ = 0;
  Eigen::Vector3d last_f_ = Eigen::Vector3d::Zero();
  bool finished_ = false;
};

// Writes each control tick until the operator is done (HydraulicDatasetInfo's layout): the
// master stream, robot.csv (the slave from its sensors) and the true slave tip.
class RecorderNode final : public core::Node {
 public:
  RecorderNode(datasets::DatasetWriter& writer, double rate_hz)
      : Node("recorder"),
        implement(DeclareInput<Implement>("implement")),
        slave(DeclareInput<SlaveState>("slave")),
        force(DeclareInput<MasterForce>("force")),
        operator_done(DeclareInput<bool>("operator_done")),
        writer_(writer) {
    RunPeriodically(core::PeriodOfRate(rate_hz));
  }
  void Process(const TickContext& ctx) override {
    if (done_) return;
    done_ = operator_done.has_value() && operator_done.value();
    const Implement& m = implement.value();
    const Eigen::Vector3d& f = force.value().force;
    const double row[] = {m.p.x(), m.p.y(), m.p.z(), m.v.x(), m.v.y(),
                          m.v.z(), f.x(),   f.y(),   f.z(),   done_ ? 1.0 : 0.0};
    writer_.AddStreamRow("master", ctx.now, row, std::size(row));
    datasets::RobotSample r;
    r.stamp = ctx.now;
    r.X_WT.translation() = slave.value().tip_measured;
    r.q = slave.value().q_measured;
    writer_.AddRobot(r);
    datasets::GroundTruthSample g;
    g.stamp = ctx.now;
    g.object = "slave_tip";
    g.X_FO.translation() = slave.value().tip_true;
    writer_.AddGroundTruth(g);
  }

  InputPort<Implement>& implement;
  InputPort<SlaveState>& slave;
  InputPort<MasterForce>& force;
  InputPort<bool>& operator_done;

 private:
  datasets::DatasetWriter& writer_;
  bool done_ = false;
};

}  // namespace vsfix::studies::hydraulic_internal
