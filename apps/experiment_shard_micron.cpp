// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix experiment micron --shard i/n` and the micron half of `vsfix merge` (experiment_shard.h):
// a shard holds, per trial it ran, what ReportMicronStudy reads of it: the trial's figures (and
// for trial 0 its tip and error traces), for a vein_vision trial its vision figures (merged in
// job order, as the unsharded run merges them), and the calibration figures of the sessions it
// calibrated.
#include <cmath>
#include <iostream>
#include <limits>

#include "commands.h"
#include "experiment_shard.h"
#include "shard_io.h"
#include "vsfix/core/error.h"

namespace vsfix::apps {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using shard::Get;
using shard::GetArray;
using shard::GetInt;
using shard::Numbers;
using shard::Rows;
using shard::Shard;
using studies::MicronStudy;
using studies::MicronStudyConfig;
using studies::MicronVisionStats;

// What a shard ran: the scenario's keys and the calibration file it names (its cameras start
// every session).
std::vector<std::string> Fingerprint(const MicronStudyConfig& c) {
  return shard::FingerprintWithFile(c, "vision_calibration_fnv1a", c.vision_config.calibration);
}

json ErrorStatsJson(const studies::ErrorStats& e) { return {e.sum2, e.max, e.count}; }

json VisionJson(const MicronVisionStats& v) {
  return {{"vein", {v.vein_sum2, v.vein_max, v.vein_samples}},
          {"filled", {v.filled_sum2, v.filled_max, v.filled_samples}},
          {"vein_counts", {v.vein_updates, v.vein_filled, v.vein_failed}},
          {"tip", {v.tip_sum2, v.tip_max, v.tip_frames, v.tip_found}},
          {"frames", v.frames},
          {"seconds", {v.vein_seconds, v.render_seconds}},
          {"camera_px", ErrorStatsJson(v.camera_px)},
          {"registration_updates", v.registration_updates},
          {"residual_px", ErrorStatsJson(v.residual_px)}};
}

// A count held as a double in a JSON array: a whole number in [0, 1e12] (a million shards'
// worth of them still sums without overflow).
std::int64_t Count(double v, const std::string& where) {
  if (!(v >= 0.0 && v <= 1e12) || v != static_cast<double>(static_cast<long long>(v))) {
    throw core::InputError(where + ": expected a count in 0 .. 1e12, got " + core::ExactNumber(v));
  }
  return static_cast<std::int64_t>(v);
}

// A sum of squares, a largest error, a time or an RMS: >= 0.
double NonNegative(double v, const std::string& where) {
  if (!(v >= 0.0)) throw core::InputError(where + ": expected >= 0, got " + core::ExactNumber(v));
  return v;
}

// A value that was a float.
float AsFloat(double v, const std::string& where) {
  if (!(std::abs(v) <= std::numeric_limits<float>::max())) {
    throw core::InputError(where + ": not a float's value: " + core::ExactNumber(v));
  }
  return static_cast<float>(v);
}

studies::ErrorStats ReadErrorStats(const json& t, const char* key, const std::string& where) {
  const std::vector<double> v = Numbers(t, key, where, 3);
  studies::ErrorStats e;
  const std::string at = where + "." + key;
  e.sum2 = NonNegative(v[0], at);
  e.max = NonNegative(v[1], at);
  e.count = Count(v[2], at);
  return e;
}

MicronVisionStats ReadVision(const json& t, const std::string& where) {
  MicronVisionStats v;
  const studies::ErrorStats vein = ReadErrorStats(t, "vein", where);  // the same triple
  v.vein_sum2 = vein.sum2;
  v.vein_max = vein.max;
  v.vein_samples = vein.count;
  const studies::ErrorStats filled = ReadErrorStats(t, "filled", where);
  v.filled_sum2 = filled.sum2;
  v.filled_max = filled.max;
  v.filled_samples = filled.count;
  std::vector<double> a = Numbers(t, "vein_counts", where, 3);
  v.vein_updates = Count(a[0], where + ".vein_counts");
  v.vein_filled = Count(a[1], where + ".vein_counts");
  v.vein_failed = Count(a[2], where + ".vein_counts");
  a = Numbers(t, "tip", where, 4);
  v.tip_sum2 = NonNegative(a[0], where + ".tip");
  v.tip_max = NonNegative(a[1], where + ".tip");
  v.tip_frames = Count(a[2], where + ".tip");
  v.tip_found = Count(a[3], where + ".tip");
  if (v.tip_found > v.tip_frames) {
    throw core::InputError(where + ".tip: the tip found in more frames than there were");
  }
  v.frames = GetInt(t, "frames", where, 0, 1000000000000ll);
  a = Numbers(t, "seconds", where, 2);
  v.vein_seconds = NonNegative(a[0], where + ".seconds");
  v.render_seconds = NonNegative(a[1], where + ".seconds");
  v.camera_px = ReadErrorStats(t, "camera_px", where);
  v.registration_updates = GetInt(t, "registration_updates", where, 0, 1000000000000ll);
  v.residual_px = ReadErrorStats(t, "residual_px", where);
  return v;
}

json TrialJson(std::size_t index, const MicronStudy& study) {
  const sim::MicronTrialResult& r = study.results[index];
  json out = {{"index", index},
              {"rms_2d_m", r.rms_2d_m},
              {"rms_3d_m", r.rms_3d_m},
              {"max_2d_m", r.max_2d_m},
              {"max_3d_m", r.max_3d_m},
              {"rms_3d_sensed_m", r.rms_3d_sensed_m},
              {"saturation_fraction", r.saturation_fraction},
              {"hand_tremor_rms_m", r.hand_tremor_rms_m},
              {"ticks", r.ticks}};
  if (study.jobs[index].trial == 0) {  // the report writes trial 0's traces
    json trace = json::array();
    for (std::size_t i = 0; i < r.tip_trace.size(); ++i) {
      trace.push_back(
          {r.tip_trace[i].x(), r.tip_trace[i].y(), r.tip_trace[i].z(), r.error_trace_m[i]});
    }
    out["trace"] = std::move(trace);
  }
  if (study.tasks[study.jobs[index].task].name == "vein_vision") {
    out["vision"] = VisionJson(study.job_vision[index]);
  }
  return out;
}

void ReadTrial(const json& t, std::size_t index, const std::string& where, MicronStudy& study) {
  sim::MicronTrialResult& r = study.results[index];
  const auto figure = [&](const char* key) {
    return NonNegative(Get<double>(t, key, where), where + "." + key);
  };
  r.rms_2d_m = figure("rms_2d_m");
  r.rms_3d_m = figure("rms_3d_m");
  r.max_2d_m = figure("max_2d_m");
  r.max_3d_m = figure("max_3d_m");
  r.rms_3d_sensed_m = figure("rms_3d_sensed_m");
  r.saturation_fraction = figure("saturation_fraction");
  if (r.saturation_fraction > 1.0) {
    throw core::InputError(where + ".saturation_fraction: expected 0 .. 1");
  }
  r.hand_tremor_rms_m = figure("hand_tremor_rms_m");
  r.ticks = static_cast<std::size_t>(GetInt(t, "ticks", where, 0, 1ll << 53));
  if (study.jobs[index].trial == 0) {
    const std::string at = where + ".trace";
    for (const std::vector<double>& row : Rows(t, "trace", where, 4)) {
      // Written from floats: each reads back to the float it was.
      r.tip_trace.emplace_back(AsFloat(row[0], at), AsFloat(row[1], at), AsFloat(row[2], at));
      r.error_trace_m.push_back(AsFloat(row[3], at));
    }
  }
  if (study.tasks[study.jobs[index].task].name == "vein_vision") {
    if (!t.contains("vision")) throw core::InputError(where + ": vision: missing");
    study.job_vision[index] = ReadVision(t.at("vision"), where + ".vision");
  }
}

}  // namespace

fs::path WriteMicronShard(const fs::path& dir, const MicronStudy& study, int shard, int shards,
                          const std::string& scenario_file, const std::vector<std::string>& set) {
  json results = json::array();
  for (std::size_t j = 0; j < study.jobs.size(); ++j) {
    if (study.ran[j]) results.push_back(TrialJson(j, study));
  }
  json out = shard::ShardDocument("micron", shard, shards, scenario_file, set, study.config.trials,
                                  Fingerprint(study.config), study.wall_time_s, std::move(results));
  json sessions = json::array();
  for (std::size_t i = 0; i < study.calibrated_sessions.size(); ++i) {
    if (!study.calibrated_sessions[i]) continue;
    const studies::MicronCalibration& c = study.calibrations[i];
    sessions.push_back({{"session", i},
                        {"truth_rms_px", c.truth_rms_px},
                        {"frames", c.frames},
                        {"correspondences", c.correspondences}});
  }
  out["calibrations"] = std::move(sessions);
  return shard::WriteShardFile(dir, shard, shards, out);
}

int MergeMicronShards(const std::vector<Shard>& shards, const MergeOptions& options) {
  const Shard& first = shards.front();
  const MicronStudyConfig config = shard::ScenarioOfShards(first, studies::LoadMicronStudyFile,
                                                           Fingerprint, "its calibration file");
  MicronStudy study = studies::PrepareMicronStudy(config);
  study.results.resize(study.jobs.size());
  study.job_vision.resize(study.jobs.size());
  study.ran.assign(study.jobs.size(), 1);
  study.wall_time_s = shard::ReadTrials(
      shards, study.jobs.size(), [&](std::size_t j, const json& t, const std::string& where) {
        ReadTrial(t, j, where, study);
      });
  studies::MergeMicronVisionStats(study);
  // Each session's calibration figures, from whichever shards calibrated it (the same numbers:
  // a session's calibration depends on its seed only).
  study.calibrations.resize(static_cast<std::size_t>(config.vision ? study.vision_trials : 0));
  std::vector<char> seen(study.calibrations.size(), 0);
  for (const Shard& s : shards) {
    const std::string where = s.file.string() + ": calibrations";
    const json& list = GetArray(s.document, "calibrations", s.file.string(), 0);
    for (std::size_t k = 0; k < list.size(); ++k) {
      const std::string at = where + "[" + std::to_string(k) + "]";
      const auto i = static_cast<std::size_t>(
          GetInt(list[k], "session", at, 0, static_cast<long long>(seen.size()) - 1));
      studies::MicronCalibration c;
      c.truth_rms_px = NonNegative(Get<double>(list[k], "truth_rms_px", at), at);
      c.frames = static_cast<int>(GetInt(list[k], "frames", at, 0, 100000000));
      c.correspondences = static_cast<int>(GetInt(list[k], "correspondences", at, 0, 100000000));
      studies::MicronCalibration& kept = study.calibrations[i];
      if (seen[i] && (kept.truth_rms_px != c.truth_rms_px || kept.frames != c.frames ||
                      kept.correspondences != c.correspondences)) {
        throw core::InputError(at + ": session " + std::to_string(i) +
                               "'s calibration differs from another shard's (a session calibrates "
                               "the same way in every shard)");
      }
      kept = c;
      seen[i] = 1;
    }
  }
  for (std::size_t i = 0; i < seen.size(); ++i) {
    if (!seen[i]) {
      throw core::InputError("merge: the calibration of session " + std::to_string(i) +
                             " is in no shard");
    }
  }
  shard::PrintMerged(shards, study.jobs.size());
  const fs::path out = options.out.empty() ? fs::path("out/micron") : fs::path(options.out);
  return ReportMicronStudy(study, out, options.json, "");
}

}  // namespace vsfix::apps
