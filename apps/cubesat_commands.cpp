// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix run` and `vsfix live`: one CubeSat trial of paper 000 (studies/cubesat), printed.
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
#include <optional>
#include <random>
#include <sstream>
#include <thread>

#include "commands.h"
#include "cubesat_report.h"
#include "live_report.h"
#include "stop_signal.h"
#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"
#include "vsfix/core/rate_transition.h"
#include "vsfix/core/report.h"
#include "vsfix/core/transform.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/perception/camera_source.h"
#include "vsfix/studies/cubesat/display.h"
#include "vsfix/studies/cubesat/graph.h"
#include "vsfix/studies/cubesat/replay.h"
#include "vsfix/studies/statistics.h"

namespace vsfix::apps {
namespace {

using namespace vsfix::studies;

namespace fs = std::filesystem;
constexpr double kDeg = 180.0 / std::numbers::pi;

}  // namespace

int RunCubesatRun(const CubesatRunOptions& options) {
  const CubesatScenario s = LoadCubesatScenarioFile(options.scenario, options.set);
  std::unique_ptr<datasets::DatasetWriter> writer;
  if (!options.record.empty()) {
    writer = std::make_unique<datasets::DatasetWriter>(
        options.record, CubesatDatasetInfo(s),
        datasets::ParseImageFormat(options.record_images, "--record-images"));
  }
  CubesatRunResult r;
  try {
    r = RunCubesatTrial(s, writer.get(), [] { return StopRequested(); });
  } catch (const core::Interrupted& e) {
    if (!writer) throw;
    // The recording keeps the rows written so far and no recording.complete: `vsfix validate`
    // reports it as cut short, which it is.
    throw core::Interrupted(std::string(e.what()) + "; " + options.record +
                            " holds the rows so far, without recording.complete");
  }
  if (writer) writer->Close();
  const sim::TrialResult& t = r.trial;
  std::cout << std::fixed << std::setprecision(3) << "cubesat run: condition "
            << ToString(s.condition) << ", perturbation " << s.perturbation << ", seed " << s.seed
            << ", latency compensation " << (s.latency_compensation ? "on" : "off") << "\n";
  const sim::TeleopOperatorConfig who = CubesatParticipant(s);
  std::cout << "participant      " << s.seed << " (session trial " << s.session_trial
            << ", spread x" << std::setprecision(2) << s.participants.spread_scale << "): reaction "
            << who.reaction_latency_s << " s, hand " << std::setprecision(0)
            << who.hand_stiffness_n_per_m << " N/m, reach " << std::setprecision(3)
            << who.reach_mean_speed_m_per_s << " m/s, visual gain " << std::setprecision(2)
            << who.visual_gain_per_s << " /s, damping " << std::setprecision(1)
            << who.hand_damping_n_s_per_m << " N s/m, push " << who.push_rate_n_per_s << " N/s\n"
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
  ReportCubesatWrenchAndFaults(s, r.wrench, r.faults, std::cout, fig);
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

// `vsfix live --source DIR`: the recording as the live camera and robot source.
int RunLiveFromSource(const CubesatLiveCommandOptions& options) {
  if (!options.record.empty()) {
    throw core::InputError("--record " + options.record +
                           ": not with --source (the source is a recording already)");
  }
  const std::string dir = LiveSourcePath(options.source);
  const std::unique_ptr<datasets::Dataset> ds = datasets::OpenDataset(dir);
  if (ds->info().scenario != "cubesat") {
    throw core::InputError(dir + "/dataset.yaml: scenario '" + ds->info().scenario +
                           "': live --source plays CubeSat recordings (scenario: cubesat)");
  }
  const CubesatScenario tuning = LoadCubesatScenarioFile(options.scenario, options.set);
  std::unique_ptr<CubesatDisplay> display;
  if (options.display) {
    display = std::make_unique<CubesatDisplay>(CubesatReplayScenario(*ds, dir, tuning),
                                               "vsfix live --source " + options.source);
  }
  const bool tty = isatty(fileno(stderr));
  const StopSignalScope stop({SIGINT});
  CubesatSourceLiveOptions lo;
  lo.duration_s = options.duration_s;
  if (display) lo.on_frame = [&](const CubesatDisplayFrame& f) { display->Show(f); };
  lo.stop_requested = [] { return StopRequested(); };
  int calls = 0;
  lo.on_status = [&](const CubesatSourceStatus& st, const core::LiveReport& rep) {
    std::ostringstream line;
    line << std::fixed << std::setprecision(1) << "t " << rep.elapsed_s << " s  played "
         << st.time_s << " s  beta_PB " << std::setprecision(2) << st.beta_pb << " beta_VS "
         << 1.0 - st.beta_pb << "  d " << std::setprecision(1) << st.d_m * 1e3
         << " mm  fixture force " << st.force_n << " N  target "
         << (st.target_valid ? "valid" : "none") << "  robot " << std::setprecision(0)
         << LiveRate(rep, "robot") << " Hz detector " << LiveRate(rep, "detector") << " Hz";
    PrintStatusLine(tty, calls, line.str());
  };
  const CubesatSourceLiveResult r = RunCubesatLiveFromDataset(*ds, dir, tuning, lo);
  if (tty) std::cerr << "\n";
  const CubesatReplayResult& p = r.replay;
  std::cout << std::fixed << std::setprecision(2) << "cubesat live from " << options.source
            << ": condition " << ToString(p.condition) << "; " << r.report.elapsed_s << " s wall, "
            << (r.interrupted   ? "interrupted"
                : r.status.done ? "recording ended"
                                : "duration reached")
            << "\n"
            << "played           " << p.recording_s << " s, " << p.frames_sent << " of " << p.frames
            << " frames, " << p.lateral_m.count << " detections with ground truth (lateral RMS "
            << std::setprecision(3) << p.lateral_m.Rms() * 1e3 << " mm), target latency p50 "
            << std::setprecision(1) << Median(p.target_latency_s) * 1e3
            << " ms (real), fixture peak force " << std::setprecision(2) << p.max_force_n << " N\n";
  core::Figures fig;
  fig.Set("elapsed_s", r.report.elapsed_s);
  fig.Set("interrupted", r.interrupted);
  fig.Set("recording_done", r.status.done);
  fig.Set("played_s", p.recording_s);
  fig.Set("frames", static_cast<std::int64_t>(p.frames_sent));
  fig.Set("detections", static_cast<std::int64_t>(p.detections.size()));
  fig.Set("connector.lateral_rms_m", p.lateral_m.Rms());
  fig.Set("latency.target_p50_s", Median(p.target_latency_s));
  fig.Set("fixture.peak_force_n", p.max_force_n);
  ReportCubesatWrenchAndFaults(tuning, p.wrench, p.faults, std::cout, fig);
  PrintLiveNodes(r.report, fig);
  if (display && !options.screenshot.empty()) {
    display->Screenshot(options.screenshot);
    std::cout << "screenshot       " << options.screenshot << "\n";
  }
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

void CheckDisplayOptions(const CubesatLiveCommandOptions& options) {
  if (!options.screenshot.empty() && !options.display) {
    throw core::InputError("--screenshot " + options.screenshot + ": only with --display");
  }
}

}  // namespace

std::string LiveSourcePath(const std::string& source) {
  if (source.rfind("dataset:", 0) == 0) return source.substr(8);
  if (perception::IsCameraSourceSpec(source)) return perception::ParseCameraSourceSpec(source).path;
  return source;
}

int RunCubesatLiveCommand(const CubesatLiveCommandOptions& options) {
  if (!options.role.empty()) return RunCubesatSplitCommand(options);
  if (options.domain != 0) throw core::InputError("--domain: only with --role");
  CheckDisplayOptions(options);
  const bool camera = perception::IsCameraSourceSpec(options.source);
  if (options.fps > 0 && !camera) {
    throw core::InputError("--fps: only with a video or an image sequence as --source");
  }
  if (!options.source.empty() && !camera) return RunLiveFromSource(options);
  const CubesatScenario s = LoadCubesatScenarioFile(options.scenario, options.set);
  std::unique_ptr<datasets::DatasetWriter> writer;
  if (camera && !options.record.empty()) {
    throw core::InputError("--record " + options.record + ": not with the camera " +
                           options.source + " (only the simulator's renders are recorded)");
  }
  if (!options.record.empty()) {
    writer = std::make_unique<datasets::DatasetWriter>(
        options.record, CubesatDatasetInfo(s),
        datasets::ParseImageFormat(options.record_images, "--record-images"));
  }
  const bool tty = isatty(fileno(stderr));
  std::optional<StopSignalScope> stop;
  stop.emplace(std::initializer_list<int>{SIGINT});
  std::unique_ptr<CubesatDisplay> display;
  if (options.display) display = std::make_unique<CubesatDisplay>(s, "vsfix live");
  apps::CubesatLiveOptions lo;
  lo.duration_s = options.duration_s;
  if (display) lo.on_frame = [&](const CubesatDisplayFrame& f) { display->Show(f); };
  if (camera) {
    const perception::CameraSourceSpec spec = perception::ParseCameraSourceSpec(options.source);
    perception::CameraSourceOptions co;
    co.fps = options.fps;
    lo.open_camera = [spec, co](const core::SteadyClock& clock) {
      return perception::OpenCameraSource(spec, clock, co);
    };
  }
  lo.stop_requested = [] { return StopRequested(); };
  int calls = 0;
  lo.on_status = [&](const CubesatLiveStatus& st, const core::LiveReport& rep) {
    const auto rate = [&](const char* node) { return LiveRate(rep, node); };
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
         << " N  world " << std::setprecision(0) << rate("world") << " Hz";
    // A camera outside the simulator: its node polls at 1 kHz, the detector's rate is its own.
    if (!camera) line << " camera " << rate("camera") << " Hz";
    line << " detector " << rate("detector") << " Hz  dropped " << dropped << " overruns "
         << overruns;
    // A terminal gets a line refreshed 4 times a second; a log (CI) one line a second.
    PrintStatusLine(tty, calls, line.str());
  };
  const CubesatLiveResult r = RunCubesatLive(s, writer.get(), lo);
  stop.reset();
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
  core::Figures fig;
  fig.Set("elapsed_s", r.report.elapsed_s);
  fig.Set("interrupted", r.interrupted);
  fig.Set("trial_done", r.status.done);
  fig.Set("success", t.success);
  fig.Set("duration_s", t.duration_s);
  fig.Set("frames", r.run.frames);
  fig.Set("detections", r.run.detections_ok);
  fig.Set("latency.target_p50_s", Median(r.run.target_latency_s));
  ReportCubesatWrenchAndFaults(s, r.run.wrench, r.run.faults, std::cout, fig);
  if (r.camera) PrintCamera(*r.camera, fig);
  PrintLiveNodes(r.report, fig);
  if (writer) std::cout << "recorded         " << options.record << "\n";
  if (display && !options.screenshot.empty()) {
    display->Screenshot(options.screenshot);
    std::cout << "screenshot       " << options.screenshot << "\n";
  }
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

}  // namespace vsfix::apps
