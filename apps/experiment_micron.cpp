// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix experiment micron`: the study of paper 003 section IV (Table I, Figs. 9-14) in simulation.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <random>
#include <sstream>
#include <thread>

#include "commands.h"
#include "vsfix/studies/micron/vision.h"
#include "vsfix/studies/parallel_trials.h"
#include "vsfix/studies/plotting.h"
#include "vsfix/studies/statistics.h"
#include "vsfix/core/config.h"
#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"
#include "vsfix/core/report.h"
#include "vsfix/registration/bspline_fit.h"
#include "vsfix/sim/micron_experiment.h"

namespace vsfix::apps {

using namespace vsfix::studies;
namespace {

namespace fs = std::filesystem;
using sim::MicronCondition;

struct MicronStudy {
  int trials = 7;
  std::uint64_t seed = 1;
  int threads = 2;
  sim::MicronTrialConfig trial;
  sim::MicronTaskConfig tasks;
  int vein_samples = 40;
  double vein_sample_noise_m = 20e-6;
  registration::BSplineFitConfig vein_fit;
  // The vein task again with the fixture from the vision path (task "vein_vision").
  bool vision = true;
  int vision_trials = 0;  // 0 = trials
  // Unaided and shelving do not use the fixture; false runs vein_vision for soft and hard only.
  bool vision_all_conditions = true;
  MicronVisionConfig vision_config;
};

Eigen::Vector3d ReadVector3(const core::Config& c, const std::string& key) {
  const std::vector<double> v = c.GetDoubles(key);
  if (v.size() != 3) c.Fail(key, "must have 3 numbers (x, y, z), got " + std::to_string(v.size()));
  return {v[0], v[1], v[2]};
}

fixtures::TremorFilterConfig ReadFilter(const core::Config& c, fixtures::TremorFilterKind kind) {
  fixtures::TremorFilterConfig f;
  f.kind =
      c.Has("kind") ? fixtures::ParseTremorFilterKind(c.GetString("kind"), c.Where("kind")) : kind;
  f.cutoff_hz = c.GetDouble("cutoff_hz", f.cutoff_hz);
  f.high_frequency_gain = c.GetDouble("high_frequency_gain", f.high_frequency_gain);
  return f;
}

MicronStudy LoadStudy(core::Config& cfg) {
  MicronStudy s;
  s.trials = static_cast<int>(cfg.GetInt("trials", s.trials));
  if (s.trials < 1 || s.trials > 1000) cfg.Fail("trials", "must be in [1, 1000]");
  s.seed = static_cast<std::uint64_t>(cfg.GetInt("seed", 1));
  s.threads = static_cast<int>(cfg.GetInt("threads", s.threads));
  if (s.threads < 1 || s.threads > 64) cfg.Fail("threads", "must be in [1, 64]");

  const core::Config tool = cfg.Section("tool");
  auto& t = s.trial.tool;
  t.rate_hz = tool.GetDouble("rate_hz", t.rate_hz);
  if (tool.Has("range_m")) t.range_m = ReadVector3(tool, "range_m");
  t.sensor_noise_m = tool.GetDouble("sensor_noise_m", t.sensor_noise_m);
  t.latency_s = tool.GetDouble("latency_s", t.latency_s);
  t.actuator_time_constant_s =
      tool.GetDouble("actuator_time_constant_s", t.actuator_time_constant_s);
  t.feedforward = tool.GetBool("feedforward", t.feedforward);
  t.kalman.jerk_psd = tool.GetDouble("kalman_jerk_psd", t.kalman.jerk_psd);
  t.kalman.measurement_noise_m = std::max(1e-9, t.sensor_noise_m);
  t.Validate();

  const core::Config op = cfg.Section("operator");
  auto& o = s.trial.op;
  o.tremor_rms_m = op.GetDouble("tremor_rms_m", o.tremor_rms_m);
  o.tremor_low_hz = op.GetDouble("tremor_low_hz", o.tremor_low_hz);
  o.tremor_high_hz = op.GetDouble("tremor_high_hz", o.tremor_high_hz);
  o.tremor_rolloff_hz = op.GetDouble("tremor_rolloff_hz", o.tremor_rolloff_hz);
  o.drift_velocity_rms_m_per_s =
      op.GetDouble("drift_velocity_rms_m_per_s", o.drift_velocity_rms_m_per_s);
  o.drift_time_constant_s = op.GetDouble("drift_time_constant_s", o.drift_time_constant_s);
  o.visual_rate_hz = op.GetDouble("visual_rate_hz", o.visual_rate_hz);
  o.visual_delay_s = op.GetDouble("visual_delay_s", o.visual_delay_s);
  o.visual_gain_per_s = op.GetDouble("visual_gain_per_s", o.visual_gain_per_s);
  o.lateral_perception_noise_m =
      op.GetDouble("lateral_perception_noise_m", o.lateral_perception_noise_m);
  o.depth_perception_noise_m = op.GetDouble("depth_perception_noise_m", o.depth_perception_noise_m);
  o.aim_error_m = op.GetDouble("aim_error_m", o.aim_error_m);
  o.Validate();

  const core::Config control = cfg.Section("control");
  auto& c = s.trial.control;
  c.shelving = ReadFilter(control.Section("shelving"), fixtures::TremorFilterKind::kShelving);
  const fixtures::TremorFilterConfig fixture_filter =
      ReadFilter(control.Section("fixture_filter"), fixtures::TremorFilterKind::kLowPass);
  c.soft.filter = c.hard.filter = fixture_filter;
  c.soft.lambda = control.GetDouble("soft_lambda", 0.2);
  c.hard.lambda = control.GetDouble("hard_lambda", 0.0);
  for (auto* f : {&c.shelving, &c.soft.filter, &c.hard.filter}) f->sample_rate_hz = t.rate_hz;
  c.shelving.Validate();
  c.soft.Validate();
  c.hard.Validate();

  const core::Config tasks = cfg.Section("tasks");
  auto& k = s.tasks;
  k.standoff_m = tasks.GetDouble("standoff_m", k.standoff_m);
  k.hold_still_s = tasks.GetDouble("hold_still_s", k.hold_still_s);
  k.circle_diameter_m = tasks.GetDouble("circle_diameter_m", k.circle_diameter_m);
  k.circle_turns = static_cast<int>(tasks.GetInt("circle_turns", k.circle_turns));
  k.circle_speed_m_per_s = tasks.GetDouble("circle_speed_m_per_s", k.circle_speed_m_per_s);
  k.square_side_m = tasks.GetDouble("square_side_m", k.square_side_m);
  k.wall_height_m = tasks.GetDouble("wall_height_m", k.wall_height_m);
  k.reach_s = tasks.GetDouble("reach_s", k.reach_s);
  k.corner_hold_s = tasks.GetDouble("corner_hold_s", k.corner_hold_s);
  k.sphere_diameter_m = tasks.GetDouble("sphere_diameter_m", k.sphere_diameter_m);
  k.vein_length_m = tasks.GetDouble("vein_length_m", k.vein_length_m);
  k.vein_speed_m_per_s = tasks.GetDouble("vein_speed_m_per_s", k.vein_speed_m_per_s);
  k.Validate();

  const core::Config vein = cfg.Section("vein_fixture");
  s.vein_samples = static_cast<int>(vein.GetInt("samples", s.vein_samples));
  s.vein_sample_noise_m = vein.GetDouble("sample_noise_m", s.vein_sample_noise_m);
  s.vein_fit.control_points = static_cast<int>(vein.GetInt("control_points", 12));
  s.vein_fit.smoothness = vein.GetDouble("smoothness", 1e-3);
  s.vein_fit.Validate();
  if (s.vein_samples < s.vein_fit.control_points) {
    vein.Fail("samples",
              "must be >= control_points (" + std::to_string(s.vein_fit.control_points) + ")");
  }
  const core::Config vision = cfg.Section("vision");
  s.vision = vision.GetBool("enabled", s.vision);
  s.vision_trials = static_cast<int>(vision.GetInt("trials", 0));
  s.vision_all_conditions = vision.GetBool("all_conditions", s.vision_all_conditions);
  if (s.vision_trials < 0 || s.vision_trials > 1000) vision.Fail("trials", "must be in [0, 1000]");
  auto& v = s.vision_config;
  v.camera_rate_hz = vision.GetDouble("camera_rate_hz", v.camera_rate_hz);
  v.vein_rate_hz = vision.GetDouble("vein_rate_hz", v.vein_rate_hz);
  v.vein_latency_s = vision.GetDouble("vein_latency_s", v.vein_latency_s);
  v.record_duration_s = vision.GetDouble("record_duration_s", v.record_duration_s);
  v.standoff_m = k.standoff_m;
  v.Validate();
  cfg.RejectUnknownKeys();
  return s;
}

// Paper 003, Table I: mean of the 3D max error over seven trials (um), unaided / shelving / soft /
// hard.
const std::map<std::string, std::array<double, 4>> kPaperMaxUm = {
    {"hold_still", {480, 261, 99, 87}},  {"circle", {710, 711, 302, 105}},
    {"move_hold", {326, 305, 132, 126}}, {"vein", {701, 492, 415, 383}},
    {"vein_gt", {701, 492, 415, 383}},   {"vein_vision", {701, 492, 415, 383}}};

struct Cell {
  std::vector<sim::MicronTrialResult> trials;
};

// Points of a fixture's geometry in the x-y plane, for the trace plots.
std::vector<std::vector<double>> TargetPolyline(const sim::MicronTask& task) {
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

}  // namespace

int RunExperimentMicron(const ExperimentOptions& options) {
  core::Config cfg = core::Config::LoadFile(options.scenario.empty()
                                                ? std::string(VSFIX_SCENARIOS_DIR) + "/micron.yaml"
                                                : options.scenario);
  cfg.ApplyOverrides(options.set);
  MicronStudy study = core::ReadConfig(cfg, LoadStudy);
  if (options.trials > 0) study.trials = options.trials;
  const fs::path out_dir = options.out.empty() ? fs::path("out/micron") : fs::path(options.out);
  if (!options.record.empty() && fs::exists(options.record) &&
      !(fs::is_directory(options.record) && fs::is_empty(options.record))) {
    throw core::InputError("--record " + options.record +
                           ": exists and is not an empty folder (the recording would not start)");
  }

  // Tasks. The vein fixture: a B-spline fitted to noisy samples of the true vein (the vision path
  // replaces these samples with a stereo reconstruction when it lands).
  std::vector<sim::MicronTask> tasks = {sim::MakeHoldStillTask(study.tasks),
                                        sim::MakeCircleTask(study.tasks),
                                        sim::MakeMoveHoldTask(study.tasks)};
  const std::vector<Eigen::Vector3d> vein = sim::MakeVeinPolyline(study.tasks);
  std::mt19937_64 vein_rng(study.seed * 7919 + 13);
  std::normal_distribution<double> vein_noise(0.0, study.vein_sample_noise_m);
  std::vector<Eigen::Vector3d> samples;
  for (int i = 0; i < study.vein_samples; ++i) {
    const std::size_t j = static_cast<std::size_t>(
        std::lround(static_cast<double>(i) * (vein.size() - 1) / (study.vein_samples - 1)));
    samples.push_back(
        vein[j] + Eigen::Vector3d(0, 0, study.tasks.standoff_m) +
        Eigen::Vector3d(vein_noise(vein_rng), vein_noise(vein_rng), vein_noise(vein_rng)));
  }
  const registration::BSplineFitResult fit = registration::FitBSplineCurve(samples, study.vein_fit);
  double fit_max = 0.0, fit_sum2 = 0.0;
  for (const Eigen::Vector3d& v : vein) {
    const double d =
        fixtures::Project(fit.curve, v + Eigen::Vector3d(0, 0, study.tasks.standoff_m)).distance;
    fit_max = std::max(fit_max, d);
    fit_sum2 += d * d;
  }
  const double fit_rms = std::sqrt(fit_sum2 / vein.size());
  tasks.push_back(sim::MakeVeinTask(study.tasks, vein, fit.curve));

  // The vision path: one stereo microscope shared by all trials (Render is const), a vision source
  // per trial. The vein_vision task is the vein task (same error reference: the fixture fitted to
  // ground-truth samples) whose law takes its fixture from vision.
  std::unique_ptr<sim::StereoMicroscope> scope;
  const std::vector<Eigen::Vector3d> vein_truth = sim::MakeVeinPolyline(study.tasks, 2000);
  const int vision_trials = study.vision_trials > 0 ? study.vision_trials : study.trials;
  if (study.vision || !options.record.empty()) {
    sim::StereoMicroscopeConfig scope_config;
    scope_config.sphere_radius_m = 0.5 * study.tasks.sphere_diameter_m;
    scope = std::make_unique<sim::StereoMicroscope>(scope_config, vein_truth);
  }
  // The true vein raised by the standoff, as a B-spline fitted to the exact polyline (its own error
  // against the polyline is reported): the error reference of vein_gt and vein_vision, so the
  // fixture from vision and the one from ground-truth samples are scored against the same truth.
  std::vector<Eigen::Vector3d> raised_truth;
  for (std::size_t i = 0; i < vein_truth.size(); i += 5) {
    raised_truth.push_back(vein_truth[i] + Eigen::Vector3d(0, 0, study.tasks.standoff_m));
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
  if (study.vision) {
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
  std::array<MicronVisionStats, 4> vision_stats;

  // Jobs: every task x condition x trial, run on `threads` workers; results land by index.
  struct Job {
    std::size_t task, condition;
    int trial;
  };
  std::vector<Job> jobs;
  for (std::size_t t = 0; t < tasks.size(); ++t) {
    const bool vision_pair = tasks[t].name == "vein_vision" || tasks[t].name == "vein_gt";
    const int n = vision_pair ? vision_trials : study.trials;
    for (std::size_t c = 0; c < 4; ++c) {
      const bool law_in_loop = sim::kMicronConditions[c] == MicronCondition::kSoft ||
                               sim::kMicronConditions[c] == MicronCondition::kHard;
      if (tasks[t].name == "vein_vision" && !study.vision_all_conditions && !law_in_loop) continue;
      for (int i = 0; i < n; ++i) jobs.push_back({t, c, i});
    }
  }
  // The vision trials are the longest: start them first so that the two workers end together.
  std::stable_partition(jobs.begin(), jobs.end(),
                        [&](const Job& job) { return tasks[job.task].name == "vein_vision"; });
  std::vector<sim::MicronTrialResult> results(jobs.size());
  std::mutex stats_mutex;
  const double wall_s =
      RunTrialsInParallel(jobs.size(), study.threads, "micron", [&](std::size_t j) {
        const Job& job = jobs[j];
        // The seed depends on the trial only, so every condition of a trial meets the same
        // operator.
        const std::uint64_t seed = study.seed + static_cast<std::uint64_t>(job.trial);
        if (tasks[job.task].name == "vein_vision") {
          MicronVisionSource source(*scope, vein_truth, study.vision_config, seed);
          results[j] = sim::RunMicronTrial(tasks[job.task], sim::kMicronConditions[job.condition],
                                           study.trial, seed, &source);
          std::lock_guard<std::mutex> lock(stats_mutex);
          vision_stats[job.condition].Merge(source.stats());
        } else {
          results[j] = sim::RunMicronTrial(tasks[job.task], sim::kMicronConditions[job.condition],
                                           study.trial, seed);
        }
      });

  // Table.
  core::Figures fig;
  std::cout << "Micron study (paper 003, Table I): " << study.trials << " trials per cell, "
            << jobs.size() << " closed-loop trials in " << std::fixed << std::setprecision(1)
            << wall_s << " s wall time\n";
  std::cout << "vein fixture (task vein): B-spline fitted to " << study.vein_samples
            << " ground-truth samples with " << study.vein_sample_noise_m * 1e6
            << " um noise; fit vs true vein: RMS " << fit_rms * 1e6 << " um, max " << fit_max * 1e6
            << " um (also the error reference of both vein tasks)\n";
  if (study.vision) {
    std::cout << "vein fixture (task vein_vision): from the stereo microscope, video "
              << study.vision_config.camera_rate_hz << " Hz, vein spline "
              << study.vision_config.vein_rate_hz << " Hz with "
              << study.vision_config.vein_latency_s * 1e3
              << " ms latency, control 2 kHz (multi-rate loop); task vein_gt: the fixture of task "
              << "vein; both scored against the true vein (reference spline within "
              << std::setprecision(2) << truth_curve_max * 1e6 << std::setprecision(1)
              << " um of it)\n";
  }
  std::cout << "\n";
  std::cout << std::left << std::setw(13) << "task" << std::setw(10) << "condition" << std::right
            << std::setw(10) << "rms2d um" << std::setw(10) << "rms3d um" << std::setw(10)
            << "max2d um" << std::setw(16) << "max3d um" << std::setw(16) << "paper max3d"
            << std::setw(8) << "sat %"
            << "\n";
  std::vector<std::vector<double>> summary_rows;
  bool ordering_all = true, hard_at_or_below_paper = true;
  std::ostringstream extra_orderings;
  std::map<std::string, std::array<double, 4>> mean_max;
  for (std::size_t t = 0; t < tasks.size(); ++t) {
    const std::string& task = tasks[t].name;
    bool complete = true;
    for (std::size_t c = 0; c < 4; ++c) {
      std::vector<double> r2, r3, m2, m3, sat, r3s;
      for (std::size_t j = 0; j < jobs.size(); ++j) {
        if (jobs[j].task != t || jobs[j].condition != c) continue;
        const auto& r = results[j];
        r2.push_back(r.rms_2d_m);
        r3.push_back(r.rms_3d_m);
        m2.push_back(r.max_2d_m);
        m3.push_back(r.max_3d_m);
        sat.push_back(r.saturation_fraction);
        r3s.push_back(r.rms_3d_sensed_m);
        summary_rows.push_back({static_cast<double>(t), static_cast<double>(c),
                                static_cast<double>(jobs[j].trial), r.rms_2d_m, r.rms_3d_m,
                                r.max_2d_m, r.max_3d_m, r.saturation_fraction});
      }
      const std::string cond = sim::ConditionName(sim::kMicronConditions[c]);
      if (r2.empty()) {
        complete = false;
        std::cout << std::left << std::setw(13) << (c == 0 ? task : "") << std::setw(10) << cond
                  << "   not run: no fixture in the loop (vision.all_conditions=true runs it)\n";
        continue;
      }
      const std::string key = "tasks." + task + "." + cond + ".";
      fig.Set(key + "rms_2d_m", Mean(r2));
      fig.Set(key + "rms_3d_m", Mean(r3));
      fig.Set(key + "max_2d_m", Mean(m2));
      fig.Set(key + "max_3d_m", Mean(m3));
      fig.Set(key + "max_3d_sd_m", Sd(m3));
      fig.Set(key + "saturation_fraction", Mean(sat));
      fig.Set(key + "rms_3d_sensed_m", Mean(r3s));
      fig.Set(key + "paper_max_3d_m", kPaperMaxUm.at(task)[c] * 1e-6);
      mean_max[task][c] = Mean(m3);
      std::ostringstream max3, paper;
      max3 << std::fixed << std::setprecision(0) << Mean(m3) * 1e6 << " +- " << Sd(m3) * 1e6;
      paper << std::fixed << std::setprecision(0) << kPaperMaxUm.at(task)[c];
      std::cout << std::left << std::setw(13) << (c == 0 ? task : "") << std::setw(10) << cond
                << std::right << std::setprecision(1) << std::setw(10) << Mean(r2) * 1e6
                << std::setw(10) << Mean(r3) * 1e6 << std::setw(10) << Mean(m2) * 1e6
                << std::setw(16) << max3.str() << std::setw(16) << paper.str() << std::setw(8)
                << Mean(sat) * 100 << "\n";
    }
    const auto& m = mean_max[task];
    // The overall verdicts are over the paper's four tasks; vein_gt / vein_vision (scored against
    // the true vein, not their own fixture) get their own ordering key.
    const bool paper_task = t < 4;
    const bool hard_ok = m[3] <= kPaperMaxUm.at(task)[3] * 1e-6;
    if (paper_task) hard_at_or_below_paper &= hard_ok;
    if (!complete) continue;  // no ordering over a partial row set
    const bool ordered = m[0] > m[1] && m[1] > m[2] && m[2] > m[3];
    if (paper_task) ordering_all &= ordered;
    if (!paper_task) extra_orderings << " " << task << ": " << (ordered ? "yes" : "no") << ";";
    fig.Set("tasks." + task + ".ordering_holds", ordered);
  }
  std::cout << "\nordering unaided > shelving > soft > hard (mean max 3D) in every task of the "
            << "paper: " << (ordering_all ? "yes" : "NO") << "\n"
            << "hard-fixture max 3D error at or below the paper's in every task of the paper: "
            << (hard_at_or_below_paper ? "yes" : "NO") << "\n";
  if (!extra_orderings.str().empty()) {
    std::cout << "ordering against the true vein:" << extra_orderings.str() << "\n";
  }
  fig.Set("ordering_holds", ordering_all);
  fig.Set("hard_at_or_below_paper", hard_at_or_below_paper);
  fig.Set("trials", study.trials);
  fig.Set("wall_time_s", wall_s);
  fig.Set("vein_fixture.fit_rms_m", fit_rms);
  fig.Set("vein_fixture.fit_max_m", fit_max);
  if (study.vision) {
    // Vision fixture beside the ground-truth-sample fixture, per condition.
    std::cout << "\nvein task, fixture from vision vs from ground-truth samples, error against "
              << "the true vein (mean over " << vision_trials << " trials):\n"
              << std::left << std::setw(10) << "condition" << std::right << std::setw(12)
              << "GT rms3d" << std::setw(12) << "vis rms3d" << std::setw(12) << "GT max3d"
              << std::setw(12) << "vis max3d" << std::setw(14) << "fixture rms" << std::setw(14)
              << "fixture max" << std::setw(10) << "tip rms" << std::setw(9) << "filled"
              << "   (um; filled = vein updates with an ICP fill)\n";
    MicronVisionStats all;
    for (std::size_t c = 0; c < 4; ++c) {
      const MicronVisionStats& st = vision_stats[c];
      if (st.vein_updates == 0) continue;  // condition not run with vision
      all.Merge(st);
      const std::string cond = sim::ConditionName(sim::kMicronConditions[c]);
      const std::string key = "tasks.vein_vision." + cond + ".";
      fig.Set(key + "fixture_rms_3d_m", st.VeinRms());
      fig.Set(key + "fixture_max_3d_m", st.vein_max);
      fig.Set(key + "fixture_filled_rms_3d_m", st.FilledRms());
      fig.Set(key + "tip_rms_3d_m", st.TipRms());
      fig.Set(key + "tip_max_3d_m", st.tip_max);
      fig.Set(key + "vein_updates", st.vein_updates);
      fig.Set(key + "vein_filled", st.vein_filled);
      fig.Set(key + "vein_failed", st.vein_failed);
      const double gt_rms = std::get<double>(fig.Get("tasks.vein_gt." + cond + ".rms_3d_m"));
      const double gt_max = std::get<double>(fig.Get("tasks.vein_gt." + cond + ".max_3d_m"));
      const double vis_rms = std::get<double>(fig.Get(key + "rms_3d_m"));
      const double vis_max = std::get<double>(fig.Get(key + "max_3d_m"));
      fig.Set(key + "max_3d_minus_gt_fixture_m", vis_max - gt_max);
      std::cout << std::left << std::setw(10) << cond << std::right << std::setprecision(1)
                << std::setw(12) << gt_rms * 1e6 << std::setw(12) << vis_rms * 1e6 << std::setw(12)
                << gt_max * 1e6 << std::setw(12) << vis_max * 1e6 << std::setw(14)
                << st.VeinRms() * 1e6 << std::setw(14) << st.vein_max * 1e6 << std::setw(10)
                << st.TipRms() * 1e6 << std::setw(5) << st.vein_filled << "/" << st.vein_updates
                << "\n";
    }
    std::cout << "vision fixture vs true vein over all updates: RMS " << all.VeinRms() * 1e6
              << " um, max " << all.vein_max * 1e6 << " um (filled updates: RMS "
              << all.FilledRms() * 1e6 << " um); tip tracker vs true tip: RMS "
              << all.TipRms() * 1e6 << " um, max " << all.tip_max * 1e6 << " um, found "
              << all.tip_found << "/" << all.tip_frames << " frames; render "
              << (all.frames ? all.render_seconds / all.frames * 1e3 : 0.0)
              << " ms/frame, vein update "
              << (all.vein_updates ? all.vein_seconds / all.vein_updates * 1e3 : 0.0) << " ms\n";
    fig.Set("vein_vision.fixture_rms_3d_m", all.VeinRms());
    fig.Set("vein_vision.fixture_max_3d_m", all.vein_max);
    fig.Set("vein_vision.fixture_filled_rms_3d_m", all.FilledRms());
    fig.Set("vein_vision.tip_rms_3d_m", all.TipRms());
    fig.Set("vein_vision.tip_max_3d_m", all.tip_max);
    fig.Set("vein_vision.vein_updates", all.vein_updates);
    fig.Set("vein_vision.vein_filled", all.vein_filled);
    fig.Set("vein_vision.trials", vision_trials);
    fig.Set("vein_vision.reference_max_m", truth_curve_max);
    fig.Set("vein_vision.camera_rate_hz", study.vision_config.camera_rate_hz);
    fig.Set("vein_vision.vein_rate_hz", study.vision_config.vein_rate_hz);
  }
  if (!options.record.empty()) {
    // One vein-tracing trial (hard fixture, trial 0) with the vision fixture, recorded as a v1
    // dataset: stereo frames, the true tip ("tip") and the true vein ("vein") as ground truth.
    const auto r0 = std::chrono::steady_clock::now();
    sim::MicronTask record_task = tasks[3];
    record_task.name = "vein_vision";
    record_task.fixture = fixtures::CompoundFixture({truth_curve});
    datasets::DatasetWriter writer(options.record,
                                   MicronDatasetInfo(*scope, study.vision_config, study.seed));
    MicronVisionSource source(*scope, vein_truth, study.vision_config, study.seed, &writer);
    const sim::MicronTrialResult r =
        sim::RunMicronTrial(record_task, MicronCondition::kHard, study.trial, study.seed, &source);
    writer.Close();
    std::cout << "recorded " << writer.frames_written() << " stereo frames of a hard-fixture "
              << "vein trial (max 3D error " << r.max_3d_m * 1e6 << " um) to " << options.record
              << " in "
              << std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count()
              << " s\n";
    fig.Set("record.frames", writer.frames_written());
  }

  // Traces of trial 0 and the summary, for the plots (each file written atomically).
  core::CreateOutputFolder(out_dir);
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    if (jobs[j].trial != 0) continue;
    const auto& r = results[j];
    std::vector<std::vector<double>> rows;
    for (std::size_t i = 0; i < r.tip_trace.size(); ++i) {
      rows.push_back({i * study.trial.trace_every_ticks / study.trial.tool.rate_hz,
                      r.tip_trace[i].x(), r.tip_trace[i].y(), r.tip_trace[i].z(),
                      r.error_trace_m[i]});
    }
    core::WriteFileAtomic(
        out_dir / ("trace_" + tasks[jobs[j].task].name + "_" +
                   sim::ConditionName(sim::kMicronConditions[jobs[j].condition]) + ".csv"),
        Csv(rows, "t_s,x_m,y_m,z_m,error_3d_m"));
  }
  for (const auto& task : tasks) {
    core::WriteFileAtomic(out_dir / ("target_" + task.name + ".csv"),
                          Csv(TargetPolyline(task), "part,x_m,y_m"));
  }
  core::WriteFileAtomic(out_dir / "summary.csv",
                        Csv(summary_rows,
                            "task,condition,trial,rms_2d_m,rms_3d_m,max_2d_m,max_3d_m,"
                            "saturation_fraction"));
  const std::string plot_status = RunPlotScript("plot_micron.py", out_dir);
  std::cout << plot_status << "\n";
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

}  // namespace vsfix::apps
