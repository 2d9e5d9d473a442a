// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/hydraulic/study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>

#include "nodes.h"
#include "vsfix/core/error.h"
#include "vsfix/core/graph.h"
#include "vsfix/core/replay.h"
#include "vsfix/studies/parallel_trials.h"

namespace vsfix::studies {

using core::Duration;
using hydraulic_internal::ArmNode;
using hydraulic_internal::CoordinatorNode;
using hydraulic_internal::FixtureNode;
using hydraulic_internal::kPathPoints;
using hydraulic_internal::MasterNode;
using hydraulic_internal::MonitorNode;
using hydraulic_internal::OperatorNode;
using hydraulic_internal::PathSize;
using hydraulic_internal::PathStart;

void HydraulicScenario::Finalize() {
  core::CheckSchema(*this, "hydraulic");
  arm.rate_hz = rate_hz;
  op.rate_hz = rate_hz;
  arm.Validate();
  op.Validate();
  fixture.Validate();
  // The stops are integrated with the device (semi-implicit Euler at rate_hz): stable while
  // k dt^2 / m < 4 and c dt / m < 2; refused well inside that (1 and 1).
  const double dt = 1.0 / rate_hz;
  if (!(device_stop_stiffness_n_per_m * dt * dt / device_mass_kg < 1.0)) {
    core::FailField("hydraulic.master.stop_stiffness_n_per_m",
                    "< master.mass_kg * rate_hz^2 (the stops must stay stable at the control rate)",
                    device_stop_stiffness_n_per_m);
  }
  if (!(device_stop_damping_n_s_per_m * dt / device_mass_kg < 1.0)) {
    core::FailField("hydraulic.master.stop_damping_n_s_per_m",
                    "< master.mass_kg * rate_hz (the stops must stay stable at the control rate)",
                    device_stop_damping_n_s_per_m);
  }
  // The home and the steady-state test's 20 mm steps about it must be reachable.
  for (int axis = 0; axis < 3; ++axis) {
    for (const double step : {0.0, 0.02, -0.02}) {
      const sim::IkResult r =
          sim::KodiakInverse(arm.geometry, slave_home_m + step * Eigen::Vector3d::Unit(axis));
      if (!r.ok()) {
        core::FailField("hydraulic.slave_home_m (" + sim::Describe(r) + ")",
                        "within the arm's reach with 20 mm to spare", slave_home_m[axis]);
      }
    }
  }
  // The paths must fit the master's workspace, and the slave's task box once scaled (the arm
  // reaches all of it).
  for (const fixtures::MaintenancePath p : kMaintenancePaths) {
    const double size = PathSize(*this, p);
    for (const Eigen::Vector3d& q :
         fixtures::MaintenancePathPolyline(p, PathStart(*this, p), size, kPathPoints)) {
      if (!((2.0 * q.cwiseAbs() - device_workspace_m).maxCoeff() <= 0.0)) {
        core::FailField(std::string("hydraulic.paths (") + fixtures::MaintenancePathName(p) +
                            " about the master's origin: outside master.workspace_m)",
                        "inside the master's workspace", size);
      }
      const sim::IkResult r = sim::KodiakInverse(arm.geometry, slave_home_m + scale * q);
      if (!r.ok()) {
        core::FailField(std::string("hydraulic.paths (") + fixtures::MaintenancePathName(p) +
                            " scaled by k_s about slave_home_m: " + sim::Describe(r) + ")",
                        "inside the arm's reach", size);
      }
    }
  }
}

HydraulicScenario LoadHydraulicScenarioFile(const std::string& path,
                                            const std::vector<std::string>& overrides) {
  return core::LoadSchemaFile<HydraulicScenario>(
      path.empty() ? std::string(VSFIX_SCENARIOS_DIR) + "/hydraulic.yaml" : path, overrides);
}

sim::PathOperatorConfig ParticipantOperator(const HydraulicScenario& s, int trial) {
  sim::PathOperatorConfig op = s.op;
  if (!(s.participant_spread > 0.0)) return op;  // all alike (normal_distribution needs sd > 0)
  std::mt19937_64 rng(s.seed * 1000003 + static_cast<std::uint64_t>(trial) * 7919 + 17);
  std::normal_distribution<double> n(0.0, s.participant_spread);
  op.speed_m_per_s *= std::exp(n(rng));
  op.yield_force_n *= std::exp(n(rng));
  return op;
}

HydraulicTrialResult RunHydraulicTrial(const HydraulicScenario& s, fixtures::MaintenancePath path,
                                       fixtures::AugmentedMode mode, int trial,
                                       double speed_m_per_s, datasets::DatasetWriter* recorder) {
  const Eigen::Vector3d start = PathStart(s, path);
  const double size = PathSize(s, path);
  sim::PathOperatorConfig op_config = ParticipantOperator(s, trial);
  if (speed_m_per_s > 0.0) op_config.speed_m_per_s = speed_m_per_s;
  const fixtures::CompoundFixture geometry = fixtures::MakeMaintenancePath(path, start, size);
  const std::uint64_t seed = s.seed * 2654435761ull + static_cast<std::uint64_t>(trial);
  const sim::IkResult home = sim::KodiakInverse(s.arm.geometry, s.slave_home_m + s.scale * start);
  if (!home.ok()) {
    throw core::InputError("hydraulic: the path's start is outside the arm's reach (" +
                           sim::Describe(home) + ")");
  }

  core::GraphBuilder b;
  auto& op = b.Add<OperatorNode>(
      op_config, fixtures::MaintenancePathPolyline(path, start, size, kPathPoints), seed * 3 + 1);
  op.SetStart(start);
  auto& master = b.Add<MasterNode>(s, start);
  auto& coordinator = b.Add<CoordinatorNode>(s);
  auto& arm = b.Add<ArmNode>(s, home.q, seed * 3 + 2);
  auto& fixture = b.Add<FixtureNode>(s, geometry, mode);
  auto& monitor = b.Add<MonitorNode>(s, geometry);
  const Duration tick = core::PeriodOfRate(s.rate_hz);
  b.Connect(op.hand, master.hand);
  b.Connect(master.implement, coordinator.implement);
  b.Connect(coordinator.command, arm.command);
  b.Connect(master.implement, fixture.implement);
  b.Connect(coordinator.command, fixture.command);
  b.Connect(arm.state, fixture.slave);
  b.Connect(coordinator.command, monitor.command);
  b.Connect(arm.state, monitor.slave);
  b.Connect(fixture.force, monitor.force);
  b.Connect(op.done, monitor.operator_done);
  // The closing edges: the device renders this tick's force from the next; the operator feels
  // and sees the stylus one tick later.
  b.Connect(fixture.force, master.fixture, tick);
  b.Connect(fixture.force, op.felt, tick);
  b.Connect(master.implement, op.implement, tick);
  if (recorder != nullptr) {
    auto& rec = b.Add<hydraulic_internal::RecorderNode>(*recorder, s.rate_hz);
    b.Connect(master.implement, rec.implement);
    b.Connect(arm.state, rec.slave);
    b.Connect(fixture.force, rec.force);
    b.Connect(op.done, rec.operator_done);
  }
  core::Graph graph = std::move(b).Build();
  core::ReplayScheduler scheduler(graph);
  // Run in one-second slices until the operator is done or the cut-off.
  const core::Stamp end = core::Stamp::FromSeconds(s.max_duration_s);
  for (core::Stamp t = core::Stamp::FromSeconds(1.0); !monitor.finished();
       t += Duration(1000000000)) {
    scheduler.RunUntil(std::min(t, end) - Duration(1));
    if (t >= end) break;
  }
  return monitor.Finish();
}

Eigen::Vector3d HydraulicSteadyStateError(const HydraulicScenario& s, double step_m,
                                          double hold_s) {
  sim::HydraulicArm arm(s.arm, s.seed);
  const sim::IkResult home = sim::KodiakInverse(s.arm.geometry, s.slave_home_m);
  arm.Reset(home.q);
  Eigen::Vector3d worst = Eigen::Vector3d::Zero();
  const auto hold_ticks = static_cast<int>(hold_s * s.rate_hz);
  for (int axis = 0; axis < 3; ++axis) {
    for (const double sign : {1.0, -1.0, 0.0}) {
      const Eigen::Vector3d target = s.slave_home_m + sign * step_m * Eigen::Vector3d::Unit(axis);
      const sim::IkResult r = sim::KodiakInverse(s.arm.geometry, target);
      if (!r.ok()) continue;
      for (int k = 0; k < hold_ticks; ++k) {
        arm.Step(r.q);
        if (k >= hold_ticks / 2) {
          worst = worst.cwiseMax((arm.TipTrue() - target).cwiseAbs());
        }
      }
    }
  }
  return worst;
}

std::vector<HydraulicJob> HydraulicJobs(const HydraulicScenario& s) {
  std::vector<HydraulicJob> jobs;
  for (std::size_t p = 0; p < std::size(kMaintenancePaths); ++p) {
    for (std::size_t m = 0; m < std::size(kAugmentedModes); ++m) {
      for (int i = 0; i < s.trials; ++i) jobs.push_back({p, m, i, 0.0});
    }
  }
  for (int k = 0; k < 4; ++k) jobs.push_back({1, 0, 0, s.speed_study_m_per_s[k]});
  return jobs;
}

HydraulicStudy RunHydraulicStudy(const HydraulicScenario& s, int shard, int shards) {
  if (shards < 1 || shard < 0 || shard >= shards) {
    throw std::logic_error("RunHydraulicStudy: shard out of range");
  }
  HydraulicStudy study;
  study.scenario = s;
  study.jobs = HydraulicJobs(s);
  study.results.resize(study.jobs.size());
  study.ran.assign(study.jobs.size(), 0);
  std::vector<std::size_t> to_run;
  for (std::size_t j = 0; j < study.jobs.size(); ++j) {
    if (static_cast<int>(j % static_cast<std::size_t>(shards)) != shard) continue;
    study.ran[j] = 1;
    to_run.push_back(j);
  }
  study.wall_time_s =
      RunTrialsInParallel(to_run.size(), s.threads, "hydraulic", [&](std::size_t k) {
        const HydraulicJob& job = study.jobs[to_run[k]];
        study.results[to_run[k]] =
            RunHydraulicTrial(s, kMaintenancePaths[job.path], kAugmentedModes[job.mode], job.trial,
                              job.speed_m_per_s);
      });
  if (shard == 0) study.steady_state_error_m = HydraulicSteadyStateError(s);
  return study;
}

}  // namespace vsfix::studies
