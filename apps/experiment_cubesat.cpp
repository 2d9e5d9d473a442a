// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix experiment cubesat`: paper 000's protocol (studies/cubesat/protocol), printed beside the
// paper's Table I, with the traces and plots written.
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <numbers>
#include <sstream>

#include "commands.h"
#include "experiment_shard.h"
#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"
#include "vsfix/core/report.h"
#include "vsfix/studies/cubesat/protocol.h"
#include "vsfix/studies/plotting.h"

namespace vsfix::apps {

using namespace vsfix::studies;

namespace {

namespace fs = std::filesystem;
constexpr double kDeg = 180.0 / std::numbers::pi;

void PrintTableOneBesideThePaper(const CubesatStudy& study, core::Figures& fig) {
  const std::vector<TableOneResult> rows = CubesatTableOne(study);
  if (rows.empty()) {
    std::cout << "\n000 Table I (repeated-measures ANOVA) needs >= 2 trials per cell; run with "
                 "--trials 5 or more\n";
    return;
  }
  std::cout << "\n000 Table I beside ours: repeated-measures ANOVA, vision_corrected vs static x "
            << CubesatPerturbations().size() << " perturbations, " << study.base.trials
            << " simulated participants (paper: 9)\n"
            << std::left << std::setw(17) << "dependent" << std::setw(15) << "factor"
            << std::setw(18) << "paper F (df)" << std::setw(9) << "paper p" << std::setw(18)
            << "ours F (df)" << std::setw(10) << "ours p"
            << "as paper (p < .05 or not)\n";
  int as_paper = 0, effects_total = 0;
  for (const TableOneResult& r : rows) {
    const PaperTableOneRow& row = *r.row;
    const struct {
      const char* key;
      const char* label;
      const AnovaEffect& ours;
      const PaperEffect& paper;
    } effects[] = {{"scenario", "scenario", r.ours.a, row.scenario},
                   {"perturbation", "perturbation", r.ours.b, row.perturbation},
                   {"interaction", "scen. x pert.", r.ours.ab, row.interaction}};
    for (const auto& e : effects) {
      std::ostringstream paper_f, ours_f, ours_p;
      paper_f << std::fixed << std::setprecision(2) << e.paper.F << " (" << e.ours.df1 << ", "
              << e.paper.df2 << ")";
      ours_f << std::fixed << std::setprecision(2) << e.ours.F << " (" << e.ours.df1 << ", "
             << e.ours.df2 << ")";
      ours_p << std::setprecision(2) << e.ours.p;
      // The paper reports p as a bound ("< .05", "< .001", "> .05"): significant when it is "<".
      const bool paper_significant = e.paper.p[0] == '<';
      const bool ours_significant = e.ours.p < 0.05;
      const bool same = paper_significant == ours_significant;
      as_paper += same ? 1 : 0;
      ++effects_total;
      std::cout << std::left << std::setw(17) << (&e == effects ? row.label : "") << std::setw(15)
                << e.label << std::setw(18) << paper_f.str() << std::setw(9) << e.paper.p
                << std::setw(18) << ours_f.str() << std::setw(10) << ours_p.str()
                << (same ? "yes" : "no") << "\n";
      const std::string key = std::string("anova.") + row.name + "." + e.key + ".";
      fig.Set(key + "F", e.ours.F);
      fig.Set(key + "p", e.ours.p);
      fig.Set(key + "df1", e.ours.df1);
      fig.Set(key + "df2", e.ours.df2);
    }
    fig.Set(std::string("cohens_d.") + row.name, r.cohens_d);
    std::ostringstream paper_d, ours_d;
    paper_d << std::fixed << std::setprecision(2) << row.cohens_d;
    ours_d << std::fixed << std::setprecision(2) << r.cohens_d;
    std::cout << std::left << std::setw(17) << "" << std::setw(15) << "Cohen's d" << std::setw(27)
              << paper_d.str() << std::setw(18) << ours_d.str()
              << "(paired d_z, static - vision_corrected)\n";
  }
  std::cout << "effects with the paper's significance at .05: " << as_paper << " of "
            << effects_total << "\n"
            << std::right;
  fig.Set("anova.effects_as_paper", as_paper);
}

}  // namespace

int RunExperimentCubesat(const ExperimentOptions& options) {
  if (options.compare_arbitration) {
    if (!options.shard.empty()) {
      throw core::InputError("--shard: not with --compare-arbitration (000's protocol only)");
    }
    return RunArbitrationComparison(options);
  }
  CubesatScenario base = LoadCubesatScenarioFile(options.scenario, options.set);
  if (options.trials > 0) base.trials = options.trials;
  const fs::path out_dir = options.out.empty() ? fs::path("out/cubesat") : fs::path(options.out);
  if (!options.shard.empty()) {
    const auto [i, n] = ShardOfOptions(options.shard, options.out, options.json);
    const CubesatStudy study = RunCubesatStudy(base, i, n);
    const fs::path file = WriteCubesatShard(out_dir, study, i, n, options.scenario, options.set);
    PrintShardWritten("cubesat", i, n, study.ran, study.wall_time_s, file);
    return kExitOk;
  }
  return ReportCubesatStudy(RunCubesatStudy(base), out_dir, options.json);
}

int ReportCubesatStudy(const CubesatStudy& study, const fs::path& out_dir,
                       const std::string& json) {
  const CubesatScenario& base = study.base;
  const auto& perturbations = CubesatPerturbations();

  core::Figures fig;
  std::cout << std::fixed << std::setprecision(1)
            << "CubeSat study (paper 000 section V): " << base.trials << " trials per cell, "
            << study.jobs.size() << " closed-loop trials (" << study.simulated_s
            << " s simulated) in " << study.wall_time_s << " s wall time\n"
            << "Operator force/torque = the simulated hand on the haptic device; our coupling "
               "reflects alpha = "
            << std::setprecision(2) << base.loop.coupling.force_feedback_scale
            << " of the fixture force (000 eq. 3), so the paper's ~20 N static/5 mm shows as ~"
            << std::setprecision(0)
            << base.loop.coupling.force_feedback_scale * base.visual_servoing.stiffness_n_per_m *
                   0.005
            << " N here.\n";
  const sim::ParticipantVariability& v = base.participants;
  std::cout << std::setprecision(2) << "Participants (docs/participants.md): between-person CV x"
            << v.spread_scale << " (latency " << v.reaction_latency_cv << ", hand stiffness "
            << v.hand_stiffness_cv << ", damping " << v.hand_damping_cv << ", reach speed "
            << v.reach_speed_cv << ", visual gain " << v.visual_gain_cv << ", push "
            << v.push_rate_cv << "), trial-to-trial CV x" << v.trial_scale << " (latency "
            << v.trial_reaction_latency_cv << ", reach speed " << v.trial_reach_speed_cv
            << ", visual gain " << v.trial_visual_gain_cv
            << "), practice a = " << v.practice_exponent << " after " << v.familiarization_trials
            << " familiarization trials, in 000 Fig. 8's block order\n\n";
  std::cout << std::left << std::setw(18) << "condition" << std::setw(9) << "pert" << std::right
            << std::setw(8) << "success" << std::setw(12) << "compl. s" << std::setw(14)
            << "force mean N" << std::setw(13) << "force peak N" << std::setw(16)
            << "torque mean Nm" << std::setw(12) << "paper force"
            << "\n";
  for (const CubesatCell& cell : CubesatCells(study)) {
    const std::size_t c = cell.condition, p = cell.perturbation;
    const std::string cond = ToString(kCubesatConditions[c]);
    const std::string key = "conditions." + cond + "." + perturbations[p].name + ".";
    fig.Set(key + "success_rate", Mean(cell.success));
    fig.Set(key + "completion_time_s", Mean(cell.completion_time_s));
    fig.Set(key + "completion_time_ci95_s", Ci95(cell.completion_time_s));
    fig.Set(key + "force_mean_n", Mean(cell.force_mean_n));
    fig.Set(key + "force_mean_ci95_n", Ci95(cell.force_mean_n));
    fig.Set(key + "force_peak_n", Mean(cell.force_peak_n));
    fig.Set(key + "torque_mean_nm", Mean(cell.torque_mean_nm));
    const bool paper_cell = c == 1 && (p == 1 || p == 2);
    std::cout << std::left << std::setw(18) << (p == 0 ? cond : "") << std::setw(9)
              << perturbations[p].name << std::right << std::setprecision(0) << std::setw(7)
              << Mean(cell.success) * 100 << "%" << std::setprecision(2) << std::setw(12)
              << Mean(cell.completion_time_s) << std::setw(14) << Mean(cell.force_mean_n)
              << std::setw(13) << Mean(cell.force_peak_n) << std::setw(16) << std::setprecision(3)
              << Mean(cell.torque_mean_nm) << std::setw(12) << (paper_cell ? "~20 N" : "") << "\n";
  }
  PrintTableOneBesideThePaper(study, fig);
  std::cout << "visp_servo = vision_corrected with the VS fixture replaced by vpServo IBVS on the "
               "connector's 4 corners (servo::VispServoFixture). Its Update allocates on every "
               "call (182 heap allocations per call measured with ViSP 3.5, "
               "tests/servo/visp_servo_fixture_test.cpp), so that condition's 1 kHz tick is not "
               "allocation-free.\n";
  const CubesatAblation ablation = CubesatLatencyAblation(study);
  const TargetStability& on = ablation.on;
  const TargetStability& off = ablation.off;
  const double handover_step = CubesatHandoverStep(study);
  std::cout << "\nlatency ablation (vision_corrected, front, seed " << base.seed
            << "; while the visual-servoing fixture acts):\n"
            << std::setprecision(3) << "  compensation on : world target std "
            << on.target_lateral_std_m * 1e3 << " mm, p2p " << on.target_lateral_p2p_m * 1e3
            << " mm, yaw std " << on.target_yaw_std_rad * kDeg << " deg, fixture force std "
            << on.fixture_force_std_n << " N\n"
            << "  compensation off: world target std " << off.target_lateral_std_m * 1e3
            << " mm, p2p " << off.target_lateral_p2p_m * 1e3 << " mm, yaw std "
            << off.target_yaw_std_rad * kDeg << " deg, fixture force std "
            << off.fixture_force_std_n << " N\n"
            << "hand-over: largest per-tick fixture force step " << handover_step
            << " N (vision_corrected trials)\n";
  for (const auto& [name, st] : {std::pair{"on", on}, std::pair{"off", off}}) {
    const std::string k = std::string("ablation.compensation_") + name + ".";
    fig.Set(k + "target_lateral_std_m", st.target_lateral_std_m);
    fig.Set(k + "target_lateral_p2p_m", st.target_lateral_p2p_m);
    fig.Set(k + "target_yaw_std_rad", st.target_yaw_std_rad);
    fig.Set(k + "fixture_force_std_n", st.fixture_force_std_n);
  }
  fig.Set("handover.max_wrench_step_n", handover_step);
  fig.Set("trials", base.trials);
  fig.Set("wall_time_s", study.wall_time_s);
  fig.Set("sim_speed_x_realtime",
          study.wall_time_s > 0 ? study.simulated_s / study.wall_time_s / base.threads : 0.0);

  core::CreateOutputFolder(out_dir);
  std::vector<std::vector<double>> summary_rows;
  for (std::size_t j = 0; j < study.jobs.size(); ++j) {
    const CubesatJob& job = study.jobs[j];
    if (job.ablation_off) continue;
    const sim::TrialResult& t = study.results[j].trial;
    summary_rows.push_back({static_cast<double>(job.condition),
                            static_cast<double>(job.perturbation), static_cast<double>(job.trial),
                            t.success ? 1.0 : 0.0, t.completion_time_s, t.force_mean_n,
                            t.force_peak_n, t.torque_mean_nm});
    if (!HasCubesatForceTrace(job)) continue;
    std::vector<std::vector<double>> rows;
    for (const sim::TraceSample& s : t.trace) {
      rows.push_back(
          {s.time_s, s.f_hand_I.norm(), s.torque_hand_nm, s.height_m, s.lateral_error_m});
    }
    core::WriteFileAtomic(
        out_dir / ("force_" + std::string(ToString(kCubesatConditions[job.condition])) + ".csv"),
        Csv(rows, "t_s,force_n,torque_nm,height_m,lateral_error_m"));
  }
  core::WriteFileAtomic(out_dir / "summary.csv",
                        Csv(summary_rows,
                            "condition,perturbation,trial,success,completion_time_s,force_mean_n,"
                            "force_peak_n,torque_mean_nm"));
  std::cout << RunPlotScript("plot_cubesat.py", out_dir) << "\n";
  if (!json.empty()) fig.WriteJson(json);
  return kExitOk;
}

}  // namespace vsfix::apps
