// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/cubesat/protocol.h"

#include <algorithm>
#include <iterator>
#include <random>
#include <stdexcept>

#include "vsfix/studies/parallel_trials.h"

namespace vsfix::studies {
namespace {

constexpr std::size_t kVisionCorrected = 0, kStatic = 1;  // kCubesatConditions order

// 000 Table I and section V-D.
constexpr PaperTableOneRow kTableOne[] = {
    {"completion_time_s",
     "completion time",
     &sim::TrialResult::completion_time_s,
     {5.33, 8, "< .05"},
     {3.39, 32, "< .05"},
     {1.76, 32, "> .05"},
     0.62},
    {"force_mean_n",
     "teleop. force",
     &sim::TrialResult::force_mean_n,
     {223.96, 8, "< .001"},
     {11.23, 32, "< .05"},
     {13.68, 32, "< .001"},
     1.3},
    {"torque_mean_nm",
     "teleop. torque",
     &sim::TrialResult::torque_mean_nm,
     {195.27, 8, "< .001"},
     {33.31, 32, "< .001"},
     {68.01, 32, "< .001"},
     1.1},
};

}  // namespace

int CubesatSessionTrial(std::uint64_t base_seed, int participant, std::size_t condition,
                        std::size_t perturbation) {
  const std::uint64_t participant_seed = base_seed + static_cast<std::uint64_t>(participant);
  constexpr std::size_t kConditions = std::size(kCubesatConditions);
  const std::size_t perturbations = CubesatPerturbations().size();
  if (condition >= kConditions || perturbation >= perturbations) {
    throw std::out_of_range("CubesatSessionTrial: condition or perturbation out of range");
  }
  // 000 Fig. 8: vision-corrected and static are the first two blocks, in alternating order
  // between participants; rotational is always third; visp_servo (ours) comes last.
  const bool vision_corrected_first = participant % 2 == 0;
  std::size_t block = 0;
  switch (kCubesatConditions[condition]) {
    case CubesatCondition::kVisionCorrected:
      block = vision_corrected_first ? 0 : 1;
      break;
    case CubesatCondition::kStatic:
      block = vision_corrected_first ? 1 : 0;
      break;
    case CubesatCondition::kRotational:
      block = 2;
      break;
    case CubesatCondition::kVispServo:
      block = 3;
      break;
  }
  // Within a block the perturbations come in an order random per participant and block: a
  // Fisher-Yates shuffle on the engine's raw output (std::shuffle's draws differ between
  // standard libraries).
  std::vector<std::size_t> order(perturbations);
  for (std::size_t i = 0; i < perturbations; ++i) order[i] = i;
  std::mt19937_64 rng(participant_seed * 0xBF58476D1CE4E5B9ULL + block * 0x2545F4914F6CDD1DULL +
                      0x0DE5);
  for (std::size_t i = perturbations - 1; i > 0; --i) std::swap(order[i], order[rng() % (i + 1)]);
  const auto at = std::find(order.begin(), order.end(), perturbation) - order.begin();
  return static_cast<int>(block * perturbations) + static_cast<int>(at) + 1;
}

std::vector<CubesatJob> CubesatJobs(const CubesatScenario& base) {
  std::vector<CubesatJob> jobs;
  const auto& perturbations = CubesatPerturbations();
  constexpr std::size_t kConditions = std::size(kCubesatConditions);
  for (std::size_t c = 0; c < kConditions; ++c) {
    for (std::size_t p = 0; p < perturbations.size(); ++p) {
      for (int i = 0; i < base.trials; ++i) jobs.push_back({c, p, i});
    }
  }
  jobs.push_back({kVisionCorrected, 1, 0, true});  // ablation: front, trial 0, off
  return jobs;
}

bool HasCubesatForceTrace(const CubesatJob& job) {
  return !job.ablation_off && job.trial == 0 && job.perturbation == 1;
}

bool IsCubesatLatencyAblation(const CubesatJob& job) {
  return job.ablation_off || (HasCubesatForceTrace(job) && job.condition == kVisionCorrected);
}

namespace {

// The scenario of one job of the study on `base`.
CubesatScenario CubesatJobScenario(const CubesatScenario& base, const CubesatJob& job) {
  CubesatScenario s = base;
  s.condition = kCubesatConditions[job.condition];
  s.perturbation = CubesatPerturbations()[job.perturbation].name;
  s.seed = base.seed + static_cast<std::uint64_t>(job.trial);
  s.session_trial = CubesatSessionTrial(base.seed, job.trial, job.condition, job.perturbation);
  s.latency_compensation = !job.ablation_off;
  s.Finalize();
  return s;
}

}  // namespace

CubesatStudy RunCubesatStudy(const CubesatScenario& base, int shard, int shards) {
  CubesatStudy study;
  study.base = base;
  study.jobs = CubesatJobs(base);
  study.results.resize(study.jobs.size());
  study.ran.assign(study.jobs.size(), 0);
  std::vector<std::size_t> mine;
  for (std::size_t j = 0; j < study.jobs.size(); ++j) {
    if (static_cast<int>(j % static_cast<std::size_t>(shards)) == shard) mine.push_back(j);
  }
  study.wall_time_s = RunTrialsInParallel(
      mine.size(), base.threads, "cubesat",
      [&](std::size_t k) {
        const std::size_t j = mine[k];
        study.results[j] = RunCubesatTrial(CubesatJobScenario(base, study.jobs[j]));
        study.results[j].trace.shrink_to_fit();
        study.ran[j] = 1;
      },
      5);
  for (const auto& r : study.results) study.simulated_s += r.trial.duration_s;
  return study;
}

std::vector<CubesatCell> CubesatCells(const CubesatStudy& study) {
  constexpr std::size_t kTableOrder[] = {0, 3, 1, 2};
  static_assert(std::size(kTableOrder) == std::size(kCubesatConditions));
  std::vector<CubesatCell> cells;
  for (const std::size_t c : kTableOrder) {
    for (std::size_t p = 0; p < CubesatPerturbations().size(); ++p) {
      CubesatCell cell;
      cell.condition = c;
      cell.perturbation = p;
      for (std::size_t j = 0; j < study.jobs.size(); ++j) {
        const CubesatJob& job = study.jobs[j];
        if (job.ablation_off || job.condition != c || job.perturbation != p) continue;
        const sim::TrialResult& t = study.results[j].trial;
        cell.success.push_back(t.success ? 1.0 : 0.0);
        cell.completion_time_s.push_back(t.completion_time_s);
        cell.force_mean_n.push_back(t.force_mean_n);
        cell.force_peak_n.push_back(t.force_peak_n);
        cell.torque_mean_nm.push_back(t.torque_mean_nm);
      }
      cells.push_back(std::move(cell));
    }
  }
  return cells;
}

double CubesatHandoverStep(const CubesatStudy& study) {
  double step = 0.0;
  for (std::size_t j = 0; j < study.jobs.size(); ++j) {
    if (study.jobs[j].ablation_off || study.jobs[j].condition != kVisionCorrected) continue;
    step = std::max(step, study.results[j].max_wrench_step_n);
  }
  return step;
}

std::vector<TableOneResult> CubesatTableOne(const CubesatStudy& study) {
  std::vector<TableOneResult> rows;
  const int trials = study.base.trials;
  if (trials < 2) return rows;
  const std::size_t perturbations = CubesatPerturbations().size();
  for (const PaperTableOneRow& row : kTableOne) {
    // y[participant][scenario][perturbation]
    std::vector<std::vector<std::vector<double>>> y(
        static_cast<std::size_t>(trials),
        std::vector<std::vector<double>>(2, std::vector<double>(perturbations, 0.0)));
    for (std::size_t j = 0; j < study.jobs.size(); ++j) {
      const CubesatJob& job = study.jobs[j];
      if (job.ablation_off || (job.condition != kVisionCorrected && job.condition != kStatic)) {
        continue;
      }
      y[static_cast<std::size_t>(job.trial)][job.condition == kStatic ? 1 : 0][job.perturbation] =
          study.results[j].trial.*row.value;
    }
    TableOneResult r;
    r.row = &row;
    r.ours = TwoWayRepeatedMeasuresAnova(y);
    // Cohen's d of static - vision_corrected on each participant's mean over the perturbations.
    std::vector<double> vc, st;
    for (const auto& person : y) {
      vc.push_back(Mean(person[0]));
      st.push_back(Mean(person[1]));
    }
    r.cohens_d = PairedCohensD(st, vc);
    rows.push_back(r);
  }
  return rows;
}

CubesatAblation CubesatLatencyAblation(const CubesatStudy& study) {
  std::size_t j_on = 0;
  for (std::size_t j = 0; j < study.jobs.size(); ++j) {
    const CubesatJob& job = study.jobs[j];
    if (IsCubesatLatencyAblation(job) && !job.ablation_off) j_on = j;
  }
  return {MeasureStability(study.results[j_on]), MeasureStability(study.results.back())};
}

}  // namespace vsfix::studies
