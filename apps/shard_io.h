// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The shard files of `vsfix experiment ... --shard i/n` (experiment_shard.h): their format, the
// exact scenario fingerprint, and the checked reads of their JSON that both experiments' merges
// use (experiment_shard.cpp: taskboard, experiment_shard_cubesat.cpp: cubesat).

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"
#include "vsfix/core/number_text.h"
#include "vsfix/core/schema.h"

namespace vsfix::apps::shard {

namespace fs = std::filesystem;
using nlohmann::json;

inline constexpr const char* kFormat = "vsfix-shard";
inline constexpr int kVersion = 1;

// FNV-1a, 64 bits: the fixture file a scenario names is part of what a shard ran.
inline std::string Fnv1a(const std::string& bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char text[24];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(h));
  return text;
}

// Lists a schema's keys with their values exactly (core::SchemaLister rounds numbers for
// people to read; a fingerprint must not).
class ExactLister {
 public:
  explicit ExactLister(std::vector<std::string>& out, std::string prefix = "")
      : out_(out), prefix_(std::move(prefix)) {}
  void Field(const char* key, const double& v, const core::Bounds&, const char* = "") {
    Add(key, core::ExactNumber(v));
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
      text += core::ExactNumber(v[i]);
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

/// What a shard ran: every schema key of `scenario` with its exact value, but the thread count
/// (results do not depend on it).
template <class Scenario>
std::vector<std::string> SchemaFingerprint(const Scenario& scenario) {
  std::vector<std::string> keys;
  ExactLister lister(keys);
  const_cast<Scenario&>(scenario).Serialize(lister);  // the lister only reads
  std::vector<std::string> out;
  for (const std::string& k : keys) {
    if (k.rfind("threads=", 0) != 0) out.push_back(k);
  }
  return out;
}

/// SchemaFingerprint and, when `file` is named, `key`=its FNV-1a hash (a file the scenario reads:
/// a fixture file, a calibration).
template <class Scenario>
std::vector<std::string> FingerprintWithFile(const Scenario& scenario, const char* key,
                                             const std::string& file) {
  std::vector<std::string> out = SchemaFingerprint(scenario);
  if (!file.empty()) out.push_back(std::string(key) + "=" + Fnv1a(core::ReadFile(file)));
  return out;
}

// An integer key in [lo, hi] (a JSON integer, not a float that would be truncated).
inline long long GetInt(const nlohmann::json& j, const char* key, const std::string& where,
                        long long lo, long long hi) {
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
inline const nlohmann::json& GetArray(const nlohmann::json& j, const char* key,
                                      const std::string& where, std::size_t n) {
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

// An array key of exactly n numbers.
inline std::vector<double> Numbers(const json& t, const char* key, const std::string& where,
                                   std::size_t n) {
  const json& v = GetArray(t, key, where, n);
  for (const json& x : v) {
    if (!x.is_number()) throw core::InputError(where + ": " + key + ": expected numbers");
  }
  return v.get<std::vector<double>>();
}

// The rows of a trace: arrays of `width` numbers (the JSON path of the first that is not).
inline std::vector<std::vector<double>> Rows(const json& t, const char* key,
                                             const std::string& where, std::size_t width) {
  const json& rows = GetArray(t, key, where, 0);
  std::vector<std::vector<double>> out;
  out.reserve(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const json& row = rows[k];
    bool ok = row.is_array() && row.size() == width;
    for (std::size_t c = 0; ok && c < width; ++c) ok = row[c].is_number();
    if (!ok) {
      throw core::InputError(where + "." + key + "[" + std::to_string(k) + "]: expected " +
                             std::to_string(width) + " numbers");
    }
    out.push_back(row.get<std::vector<double>>());
  }
  return out;
}

/// One shard file as read (its results still JSON: the experiment's merge reads them).
struct Shard {
  fs::path file;
  std::string experiment;
  int shard = 0, shards = 1;
  std::string scenario_file;
  std::vector<std::string> set;
  int trials = 0;
  std::vector<std::string> fingerprint;
  double wall_time_s = 0.0;
  json document;  ///< the whole file: "results" (checked an array) and the experiment's own keys
};

inline Shard ReadShard(const fs::path& file) {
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
  Shard s;
  s.experiment = Get<std::string>(j, "experiment", where);  // checked by the merge's table
  s.file = file;
  s.shards = static_cast<int>(GetInt(j, "shards", where, 1, 10000));
  s.shard = static_cast<int>(GetInt(j, "shard", where, 0, s.shards - 1));
  s.scenario_file = Get<std::string>(j, "scenario_file", where);
  s.set = Get<std::vector<std::string>>(j, "set", where);
  s.trials = static_cast<int>(GetInt(j, "trials", where, 1, 100000));
  s.fingerprint = Get<std::vector<std::string>>(j, "fingerprint", where);
  s.wall_time_s = Get<double>(j, "wall_time_s", where);
  GetArray(j, "results", where, 0);
  s.document = std::move(j);
  return s;
}

/// Checks that `shards` are the n shards of one run (same n, same fingerprint, each index once,
/// none missing); throws core::InputError naming the file otherwise.
void CheckShardSet(const std::vector<Shard>& shards);

/// Calls read(j, trial, where) for every trial of every shard (j its job index, `where` its JSON
/// path for messages), after checking that j is one of that shard's jobs and not given before;
/// then that each of the `jobs` jobs came. Returns the shards' summed wall time.
template <class Read>
double ReadTrials(const std::vector<Shard>& shards, std::size_t jobs, Read&& read) {
  std::vector<char> got(jobs, 0);
  double wall_time_s = 0.0;
  for (const Shard& s : shards) {
    wall_time_s += s.wall_time_s;
    const json& results = s.document.at("results");
    for (std::size_t k = 0; k < results.size(); ++k) {
      const json& t = results[k];
      const std::string where = s.file.string() + ": results[" + std::to_string(k) + "]";
      const auto j =
          static_cast<std::size_t>(GetInt(t, "index", where, 0, static_cast<long long>(jobs) - 1));
      if (got[j] || static_cast<int>(j % static_cast<std::size_t>(s.shards)) != s.shard) {
        throw core::InputError(where + ".index " + std::to_string(j) +
                               ": not a trial of this shard, or given twice");
      }
      got[j] = 1;
      read(j, t, where);
    }
  }
  for (std::size_t j = 0; j < jobs; ++j) {
    if (!got[j]) {
      throw core::InputError("merge: trial " + std::to_string(j) + " is in no shard (shard " +
                             std::to_string(j % static_cast<std::size_t>(shards.front().shards)) +
                             " lacks it)");
    }
  }
  return wall_time_s;
}

/// A shard's document: the format, what ran (the experiment, which shard of how many, the scenario
/// file (absolute) and its --set values, the trials per cell, the fingerprint) and the results.
inline json ShardDocument(const char* experiment, int shard, int shards,
                          const std::string& scenario_file, const std::vector<std::string>& set,
                          int trials, const std::vector<std::string>& fingerprint,
                          double wall_time_s, json results) {
  return {{"format", kFormat},
          {"version", kVersion},
          {"experiment", experiment},
          {"shard", shard},
          {"shards", shards},
          {"scenario_file",
           scenario_file.empty() ? scenario_file : fs::absolute(scenario_file).string()},
          {"set", set},
          {"trials", trials},
          {"fingerprint", fingerprint},
          {"wall_time_s", wall_time_s},
          {"results", std::move(results)}};
}

/// Refuses a scenario, loaded again from the first shard's file and --set values, whose
/// fingerprint is not the shards' (`named`: the files the fingerprint hashes besides the YAML).
inline void CheckSameScenario(const std::vector<std::string>& fingerprint, const Shard& first,
                              const char* named) {
  if (fingerprint != first.fingerprint) {
    throw core::InputError(
        (first.scenario_file.empty() ? std::string("the default scenario") : first.scenario_file) +
        ": is not the scenario " + first.file.string() + " and its shards ran (it" +
        (*named ? std::string(" or ") + named : std::string()) + " changed since)");
  }
}

/// The scenario the shards ran, loaded again from the first shard's file and --set values with
/// its trial count, after refusing one whose fingerprint (`fingerprint(scenario)`) is not theirs.
template <class Load, class Fingerprint>
auto ScenarioOfShards(const Shard& first, Load&& load, Fingerprint&& fingerprint,
                      const char* named) {
  auto scenario = load(first.scenario_file, first.set);
  scenario.trials = first.trials;
  CheckSameScenario(fingerprint(scenario), first, named);
  return scenario;
}

/// The line a merge prints before its report.
void PrintMerged(const std::vector<Shard>& shards, std::size_t jobs);

/// Writes `out` to `dir`/shard-I-of-N.json (staged and renamed); returns the file.
fs::path WriteShardFile(const fs::path& dir, int shard, int shards, const json& out);

}  // namespace vsfix::apps::shard

namespace vsfix::apps {
struct MergeOptions;
/// `vsfix merge` of cubesat shards (experiment_shard_cubesat.cpp), after CheckShardSet.
int MergeCubesatShards(const std::vector<shard::Shard>& shards, const MergeOptions& options);
/// `vsfix merge` of micron shards (experiment_shard_micron.cpp), after CheckShardSet.
int MergeMicronShards(const std::vector<shard::Shard>& shards, const MergeOptions& options);
/// `vsfix merge` of hydraulic shards (experiment_shard_hydraulic.cpp), after CheckShardSet.
int MergeHydraulicShards(const std::vector<shard::Shard>& shards, const MergeOptions& options);
}  // namespace vsfix::apps
