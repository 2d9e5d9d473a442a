// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix experiment taskboard --shard i/n` and `vsfix merge DIR...` (experiment_shard.h).
#include "experiment_shard.h"

#include <algorithm>
#include <cstdint>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>

#include "commands.h"
#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"
#include "vsfix/core/schema.h"

namespace vsfix::apps {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using studies::TaskboardScenario;
using studies::TaskboardStudy;
using studies::TaskboardTrialResult;

constexpr const char* kFormat = "vsfix-shard";
constexpr int kVersion = 1;

// FNV-1a, 64 bits: the fixture file a scenario names is part of what a shard ran.
std::string Fnv1a(const std::string& bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char text[24];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(h));
  return text;
}

// What a shard ran: every schema key with its value (but the thread count, which results do not
// depend on), and the fixture file's hash.
std::vector<std::string> Fingerprint(const TaskboardScenario& s) {
  std::vector<std::string> out;
  for (const core::SchemaKey& k : core::ListSchema(s)) {
    if (k.key != "threads") out.push_back(k.key + "=" + k.value);
  }
  out.push_back("fixture_file_fnv1a=" + Fnv1a(core::ReadFile(s.fixtures_path)));
  return out;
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

// One key of a shard's JSON, with its JSON path in the message when it is missing or of another
// type.
template <class T>
T Get(const json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) {
    throw core::InputError(where + ": " + key + ": missing");
  }
  try {
    return j.at(key).get<T>();
  } catch (const json::exception&) {
    throw core::InputError(where + ": " + key + ": not of the expected type");
  }
}

struct Shard {
  fs::path file;
  int shard = 0, shards = 1;
  std::string scenario_file;
  std::vector<std::string> set;
  int trials = 0;
  std::vector<std::string> fingerprint;
  double wall_time_s = 0.0;
  json trials_json;
};

Shard ReadShard(const fs::path& file) {
  const std::string where = file.string();
  json j;
  try {
    j = json::parse(core::ReadFile(file));
  } catch (const json::parse_error& e) {
    throw core::InputError(where + ": not JSON (" + e.what() + ")");
  }
  if (Get<std::string>(j, "format", where) != kFormat ||
      Get<int>(j, "version", where) != kVersion) {
    throw core::InputError(where + ": format/version: expected " + kFormat + " version " +
                           std::to_string(kVersion));
  }
  if (Get<std::string>(j, "experiment", where) != "taskboard") {
    throw core::InputError(where + ": experiment: only taskboard shards are merged (got '" +
                           j.at("experiment").dump() + "')");
  }
  Shard s;
  s.file = file;
  s.shard = Get<int>(j, "shard", where);
  s.shards = Get<int>(j, "shards", where);
  s.scenario_file = Get<std::string>(j, "scenario_file", where);
  s.set = Get<std::vector<std::string>>(j, "set", where);
  s.trials = Get<int>(j, "trials", where);
  s.fingerprint = Get<std::vector<std::string>>(j, "fingerprint", where);
  s.wall_time_s = Get<double>(j, "wall_time_s", where);
  s.trials_json = Get<json>(j, "results", where);
  if (s.shards < 1 || s.shard < 0 || s.shard >= s.shards || !s.trials_json.is_array()) {
    throw core::InputError(where + ": shard " + std::to_string(s.shard) + "/" +
                           std::to_string(s.shards) + ": expected 0 <= i < n and results[]");
  }
  return s;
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

fs::path WriteTaskboardShard(const fs::path& dir, const TaskboardStudy& study, int shard,
                             int shards, const std::string& scenario_file,
                             const std::vector<std::string>& set) {
  core::CreateOutputFolder(dir);
  json results = json::array();
  for (std::size_t j = 0; j < study.jobs.size(); ++j) {
    if (study.ran[j]) results.push_back(TrialJson(j, study.results[j]));
  }
  const json out = {{"format", kFormat},
                    {"version", kVersion},
                    {"experiment", "taskboard"},
                    {"shard", shard},
                    {"shards", shards},
                    {"scenario_file", scenario_file},
                    {"set", set},
                    {"trials", study.scenario.trials},
                    {"fingerprint", Fingerprint(study.scenario)},
                    {"wall_time_s", study.wall_time_s},
                    {"results", std::move(results)}};
  const fs::path file =
      dir / ("shard-" + std::to_string(shard) + "-of-" + std::to_string(shards) + ".json");
  core::WriteFileAtomic(file, out.dump(1) + "\n");  // nlohmann writes doubles round-trip exact
  return file;
}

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
    for (const fs::path& f : files) shards.push_back(ReadShard(f));
  }
  const Shard& first = shards.front();
  std::map<int, const Shard*> by_index;
  for (const Shard& s : shards) {
    if (s.shards != first.shards) {
      throw core::InputError(s.file.string() + ": a shard of " + std::to_string(s.shards) +
                             ", but " + first.file.string() + " is one of " +
                             std::to_string(first.shards));
    }
    if (s.fingerprint != first.fingerprint) {
      throw core::InputError(s.file.string() + ": ran another scenario than " +
                             first.file.string() + " (scenario keys or fixture file differ)");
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
  // The scenario again, from the same file and settings, must be the one the shards ran.
  TaskboardScenario scenario = studies::LoadTaskboardScenarioFile(first.scenario_file, first.set);
  scenario.trials = first.trials;
  if (Fingerprint(scenario) != first.fingerprint) {
    throw core::InputError(first.scenario_file +
                           ": is not the scenario the shards ran (it or its fixture file "
                           "changed since)");
  }
  TaskboardStudy study;
  study.scenario = scenario;
  study.jobs = studies::TaskboardJobs(scenario);
  study.results.resize(study.jobs.size());
  study.ran.assign(study.jobs.size(), 1);
  std::vector<char> got(study.jobs.size(), 0);
  for (const Shard& s : shards) {
    study.wall_time_s += s.wall_time_s;
    for (const json& t : s.trials_json) {
      const std::string where = s.file.string() + ": results[]";
      const std::size_t j = Get<std::size_t>(t, "index", where);
      if (j >= study.jobs.size() || got[j] ||
          static_cast<int>(j % static_cast<std::size_t>(s.shards)) != s.shard) {
        throw core::InputError(where + ".index " + std::to_string(j) +
                               ": not a trial of this shard, or given twice");
      }
      got[j] = 1;
      TaskboardTrialResult& r = study.results[j];
      r.success = Get<decltype(r.success)>(t, "success", where);
      r.task_time_s = Get<decltype(r.task_time_s)>(t, "task_time_s", where);
      r.time_s = Get<double>(t, "time_s", where);
      r.distance_m = Get<double>(t, "distance_m", where);
      r.board_pose_error_m = Get<double>(t, "board_pose_error_m", where);
      r.handle_slips = Get<int>(t, "handle_slips", where);
      r.max_jam_n = Get<double>(t, "max_jam_n", where);
      for (const auto& p : Get<std::vector<std::array<float, 3>>>(t, "follower_B", where)) {
        r.follower_B.emplace_back(p[0], p[1], p[2]);
      }
    }
  }
  for (std::size_t j = 0; j < got.size(); ++j) {
    if (!got[j]) {
      throw core::InputError("merge: trial " + std::to_string(j) + " is in no shard (shard " +
                             std::to_string(j % static_cast<std::size_t>(first.shards)) +
                             " lacks it)");
    }
  }
  std::cout << "merged " << shards.size() << " shards of " << first.shards << " ("
            << study.jobs.size() << " trials; wall time below is the shards' sum)\n";
  const fs::path out = options.out.empty() ? fs::path("out/taskboard") : fs::path(options.out);
  return ReportTaskboardStudy(study, out, options.json);
}

}  // namespace vsfix::apps
