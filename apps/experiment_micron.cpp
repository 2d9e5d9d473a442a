// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix experiment micron`: the study of paper 003 section IV (Table I, Figs. 9-14) in simulation.
// The study is studies/micron/protocol; this prints it beside the paper and writes the plots.
#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include "commands.h"
#include "experiment_shard.h"
#include "vsfix/core/config.h"
#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"
#include "vsfix/core/report.h"
#include "vsfix/studies/micron/protocol.h"
#include "vsfix/studies/plotting.h"
#include "vsfix/studies/statistics.h"

namespace vsfix::apps {

using namespace vsfix::studies;
namespace fs = std::filesystem;

int RunExperimentMicron(const ExperimentOptions& options) {
  MicronStudyConfig config = LoadMicronStudyFile(options.scenario, options.set);
  if (options.trials > 0) config.trials = options.trials;
  const fs::path out_dir = options.out.empty() ? fs::path("out/micron") : fs::path(options.out);
  if (!options.shard.empty()) {
    if (!options.record.empty()) {
      throw core::InputError("--record " + options.record +
                             ": not with --shard (record it in a run of its own)");
    }
    const auto [i, n] = ShardOfOptions(options.shard, options.out, options.json);
    const MicronStudy study = RunMicronStudy(config, false, i, n);
    const fs::path file = WriteMicronShard(out_dir, study, i, n, options.scenario, options.set);
    PrintShardWritten("micron", i, n, study.ran, study.wall_time_s, file);
    return kExitOk;
  }
  if (!options.record.empty() && fs::exists(options.record) &&
      !(fs::is_directory(options.record) && fs::is_empty(options.record))) {
    throw core::InputError("--record " + options.record +
                           ": exists and is not an empty folder (the recording would not start)");
  }
  return ReportMicronStudy(RunMicronStudy(config, !options.record.empty()), out_dir, options.json,
                           options.record);
}

int ReportMicronStudy(const MicronStudy& result, const fs::path& out_dir, const std::string& json,
                      const std::string& record) {
  const MicronStudyConfig& study = result.config;
  const std::vector<sim::MicronTask>& tasks = result.tasks;
  const std::vector<MicronJob>& jobs = result.jobs;
  const std::vector<sim::MicronTrialResult>& results = result.results;
  const auto& vision_stats = result.vision_stats;
  const int vision_trials = result.vision_trials;
  const double wall_s = result.wall_time_s;
  const double fit_rms = result.fit_rms_m, fit_max = result.fit_max_m;
  const double truth_curve_max = result.reference_max_m;
  const auto& kPaperMaxUm = MicronPaperMaxUm();

  // Table.
  core::Figures fig;
  std::cout << "Micron study (paper 003, Table I): " << study.trials << " trials per cell, "
            << jobs.size() << " closed-loop trials in " << std::fixed << std::setprecision(1)
            << wall_s << " s wall time\n";
  const sim::MicronOperatorVariability& v = study.participants;
  std::cout << "operators (docs/participants.md): " << v.people << " people (trial i: person i mod "
            << v.people << "), between-person CV x" << std::setprecision(2) << v.spread_scale
            << " (tremor " << v.tremor_rms_cv << ", drift " << v.drift_cv << ", visual delay "
            << v.visual_delay_cv << "), trial-to-trial CV x" << v.trial_scale << " (tremor "
            << v.trial_tremor_rms_cv << ", drift " << v.trial_drift_cv << "); median tremor "
            << std::setprecision(1) << study.trial.op.tremor_rms_m * 1e6 << " um/axis, delay "
            << study.trial.op.visual_delay_s * 1e3 << " ms\n";
  sim::MicronOperatorVariability person_only = v;
  person_only.trial_scale = 0.0;
  for (int p = 0; p < std::min(v.people, study.trials); ++p) {
    const sim::OperatorConfig o =
        sim::DrawMicronOperator(study.trial.op, person_only, study.seed, p);
    std::cout << "  person " << p << ": tremor " << o.tremor_rms_m * 1e6 << " um/axis, drift "
              << o.drift_velocity_rms_m_per_s * 1e6 << " um/s, delay " << o.visual_delay_s * 1e3
              << " ms\n";
  }
  std::cout << "vein fixture (task vein): B-spline fitted to " << study.vein_samples
            << " ground-truth samples with " << study.vein_sample_noise_m * 1e6
            << " um noise; fit vs true vein: RMS " << fit_rms * 1e6 << " um, max " << fit_max * 1e6
            << " um (also the error reference of both vein tasks)\n";
  if (study.vision) {
    std::cout << "vein fixture (task vein_vision): from the stereo microscope, video "
              << study.vision_config.camera_rate_hz << " Hz, vein spline "
              << study.vision_config.vein_rate_hz << " Hz with "
              << study.vision_config.vein_latency_s * 1e3
              << " ms latency, control 2 kHz (one graph), cameras registered from the tracked tip ("
              << RegistrationName(study.vision_config.registration)
              << "); task vein_gt: the fixture of task "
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
    const bool paper_task = IsMicronPaperTask(task);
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
  // 003's comparisons: ratios to hard and the two-tailed t-tests, beside the paper's ratios.
  std::cout << "\nmean max 3D over hard     unaided/hard      shelving/hard     soft/hard     "
               "hard vs unaided      hard vs shelving (003: p < .05)\n"
            << "task                      ours   paper      ours   paper      ours   paper   "
               "p Welch / paired     p Welch / paired\n";
  for (const MicronComparison& c : CompareMicronConditions(result)) {
    std::cout << std::left << std::setw(24) << c.task << std::right << std::setprecision(1);
    for (std::size_t k = 0; k < 3; ++k) {
      std::cout << std::setw(8) << c.ratio_to_hard[k] << std::setw(8) << c.paper_ratio_to_hard[k]
                << "  ";
      fig.Set(std::string("tasks.") + c.task + ".ratio_to_hard." +
                  sim::ConditionName(sim::kMicronConditions[k]),
              c.ratio_to_hard[k]);
    }
    std::ostringstream pu, ps;
    pu << std::setprecision(2) << std::defaultfloat << c.p_hard_vs_unaided << " / "
       << c.paired_p_hard_vs_unaided;
    ps << std::setprecision(2) << std::defaultfloat << c.p_hard_vs_shelving << " / "
       << c.paired_p_hard_vs_shelving;
    std::cout << std::left << " " << std::setw(21) << pu.str() << ps.str() << std::right << "\n"
              << std::fixed;
    const std::string key = "tasks." + c.task + ".";
    fig.Set(key + "p_hard_vs_unaided", c.p_hard_vs_unaided);
    fig.Set(key + "p_hard_vs_shelving", c.p_hard_vs_shelving);
    fig.Set(key + "paired_p_hard_vs_unaided", c.paired_p_hard_vs_unaided);
    fig.Set(key + "paired_p_hard_vs_shelving", c.paired_p_hard_vs_shelving);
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
    double calibration_px = 0.0;
    for (const MicronCalibration& c : result.calibrations) calibration_px += c.truth_rms_px;
    calibration_px /= std::max<std::size_t>(1, result.calibrations.size());
    const MicronCalibration& c0 = result.calibrations.front();
    std::cout << "registration (" << RegistrationName(study.vision_config.registration) << "): ";
    if (study.vision_config.calibration.empty()) {
      std::cout << "per session a " << study.vision_config.calibration_s
                << " s calibration motion (" << c0.correspondences << "/" << c0.frames
                << " frames with the tip in both images), DLT vs the true cameras ";
    } else {
      std::cout << "every session from the cameras of " << study.vision_config.calibration
                << " (vision.calibration: " << c0.correspondences
                << " correspondences, no motion filmed), vs the true cameras over the true vein ";
    }
    std::cout << calibration_px << " px RMS (mean of " << result.calibrations.size()
              << " sessions); during the trials vs the true cameras over the true vein: RMS "
              << all.camera_px.Rms() << " px, max " << all.camera_px.max << " px ("
              << all.registration_updates << " updates)\n";
    fig.Set("vein_vision.registration.method",
            std::string(RegistrationName(study.vision_config.registration)));
    fig.Set("vein_vision.registration.calibration_truth_rms_px", calibration_px);
    fig.Set("vein_vision.registration.camera_rms_px", all.camera_px.Rms());
    fig.Set("vein_vision.registration.camera_max_px", all.camera_px.max);
    fig.Set("vein_vision.registration.updates", all.registration_updates);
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
  if (!record.empty()) {
    const MicronRecording rec = RecordMicronVeinTrial(result, record);
    std::cout << "recorded " << rec.frames << " stereo frames of a hard-fixture "
              << "vein trial (max 3D error " << rec.max_3d_m * 1e6 << " um) to " << record << " in "
              << rec.wall_time_s << " s\n";
    fig.Set("record.frames", static_cast<std::int64_t>(rec.frames));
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
                          Csv(MicronTargetPolyline(task), "part,x_m,y_m"));
  }
  core::WriteFileAtomic(out_dir / "summary.csv",
                        Csv(summary_rows,
                            "task,condition,trial,rms_2d_m,rms_3d_m,max_2d_m,max_3d_m,"
                            "saturation_fraction"));
  const std::string plot_status = RunPlotScript("plot_micron.py", out_dir);
  std::cout << plot_status << "\n";
  if (!json.empty()) fig.WriteJson(json);
  return kExitOk;
}

}  // namespace vsfix::apps
