// SPDX-License-Identifier: GPL-2.0-or-later
// A hydraulic trial's recording (HydraulicDatasetInfo) and its replay: the recorded master and
// slave played, tick by tick, into the trial's own coordinator, fixture and monitor nodes.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <sstream>
#include <utility>

#include "nodes.h"
#include "vsfix/core/error.h"
#include "vsfix/core/graph.h"
#include "vsfix/core/replay.h"
#include "vsfix/core/schema.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/studies/hydraulic/study.h"

namespace vsfix::studies {

namespace {

using core::OutputPort;
using core::TickContext;
using hydraulic_internal::CoordinatorNode;
using hydraulic_internal::FixtureNode;
using hydraulic_internal::Implement;
using hydraulic_internal::MasterForce;
using hydraulic_internal::MonitorNode;
using hydraulic_internal::PathSize;
using hydraulic_internal::PathStart;
using hydraulic_internal::SlaveState;

// The fixture config as dataset.yaml params, one list for writing and reading (the names are its
// scenario keys; the threshold per axis).
std::vector<std::pair<const char*, double*>> FixtureParams(fixtures::AugmentedFixtureConfig& c) {
  return {{"g_vf_n_per_m", &c.g_vf_n_per_m},
          {"g_au_n_per_m", &c.g_au_n_per_m},
          {"q_vf", &c.q_vf},
          {"q_au", &c.q_au},
          {"threshold_x_m", &c.threshold_m.x()},
          {"threshold_y_m", &c.threshold_m.y()},
          {"threshold_z_m", &c.threshold_m.z()},
          {"fade_speed_m_per_s", &c.fade_speed_m_per_s}};
}

std::vector<std::pair<const char*, double*>> ArmParams(sim::KodiakGeometry& g) {
  return {
      {"arm_l1_m", &g.l1_m}, {"arm_l2_m", &g.l2_m}, {"arm_l3_m", &g.l3_m}, {"arm_l4_m", &g.l4_m}};
}

// The recorded master: row k at tick k (checked before the graph is built).
class RecordedMasterNode final : public core::Node {
 public:
  RecordedMasterNode(const datasets::StreamTable& table, std::array<std::size_t, 10> columns,
                     double rate_hz)
      : Node("master"),
        implement(DeclareOutput<Implement>("implement")),
        recorded_force(DeclareOutput<Eigen::Vector3d>("recorded_force")),
        done(DeclareOutput<bool>("done")),
        table_(table),
        c_(columns) {
    RunPeriodically(core::PeriodOfRate(rate_hz));
  }
  void Process(const TickContext&) override {
    if (k_ >= table_.rows()) return;
    auto at = [&](int i) { return table_.At(k_, c_[static_cast<std::size_t>(i)]); };
    implement.Send({Eigen::Vector3d(at(0), at(1), at(2)), Eigen::Vector3d(at(3), at(4), at(5))});
    recorded_force.Send(Eigen::Vector3d(at(6), at(7), at(8)));
    done.Send(at(9) != 0.0);
    ++k_;
  }

  OutputPort<Implement>& implement;
  OutputPort<Eigen::Vector3d>& recorded_force;
  OutputPort<bool>& done;

 private:
  const datasets::StreamTable& table_;
  std::array<std::size_t, 10> c_;
  std::size_t k_ = 0;
};

// The recorded slave: robot.csv's sensed tip and joints, the true tip from ground_truth.csv.
class RecordedSlaveNode final : public core::Node {
 public:
  RecordedSlaveNode(const std::vector<datasets::RobotSample>& robot,
                    std::vector<Eigen::Vector3d> tip_true, double rate_hz)
      : Node("slave"),
        state(DeclareOutput<SlaveState>("state")),
        robot_(robot),
        tip_true_(std::move(tip_true)) {
    RunPeriodically(core::PeriodOfRate(rate_hz));
  }
  void Process(const TickContext&) override {
    if (k_ >= robot_.size() || k_ >= tip_true_.size()) return;
    SlaveState s;
    s.tip_measured = robot_[k_].X_WT.translation();
    s.tip_true = tip_true_[k_];
    s.q_measured = robot_[k_].q.head<4>();
    state.Send(s);
    ++k_;
  }

  OutputPort<SlaveState>& state;

 private:
  const std::vector<datasets::RobotSample>& robot_;
  std::vector<Eigen::Vector3d> tip_true_;
  std::size_t k_ = 0;
};

// The recomputed fixture force against the recorded one.
class ForceCheckNode final : public core::Node {
 public:
  explicit ForceCheckNode(double rate_hz)
      : Node("force_check"),
        force(DeclareInput<MasterForce>("force")),
        recorded(DeclareInput<Eigen::Vector3d>("recorded")) {
    RunPeriodically(core::PeriodOfRate(rate_hz));
  }
  void Process(const TickContext&) override {
    if (!force.has_value() || !recorded.has_value()) return;
    max_ = std::max(max_, (force.value().force - recorded.value()).norm());
  }
  double max() const { return max_; }

  core::InputPort<MasterForce>& force;
  core::InputPort<Eigen::Vector3d>& recorded;

 private:
  double max_ = 0.0;
};

}  // namespace

datasets::DatasetInfo HydraulicDatasetInfo(const HydraulicScenario& s,
                                           fixtures::MaintenancePath path,
                                           fixtures::AugmentedMode mode, int trial) {
  datasets::DatasetInfo info;
  info.name = std::string("hydraulic_") + fixtures::MaintenancePathName(path);
  info.scenario = "hydraulic";
  info.condition = fixtures::AugmentedModeName(mode);
  info.seed = s.seed;  // with objects.path.params.participant, every draw of the trial
  info.rates_hz = {{"control", s.rate_hz}};
  const auto path_index = static_cast<std::size_t>(
      std::find(std::begin(kMaintenancePaths), std::end(kMaintenancePaths), path) -
      std::begin(kMaintenancePaths));
  datasets::ObjectInfo geometry{"path",
                                core::Isometry3d::Identity(),
                                {{"path_index", static_cast<double>(path_index)},
                                 {"size_m", PathSize(s, path)},
                                 {"scale", s.scale},
                                 {"home_x_m", s.slave_home_m.x()},
                                 {"home_y_m", s.slave_home_m.y()},
                                 {"home_z_m", s.slave_home_m.z()},
                                 {"participant", static_cast<double>(trial)},
                                 {"workspace_x_m", s.device_workspace_m.x()},
                                 {"workspace_y_m", s.device_workspace_m.y()},
                                 {"workspace_z_m", s.device_workspace_m.z()}}};
  // The arm's link lengths: the coordinator's IK on replay must be the recorded arm's.
  sim::KodiakGeometry arm = s.arm.geometry;
  for (const auto& [key, value] : ArmParams(arm)) geometry.params[key] = *value;
  datasets::ObjectInfo fixture{"fixture", core::Isometry3d::Identity(), {}};
  fixtures::AugmentedFixtureConfig config = s.fixture;
  for (const auto& [key, value] : FixtureParams(config)) fixture.params[key] = *value;
  info.objects = {geometry, fixture, {"slave_tip", core::Isometry3d::Identity(), {}}};
  info.streams = {{"master", kHydraulicMasterColumns}};
  return info;
}

HydraulicReplayResult ReplayHydraulic(const datasets::Dataset& ds, const std::string& dir,
                                      const HydraulicScenario& scenario) {
  const auto t0 = std::chrono::steady_clock::now();
  const datasets::DatasetInfo& info = ds.info();
  const std::string yaml = dir + "/dataset.yaml";
  HydraulicReplayResult out;
  // The mode and the geometry are the recording's.
  bool mode_known = false;
  for (const fixtures::AugmentedMode m : kAugmentedModes) {
    if (info.condition == fixtures::AugmentedModeName(m)) out.mode = m, mode_known = true;
  }
  if (!mode_known) {
    throw core::InputError(yaml + ": condition '" + info.condition +
                           "' is not a hydraulic mode (vf, avf, conventional)");
  }
  const datasets::ObjectInfo& geometry = datasets::FindObject(info, "path", dir);
  const double path_index = datasets::FindParam(geometry, "path_index", dir);
  if (!(path_index >= 0 && path_index <= 3 && path_index == std::floor(path_index))) {
    throw core::InputError(yaml + ": objects.path.params.path_index must be 0, 1, 2 or 3, got " +
                           core::ShortestNumber(path_index));
  }
  out.path = kMaintenancePaths[static_cast<std::size_t>(path_index)];
  // The recorded geometry, each value checked here so that a bad one is named as the dataset's.
  HydraulicScenario s = scenario;
  const auto rate = info.rates_hz.find("control");
  if (rate == info.rates_hz.end() || !(rate->second >= 100.0 && rate->second <= 20000.0)) {
    throw core::InputError(yaml + ": rates_hz.control must be in [100, 20000] Hz (the trial's)");
  }
  auto checked = [&](const char* key, double lo, double hi) {
    const double v = datasets::FindParam(geometry, key, dir);
    if (!(v > lo && v <= hi)) {
      throw core::InputError(yaml + ": objects.path.params." + key + " must be in (" +
                             core::ShortestNumber(lo) + ", " + core::ShortestNumber(hi) +
                             "], got " + core::ShortestNumber(v));
    }
    return v;
  };
  s.rate_hz = rate->second;
  s.scale = checked("scale", 0.0, 100.0);
  s.slave_home_m =
      Eigen::Vector3d(checked("home_x_m", -10.0, 10.0), checked("home_y_m", -10.0, 10.0),
                      checked("home_z_m", -10.0, 10.0));
  hydraulic_internal::PathSizeOf(s, out.path) = checked("size_m", 0.0, 0.16);
  s.device_workspace_m =
      Eigen::Vector3d(checked("workspace_x_m", 0.0, 2.0), checked("workspace_y_m", 0.0, 2.0),
                      checked("workspace_z_m", 0.0, 2.0));
  for (const auto& [key, value] : ArmParams(s.arm.geometry)) *value = checked(key, 0.0, 10.0);
  // The study's own checks on the recorded trial: its path within the arm's reach and the
  // master's workspace, the stops stable at the recorded rate.
  try {
    s.Finalize();
  } catch (const core::InputError& e) {
    throw core::InputError(yaml +
                           ": the recorded geometry (objects.path.params, rates_hz) with "
                           "the replay's scenario: " +
                           e.what());
  }
  // The fixture is the scenario's; say where it is not the recorded one.
  const datasets::ObjectInfo& recorded_fixture = datasets::FindObject(info, "fixture", dir);
  for (const auto& [key, value] : FixtureParams(s.fixture)) {
    const double recorded = datasets::FindParam(recorded_fixture, key, dir);
    if (recorded != *value) {
      out.differences.push_back(std::string("the replay's fixture.") + key + " is " +
                                core::ShortestNumber(*value) + ", the recorded " +
                                core::ShortestNumber(recorded) +
                                " (the forces are recomputed with the replay's)");
    }
  }

  // The streams: the master's columns by name, every table on the same control ticks.
  const auto stream = ds.streams().find("master");
  if (stream == ds.streams().end()) {
    throw core::InputError(yaml + ": streams has no 'master' (a hydraulic recording has it)");
  }
  const datasets::StreamTable& master = stream->second;
  const std::string master_file = dir + "/streams/master.csv";
  std::array<std::size_t, 10> columns{};
  for (std::size_t i = 0; i < columns.size(); ++i) {
    columns[i] = master.Column(kHydraulicMasterColumns[i], master_file);
  }
  const std::vector<datasets::RobotSample>& robot = ds.robot();
  std::vector<Eigen::Vector3d> tip_true;
  for (const datasets::GroundTruthSample& g : ds.ground_truth()) {
    if (g.object == "slave_tip") tip_true.push_back(g.X_FO.translation());
  }
  // A recording cut short (killed: no recording.complete) has its tables flushed at different
  // moments; the ticks all of them hold are replayed, and the replay says so.
  const bool complete = datasets::IsRecordingComplete(dir);
  std::size_t n = master.rows();
  if (!complete) {
    n = std::min({n, robot.size(), tip_true.size()});
    out.differences.push_back("the recording was cut short (no recording.complete): its first " +
                              std::to_string(n) + " ticks are replayed");
  }
  if (n == 0) {
    throw core::InputError(dir + ": no control tick to replay (streams/master.csv " +
                           std::to_string(master.rows()) + " rows, robot.csv " +
                           std::to_string(robot.size()) + ", ground_truth.csv slave_tip " +
                           std::to_string(tip_true.size()) + ")");
  }
  if (complete && (robot.size() != n || tip_true.size() != n)) {
    throw core::InputError(dir + ": robot.csv has " + std::to_string(robot.size()) +
                           " rows and ground_truth.csv " + std::to_string(tip_true.size()) +
                           " 'slave_tip' rows, streams/master.csv " + std::to_string(n) +
                           ": a hydraulic recording has one of each per control tick");
  }
  const core::Duration tick = core::PeriodOfRate(s.rate_hz);
  std::size_t k_tip = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const core::Stamp expected = core::Stamp{} + core::Duration(tick.count() * std::int64_t(k));
    if (master.stamps[k] != expected) {
      throw core::InputError(master_file + ": row " + std::to_string(k + 1) + " has stamp_ns " +
                             std::to_string(master.stamps[k].ns) + ", expected control tick " +
                             std::to_string(k) + " at " + std::to_string(expected.ns));
    }
    if (robot[k].stamp != expected || robot[k].q.size() != 4) {
      throw core::InputError(dir + "/robot.csv: row " + std::to_string(k + 1) +
                             " must be at stamp_ns " + std::to_string(expected.ns) +
                             " with 4 joint angles (q0..q3)");
    }
    while (ds.ground_truth()[k_tip].object != "slave_tip") ++k_tip;
    if (ds.ground_truth()[k_tip].stamp != expected) {
      throw core::InputError(dir + "/ground_truth.csv: the slave_tip row of tick " +
                             std::to_string(k) + " must be at stamp_ns " +
                             std::to_string(expected.ns));
    }
    ++k_tip;
  }

  // The trial's nodes downstream of the operator, master and arm.
  const Eigen::Vector3d start = PathStart(s, out.path);
  const fixtures::CompoundFixture path_geometry =
      fixtures::MakeMaintenancePath(out.path, start, PathSize(s, out.path));
  core::GraphBuilder b;
  auto& master_source = b.Add<RecordedMasterNode>(master, columns, s.rate_hz);
  auto& slave_source = b.Add<RecordedSlaveNode>(robot, std::move(tip_true), s.rate_hz);
  auto& coordinator = b.Add<CoordinatorNode>(s);
  auto& fixture = b.Add<FixtureNode>(s, path_geometry, out.mode);
  auto& monitor = b.Add<MonitorNode>(s, path_geometry);
  auto& check = b.Add<ForceCheckNode>(s.rate_hz);
  b.Connect(master_source.implement, coordinator.implement);
  b.Connect(master_source.implement, fixture.implement);
  b.Connect(coordinator.command, fixture.command);
  b.Connect(slave_source.state, fixture.slave);
  b.Connect(coordinator.command, monitor.command);
  b.Connect(slave_source.state, monitor.slave);
  b.Connect(fixture.force, monitor.force);
  b.Connect(master_source.done, monitor.operator_done);
  b.Connect(fixture.force, check.force);
  b.Connect(master_source.recorded_force, check.recorded);
  core::Graph graph = std::move(b).Build();
  core::ReplayScheduler scheduler(graph);
  scheduler.RunUntil(core::Stamp{} + core::Duration(tick.count() * std::int64_t(n - 1)));
  out.figures = monitor.Finish();
  out.ticks = n;
  out.force_difference_max_n = check.max();
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace vsfix::studies
