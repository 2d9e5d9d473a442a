// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix experiment taskboard --shard i/n` and `vsfix merge DIR...` (experiment_shard.h).
#include "experiment_shard.h"

#include <algorithm>
#include <array>
#include <charconv>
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

// The shortest text that reads back to the same double.
std::string Exact(double v) {
  char text[32];
  const auto r = std::to_chars(text, text + sizeof(text), v);
  return std::string(text, r.ptr);
}

// Lists a schema's keys with their values exactly (core::SchemaLister rounds numbers for
// people to read; a fingerprint must not).
class ExactLister {
 public:
  explicit ExactLister(std::vector<std::string>& out, std::string prefix = "")
      : out_(out), prefix_(std::move(prefix)) {}
  void Field(const char* key, const double& v, const core::Bounds&, const char* = "") {
    Add(key, Exact(v));
  }
  template <class T, std::enable_if_t<core::internal::kIsInteger<T>, int> = 0>
  void Field(const char* key, const T& v, const core::Bounds&, const char* = "") {
    Add(key, std::to_string(v));
  }
  void Field(const char* key, const bool& v, const char* = "") { Add(key, v ? "true" : "false"); }
  void Field(const char* key, const std::string& v, const char* = "") { Add(key, v); }
  template <int N>
  void Field(const char* key, const Eigen::Matrix<double, N, 1>& v, const core::Bounds&,
             const char* = "") {
    std::string text;
    for (int i = 0; i < N; ++i) {
      if (i) text += ' ';
      text += Exact(v[i]);
    }
    Add(key, text);
  }
  template <class E>
  void Field(const char* key, const E& v, std::initializer_list<core::Choice<E>> choices,
             const char* = "") {
    for (const core::Choice<E>& c : choices) {
      if (c.value == v) Add(key, c.name);
    }
  }
  template <class F>
  void Section(const char* key, F&& fields) {
    ExactLister sub(out_, Path(key));
    fields(sub);
  }

 private:
  void Add(const char* key, const std::string& value) { out_.push_back(Path(key) + "=" + value); }
  std::string Path(const char* key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  std::vector<std::string>& out_;
  std::string prefix_;
};

// What a shard ran: every schema key with its exact value (but the thread count, which results
// do not depend on), and the fixture file's hash.
std::vector<std::string> Fingerprint(const TaskboardScenario& s) {
  std::vector<std::string> keys;
  ExactLister lister(keys);
  const_cast<TaskboardScenario&>(s).Serialize(lister);  // the lister only reads
  std::vector<std::string> out;
  for (const std::string& k : keys) {
    if (k.rfind("threads=", 0) != 0) out.push_back(k);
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

// An integer key in [lo, hi] (a JSON integer, not a float that would be truncated).
long long GetInt(const nlohmann::json& j, const char* key, const std::string& where, long long lo,
                 long long hi) {
  if (!j.is_object() || !j.contains(key)) throw core::InputError(where + ": " + key + ": missing");
  const nlohmann::json& v = j.at(key);
  if (!v.is_number_integer()) {
    throw core::InputError(where + ": " + key + ": expected an integer, got " + v.dump());
  }
  const long long n = v.is_number_unsigned() && v.get<unsigned long long>() > (1ull << 62)
                          ? hi + 1
                          : v.get<long long>();
  if (n < lo || n > hi) {
    throw core::InputError(where + ": " + key + ": expected " + std::to_string(lo) + " to " +
                           std::to_string(hi) + ", got " + v.dump());
  }
  return n;
}

// An array key (of exactly `n` elements when n > 0).
const nlohmann::json& GetArray(const nlohmann::json& j, const char* key, const std::string& where,
                               std::size_t n) {
  if (!j.is_object() || !j.contains(key)) throw core::InputError(where + ": " + key + ": missing");
  const nlohmann::json& v = j.at(key);
  if (!v.is_array() || (n > 0 && v.size() != n)) {
    throw core::InputError(where + ": " + key + ": expected an array" +
                           (n > 0 ? " of " + std::to_string(n) : std::string()));
  }
  return v;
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
  } catch (const json::exception& e) {  // a syntax error, a number out of range, ...
    throw core::InputError(where + ": not a JSON document vsfix can read (" + e.what() + ")");
  }
  if (Get<std::string>(j, "format", where) != kFormat ||
      GetInt(j, "version", where, 0, 1000) != kVersion) {
    throw core::InputError(where + ": format/version: expected " + kFormat + " version " +
                           std::to_string(kVersion));
  }
  if (Get<std::string>(j, "experiment", where) != "taskboard") {
    throw core::InputError(where + ": experiment: only taskboard shards are merged (got '" +
                           j.at("experiment").dump() + "')");
  }
  Shard s;
  s.file = file;
  s.shards = static_cast<int>(GetInt(j, "shards", where, 1, 10000));
  s.shard = static_cast<int>(GetInt(j, "shard", where, 0, s.shards - 1));
  s.scenario_file = Get<std::string>(j, "scenario_file", where);
  s.set = Get<std::vector<std::string>>(j, "set", where);
  s.trials = static_cast<int>(GetInt(j, "trials", where, 1, 100000));
  s.fingerprint = Get<std::vector<std::string>>(j, "fingerprint", where);
  s.wall_time_s = Get<double>(j, "wall_time_s", where);
  s.trials_json = GetArray(j, "results", where, 0);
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
                    {"scenario_file",
                     scenario_file.empty() ? scenario_file : fs::absolute(scenario_file).string()},
                    {"set", set},
                    {"trials", study.scenario.trials},
                    {"fingerprint", Fingerprint(study.scenario)},
                    {"wall_time_s", study.wall_time_s},
                    {"results", std::move(results)}};
  const fs::path file =
      dir / ("shard-" + std::to_string(shard) + "-of-" + std::to_string(shards) + ".json");
  std::string text;
  try {
    text = out.dump(1) + "\n";          // nlohmann writes doubles round-trip exact
  } catch (const json::exception& e) {  // text that is not UTF-8 (a scenario path, a --set)
    throw core::InputError(file.string() + ": not written: " + e.what());
  }
  core::WriteFileAtomic(file, text);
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
    for (std::size_t k = 0; k < s.trials_json.size(); ++k) {
      const json& t = s.trials_json[k];
      const std::string where = s.file.string() + ": results[" + std::to_string(k) + "]";
      const auto j = static_cast<std::size_t>(
          GetInt(t, "index", where, 0, static_cast<long long>(study.jobs.size()) - 1));
      if (got[j] || static_cast<int>(j % static_cast<std::size_t>(s.shards)) != s.shard) {
        throw core::InputError(where + ".index " + std::to_string(j) +
                               ": not a trial of this shard, or given twice");
      }
      got[j] = 1;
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
