// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix live --role vision|controller`: one half of the CubeSat live graph, the other half in
// another process, joined over DDS (studies/cubesat/split.h; docs/dds.md).
#include <unistd.h>

#include <csignal>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "cubesat_report.h"
#include "live_report.h"
#include "stop_signal.h"
#include "vsfix/core/error.h"
#include "vsfix/core/report.h"
#include "vsfix/perception/camera_source.h"
#include "vsfix/studies/cubesat/split.h"
#include "vsfix/studies/statistics.h"

namespace vsfix::apps {
namespace {

using namespace vsfix::studies;

}  // namespace

int RunCubesatSplitCommand(const CubesatLiveCommandOptions& options) {
  CubesatSplitOptions so;
  if (options.role == "vision") {
    so.role = CubesatRole::kVision;
  } else if (options.role == "controller") {
    so.role = CubesatRole::kController;
  } else {
    throw core::InputError("--role " + options.role + ": expected vision or controller");
  }
  for (const auto& [given, flag] :
       {std::pair{!options.record.empty(), "--record"}, std::pair{options.display, "--display"},
        std::pair{!options.screenshot.empty(), "--screenshot"}}) {
    if (given) throw core::InputError(std::string(flag) + ": not with --role (run without it)");
  }
  const bool camera = perception::IsCameraSourceSpec(options.source);
  if (options.fps > 0 && !camera) {
    throw core::InputError("--fps: only with a video or an image sequence as --source");
  }
  if (!options.source.empty() && (!camera || so.role == CubesatRole::kController)) {
    throw core::InputError("--source " + options.source +
                           ": with --role, only the vision process takes a camera (video:, "
                           "images:, v4l2:)");
  }
  const CubesatScenario s = LoadCubesatScenarioFile(options.scenario, options.set);
  so.dds.domain_id = options.domain;
  so.live.duration_s = options.duration_s;
  if (camera) {
    const perception::CameraSourceSpec spec = perception::ParseCameraSourceSpec(options.source);
    perception::CameraSourceOptions co;
    co.fps = options.fps;
    so.live.open_camera = [spec, co](const core::SteadyClock& clock) {
      return perception::OpenCameraSource(spec, clock, co);
    };
  }
  const bool tty = isatty(fileno(stderr));
  std::optional<StopSignalScope> stop;
  stop.emplace(std::initializer_list<int>{SIGINT, SIGTERM});
  so.live.stop_requested = [] { return StopRequested(); };
  int calls = 0;
  so.live.on_status = [&](const CubesatLiveStatus& st, const core::LiveReport& rep) {
    std::ostringstream line;
    line << std::fixed << std::setprecision(1) << "controller t " << rep.elapsed_s << " s  "
         << std::setw(7) << st.phase << "  beta_PB " << std::setprecision(2) << st.beta_pb << "  d "
         << std::setprecision(1) << st.d_m * 1e3 << " mm  height " << st.height_m * 1e3
         << " mm  target " << (st.target_valid ? "valid" : "none") << "  world "
         << std::setprecision(0) << LiveRate(rep, "world") << " Hz";
    PrintStatusLine(tty, calls, line.str());
  };
  const auto on_vision = [&](const CubesatVisionStatus& v) {
    std::ostringstream line;
    line << std::fixed << std::setprecision(1) << "vision t " << v.time_s << " s  robot states "
         << v.robot_states << "  frames " << v.frames << "  detections " << v.detections_ok
         << "  targets sent " << v.targets_sent;
    PrintStatusLine(tty, calls, line.str());
  };
  const CubesatSplitResult r = RunCubesatSplit(s, so, on_vision);
  stop.reset();
  if (tty) std::cerr << "\n";
  core::Figures fig;
  fig.Set("role", std::string(ToString(r.role)));
  fig.Set("dds.domain", static_cast<std::int64_t>(so.dds.domain_id));
  fig.Set("elapsed_s", r.live.report.elapsed_s);
  fig.Set("interrupted", r.live.interrupted);
  std::cout << std::fixed << std::setprecision(2);
  if (r.role == CubesatRole::kController) {
    const sim::TrialResult& t = r.live.run.trial;
    std::cout << "cubesat live --role controller (DDS domain " << so.dds.domain_id
              << "): condition " << ToString(s.condition) << ", perturbation " << s.perturbation
              << ", seed " << s.seed << "; " << r.live.report.elapsed_s << " s wall, "
              << (r.live.interrupted ? "interrupted"
                  : r.live.status.done
                      ? (t.success ? "trial ended: mated" : "trial ended: NOT mated")
                      : "duration reached")
              << "\n"
              << "trial            " << (r.live.status.done ? t.duration_s : r.live.status.time_s)
              << " s simulated, phase " << r.live.status.phase << "; vision silent > "
              << s.camera_timeout_s << " s: " << r.target_silences << " times, fell back to the "
              << "trajectory fixture " << r.vision_fallbacks
              << " times, visual-servoing fixture back " << r.vision_resumptions
              << " times; largest hand-over step " << std::setprecision(4)
              << r.live.run.max_wrench_step_n << " N per tick\n";
    fig.Set("trial_done", r.live.status.done);
    fig.Set("success", t.success);
    fig.Set("duration_s", t.duration_s);
    fig.Set("vision_silences", static_cast<std::int64_t>(r.target_silences));
    fig.Set("vision_fallbacks", static_cast<std::int64_t>(r.vision_fallbacks));
    fig.Set("vision_resumptions", static_cast<std::int64_t>(r.vision_resumptions));
    fig.Set("fixture.max_handover_step_n", r.live.run.max_wrench_step_n);
    ReportCubesatWrenchAndFaults(s, r.live.run.wrench, r.live.run.faults, std::cout, fig);
    if (s.fixtures.max_beta_rate_per_s <= 0.0) {
      std::cout << "note             fixtures.max_beta_rate_per_s is 0 (000's eq. (8) as written): "
                   "the weights jump when the vision process is lost; --set "
                   "fixtures.max_beta_rate_per_s=2 ramps them (docs/dds.md)\n";
    }
  } else {
    const CubesatVisionStatus& v = r.vision;
    std::cout << "cubesat live --role vision (DDS domain " << so.dds.domain_id
              << "): " << r.live.report.elapsed_s << " s wall, "
              << (r.live.interrupted  ? "interrupted"
                  : r.controller_gone ? "the controller's robot states stopped"
                                      : "duration reached")
              << "\n"
              << "vision           " << v.frames << " frames, " << v.detections_ok
              << " target detections used, " << v.targets_sent
              << " targets sent, latency image -> target p50 " << std::setprecision(1)
              << Median(r.live.run.target_latency_s) * 1e3 << " ms (real)\n";
    fig.Set("controller_gone", r.controller_gone);
    fig.Set("frames", static_cast<std::int64_t>(v.frames));
    fig.Set("detections", v.detections_ok);
    fig.Set("targets_sent", static_cast<std::int64_t>(v.targets_sent));
    fig.Set("latency.target_p50_s", Median(r.live.run.target_latency_s));
    if (r.live.camera) PrintCamera(*r.live.camera, fig);
  }
  PrintDdsEdges(r.edges, fig);
  PrintLiveNodes(r.live.report, fig);
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

}  // namespace vsfix::apps
