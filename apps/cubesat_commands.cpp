// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix run`, `vsfix replay` and `vsfix experiment cubesat`: the CubeSat scenario of paper 000.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <numbers>
#include <random>
#include <sstream>
#include <thread>

#include "commands.h"
#include "cubesat_graph.h"
#include "parallel_trials.h"
#include "plotting.h"
#include "study_report.h"
#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"
#include "vsfix/core/rate_transition.h"
#include "vsfix/core/report.h"
#include "vsfix/core/transform.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/servo/robot_state_buffer.h"

namespace vsfix::apps {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = 180.0 / std::numbers::pi;

double YawInImage(const core::Isometry3d& X) {
  return std::atan2(X.linear()(1, 0), X.linear()(0, 0));
}

}  // namespace

int RunCubesatRun(const CubesatRunOptions& options) {
  const CubesatScenario s = LoadCubesatScenarioFile(options.scenario, options.set);
  std::unique_ptr<datasets::DatasetWriter> writer;
  if (!options.record.empty()) {
    writer = std::make_unique<datasets::DatasetWriter>(options.record, CubesatDatasetInfo(s));
  }
  const CubesatRunResult r = RunCubesatTrial(s, writer.get());
  if (writer) writer->Close();
  const sim::TrialResult& t = r.trial;
  std::cout << std::fixed << std::setprecision(3) << "cubesat run: condition "
            << ToString(s.condition) << ", perturbation " << s.perturbation << ", seed " << s.seed
            << ", latency compensation " << (s.latency_compensation ? "on" : "off") << "\n";
  const sim::TeleopOperatorConfig who = CubesatParticipant(s);
  std::cout << "participant      " << s.seed << " (spread " << std::setprecision(2)
            << s.participant_spread << "): reaction " << who.reaction_latency_s << " s, hand "
            << std::setprecision(0) << who.hand_stiffness_n_per_m << " N/m, reach "
            << std::setprecision(3) << who.reach_mean_speed_m_per_s << " m/s, visual gain "
            << std::setprecision(2) << who.visual_gain_per_s << " /s\n"
            << std::setprecision(3) << "success          " << (t.success ? "yes" : "NO")
            << (t.timed_out ? " (timed out)" : "") << "\n"
            << "lateral error    " << t.lateral_error_m * 1e3 << " mm (tolerance 0.7 mm)\n"
            << "angular error    " << t.angular_error_rad * kDeg << " deg [long "
            << t.angle_error_rad.x() * kDeg << ", short " << t.angle_error_rad.y() * kDeg
            << ", yaw " << t.angle_error_rad.z() * kDeg << "]\n"
            << "completion time  " << t.completion_time_s << " s from 2 cm above (trial "
            << t.duration_s << " s)\n"
            << "operator force   mean " << t.force_mean_n << " N, peak " << t.force_peak_n
            << " N; torque mean " << t.torque_mean_nm << " N m\n"
            << "vision           " << r.frames << " frames, " << r.detections_ok
            << " target detections used, latency p50 " << Median(r.target_latency_s) * 1e3
            << " ms\n"
            << "sim speed        " << std::setprecision(1) << r.speed_x_realtime
            << "x real time (rendering + perception in the loop)\n";
  if (writer) std::cout << "recorded         " << options.record << "\n";
  core::Figures fig;
  fig.Set("success", t.success);
  fig.Set("lateral_error_m", t.lateral_error_m);
  fig.Set("angular_error_rad", t.angular_error_rad);
  fig.Set("completion_time_s", t.completion_time_s);
  fig.Set("duration_s", t.duration_s);
  fig.Set("force_mean_n", t.force_mean_n);
  fig.Set("force_peak_n", t.force_peak_n);
  fig.Set("torque_mean_nm", t.torque_mean_nm);
  fig.Set("frames", r.frames);
  fig.Set("detections", r.detections_ok);
  fig.Set("latency.target_p50_s", Median(r.target_latency_s));
  fig.Set("handover.max_wrench_step_n", r.max_wrench_step_n);
  fig.Set("sim_speed_x_realtime", r.speed_x_realtime);
  fig.Set("wall_time_s", r.wall_time_s);
  if (!options.json.empty()) fig.WriteJson(options.json);
  return t.success ? kExitOk : kExitFailed;
}

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void OnSigint(int) { g_interrupted = 1; }

const core::LiveNodeStats* FindNode(const core::LiveReport& r, const std::string& name) {
  for (const auto& n : r.nodes) {
    if (n.node == name) return &n;
  }
  return nullptr;
}

}  // namespace

int RunCubesatLiveCommand(const CubesatLiveCommandOptions& options) {
  const CubesatScenario s = LoadCubesatScenarioFile(options.scenario, options.set);
  std::unique_ptr<datasets::DatasetWriter> writer;
  if (!options.record.empty()) {
    writer = std::make_unique<datasets::DatasetWriter>(options.record, CubesatDatasetInfo(s));
  }
  const bool tty = isatty(fileno(stderr));
  g_interrupted = 0;
  struct sigaction sa {};
  sa.sa_handler = OnSigint;
  sigemptyset(&sa.sa_mask);
  struct sigaction previous {};
  sigaction(SIGINT, &sa, &previous);
  apps::CubesatLiveOptions lo;
  lo.duration_s = options.duration_s;
  lo.stop_requested = [] { return g_interrupted != 0; };
  int calls = 0;
  lo.on_status = [&](const CubesatLiveStatus& st, const core::LiveReport& rep) {
    // A terminal gets a line refreshed 4 times a second; a log (CI) one line a second.
    if (!tty && ++calls % 4 != 0) return;
    const auto rate = [&](const char* node) {
      const core::LiveNodeStats* n = FindNode(rep, node);
      return n ? n->achieved_rate_hz : 0.0;
    };
    std::uint64_t dropped = 0, overruns = 0;
    for (const auto& n : rep.nodes) {
      dropped += n.dropped_queued;
      overruns += n.overruns;
    }
    std::ostringstream line;
    line << std::fixed << std::setprecision(1) << "t " << rep.elapsed_s << " s  " << std::setw(7)
         << st.phase << "  beta_PB " << std::setprecision(2) << st.beta_pb << " beta_VS "
         << 1.0 - st.beta_pb << "  d " << std::setprecision(1) << st.d_m * 1e3 << " mm  height "
         << st.height_m * 1e3 << " mm  force " << std::setprecision(1) << st.hand_force_n
         << " N  plant " << std::setprecision(0) << rate("plant") << " Hz camera " << rate("camera")
         << " Hz detector " << rate("detector") << " Hz  dropped " << dropped << " overruns "
         << overruns;
    if (tty) {
      std::cerr << "\r" << line.str() << "\033[K" << std::flush;
    } else {
      std::cerr << line.str() << "\n";
    }
  };
  const CubesatLiveResult r = RunCubesatLive(s, writer.get(), lo);
  sigaction(SIGINT, &previous, nullptr);
  if (tty) std::cerr << "\n";
  if (writer) writer->Close();
  const sim::TrialResult& t = r.run.trial;
  std::cout << std::fixed << std::setprecision(2) << "cubesat live: condition "
            << ToString(s.condition) << ", perturbation " << s.perturbation << ", seed " << s.seed
            << "; " << r.report.elapsed_s << " s wall, "
            << (r.interrupted   ? "interrupted"
                : r.status.done ? (t.success ? "trial ended: mated" : "trial ended: NOT mated")
                                : "duration reached")
            << "\n"
            << "trial            " << (r.status.done ? t.duration_s : r.status.time_s)
            << " s simulated, phase " << r.status.phase << ", " << r.run.frames << " frames, "
            << r.run.detections_ok << " target detections used, latency p50 "
            << std::setprecision(1) << Median(r.run.target_latency_s) * 1e3 << " ms (real)\n";
  std::cout << std::left << std::setw(16) << "node" << std::right << std::setw(10) << "rate Hz"
            << std::setw(10) << "target" << std::setw(14) << "period err" << std::setw(10)
            << "p99 us" << std::setw(14) << "process p50" << std::setw(10) << "p99 us"
            << std::setw(10) << "overruns" << std::setw(9) << "dropped" << std::setw(13)
            << "overwritten\n";
  core::Figures fig;
  fig.Set("elapsed_s", r.report.elapsed_s);
  fig.Set("interrupted", r.interrupted);
  fig.Set("trial_done", r.status.done);
  fig.Set("success", t.success);
  fig.Set("duration_s", t.duration_s);
  fig.Set("frames", r.run.frames);
  fig.Set("detections", r.run.detections_ok);
  fig.Set("latency.target_p50_s", Median(r.run.target_latency_s));
  std::uint64_t dropped = 0;
  for (const core::LiveNodeStats& n : r.report.nodes) {
    std::cout << std::left << std::setw(16) << n.node << std::right << std::setprecision(1)
              << std::setw(10) << n.achieved_rate_hz << std::setw(10)
              << (n.period_s > 0 ? std::to_string(static_cast<int>(std::lround(1.0 / n.period_s)))
                                 : std::string("trig"))
              << std::setw(14) << n.period_error_p50_s * 1e6 << std::setw(10)
              << n.period_error_p99_s * 1e6 << std::setw(14) << n.process_p50_s * 1e6
              << std::setw(10) << n.process_p99_s * 1e6 << std::setw(10) << n.overruns
              << std::setw(9) << n.dropped_queued << std::setw(13) << n.overwritten << "\n";
    const std::string k = "nodes." + n.node + ".";
    fig.Set(k + "runs", static_cast<std::int64_t>(n.runs));
    fig.Set(k + "achieved_rate_hz", n.achieved_rate_hz);
    fig.Set(k + "period_error_p50_s", n.period_error_p50_s);
    fig.Set(k + "period_error_p99_s", n.period_error_p99_s);
    fig.Set(k + "process_p50_s", n.process_p50_s);
    fig.Set(k + "process_p99_s", n.process_p99_s);
    fig.Set(k + "overruns", static_cast<std::int64_t>(n.overruns));
    fig.Set(k + "dropped", static_cast<std::int64_t>(n.dropped_queued));
    fig.Set(k + "overwritten", static_cast<std::int64_t>(n.overwritten));
    dropped += n.dropped_queued;
  }
  fig.Set("dropped", static_cast<std::int64_t>(dropped));
  std::cout << "(period error = |start - scheduled start| of periodic nodes; process = time in "
               "Process(); dropped = pushed out of a full trigger queue; overwritten = a "
               "latest-value mailbox sampled slower than its producer)\n";
  if (writer) std::cout << "recorded         " << options.record << "\n";
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

int RunCubesatReplay(const CubesatReplayOptions& options) {
  const fs::path dir(options.dataset);
  const std::unique_ptr<datasets::Dataset> ds = datasets::OpenDataset(dir);
  const datasets::DatasetInfo& info = ds->info();
  if (ds->robot().empty()) {
    throw core::InputError(dir.string() +
                           "/robot.csv: no robot poses; replay needs X_WT to place the target in "
                           "the world");
  }
  if (info.cameras.empty() || !info.cameras[0].X_TC) {
    throw core::InputError(dir.string() + "/dataset.yaml: cameras[0] needs X_TC (in-hand camera)");
  }
  const datasets::CameraInfo& cam = info.cameras[0];
  const auto find_object = [&](const std::string& name) -> const datasets::ObjectInfo& {
    for (const auto& o : info.objects) {
      if (o.name == name) return o;
    }
    throw core::InputError(dir.string() + "/dataset.yaml: objects has no '" + name + "'");
  };
  const datasets::ObjectInfo& target = find_object("target");
  const datasets::ObjectInfo& subsystem = find_object("subsystem");
  // Tuning from the scenario's defaults; geometry from the dataset.
  CubesatScenario s = LoadCubesatScenarioFile(options.scenario, options.set);
  perception::SubsystemModel model = SubsystemModelOf(s.scene);
  model.X_CS_nominal = subsystem.X_WO_nominal;
  if (target.params.count("width_m")) model.connector.width_m = target.params.at("width_m");
  if (target.params.count("height_m")) model.connector.height_m = target.params.at("height_m");
  model.connector.Validate();
  const core::Isometry3d X_TC = *cam.X_TC;
  const core::Isometry3d X_WBp_twin = target.X_WO_nominal;

  // Ground truth by stamp.
  std::map<std::int64_t, core::Isometry3d> gt_X_CB;
  std::map<std::int64_t, double> gt_visible;
  for (const auto& g : ds->ground_truth()) {
    if (g.object == "target" && g.frame == cam.name) gt_X_CB[g.stamp.ns] = g.X_FO;
  }
  for (const auto& k : ds->keypoints()) {
    if (k.object == "target" && k.index == 100) gt_visible[k.stamp.ns] = k.u_px;
  }
  servo::RobotStateBuffer buffer(ds->robot().size() + 1);
  for (const auto& r : ds->robot()) {
    core::RobotState st;
    st.stamp = r.stamp;
    st.X_WT = r.X_WT;
    buffer.Push(st);
  }

  perception::ConnectorDetector detector(s.detector);
  perception::ConnectorTracker tracker(s.tracker);
  std::mt19937_64 latency_rng(info.seed * 7919 + 3);
  std::uniform_real_distribution<double> latency(s.latency_min_s, s.latency_max_s);
  bool subsystem_found = false;
  const core::Isometry3d F = FlipX();
  core::Isometry3d X_TpSp = F * X_TC * model.X_CS_nominal;
  const core::Isometry3d X_TpSp_nominal = X_TpSp;

  struct Arrival {
    core::Stamp at;
    core::TargetPose target;
  };
  std::vector<Arrival> arrivals;
  std::vector<std::vector<double>> frame_rows;
  std::vector<double> latencies;
  double sum_lat = 0, sum_yaw = 0, sum_lat65 = 0, sum_yaw65 = 0;
  int n_ok = 0, n_ok65 = 0, n_eligible = 0, n_detected_eligible = 0;
  const auto& frames = ds->frames();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const core::ImageFrame f = ds->LoadFrame(i);
    if (f.left.cols != cam.width_px || f.left.rows != cam.height_px) {
      throw core::InputError(dir.string() + "/" + frames[i].left_path + ": image is " +
                             std::to_string(f.left.cols) + "x" + std::to_string(f.left.rows) +
                             " but the intrinsics are for " + std::to_string(cam.width_px) + "x" +
                             std::to_string(cam.height_px));
    }
    cv::Mat gray = f.left;
    if (gray.channels() != 1) {
      throw core::InputError(dir.string() + "/" + frames[i].left_path + ": expected 8-bit grey");
    }
    if (!subsystem_found) {
      const perception::GraspedSubsystem g = detector.DetectGraspedSubsystem(gray, cam.K, model);
      if (g.status == core::DetectionStatus::kOk) {
        subsystem_found = true;
        X_TpSp = F * X_TC * g.X_CS;
      }
    }
    const std::optional<core::Isometry3d> X_WT = buffer.PoseAt(f.stamp);
    perception::DetectorContext ctx;
    ctx.K = cam.K;
    ctx.connector = model.connector;
    ctx.stamp = f.stamp;
    ctx.frame_index = f.index;
    if (X_WT) ctx.X_CB_expected = (*X_WT * X_TC).inverse() * X_WBp_twin;
    const perception::ConnectorDetection d = detector.Detect(gray, ctx);
    const double lat = latency(latency_rng);
    const double visible = gt_visible.count(f.stamp.ns) ? gt_visible[f.stamp.ns] : -1.0;
    if (visible >= 0.65) {
      ++n_eligible;
      if (d.status == core::DetectionStatus::kOk) ++n_detected_eligible;
    }
    double e_lat = -1, e_yaw = -1;
    if (d.status == core::DetectionStatus::kOk && gt_X_CB.count(f.stamp.ns)) {
      const core::Isometry3d& X_CB = gt_X_CB[f.stamp.ns];
      e_lat = (d.X_CB.translation() - X_CB.translation()).head<2>().norm();
      e_yaw = std::abs(std::remainder(YawInImage(d.X_CB) - YawInImage(X_CB), 2 * std::numbers::pi));
      sum_lat += e_lat * e_lat;
      sum_yaw += e_yaw * e_yaw;
      ++n_ok;
      if (visible >= 0.65) {
        sum_lat65 += e_lat * e_lat;
        sum_yaw65 += e_yaw * e_yaw;
        ++n_ok65;
      }
    }
    frame_rows.push_back({static_cast<double>(f.index), f.stamp.seconds(),
                          static_cast<double>(static_cast<int>(d.status)), visible,
                          d.visible_fraction, e_lat, e_yaw});
    if (X_WT) {
      const perception::TrackedConnector tc = tracker.Update(d, X_WBp_twin, *X_WT * X_TC);
      core::TargetPose t;
      t.stamp = f.stamp;
      t.valid = tc.valid;
      t.X_WB = tc.X_AB;
      arrivals.push_back({f.stamp + core::DurationFromSeconds(lat), t});
      if (d.status == core::DetectionStatus::kOk) latencies.push_back(lat);
    }
  }

  // Fixture evaluation at the robot rate: the target arrives latency after its image, is
  // low-passed at 1 kHz, and the multi-modal fixture acts on the recorded tool pose.
  const auto& robot = ds->robot();
  fixtures::TrajectoryFixtureConfig tc = s.trajectory;
  tc.X_WT_start = robot.front().X_WT * F;
  tc.X_WG = X_WBp_twin * X_TpSp_nominal.inverse();
  fixtures::MultiModalFixture fixture(tc, s.visual_servoing, s.arbitrator);
  const double dt = robot.size() > 1 ? (robot[1].stamp - robot[0].stamp).count() * 1e-9 : 1e-3;
  const double a = 1.0 - std::exp(-dt / s.target_lowpass_tau_s);
  std::size_t next_arrival = 0;
  core::TargetPose latest, filtered;
  bool primed = false;
  std::vector<std::vector<double>> wrench_rows;
  double max_force = 0.0;
  for (std::size_t k = 0; k < robot.size(); ++k) {
    while (next_arrival < arrivals.size() && arrivals[next_arrival].at <= robot[k].stamp) {
      latest = arrivals[next_arrival++].target;
    }
    if (!latest.valid) {
      filtered = latest;
      primed = false;
    } else {
      filtered = primed ? core::Blend(filtered, latest, a) : latest;
      primed = true;
    }
    fixtures::MultiModalInput in;
    in.X_WT = robot[k].X_WT * F;
    if (k > 0) {
      const double h = (robot[k].stamp - robot[k - 1].stamp).count() * 1e-9;
      in.V_WT_W.tail<3>() = (robot[k].X_WT.translation() - robot[k - 1].X_WT.translation()) / h;
      in.V_WT_W.head<3>() =
          core::LogSO3(robot[k].X_WT.linear() * robot[k - 1].X_WT.linear().transpose()) / h;
    }
    in.X_TS = X_TpSp;
    in.X_WB = filtered.X_WB;
    in.target_valid = filtered.valid;
    const fixtures::MultiModalOutput out = fixture.Update(in);
    const core::Vector6d w_T = core::TransformWrench(F, out.w_T);
    max_force = std::max(max_force, w_T.tail<3>().norm());
    if (k % 10 == 0) {
      wrench_rows.push_back({robot[k].stamp.seconds(), out.weights.beta_PB(3), out.d_m, w_T(3),
                             w_T(4), w_T(5), w_T(0), w_T(1), w_T(2)});
    }
  }

  const auto rms = [](double sum, int n) { return n ? std::sqrt(sum / n) : 0.0; };
  const double detected_fraction =
      n_eligible ? static_cast<double>(n_detected_eligible) / n_eligible : 0.0;
  std::cout << std::fixed << std::setprecision(3) << "replay " << dir.string() << ": "
            << frames.size() << " frames, " << robot.size() << " robot poses\n";
  std::cout << "per frame (every 10th; all in frames.csv):\n  frame   t s  status visible  "
               "lateral mm  yaw deg\n";
  for (std::size_t i = 0; i < frame_rows.size(); i += 10) {
    const auto& row = frame_rows[i];
    std::cout << "  " << std::setw(5) << static_cast<int>(row[0]) << std::setw(6)
              << std::setprecision(2) << row[1] << std::setw(8) << static_cast<int>(row[2])
              << std::setw(8) << row[3];
    std::ostringstream lat, yaw;
    lat << std::fixed << std::setprecision(3) << row[5] * 1e3;
    yaw << std::fixed << std::setprecision(3) << row[6] * kDeg;
    std::cout << std::setw(12) << (row[5] < 0 ? "-" : lat.str()) << std::setw(9)
              << (row[6] < 0 ? "-" : yaw.str()) << "\n";
  }
  std::cout << "connector pose vs ground truth (detections used, >= 65 % visible estimated):\n"
            << "  all:            lateral RMS " << rms(sum_lat, n_ok) * 1e3 << " mm, yaw RMS "
            << rms(sum_yaw, n_ok) * kDeg << " deg over " << n_ok << " frames\n"
            << "  >= 65 % visible: lateral RMS " << rms(sum_lat65, n_ok65) * 1e3 << " mm, yaw RMS "
            << rms(sum_yaw65, n_ok65) * kDeg << " deg over " << n_ok65
            << " frames (goal <= 0.2 mm, <= 0.3 deg)\n"
            << "  detected in " << std::setprecision(1) << detected_fraction * 100
            << " % of the frames >= 65 % visible; target latency p50 " << Median(latencies) * 1e3
            << " ms (modelled, compensated at the image stamp)\n"
            << "fixture wrench trace: peak force " << std::setprecision(2) << max_force
            << " N over " << wrench_rows.size() << " samples";
  const fs::path out_dir = options.out.empty() ? fs::path("out/replay") : fs::path(options.out);
  core::CreateOutputFolder(out_dir);
  core::WriteFileAtomic(out_dir / "frames.csv",
                        Csv(frame_rows,
                            "index,t_s,status,visible_true,visible_estimated,lateral_error_m,"
                            "yaw_error_rad"));
  core::WriteFileAtomic(out_dir / "wrench.csv",
                        Csv(wrench_rows, "t_s,beta_pb,d_m,fx_n,fy_n,fz_n,tx_nm,ty_nm,tz_nm"));
  std::cout << " (" << (out_dir / "wrench.csv").string() << ")\n";
  core::Figures fig;
  fig.Set("frames", static_cast<std::int64_t>(frames.size()));
  fig.Set("connector.detected_fraction", detected_fraction);
  fig.Set("connector.lateral_rms_m", rms(sum_lat, n_ok));
  fig.Set("connector.yaw_rms_rad", rms(sum_yaw, n_ok));
  fig.Set("connector.lateral_rms_m_visible65", rms(sum_lat65, n_ok65));
  fig.Set("connector.yaw_rms_rad_visible65", rms(sum_yaw65, n_ok65));
  fig.Set("connector.frames_used", n_ok);
  fig.Set("latency.target_p50_s", Median(latencies));
  fig.Set("fixture.peak_force_n", max_force);
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

namespace {

// 000 Table I and section V-D: repeated-measures ANOVA of Vision-Corrected vs Static Position
// (factor "scenario") x the 5 perturbations, participants = trials (each seed is one simulated
// participant in every cell, as in the paper's within-subject design), and Cohen's d.
struct PaperEffect {
  double F;
  int df2;  // with the paper's 9 participants
  const char* p;
};
struct PaperRow {
  const char* name;   // JSON key part
  const char* label;  // printed
  double sim::TrialResult::*value;
  PaperEffect scenario, perturbation, interaction;
  double cohens_d;
};
constexpr PaperRow kTableOne[] = {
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

template <typename Job>
void PrintTableOneBesideThePaper(const std::vector<Job>& jobs,
                                 const std::vector<CubesatRunResult>& results,
                                 std::size_t perturbations, int trials, core::Figures& fig) {
  constexpr std::size_t kVisionCorrected = 0, kStatic = 1;  // kCubesatConditions order
  if (trials < 2) {
    std::cout << "\n000 Table I (repeated-measures ANOVA) needs >= 2 trials per cell; run with "
                 "--trials 5 or more\n";
    return;
  }
  std::cout << "\n000 Table I beside ours: repeated-measures ANOVA, vision_corrected vs static x "
            << perturbations << " perturbations, " << trials
            << " simulated participants (paper: 9)\n"
            << std::left << std::setw(17) << "dependent" << std::setw(15) << "factor"
            << std::setw(18) << "paper F (df)" << std::setw(9) << "paper p" << std::setw(18)
            << "ours F (df)"
            << "ours p\n";
  for (const PaperRow& row : kTableOne) {
    // y[participant][scenario][perturbation]
    std::vector<std::vector<std::vector<double>>> y(
        static_cast<std::size_t>(trials),
        std::vector<std::vector<double>>(2, std::vector<double>(perturbations, 0.0)));
    for (std::size_t j = 0; j < jobs.size(); ++j) {
      const Job& job = jobs[j];
      if (job.ablation_off || (job.condition != kVisionCorrected && job.condition != kStatic)) {
        continue;
      }
      y[static_cast<std::size_t>(job.trial)][job.condition == kStatic ? 1 : 0][job.perturbation] =
          results[j].trial.*row.value;
    }
    const RepeatedMeasuresAnova r = TwoWayRepeatedMeasuresAnova(y);
    const struct {
      const char* key;
      const char* label;
      const AnovaEffect& ours;
      const PaperEffect& paper;
    } effects[] = {{"scenario", "scenario", r.a, row.scenario},
                   {"perturbation", "perturbation", r.b, row.perturbation},
                   {"interaction", "scen. x pert.", r.ab, row.interaction}};
    for (const auto& e : effects) {
      std::ostringstream paper_f, ours_f, ours_p;
      paper_f << std::fixed << std::setprecision(2) << e.paper.F << " (" << e.ours.df1 << ", "
              << e.paper.df2 << ")";
      ours_f << std::fixed << std::setprecision(2) << e.ours.F << " (" << e.ours.df1 << ", "
             << e.ours.df2 << ")";
      ours_p << std::setprecision(2) << e.ours.p;
      std::cout << std::left << std::setw(17) << (&e == effects ? row.label : "") << std::setw(15)
                << e.label << std::setw(18) << paper_f.str() << std::setw(9) << e.paper.p
                << std::setw(18) << ours_f.str() << ours_p.str() << "\n";
      const std::string key = std::string("anova.") + row.name + "." + e.key + ".";
      fig.Set(key + "F", e.ours.F);
      fig.Set(key + "p", e.ours.p);
      fig.Set(key + "df1", e.ours.df1);
      fig.Set(key + "df2", e.ours.df2);
    }
    // Cohen's d of static - vision_corrected on each participant's mean over the perturbations.
    std::vector<double> vc, st;
    for (const auto& person : y) {
      vc.push_back(Mean(person[0]));
      st.push_back(Mean(person[1]));
    }
    const double d = PairedCohensD(st, vc);
    fig.Set(std::string("cohens_d.") + row.name, d);
    std::ostringstream paper_d, ours_d;
    paper_d << std::fixed << std::setprecision(2) << row.cohens_d;
    ours_d << std::fixed << std::setprecision(2) << d;
    std::cout << std::left << std::setw(17) << "" << std::setw(15) << "Cohen's d" << std::setw(27)
              << paper_d.str() << std::setw(18) << ours_d.str()
              << "(paired d_z, static - vision_corrected)\n";
  }
  std::cout << std::right;
}

}  // namespace

int RunExperimentCubesat(const ExperimentOptions& options) {
  CubesatScenario base = LoadCubesatScenarioFile(options.scenario, options.set);
  if (options.trials > 0) base.trials = options.trials;
  const fs::path out_dir = options.out.empty() ? fs::path("out/cubesat") : fs::path(options.out);
  const auto& perturbations = CubesatPerturbations();
  struct Job {
    std::size_t condition, perturbation;
    int trial;
    bool ablation_off = false;  // extra: vision_corrected with compensation off
  };
  std::vector<Job> jobs;
  constexpr std::size_t kConditions = std::size(kCubesatConditions);
  for (std::size_t c = 0; c < kConditions; ++c) {
    for (std::size_t p = 0; p < perturbations.size(); ++p) {
      for (int i = 0; i < base.trials; ++i) jobs.push_back({c, p, i});
    }
  }
  jobs.push_back({0, 1, 0, true});  // ablation: front, trial 0, compensation off
  std::vector<CubesatRunResult> results(jobs.size());
  const double wall_s = RunTrialsInParallel(
      jobs.size(), base.threads, "cubesat",
      [&](std::size_t j) {
        CubesatScenario s = base;
        s.condition = kCubesatConditions[jobs[j].condition];
        s.perturbation = perturbations[jobs[j].perturbation].name;
        s.seed = base.seed + static_cast<std::uint64_t>(jobs[j].trial);
        s.latency_compensation = !jobs[j].ablation_off;
        s.Finalize();
        results[j] = RunCubesatTrial(s);
        results[j].trace.shrink_to_fit();
      },
      5);

  core::Figures fig;
  double sim_s = 0.0;
  for (const auto& r : results) sim_s += r.trial.duration_s;
  std::cout << std::fixed << std::setprecision(1)
            << "CubeSat study (paper 000 section V): " << base.trials << " trials per cell, "
            << jobs.size() << " closed-loop trials (" << sim_s << " s simulated) in " << wall_s
            << " s wall time\n"
            << "Operator force/torque = the simulated hand on the haptic device; our coupling "
               "reflects alpha = "
            << std::setprecision(2) << base.loop.coupling.force_feedback_scale
            << " of the fixture force (000 eq. 3), so the paper's ~20 N static/5 mm shows as ~"
            << std::setprecision(0)
            << base.loop.coupling.force_feedback_scale * base.visual_servoing.stiffness_n_per_m *
                   0.005
            << " N here.\n\n";
  std::cout << std::left << std::setw(18) << "condition" << std::setw(9) << "pert" << std::right
            << std::setw(8) << "success" << std::setw(12) << "compl. s" << std::setw(14)
            << "force mean N" << std::setw(13) << "force peak N" << std::setw(16)
            << "torque mean Nm" << std::setw(12) << "paper force"
            << "\n";
  std::vector<std::vector<double>> summary_rows;
  double handover_step = 0.0;
  // visp_servo is printed beside vision_corrected, the condition it replaces the VS fixture of.
  constexpr std::size_t kTableOrder[] = {0, 3, 1, 2};
  static_assert(std::size(kTableOrder) == kConditions);
  for (const std::size_t c : kTableOrder) {
    for (std::size_t p = 0; p < perturbations.size(); ++p) {
      std::vector<double> succ, compl_s, fmean, fpeak, tmean;
      for (std::size_t j = 0; j < jobs.size(); ++j) {
        if (jobs[j].ablation_off || jobs[j].condition != c || jobs[j].perturbation != p) continue;
        const sim::TrialResult& t = results[j].trial;
        succ.push_back(t.success ? 1.0 : 0.0);
        compl_s.push_back(t.completion_time_s);
        fmean.push_back(t.force_mean_n);
        fpeak.push_back(t.force_peak_n);
        tmean.push_back(t.torque_mean_nm);
        if (c == 0) handover_step = std::max(handover_step, results[j].max_wrench_step_n);
        summary_rows.push_back({static_cast<double>(c), static_cast<double>(p),
                                static_cast<double>(jobs[j].trial), succ.back(), compl_s.back(),
                                fmean.back(), fpeak.back(), tmean.back()});
      }
      const std::string cond = ToString(kCubesatConditions[c]);
      const std::string key = "conditions." + cond + "." + perturbations[p].name + ".";
      fig.Set(key + "success_rate", Mean(succ));
      fig.Set(key + "completion_time_s", Mean(compl_s));
      fig.Set(key + "completion_time_ci95_s", Ci95(compl_s));
      fig.Set(key + "force_mean_n", Mean(fmean));
      fig.Set(key + "force_mean_ci95_n", Ci95(fmean));
      fig.Set(key + "force_peak_n", Mean(fpeak));
      fig.Set(key + "torque_mean_nm", Mean(tmean));
      const bool paper_cell = c == 1 && (p == 1 || p == 2);
      std::cout << std::left << std::setw(18) << (p == 0 ? cond : "") << std::setw(9)
                << perturbations[p].name << std::right << std::setprecision(0) << std::setw(7)
                << Mean(succ) * 100 << "%" << std::setprecision(2) << std::setw(12) << Mean(compl_s)
                << std::setw(14) << Mean(fmean) << std::setw(13) << Mean(fpeak) << std::setw(16)
                << std::setprecision(3) << Mean(tmean) << std::setw(12)
                << (paper_cell ? "~20 N" : "") << "\n";
    }
  }
  PrintTableOneBesideThePaper(jobs, results, perturbations.size(), base.trials, fig);
  std::cout << "visp_servo = vision_corrected with the VS fixture replaced by vpServo IBVS on the "
               "connector's 4 corners (servo::VispServoFixture). Its Update allocates on every "
               "call (182 heap allocations per call measured with ViSP 3.5, "
               "tests/servo/visp_servo_fixture_test.cpp), so that condition's 1 kHz tick is not "
               "allocation-free.\n";
  // Ablation: front, vision_corrected, trial 0, compensation on vs off.
  std::size_t j_on = 0;
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    if (!jobs[j].ablation_off && jobs[j].condition == 0 && jobs[j].perturbation == 1 &&
        jobs[j].trial == 0) {
      j_on = j;
    }
  }
  const TargetStability on = MeasureStability(results[j_on]);
  const TargetStability off = MeasureStability(results.back());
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
  fig.Set("wall_time_s", wall_s);
  fig.Set("sim_speed_x_realtime", wall_s > 0 ? sim_s / wall_s / base.threads : 0.0);

  core::CreateOutputFolder(out_dir);
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    if (jobs[j].ablation_off || jobs[j].trial != 0 || jobs[j].perturbation != 1) continue;
    std::vector<std::vector<double>> rows;
    for (const sim::TraceSample& t : results[j].trial.trace) {
      rows.push_back(
          {t.time_s, t.f_hand_I.norm(), t.torque_hand_nm, t.height_m, t.lateral_error_m});
    }
    core::WriteFileAtomic(
        out_dir /
            ("force_" + std::string(ToString(kCubesatConditions[jobs[j].condition])) + ".csv"),
        Csv(rows, "t_s,force_n,torque_nm,height_m,lateral_error_m"));
  }
  core::WriteFileAtomic(out_dir / "summary.csv",
                        Csv(summary_rows,
                            "condition,perturbation,trial,success,completion_time_s,force_mean_n,"
                            "force_peak_n,torque_mean_nm"));
  std::cout << RunPlotScript("plot_cubesat.py", out_dir) << "\n";
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

}  // namespace vsfix::apps
