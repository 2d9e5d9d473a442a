// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The protocol of paper 000 section V: every condition x perturbation x trial (each trial k is
// simulated participant k in every cell, the within-subject design), plus one latency ablation
// trial; the cell means, 000 Table I (repeated-measures ANOVA and Cohen's d) beside the paper's,
// and the ablation's stability figures. The command line prints them.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "vsfix/studies/cubesat/graph.h"
#include "vsfix/studies/statistics.h"

namespace vsfix::studies {

/// One trial of the study: indices into kCubesatConditions and CubesatPerturbations().
struct CubesatJob {
  std::size_t condition = 0;
  std::size_t perturbation = 0;
  int trial = 0;              ///< participant: seed = base seed + trial
  bool ablation_off = false;  ///< the extra trial: vision_corrected, front, compensation off
};

/// Every trial of the study, run.
struct CubesatStudy {
  CubesatScenario base;
  std::vector<CubesatJob> jobs;
  std::vector<CubesatRunResult> results;  ///< by job
  std::vector<char> ran;                  ///< by job: run here (all but a shard's others)
  double wall_time_s = 0.0;
  double simulated_s = 0.0;
};

/// The session position (1-based) of participant `participant`'s trial (the study seeded
/// `base_seed`: the participant's seed is base_seed + participant) in 000 Fig. 8's order: blocks
/// of the five perturbations, vision_corrected and static first and second (alternating between
/// participants: even `participant` starts with vision_corrected), rotational third, visp_servo
/// (not in 000) last; the perturbations' order within a block is random per participant and
/// block. Indices into kCubesatConditions and CubesatPerturbations(); throws std::out_of_range
/// outside them (a programming error, not an input).
int CubesatSessionTrial(std::uint64_t base_seed, int participant, std::size_t condition,
                        std::size_t perturbation);

/// The study's trials in their order: condition x perturbation x trial, then the ablation's.
std::vector<CubesatJob> CubesatJobs(const CubesatScenario& base);

/// The job whose hand force trace the report writes (force_<condition>.csv): trial 0 at front
/// (+5 mm), latency compensation on.
bool HasCubesatForceTrace(const CubesatJob& job);
/// The latency ablation's two trials: vision_corrected's force-trace job and the one without
/// latency compensation.
bool IsCubesatLatencyAblation(const CubesatJob& job);

/// Runs the protocol with `base` (its trials and threads), progress on stderr. With `shards` > 1,
/// only the jobs j with j % shards == shard (the others' results stay empty, `ran` says which).
CubesatStudy RunCubesatStudy(const CubesatScenario& base, int shard = 0, int shards = 1);

/// One cell's trials (condition x perturbation), the ablation trial excluded.
struct CubesatCell {
  std::size_t condition = 0;
  std::size_t perturbation = 0;
  std::vector<double> success, completion_time_s, force_mean_n, force_peak_n, torque_mean_nm;
};
/// The cells in the report's order: vision_corrected, visp_servo (beside the condition whose VS
/// fixture it replaces), static, rotational; perturbations in CubesatPerturbations() order.
std::vector<CubesatCell> CubesatCells(const CubesatStudy& study);

/// Largest per-tick fixture force step over the vision_corrected trials (the hand-over).
double CubesatHandoverStep(const CubesatStudy& study);

/// A published effect of 000 Table I.
struct PaperEffect {
  double F;
  int df2;  ///< with the paper's 9 participants
  const char* p;
};
/// One dependent variable of 000 Table I.
struct PaperTableOneRow {
  const char* name;   ///< JSON key part
  const char* label;  ///< printed
  double sim::TrialResult::*value;
  PaperEffect scenario, perturbation, interaction;
  double cohens_d;
};
/// Ours beside the paper for one row: vision_corrected vs static ("scenario") x perturbation.
struct TableOneResult {
  const PaperTableOneRow* row = nullptr;
  RepeatedMeasuresAnova ours;
  double cohens_d = 0.0;  ///< paired d_z of static - vision_corrected, per-participant means
};
/// 000 Table I over the study; empty when it has fewer than 2 trials per cell.
std::vector<TableOneResult> CubesatTableOne(const CubesatStudy& study);

/// The latency ablation: vision_corrected, front, trial 0 with compensation on and off.
struct CubesatAblation {
  TargetStability on, off;
};
CubesatAblation CubesatLatencyAblation(const CubesatStudy& study);

}  // namespace vsfix::studies
