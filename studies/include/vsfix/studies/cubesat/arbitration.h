// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Issue 14 item 7: the paper's binary arbitration rule (000 eq. (8): beta_VS on found / not found)
// beside the vision-quality rule (beta_VS = (1 - beta_PB(d)) g(q), fixtures/arbitrator.h) on the
// CubeSat loop with a detection that degrades: a blur ramp, an occlusion ramp and an unmodelled
// lens, each rendered by the camera (sim::CubesatScene), and a camera dropout (no detection at
// all), at 000's +-5 mm perturbations (front, back), vision_corrected condition. The same
// participants (seeds) in every cell.

#include <cstddef>
#include <vector>

#include "vsfix/studies/cubesat/graph.h"

namespace vsfix::studies {

/// A degraded-vision condition of the comparison: its name and the `fault` keys it sets.
struct CubesatVisionFault {
  const char* name;
  void (*apply)(CubesatFaults& faults);
};
/// blur_ramp, occlusion_ramp, lens (rendered; levels and timing in arbitration.cpp and
/// docs/arbitration.md) and camera_dropout (1 s without frames from 3.5 s, docs/faults.md).
const std::vector<CubesatVisionFault>& CubesatVisionFaults();

/// The two rules compared, in the table's order.
inline constexpr fixtures::ArbitrationRule kArbitrationRules[] = {
    fixtures::ArbitrationRule::kBinary, fixtures::ArbitrationRule::kQuality};
const char* ToString(fixtures::ArbitrationRule rule);

/// One trial: indices into kArbitrationRules, CubesatVisionFaults() and the perturbations used.
struct ArbitrationJob {
  std::size_t rule = 0;
  std::size_t fault = 0;
  std::size_t perturbation = 0;  ///< into kArbitrationPerturbations
  int trial = 0;                 ///< participant: seed = base seed + trial
};
/// 000's translational perturbations.
inline constexpr const char* kArbitrationPerturbations[] = {"front", "back"};

/// The trials' per-trial figures (success; the operator's hand force; the commanded fixture
/// force's largest change in one control tick).
struct ArbitrationTrial {
  bool success = false;
  double force_mean_n = 0.0;
  double force_peak_n = 0.0;
  double max_force_step_n = 0.0;
  double completion_time_s = 0.0;
  double lateral_error_m = 0.0;  ///< at insertion (or the end)
};

struct CubesatArbitrationComparison {
  CubesatScenario base;
  std::vector<ArbitrationJob> jobs;
  std::vector<ArbitrationTrial> results;  ///< by job
  double wall_time_s = 0.0;
};

/// Runs every rule x fault x perturbation x trial (base.trials, base.threads), progress on stderr.
/// base's own fault keys and arbitration rule are overwritten per job.
CubesatArbitrationComparison RunCubesatArbitrationComparison(const CubesatScenario& base);

/// One row of the table: a rule under a fault, over both perturbations and every trial.
struct ArbitrationRow {
  std::size_t rule = 0;
  std::size_t fault = 0;
  std::vector<double> success, force_mean_n, force_peak_n, max_force_step_n;
};
/// Rows by fault, then rule (binary first).
std::vector<ArbitrationRow> ArbitrationRows(const CubesatArbitrationComparison& comparison);

}  // namespace vsfix::studies
