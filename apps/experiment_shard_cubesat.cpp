// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix experiment cubesat --shard i/n` and the cubesat half of `vsfix merge`
// (experiment_shard.h): a shard holds, per trial it ran, what ReportCubesatStudy reads of it: the
// trial's figures and hand-over step, the hand force trace of trial 0 at +5 mm (the
// force_<condition>.csv files), and for the latency ablation's two trials the target trace
// MeasureStability reads.

#include "commands.h"
#include "experiment_shard.h"
#include "shard_io.h"

namespace vsfix::apps {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using shard::Get;
using shard::GetInt;
using shard::Numbers;
using shard::Rows;
using shard::Shard;
using studies::CubesatJob;
using studies::CubesatScenario;
using studies::CubesatStudy;

// What a shard ran: the scenario's keys and the calibration file it names (its camera replaces
// camera.*).
std::vector<std::string> Fingerprint(const CubesatScenario& s) {
  return shard::FingerprintWithFile(s, "camera_calibration_fnv1a", s.camera_calibration);
}

json TrialJson(std::size_t index, const CubesatJob& job, const studies::CubesatRunResult& r) {
  const sim::TrialResult& t = r.trial;
  json out = {
      {"index", index},
      {"success", t.success},
      {"timed_out", t.timed_out},
      {"lateral_error_m", t.lateral_error_m},
      {"angle_error_rad", {t.angle_error_rad.x(), t.angle_error_rad.y(), t.angle_error_rad.z()}},
      {"angular_error_rad", t.angular_error_rad},
      {"completion_time_s", t.completion_time_s},
      {"duration_s", t.duration_s},
      {"force_mean_n", t.force_mean_n},
      {"force_peak_n", t.force_peak_n},
      {"torque_mean_nm", t.torque_mean_nm},
      {"torque_peak_nm", t.torque_peak_nm},
      {"feedback_force_mean_n", t.feedback_force_mean_n},
      {"attempts", t.attempts},
      {"max_wrench_step_n", r.max_wrench_step_n}};
  if (studies::HasCubesatForceTrace(job)) {
    json trace = json::array();
    for (const sim::TraceSample& s : t.trace) {
      trace.push_back(
          {s.time_s, s.f_hand_I.norm(), s.torque_hand_nm, s.height_m, s.lateral_error_m});
    }
    out["force_trace"] = std::move(trace);
  }
  if (studies::IsCubesatLatencyAblation(job)) {
    json trace = json::array();
    for (const studies::CubesatTraceSample& s : r.trace) {
      trace.push_back({s.time_s, s.target_valid ? 1 : 0, s.target_p_W.x(), s.target_p_W.y(),
                       s.target_p_W.z(), s.target_yaw_rad, s.fixture_f_W.x(), s.fixture_f_W.y(),
                       s.fixture_f_W.z(), s.beta_pb});
    }
    out["target_trace"] = std::move(trace);
    const Eigen::Vector3d p = r.X_WB_true_scene.translation();
    out["X_WB_true_p"] = {p.x(), p.y(), p.z()};
  }
  return out;
}

void ReadTrial(const json& t, const CubesatJob& job, const std::string& where,
               studies::CubesatRunResult& r) {
  sim::TrialResult& tr = r.trial;
  tr.success = Get<bool>(t, "success", where);
  tr.timed_out = Get<bool>(t, "timed_out", where);
  tr.lateral_error_m = Get<double>(t, "lateral_error_m", where);
  const std::vector<double> angle = Numbers(t, "angle_error_rad", where, 3);
  tr.angle_error_rad = Eigen::Vector3d(angle[0], angle[1], angle[2]);
  tr.angular_error_rad = Get<double>(t, "angular_error_rad", where);
  tr.completion_time_s = Get<double>(t, "completion_time_s", where);
  tr.duration_s = Get<double>(t, "duration_s", where);
  tr.force_mean_n = Get<double>(t, "force_mean_n", where);
  tr.force_peak_n = Get<double>(t, "force_peak_n", where);
  tr.torque_mean_nm = Get<double>(t, "torque_mean_nm", where);
  tr.torque_peak_nm = Get<double>(t, "torque_peak_nm", where);
  tr.feedback_force_mean_n = Get<double>(t, "feedback_force_mean_n", where);
  tr.attempts = static_cast<int>(GetInt(t, "attempts", where, 0, 1000000));
  r.max_wrench_step_n = Get<double>(t, "max_wrench_step_n", where);
  if (studies::HasCubesatForceTrace(job)) {
    for (const std::vector<double>& row : Rows(t, "force_trace", where, 5)) {
      sim::TraceSample s;
      s.time_s = row[0];
      s.f_hand_I = Eigen::Vector3d(row[1], 0.0, 0.0);  // the report reads its norm
      s.torque_hand_nm = row[2];
      s.height_m = row[3];
      s.lateral_error_m = row[4];
      tr.trace.push_back(s);
    }
  }
  if (studies::IsCubesatLatencyAblation(job)) {
    for (const std::vector<double>& row : Rows(t, "target_trace", where, 10)) {
      studies::CubesatTraceSample s;
      s.time_s = row[0];
      s.target_valid = row[1] != 0.0;
      s.target_p_W = Eigen::Vector3d(row[2], row[3], row[4]);
      s.target_yaw_rad = row[5];
      s.fixture_f_W = Eigen::Vector3d(row[6], row[7], row[8]);
      s.beta_pb = row[9];
      r.trace.push_back(s);
    }
    const std::vector<double> p = Numbers(t, "X_WB_true_p", where, 3);
    r.X_WB_true_scene.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  }
}

}  // namespace

fs::path WriteCubesatShard(const fs::path& dir, const CubesatStudy& study, int shard, int shards,
                           const std::string& scenario_file, const std::vector<std::string>& set) {
  json results = json::array();
  for (std::size_t j = 0; j < study.jobs.size(); ++j) {
    if (study.ran[j]) results.push_back(TrialJson(j, study.jobs[j], study.results[j]));
  }
  const json out =
      shard::ShardDocument("cubesat", shard, shards, scenario_file, set, study.base.trials,
                           Fingerprint(study.base), study.wall_time_s, std::move(results));
  return shard::WriteShardFile(dir, shard, shards, out);
}

int MergeCubesatShards(const std::vector<Shard>& shards, const MergeOptions& options) {
  const Shard& first = shards.front();
  const CubesatScenario base = shard::ScenarioOfShards(first, studies::LoadCubesatScenarioFile,
                                                       Fingerprint, "its calibration file");
  CubesatStudy study;
  study.base = base;
  study.jobs = studies::CubesatJobs(base);
  study.results.resize(study.jobs.size());
  study.ran.assign(study.jobs.size(), 1);
  study.wall_time_s = shard::ReadTrials(
      shards, study.jobs.size(), [&](std::size_t j, const json& t, const std::string& where) {
        ReadTrial(t, study.jobs[j], where, study.results[j]);
        study.simulated_s += study.results[j].trial.duration_s;
      });
  shard::PrintMerged(shards, study.jobs.size());
  const fs::path out = options.out.empty() ? fs::path("out/cubesat") : fs::path(options.out);
  return ReportCubesatStudy(study, out, options.json);
}

}  // namespace vsfix::apps
