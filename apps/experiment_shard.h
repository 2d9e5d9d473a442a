// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Experiments across machines: `vsfix experiment taskboard|cubesat --shard i/n --out DIR` runs
// every n-th trial from the i-th and writes DIR/shard-I-of-N.json; `vsfix merge DIR...` reads the n
// shards back and reports them as the unsharded run does. A shard holds the scenario it ran (every
// schema key with its value, and the fixture file's FNV-1a hash), so shards of different
// scenarios are refused, as is a shard missing or given twice. Doubles are written as the shortest
// text that reads back to the same bits: the merged figures are the unsharded run's to the bit.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "vsfix/studies/cubesat/protocol.h"
#include "vsfix/studies/hydraulic/study.h"
#include "vsfix/studies/micron/protocol.h"
#include "vsfix/studies/taskboard/study.h"

namespace vsfix::apps {

/// "i/n" with 0 <= i < n <= 10000. Throws core::InputError naming --shard.
std::pair<int, int> ParseShard(const std::string& text);

/// `--shard` of `vsfix experiment NAME` as i/n, after refusing `--json` (a shard has no figures)
/// and a missing `--out`. Throws core::InputError naming the flag.
std::pair<int, int> ShardOfOptions(const std::string& shard, const std::string& out,
                                   const std::string& json);

/// The line a shard's run prints: what ran of the study and where it went.
void PrintShardWritten(const char* experiment, int shard, int shards, const std::vector<char>& ran,
                       double wall_time_s, const std::filesystem::path& file);

/// Writes the trials `study` ran (study.ran) to `dir`/shard-I-of-N.json (staged and renamed);
/// returns the file.
/// `scenario_file` and `set` are what the scenario was loaded from (a merge loads it again and
/// checks it is the same).
std::filesystem::path WriteTaskboardShard(const std::filesystem::path& dir,
                                          const studies::TaskboardStudy& study, int shard,
                                          int shards, const std::string& scenario_file,
                                          const std::vector<std::string>& set);

/// The same for `vsfix experiment cubesat --shard i/n` (experiment_shard_cubesat.cpp): each trial's
/// figures, the traces the report writes (trial 0, front) and the latency ablation's.
std::filesystem::path WriteCubesatShard(const std::filesystem::path& dir,
                                        const studies::CubesatStudy& study, int shard, int shards,
                                        const std::string& scenario_file,
                                        const std::vector<std::string>& set);

/// The same for `vsfix experiment micron --shard i/n` (experiment_shard_micron.cpp): each trial's
/// figures (the traces of trial 0), the vision figures of the vein_vision trials and the
/// calibrations of the sessions the shard ran.
std::filesystem::path WriteMicronShard(const std::filesystem::path& dir,
                                       const studies::MicronStudy& study, int shard, int shards,
                                       const std::string& scenario_file,
                                       const std::vector<std::string>& set);

/// The same for `vsfix experiment hydraulic --shard i/n` (experiment_shard_hydraulic.cpp): each
/// trial's figures (participant 0's traces); shard 0 also the arm's steady-state error.
std::filesystem::path WriteHydraulicShard(const std::filesystem::path& dir,
                                          const studies::HydraulicStudy& study, int shard,
                                          int shards, const std::string& scenario_file,
                                          const std::vector<std::string>& set);

/// The report of `vsfix experiment hydraulic` (the table beside 004's, JSON, traces and plots).
int ReportHydraulicStudy(const studies::HydraulicStudy& study, const std::filesystem::path& out_dir,
                         const std::string& json);

/// The report of `vsfix experiment micron` (the table beside 003's, JSON, traces and plots; with
/// `record`, a vein trial recorded there).
int ReportMicronStudy(const studies::MicronStudy& study, const std::filesystem::path& out_dir,
                      const std::string& json, const std::string& record);

/// The report of `vsfix experiment cubesat` (table beside 000's, JSON, traces and plots).
int ReportCubesatStudy(const studies::CubesatStudy& study, const std::filesystem::path& out_dir,
                       const std::string& json);

/// The report of `vsfix experiment taskboard` (table, JSON, traces and plots in `out_dir`).
int ReportTaskboardStudy(const studies::TaskboardStudy& study, const std::filesystem::path& out_dir,
                         const std::string& json);

}  // namespace vsfix::apps
