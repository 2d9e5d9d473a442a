// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix experiment hydraulic --shard i/n` and the hydraulic half of `vsfix merge`
// (experiment_shard.h): a shard holds, per trial it ran, what ReportHydraulicStudy reads of it:
// the trial's figures and, for participant 0's path trials, the slave and force traces; shard 0
// also holds the arm's steady-state error.
#include "commands.h"
#include "experiment_shard.h"
#include "shard_io.h"
#include "vsfix/core/error.h"

namespace vsfix::apps {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using shard::Get;
using shard::GetInt;
using shard::Numbers;
using shard::Rows;
using shard::Shard;
using studies::HydraulicJob;
using studies::HydraulicStudy;
using studies::HydraulicTrialResult;

// The jobs whose traces the report writes (trace_<path>_<mode>.csv).
bool HasTrace(const HydraulicJob& job) { return job.trial == 0 && job.speed_m_per_s <= 0.0; }

json TrialJson(std::size_t index, const HydraulicJob& job, const HydraulicTrialResult& r) {
  json out = {{"index", index},
              {"master_error_mean_m", r.master_error_mean_m},
              {"master_error_max_m", r.master_error_max_m},
              {"slave_error_mean_m", r.slave_error_mean_m},
              {"slave_error_max_m", r.slave_error_max_m},
              {"slave_path_error_mean_m", r.slave_path_error_mean_m},
              {"time_s", r.time_s},
              {"completed", r.completed},
              {"force_mean_n", r.force_mean_n},
              {"force_max_n", r.force_max_n},
              {"force_step_max_n", r.force_step_max_n},
              {"augmenting_fraction", r.augmenting_fraction},
              {"ik_failures", r.ik_failures}};
  if (HasTrace(job)) {
    json trace = json::array();
    for (std::size_t i = 0; i < r.t_trace_s.size(); ++i) {
      trace.push_back({r.t_trace_s[i], r.slave_desired[i].x(), r.slave_desired[i].y(),
                       r.slave_desired[i].z(), r.slave_actual[i].x(), r.slave_actual[i].y(),
                       r.slave_actual[i].z(), r.force_trace_n[i], r.force_au_trace_n[i]});
    }
    out["trace"] = std::move(trace);
  }
  return out;
}

void ReadTrial(const json& t, const HydraulicJob& job, const std::string& where,
               HydraulicTrialResult& r) {
  r.master_error_mean_m = Get<double>(t, "master_error_mean_m", where);
  r.master_error_max_m = Get<double>(t, "master_error_max_m", where);
  r.slave_error_mean_m = Get<double>(t, "slave_error_mean_m", where);
  r.slave_error_max_m = Get<double>(t, "slave_error_max_m", where);
  r.slave_path_error_mean_m = Get<double>(t, "slave_path_error_mean_m", where);
  r.time_s = Get<double>(t, "time_s", where);
  r.completed = Get<bool>(t, "completed", where);
  r.force_mean_n = Get<double>(t, "force_mean_n", where);
  r.force_max_n = Get<double>(t, "force_max_n", where);
  r.force_step_max_n = Get<double>(t, "force_step_max_n", where);
  r.augmenting_fraction = Get<double>(t, "augmenting_fraction", where);
  r.ik_failures = static_cast<int>(GetInt(t, "ik_failures", where, 0, 1ll << 30));
  if (!HasTrace(job)) return;
  // Written from floats: each reads back to the float it was.
  const auto f = [](double v) { return static_cast<float>(v); };
  for (const std::vector<double>& row : Rows(t, "trace", where, 9)) {
    r.t_trace_s.push_back(f(row[0]));
    r.slave_desired.emplace_back(f(row[1]), f(row[2]), f(row[3]));
    r.slave_actual.emplace_back(f(row[4]), f(row[5]), f(row[6]));
    r.force_trace_n.push_back(f(row[7]));
    r.force_au_trace_n.push_back(f(row[8]));
  }
}

}  // namespace

fs::path WriteHydraulicShard(const fs::path& dir, const HydraulicStudy& study, int shard,
                             int shards, const std::string& scenario_file,
                             const std::vector<std::string>& set) {
  json results = json::array();
  for (std::size_t j = 0; j < study.jobs.size(); ++j) {
    if (study.ran[j]) results.push_back(TrialJson(j, study.jobs[j], study.results[j]));
  }
  json out = shard::ShardDocument("hydraulic", shard, shards, scenario_file, set,
                                  study.scenario.trials, shard::SchemaFingerprint(study.scenario),
                                  study.wall_time_s, std::move(results));
  if (shard == 0) {
    const Eigen::Vector3d& e = study.steady_state_error_m;
    out["steady_state_error_m"] = {e.x(), e.y(), e.z()};
  }
  return shard::WriteShardFile(dir, shard, shards, out);
}

int MergeHydraulicShards(const std::vector<Shard>& shards, const MergeOptions& options) {
  const Shard& first = shards.front();
  const studies::HydraulicScenario scenario =
      shard::ScenarioOfShards(first, studies::LoadHydraulicScenarioFile,
                              shard::SchemaFingerprint<studies::HydraulicScenario>, "");
  HydraulicStudy study;
  study.scenario = scenario;
  study.jobs = studies::HydraulicJobs(scenario);
  study.results.resize(study.jobs.size());
  study.ran.assign(study.jobs.size(), 1);
  study.wall_time_s = shard::ReadTrials(
      shards, study.jobs.size(), [&](std::size_t j, const json& t, const std::string& where) {
        ReadTrial(t, study.jobs[j], where, study.results[j]);
      });
  for (const Shard& s : shards) {
    if (s.shard != 0) continue;
    const std::vector<double> e = Numbers(s.document, "steady_state_error_m", s.file.string(), 3);
    study.steady_state_error_m = Eigen::Vector3d(e[0], e[1], e[2]);
  }
  shard::PrintMerged(shards, study.jobs.size());
  const fs::path out = options.out.empty() ? fs::path("out/hydraulic") : fs::path(options.out);
  return ReportHydraulicStudy(study, out, options.json);
}

}  // namespace vsfix::apps
