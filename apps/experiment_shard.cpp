// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix experiment taskboard --shard i/n` and `vsfix merge DIR...` (experiment_shard.h).
#include "experiment_shard.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>

#include "commands.h"
#include "shard_io.h"
#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"

namespace vsfix::apps {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using shard::Get;
using shard::GetArray;
using shard::GetInt;
using shard::Shard;
using studies::TaskboardScenario;
using studies::TaskboardStudy;
using studies::TaskboardTrialResult;

// What a shard ran: the scenario's keys and the fixture file's hash.
std::vector<std::string> Fingerprint(const TaskboardScenario& s) {
  return shard::FingerprintWithFile(s, "fixture_file_fnv1a", s.fixtures_path);
}

json TrialJson(std::size_t index, const TaskboardTrialResult& r) {
  json path = json::array();
  for (const Eigen::Vector3f& p : r.follower_B) path.push_back({p.x(), p.y(), p.z()});
  return {{"index", index},
          {"success", r.success},
          {"task_time_s", r.task_time_s},
          {"time_s", r.time_s},
          {"distance_m", r.distance_m},
          {"board_pose_error_m", r.board_pose_error_m},
          {"handle_slips", r.handle_slips},
          {"max_jam_n", r.max_jam_n},
          {"follower_B", std::move(path)}};
}

}  // namespace

std::pair<int, int> ParseShard(const std::string& text) {
  std::smatch m;
  if (!std::regex_match(text, m, std::regex(R"((\d{1,5})/(\d{1,5}))"))) {
    throw core::InputError("--shard " + text + ": expected i/n (e.g. 0/4)");
  }
  const int i = std::stoi(m[1]), n = std::stoi(m[2]);
  if (n < 1 || n > 10000 || i >= n) {
    throw core::InputError("--shard " + text + ": expected 0 <= i < n <= 10000");
  }
  return {i, n};
}

std::pair<int, int> ShardOfOptions(const std::string& shard, const std::string& out,
                                   const std::string& json) {
  const auto [i, n] = ParseShard(shard);
  if (!json.empty()) {
    throw core::InputError(
        "--json " + json +
        ": not with --shard (a shard has no figures; `vsfix merge` writes them)");
  }
  if (out.empty()) throw core::InputError("--shard: needs --out DIR for the shard");
  return {i, n};
}

void PrintShardWritten(const char* experiment, int shard, int shards, const std::vector<char>& ran,
                       double wall_time_s, const fs::path& file) {
  std::size_t count = 0;
  for (const char r : ran) count += r ? 1 : 0;
  std::cout << experiment << " shard " << shard << "/" << shards << ": " << count << " of "
            << ran.size() << " trials in " << std::fixed << std::setprecision(1) << wall_time_s
            << " s, written to " << file.string() << " (`vsfix merge` the shards' folders)\n";
}

fs::path WriteTaskboardShard(const fs::path& dir, const TaskboardStudy& study, int shard,
                             int shards, const std::string& scenario_file,
                             const std::vector<std::string>& set) {
  json results = json::array();
  for (std::size_t j = 0; j < study.jobs.size(); ++j) {
    if (study.ran[j]) results.push_back(TrialJson(j, study.results[j]));
  }
  const json out =
      shard::ShardDocument("taskboard", shard, shards, scenario_file, set, study.scenario.trials,
                           Fingerprint(study.scenario), study.wall_time_s, std::move(results));
  return shard::WriteShardFile(dir, shard, shards, out);
}

namespace shard {

void CheckShardSet(const std::vector<Shard>& shards) {
  const Shard& first = shards.front();
  std::map<int, const Shard*> by_index;
  for (const Shard& s : shards) {
    if (s.experiment != first.experiment) {
      throw core::InputError(s.file.string() + ": a " + s.experiment + " shard, but " +
                             first.file.string() + " is a " + first.experiment + " one");
    }
    if (s.shards != first.shards) {
      throw core::InputError(s.file.string() + ": a shard of " + std::to_string(s.shards) +
                             ", but " + first.file.string() + " is one of " +
                             std::to_string(first.shards));
    }
    if (s.fingerprint != first.fingerprint) {
      throw core::InputError(s.file.string() + ": ran another scenario than " +
                             first.file.string() + " (scenario keys or the files it names differ)");
    }
    if (!by_index.emplace(s.shard, &s).second) {
      throw core::InputError(s.file.string() + ": shard " + std::to_string(s.shard) +
                             " given twice (also " + by_index.at(s.shard)->file.string() + ")");
    }
  }
  for (int i = 0; i < first.shards; ++i) {
    if (!by_index.count(i)) {
      throw core::InputError("merge: shard " + std::to_string(i) + " of " +
                             std::to_string(first.shards) + " is missing (" +
                             std::to_string(shards.size()) + " given)");
    }
  }
}

namespace {

// The JSON path of the first number that is not finite (JSON would write it as null, which no
// merge reads back), or "".
std::string NonFinite(const json& j, const std::string& path) {
  if (j.is_number_float() && !std::isfinite(j.get<double>())) return path.empty() ? "." : path;
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string at = NonFinite(it.value(), path + "." + it.key());
      if (!at.empty()) return at;
    }
  } else if (j.is_array()) {
    for (std::size_t k = 0; k < j.size(); ++k) {
      const std::string at = NonFinite(j[k], path + "[" + std::to_string(k) + "]");
      if (!at.empty()) return at;
    }
  }
  return "";
}

}  // namespace

void PrintMerged(const std::vector<Shard>& shards, std::size_t jobs) {
  std::cout << "merged " << shards.size() << " shards of " << shards.front().shards << " (" << jobs
            << " trials; wall time below is the shards' sum)\n";
}

fs::path WriteShardFile(const fs::path& dir, int shard, int shards, const json& out) {
  core::CreateOutputFolder(dir);
  const fs::path file =
      dir / ("shard-" + std::to_string(shard) + "-of-" + std::to_string(shards) + ".json");
  if (const std::string at = NonFinite(out, ""); !at.empty()) {
    throw core::InputError(file.string() + ": not written: " + at +
                           " is not a finite number (a shard holds only what reads back)");
  }
  std::string text;
  try {
    text = out.dump(1) + "\n";          // nlohmann writes doubles round-trip exact
  } catch (const json::exception& e) {  // text that is not UTF-8 (a scenario path, a --set)
    throw core::InputError(file.string() + ": not written: " + e.what());
  }
  core::WriteFileAtomic(file, text);
  return file;
}

}  // namespace shard

namespace {

int MergeTaskboard(const std::vector<Shard>& shards, const MergeOptions& options) {
  const Shard& first = shards.front();
  const TaskboardScenario scenario = shard::ScenarioOfShards(
      first, studies::LoadTaskboardScenarioFile, Fingerprint, "its fixture file");
  TaskboardStudy study;
  study.scenario = scenario;
  study.jobs = studies::TaskboardJobs(scenario);
  study.results.resize(study.jobs.size());
  study.ran.assign(study.jobs.size(), 1);
  study.wall_time_s = shard::ReadTrials(
      shards, study.jobs.size(), [&](std::size_t j, const json& t, const std::string& where) {
        TaskboardTrialResult& r = study.results[j];
        GetArray(t, "success", where, r.success.size());
        GetArray(t, "task_time_s", where, r.task_time_s.size());
        r.success = Get<decltype(r.success)>(t, "success", where);
        r.task_time_s = Get<decltype(r.task_time_s)>(t, "task_time_s", where);
        r.time_s = Get<double>(t, "time_s", where);
        r.distance_m = Get<double>(t, "distance_m", where);
        r.board_pose_error_m = Get<double>(t, "board_pose_error_m", where);
        r.handle_slips = static_cast<int>(GetInt(t, "handle_slips", where, 0, 1000000));
        r.max_jam_n = Get<double>(t, "max_jam_n", where);
        const json& path = GetArray(t, "follower_B", where, 0);
        for (std::size_t q = 0; q < path.size(); ++q) {
          const std::string at = where + ".follower_B[" + std::to_string(q) + "]";
          if (!path[q].is_array() || path[q].size() != 3 || !path[q][0].is_number() ||
              !path[q][1].is_number() || !path[q][2].is_number()) {
            throw core::InputError(at + ": expected [x, y, z]");
          }
          r.follower_B.emplace_back(path[q][0].get<float>(), path[q][1].get<float>(),
                                    path[q][2].get<float>());
        }
      });
  shard::PrintMerged(shards, study.jobs.size());
  const fs::path out = options.out.empty() ? fs::path("out/taskboard") : fs::path(options.out);
  return ReportTaskboardStudy(study, out, options.json);
}

}  // namespace

int RunMerge(const MergeOptions& options) {
  std::vector<Shard> shards;
  for (const std::string& d : options.dirs) {
    std::error_code ec;
    if (!fs::is_directory(d, ec)) throw core::InputError(d + ": not a folder of shards");
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(d)) {
      if (std::regex_match(e.path().filename().string(), std::regex(R"(shard-\d+-of-\d+\.json)"))) {
        files.push_back(e.path());
      }
    }
    if (files.empty()) throw core::InputError(d + ": no shard-I-of-N.json in it");
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) shards.push_back(shard::ReadShard(f));
  }
  // The experiments a merge knows (each shard names its own; CheckShardSet: all the same).
  using Merge = int (*)(const std::vector<Shard>&, const MergeOptions&);
  static const std::map<std::string, Merge> kMerges = {{"cubesat", MergeCubesatShards},
                                                       {"hydraulic", MergeHydraulicShards},
                                                       {"micron", MergeMicronShards},
                                                       {"taskboard", MergeTaskboard}};
  for (const Shard& s : shards) {
    if (kMerges.count(s.experiment) == 0) {
      throw core::InputError(
          s.file.string() +
          ": experiment: expected cubesat, hydraulic, micron or taskboard, got '" + s.experiment +
          "'");
    }
  }
  shard::CheckShardSet(shards);
  return kMerges.at(shards.front().experiment)(shards, options);
}

}  // namespace vsfix::apps
