// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/micron/protocol.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <numbers>
#include <random>
#include <stdexcept>

#include "vsfix/core/error.h"
#include "vsfix/core/random.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/studies/parallel_trials.h"
#include "vsfix/studies/statistics.h"

namespace vsfix::studies {
namespace {

using sim::MicronCondition;

}  // namespace

void MicronStudyConfig::Finalize() {
  core::CheckSchema(*this, "micron");
  auto& t = trial.tool;
  t.kalman.measurement_noise_m = std::max(1e-9, t.sensor_noise_m);
  t.Validate();
  trial.op.Validate();
  core::CheckSchema(participants, "micron.participants");
  auto& c = trial.control;
  c.shelving = shelving;
  c.soft.filter = c.hard.filter = fixture_filter;
  c.soft.lambda = soft_lambda;
  c.hard.lambda = hard_lambda;
  for (auto* f : {&c.shelving, &c.soft.filter, &c.hard.filter}) f->sample_rate_hz = t.rate_hz;
  c.shelving.Validate();
  c.soft.Validate();
  c.hard.Validate();
  tasks.Validate();
  vein_fit.Validate();
  if (vein_samples < vein_fit.control_points) {
    core::FailField("micron.vein_fixture.samples", ">= vein_fixture.control_points", vein_samples);
  }
  vision_config.standoff_m = tasks.standoff_m;
  vision_config.Validate();
  microscope.sphere_radius_m = 0.5 * tasks.sphere_diameter_m;
  microscope.Validate();
}

sim::MicronTrialConfig MicronTrialFor(const MicronStudyConfig& config, int trial) {
  sim::MicronTrialConfig t = config.trial;
  t.op = sim::DrawMicronOperator(config.trial.op, config.participants, config.seed, trial);
  return t;
}

MicronStudyConfig LoadMicronStudyFile(const std::string& path,
                                      const std::vector<std::string>& overrides) {
  return core::LoadSchemaFile<MicronStudyConfig>(
      path.empty() ? std::string(VSFIX_SCENARIOS_DIR) + "/micron.yaml" : path, overrides);
}

const std::map<std::string, std::array<double, 4>>& MicronPaperMaxUm() {
  // Paper 003, Table I: mean of the 3D max error over seven trials (um), unaided / shelving / soft
  // / hard.
  static const std::map<std::string, std::array<double, 4>> kPaperMaxUm = {
      {"hold_still", {480, 261, 99, 87}},  {"circle", {710, 711, 302, 105}},
      {"move_hold", {326, 305, 132, 126}}, {"vein", {701, 492, 415, 383}},
      {"vein_gt", {701, 492, 415, 383}},   {"vein_vision", {701, 492, 415, 383}}};
  return kPaperMaxUm;
}

// Points of a fixture's geometry in the x-y plane, for the trace plots.
std::vector<std::vector<double>> MicronTargetPolyline(const sim::MicronTask& task) {
  std::vector<std::vector<double>> rows;
  for (std::size_t i = 0; i < task.fixture.Size(); ++i) {
    const fixtures::Fixture& f = task.fixture.At(i);
    const double id = static_cast<double>(i);
    if (const auto* p = std::get_if<fixtures::PointFixture>(&f)) {
      rows.push_back({id, p->Position().x(), p->Position().y()});
    } else if (const auto* c = std::get_if<fixtures::Circle>(&f)) {
      for (int k = 0; k <= 200; ++k) {
        const double a = 2.0 * std::numbers::pi * k / 200;
        const Eigen::Vector3d q =
            c->Centre() + c->Radius() * (std::cos(a) * c->Basis0() + std::sin(a) * c->Basis1());
        rows.push_back({id, q.x(), q.y()});
      }
    } else if (const auto* s = std::get_if<fixtures::PlaneSegment>(&f)) {
      const Eigen::Vector3d a = s->Corner(), b = s->Corner() + s->EdgeU();
      rows.push_back({id, a.x(), a.y()});
      rows.push_back({id, b.x(), b.y()});
    } else if (const auto* b = std::get_if<fixtures::BSplineCurve>(&f)) {
      for (int k = 0; k <= 400; ++k) {
        const double u = b->MinParameter() + (b->MaxParameter() - b->MinParameter()) * k / 400;
        const Eigen::Vector3d q = b->Evaluate(u);
        rows.push_back({id, q.x(), q.y()});
      }
    }
  }
  return rows;
}

MicronStudy PrepareMicronStudy(const MicronStudyConfig& config, bool with_scope) {
  MicronStudy study;
  study.config = config;
  // Tasks. The vein fixture: a B-spline fitted to noisy samples of the true vein (the vision path
  // replaces these samples with a stereo reconstruction when it lands).
  std::vector<sim::MicronTask> tasks = {sim::MakeHoldStillTask(config.tasks),
                                        sim::MakeCircleTask(config.tasks),
                                        sim::MakeMoveHoldTask(config.tasks)};
  const std::vector<Eigen::Vector3d> vein = sim::MakeVeinPolyline(config.tasks);
  std::mt19937_64 vein_rng(config.seed * 7919 + 13);
  std::normal_distribution<double> vein_noise(0.0, config.vein_sample_noise_m);
  std::vector<Eigen::Vector3d> samples;
  for (int i = 0; i < config.vein_samples; ++i) {
    const std::size_t j = static_cast<std::size_t>(
        std::lround(static_cast<double>(i) * (vein.size() - 1) / (config.vein_samples - 1)));
    samples.push_back(vein[j] + Eigen::Vector3d(0, 0, config.tasks.standoff_m) +
                      core::DrawVector<3>(vein_noise, vein_rng));
  }
  const registration::BSplineFitResult fit =
      registration::FitBSplineCurve(samples, config.vein_fit);
  double fit_max = 0.0, fit_sum2 = 0.0;
  for (const Eigen::Vector3d& v : vein) {
    const double d =
        fixtures::Project(fit.curve, v + Eigen::Vector3d(0, 0, config.tasks.standoff_m)).distance;
    fit_max = std::max(fit_max, d);
    fit_sum2 += d * d;
  }
  const double fit_rms = std::sqrt(fit_sum2 / vein.size());
  tasks.push_back(sim::MakeVeinTask(config.tasks, vein, fit.curve));

  // The vision path: one stereo microscope shared by all trials (Render is const), the vision
  // nodes built in each trial's graph. The vein_vision task is the vein task (same error reference:
  // the fixture fitted to ground-truth samples) whose law takes its fixture from vision.
  std::unique_ptr<sim::StereoMicroscope> scope;
  const std::vector<Eigen::Vector3d> vein_truth = sim::MakeVeinPolyline(config.tasks, 2000);
  const int vision_trials = config.vision_trials > 0 ? config.vision_trials : config.trials;
  if (config.vision || with_scope) {
    scope = std::make_unique<sim::StereoMicroscope>(config.microscope, vein_truth);
  }
  // The true vein raised by the standoff, as a B-spline fitted to the exact polyline (its own error
  // against the polyline is reported): the error reference of vein_gt and vein_vision, so the
  // fixture from vision and the one from ground-truth samples are scored against the same truth.
  std::vector<Eigen::Vector3d> raised_truth;
  for (std::size_t i = 0; i < vein_truth.size(); i += 5) {
    raised_truth.push_back(vein_truth[i] + Eigen::Vector3d(0, 0, config.tasks.standoff_m));
  }
  const fixtures::BSplineCurve truth_curve =
      registration::FitBSplineCurve(raised_truth, {3, 40, 1e-9}).curve;
  double truth_curve_max = 0.0;
  for (int i = 0; i <= 1000; ++i) {
    const double u = truth_curve.MinParameter() +
                     (truth_curve.MaxParameter() - truth_curve.MinParameter()) * i / 1000;
    truth_curve_max =
        std::max(truth_curve_max, DistanceToPolyline(raised_truth, truth_curve.Evaluate(u)));
  }
  if (config.vision) {
    sim::MicronTask gt_task = tasks.back();
    gt_task.name = "vein_gt";
    gt_task.law_fixture = gt_task.fixture;
    gt_task.fixture = fixtures::CompoundFixture({truth_curve});
    sim::MicronTask vision_task = gt_task;
    vision_task.name = "vein_vision";
    vision_task.law_fixture.reset();
    tasks.push_back(std::move(gt_task));
    tasks.push_back(std::move(vision_task));
  }
  // Jobs: every task x condition x trial (run on `threads` workers; results land by index).
  std::vector<MicronJob> jobs;
  for (std::size_t t = 0; t < tasks.size(); ++t) {
    const bool vision_pair = tasks[t].name == "vein_vision" || tasks[t].name == "vein_gt";
    const int n = vision_pair ? vision_trials : config.trials;
    for (std::size_t c = 0; c < 4; ++c) {
      const bool law_in_loop = sim::kMicronConditions[c] == MicronCondition::kSoft ||
                               sim::kMicronConditions[c] == MicronCondition::kHard;
      if (tasks[t].name == "vein_vision" && !config.vision_all_conditions && !law_in_loop) continue;
      for (int i = 0; i < n; ++i) jobs.push_back({t, c, i});
    }
  }
  // The vision trials are the longest: start them first so that the two workers end together.
  std::stable_partition(jobs.begin(), jobs.end(), [&](const MicronJob& job) {
    return tasks[job.task].name == "vein_vision";
  });
  study.jobs = std::move(jobs);
  study.tasks = std::move(tasks);
  study.vision_trials = vision_trials;
  study.fit_rms_m = fit_rms;
  study.fit_max_m = fit_max;
  study.reference_max_m = truth_curve_max;
  study.scope = std::move(scope);
  study.vein_truth = vein_truth;
  study.truth_curve = truth_curve;
  if (!config.vision_config.calibration.empty() && study.scope) {
    // Scored, as the trials score their cameras, over every 20th point of the true vein.
    std::vector<Eigen::Vector3d> points;
    for (std::size_t i = 0; i < vein_truth.size(); i += 20) points.push_back(vein_truth[i]);
    study.file_calibration =
        ReadMicronCalibration(config.vision_config.calibration, *study.scope, points);
  }
  return study;
}

void MergeMicronVisionStats(MicronStudy& study) {
  // In job order, whatever order the workers finished in: the sums are the same to the bit in
  // every run and in a merge of shards.
  study.vision_stats = {};
  for (std::size_t j = 0; j < study.jobs.size() && j < study.job_vision.size(); ++j) {
    if (study.tasks[study.jobs[j].task].name != "vein_vision") continue;
    study.vision_stats[study.jobs[j].condition].Merge(study.job_vision[j]);
  }
}

MicronStudy RunMicronStudy(const MicronStudyConfig& config, bool with_scope, int shard,
                           int shards) {
  if (shards < 1 || shard < 0 || shard >= shards) {
    throw std::logic_error("RunMicronStudy: shard out of range");
  }
  MicronStudy study = PrepareMicronStudy(config, with_scope);
  const std::vector<sim::MicronTask>& tasks = study.tasks;
  const int vision_trials = study.vision_trials;
  const sim::StereoMicroscope* scope = study.scope.get();
  const std::vector<Eigen::Vector3d>& vein_truth = study.vein_truth;
  // One calibration per session (operator seed), shared by its conditions: 003 calibrates the
  // cameras before the trials, with a motion of the tool through the field of view.
  const std::vector<MicronJob>& jobs = study.jobs;
  study.ran.assign(jobs.size(), 0);
  std::vector<std::size_t> to_run;
  std::vector<char> session_needed(static_cast<std::size_t>(std::max(vision_trials, 0)), 0);
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    if (static_cast<int>(j % static_cast<std::size_t>(shards)) != shard) continue;
    study.ran[j] = 1;
    to_run.push_back(j);
    if (tasks[jobs[j].task].name == "vein_vision") {
      session_needed[static_cast<std::size_t>(jobs[j].trial)] = 1;
    }
  }
  std::vector<MicronCalibration> calibrations;
  std::vector<std::size_t> sessions;
  for (std::size_t i = 0; i < session_needed.size(); ++i) {
    if (session_needed[i]) sessions.push_back(i);
  }
  if (config.vision) {
    calibrations.resize(static_cast<std::size_t>(vision_trials));
    RunTrialsInParallel(sessions.size(), config.threads, "micron calibration", [&](std::size_t k) {
      const std::size_t i = sessions[k];
      calibrations[i] =
          study.file_calibration
              ? *study.file_calibration
              : CalibrateMicronCameras(*scope, config.vision_config, config.trial.tool,
                                       config.seed + static_cast<std::uint64_t>(i));
    });
  }
  study.calibrated_sessions = session_needed;

  std::vector<sim::MicronTrialResult> results(jobs.size());
  std::vector<MicronVisionStats> job_vision(jobs.size());
  study.wall_time_s =
      RunTrialsInParallel(to_run.size(), config.threads, "micron", [&](std::size_t k) {
        const std::size_t j = to_run[k];
        const MicronJob& job = jobs[j];
        // The seed depends on the trial only, so every condition of a trial meets the same
        // operator.
        const std::uint64_t seed = config.seed + static_cast<std::uint64_t>(job.trial);
        if (tasks[job.task].name == "vein_vision") {
          MicronVisionInput vision;
          vision.scope = scope;
          vision.vein_truth_W = &vein_truth;
          vision.config = config.vision_config;
          vision.calibration = calibrations[static_cast<std::size_t>(job.trial)];
          MicronTrialRun run =
              RunMicronTrial(tasks[job.task], sim::kMicronConditions[job.condition],
                             MicronTrialFor(config, job.trial), seed, &vision);
          results[j] = std::move(run.result);
          job_vision[j] = std::move(run.vision);
        } else {
          results[j] = RunMicronTrial(tasks[job.task], sim::kMicronConditions[job.condition],
                                      MicronTrialFor(config, job.trial), seed)
                           .result;
        }
      });

  study.results = std::move(results);
  study.job_vision = std::move(job_vision);
  study.calibrations = std::move(calibrations);
  MergeMicronVisionStats(study);
  return study;
}

bool IsMicronPaperTask(std::string_view task) {
  return std::find(kMicronPaperTasks.begin(), kMicronPaperTasks.end(), task) !=
         kMicronPaperTasks.end();
}

std::vector<MicronComparison> CompareMicronConditions(const MicronStudy& study) {
  std::vector<MicronComparison> out;
  const auto& paper = MicronPaperMaxUm();
  for (std::size_t t = 0; t < study.tasks.size(); ++t) {
    const std::string& name = study.tasks[t].name;
    if (!IsMicronPaperTask(name)) continue;
    const std::array<double, 4>& paper_um = paper.at(name);
    // By condition, at each trial's index: the paired test pairs trial i (one operator) of two
    // conditions.
    std::array<std::vector<double>, 4> max3d;
    for (auto& v : max3d) v.assign(static_cast<std::size_t>(study.config.trials), 0.0);
    for (std::size_t j = 0; j < study.jobs.size(); ++j) {
      const MicronJob& job = study.jobs[j];
      if (job.task == t)
        max3d[job.condition][static_cast<std::size_t>(job.trial)] = study.results[j].max_3d_m;
    }
    MicronComparison c;
    c.task = name;
    const double hard = Mean(max3d[3]);
    for (std::size_t k = 0; k < 3; ++k) {
      c.ratio_to_hard[k] = hard > 0.0 ? Mean(max3d[k]) / hard : 0.0;
      c.paper_ratio_to_hard[k] = paper_um[k] / paper_um[3];
    }
    c.p_hard_vs_unaided = WelchTTestP(max3d[3], max3d[0]);
    c.p_hard_vs_shelving = WelchTTestP(max3d[3], max3d[1]);
    c.paired_p_hard_vs_unaided = PairedTTestP(max3d[3], max3d[0]);
    c.paired_p_hard_vs_shelving = PairedTTestP(max3d[3], max3d[1]);
    out.push_back(c);
  }
  return out;
}

MicronVeinTrial RunMicronVeinTrial(const MicronStudy& study,
                                   const MicronVeinTrialOptions& options) {
  if (!study.scope) throw std::logic_error("RunMicronVeinTrial: the study has no microscope");
  const MicronStudyConfig& config = study.config;
  const auto r0 = std::chrono::steady_clock::now();
  sim::MicronTask task = study.tasks[3];
  task.name = "vein_vision";
  task.fixture = fixtures::CompoundFixture({*study.truth_curve});
  std::unique_ptr<datasets::DatasetWriter> writer;
  if (!options.record_dir.empty()) {
    writer = std::make_unique<datasets::DatasetWriter>(
        options.record_dir, MicronDatasetInfo(*study.scope, config.vision_config, config.seed));
  }
  MicronVisionInput vision;
  vision.scope = study.scope.get();
  vision.vein_truth_W = &study.vein_truth;
  vision.config = config.vision_config;
  vision.calibration = !study.calibrations.empty() ? study.calibrations.front()
                       : study.file_calibration
                           ? *study.file_calibration
                           : CalibrateMicronCameras(*study.scope, config.vision_config,
                                                    config.trial.tool, config.seed);
  vision.recorder = writer.get();
  vision.on_frame = options.on_frame;
  vision.display_pace = options.display_pace;
  MicronTrialRun run =
      RunMicronTrial(task, options.condition, MicronTrialFor(config, 0), config.seed, &vision);
  MicronVeinTrial out;
  if (writer) {
    writer->Close();
    out.frames_recorded = writer->frames_written();
  }
  out.result = std::move(run.result);
  out.vision = std::move(run.vision);
  out.calibration_truth_rms_px = vision.calibration.truth_rms_px;
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
  return out;
}

MicronRecording RecordMicronVeinTrial(const MicronStudy& study, const std::string& dir) {
  MicronVeinTrialOptions options;
  options.record_dir = dir;
  const MicronVeinTrial t = RunMicronVeinTrial(study, options);
  MicronRecording out;
  out.frames = t.frames_recorded;
  out.max_3d_m = t.result.max_3d_m;
  out.wall_time_s = t.wall_time_s;
  return out;
}

}  // namespace vsfix::studies
