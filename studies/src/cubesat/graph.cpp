// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/cubesat/graph.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <mutex>
#include <numbers>
#include <sstream>
#include <thread>

#include "chain.h"
#include "display_tap.h"
#include "loop_nodes.h"
#include "vsfix/core/clock.h"
#include "vsfix/core/error.h"
#include "vsfix/core/graph.h"
#include "vsfix/core/live.h"
#include "vsfix/core/rate_transition.h"
#include "vsfix/core/replay.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/servo/robot_state_buffer.h"
#include "vsfix/servo/visp_servo_fixture.h"

namespace vsfix::studies {

namespace {

using namespace internal;

/// The scenario graph, built once for either scheduler.
struct CubesatGraph {
  PerceptionChain chain;                 // before the graph: its fault clock outlives the nodes
  std::unique_ptr<SharedWriter> writer;  // before the graph: the recorders write through it
  core::Graph graph;
  WorldNode* world = nullptr;
  TrialLogNode* log = nullptr;
  CameraNode* camera = nullptr;                           // the simulator's renderer, or
  perception::CameraSourceNode* camera_source = nullptr;  // a camera outside it
  LocaliserNode* localiser = nullptr;
  RobotRecorderNode* robot_recorder = nullptr;
  DisplayTapNode* display_tap = nullptr;
};

/// With `camera_source`, its node is the camera in place of the renderer (live only); with
/// `display_tap`, the live display's tap is added.
std::unique_ptr<CubesatGraph> BuildCubesatGraph(
    const CubesatScenario& s, datasets::DatasetWriter* recorder,
    std::shared_ptr<perception::CameraSource> camera_source = nullptr,
    perception::CameraSourceNodeOptions camera_options = {}, bool display_tap = false) {
  core::GraphBuilder b;
  WorldNode& world = b.Add<WorldNode>(s);
  CameraNode* camera = nullptr;
  perception::CameraSourceNode* source = nullptr;
  core::OutputPort<core::ImageFrame>* image = nullptr;
  if (camera_source) {
    camera_options.width_px = s.scene.camera.width_px;
    camera_options.height_px = s.scene.camera.height_px;
    camera_options.poll_period = kControlPeriod;
    source = &b.Add<perception::CameraSourceNode>(std::move(camera_source), camera_options);
    image = &source->image;
  } else {
    camera = &b.Add<CameraNode>(s);
    b.Connect(world.truth, camera->truth);
    image = &camera->image;
  }
  PerceptionChain chain = AddPerceptionChain(b, s, *image, world.robot_state);
  const auto [fixture, log] = AddClosedLoop(b, s, chain, world);
  DisplayTapNode* tap =
      display_tap ? &AddDisplayTap(b, s, *image, chain, fixture.command) : nullptr;
  std::unique_ptr<SharedWriter> writer;
  RobotRecorderNode* robot_recorder = nullptr;
  if (recorder) {
    if (!camera) throw core::InputError("a camera outside the simulator is not recorded");
    writer = std::make_unique<SharedWriter>(*recorder);
    robot_recorder = &b.Add<RobotRecorderNode>(*writer);
    b.Connect(world.robot_state, robot_recorder->robot_state);
    b.Connect(camera->recorded, b.Add<FrameRecorderNode>(*writer).frame);
  }
  auto g = std::make_unique<CubesatGraph>(
      CubesatGraph{std::move(chain), std::move(writer), std::move(b).Build()});
  g->world = &world;
  g->log = &log;
  g->camera = camera;
  g->camera_source = source;
  g->localiser = g->chain.localiser;
  g->robot_recorder = robot_recorder;
  g->display_tap = tap;
  return g;
}

CubesatRunResult CollectResult(const CubesatGraph& g, double wall_time_s) {
  CubesatRunResult r;
  r.wall_time_s = wall_time_s;
  r.trial = g.world->world().result();
  r.trial.wall_time_s = r.wall_time_s;
  r.speed_x_realtime = r.wall_time_s > 0 ? r.trial.duration_s / r.wall_time_s : 0.0;
  r.trial.speed_x_realtime = r.speed_x_realtime;
  r.trace = g.log->trace();
  r.frames =
      g.camera ? g.camera->frames() : static_cast<int>(g.camera_source->Report().frames_sent);
  r.detections_ok = g.localiser->detections_ok();
  r.target_latency_s = g.localiser->latencies();
  r.detections = g.localiser->log();
  r.max_wrench_step_n = g.log->max_wrench_step_n();
  r.wrench = g.log->stats().wrench;
  r.faults = g.chain.Report();
  g.log->stats().AddTo(r.faults);
  r.X_WB_true_scene = g.world->world().X_WB_true() * FlipX();
  return r;
}

}  // namespace

CubesatFaultInjections& CubesatFaultInjections::operator+=(const CubesatFaultInjections& o) {
  frames_withheld += o.frames_withheld;
  frames_dropped += o.frames_dropped;
  frames_undeliverable += o.frames_undeliverable;
  frames_duplicated += o.frames_duplicated;
  stamps_jumped += o.stamps_jumped;
  nan_detections += o.nan_detections;
  robot_states_frozen += o.robot_states_frozen;
  target_jump_samples += o.target_jump_samples;
  return *this;
}

void CubesatWrenchStats::Add(const core::Vector6d& w_Tp) {
  if (!w_Tp.allFinite()) {
    ++nonfinite;
    return;
  }
  // From a zero wrench before the first tick (the arm had none before the fixture ran).
  max_force_step_n = std::max(max_force_step_n, (w_Tp.tail<3>() - last_.tail<3>()).norm());
  max_torque_step_nm = std::max(max_torque_step_nm, (w_Tp.head<3>() - last_.head<3>()).norm());
  peak_force_n = std::max(peak_force_n, w_Tp.tail<3>().norm());
  peak_torque_nm = std::max(peak_torque_nm, w_Tp.head<3>().norm());
  last_ = w_Tp;
  ++ticks;
}

CubesatRunResult RunCubesatTrial(const CubesatScenario& s, datasets::DatasetWriter* recorder,
                                 const std::function<bool()>& stop) {
  const std::unique_ptr<CubesatGraph> g = BuildCubesatGraph(s, recorder);
  core::ReplayScheduler scheduler(g->graph);
  const core::SteadyClock clock;
  const Stamp wall0 = clock.Now();
  Stamp t;
  while (!g->world->done()) {
    t += Duration(100'000'000);
    scheduler.RunUntil(t);
    if (stop && stop()) {
      if (g->robot_recorder) g->robot_recorder->Finish();
      char at[32];
      std::snprintf(at, sizeof(at), "%.1f", t.seconds());
      throw core::Interrupted(std::string("cubesat run: interrupted at ") + at +
                              " s of simulated time");
    }
  }
  if (g->robot_recorder) g->robot_recorder->Finish();  // one thread here: nothing waits, in fact
  return CollectResult(*g, core::ToSeconds(clock.Now() - wall0));
}

CubesatLiveResult RunCubesatLive(const CubesatScenario& s, datasets::DatasetWriter* recorder,
                                 const CubesatLiveOptions& options) {
  const core::SteadyClock clock;
  std::shared_ptr<perception::CameraSource> camera;
  if (options.open_camera) camera = options.open_camera(clock);
  const std::unique_ptr<CubesatGraph> g = BuildCubesatGraph(
      s, recorder, std::move(camera), options.camera, static_cast<bool>(options.on_frame));
  core::LiveOptions lo;
  // The frame recorder encodes a PNG per frame (tens of ms) and holds the recording's lock
  // meanwhile: deep trigger queues ride that out instead of dropping 1 kHz robot samples or
  // frames (at most 512 frames in flight). Allocated before the run.
  lo.trigger_queue_capacity = 512;
  core::LiveScheduler scheduler(g->graph, clock, lo);
  CubesatLiveResult result;
  scheduler.Start();
  const Stamp t0 = clock.Now();
  const double period_s = options.on_frame
                              ? std::min(options.status_period_s, options.display_period_s)
                              : options.status_period_s;
  const auto period = std::chrono::duration<double>(period_s);
  CubesatDisplayFrame frame;
  std::uint64_t frame_seen = 0;
  Stamp next_status = t0;
  while (true) {
    std::this_thread::sleep_for(period);
    if (g->display_tap && g->display_tap->Take(frame, frame_seen)) options.on_frame(frame);
    if (clock.Now() < next_status) continue;
    next_status = clock.Now() + core::DurationFromSeconds(options.status_period_s);
    result.status = g->log->status();
    if (options.on_status) options.on_status(result.status, scheduler.Report());
    if (g->world->done() || scheduler.failed()) break;
    if (options.duration_s > 0 && core::ToSeconds(clock.Now() - t0) >= options.duration_s) break;
    if (options.stop_requested && options.stop_requested()) {
      result.interrupted = true;
      break;
    }
  }
  scheduler.Stop();
  const double wall_s = core::ToSeconds(clock.Now() - t0);
  if (g->robot_recorder) g->robot_recorder->Finish();
  result.status = g->log->status();
  result.report = scheduler.Report();
  result.run = CollectResult(*g, wall_s);
  if (g->camera_source) result.camera = g->camera_source->Report();
  return result;
}

TargetStability MeasureStability(const CubesatRunResult& run) {
  TargetStability st;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  Eigen::Vector3d fsum = Eigen::Vector3d::Zero();
  double yaw_sum = 0.0;
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e9), hi = -lo;
  const Eigen::Vector2d p_true = run.X_WB_true_scene.translation().head<2>();
  std::vector<const CubesatTraceSample*> used;
  for (const CubesatTraceSample& s : run.trace) {
    if (!s.target_valid || s.beta_pb >= 1.0) continue;
    used.push_back(&s);
    const Eigen::Vector2d p = s.target_p_W.head<2>();
    sum += p;
    fsum += s.fixture_f_W;
    yaw_sum += s.target_yaw_rad;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    st.target_max_error_m = std::max(st.target_max_error_m, (p - p_true).norm());
  }
  st.samples = static_cast<int>(used.size());
  if (used.empty()) return st;
  const double n = static_cast<double>(used.size());
  const Eigen::Vector2d mean = sum / n;
  const Eigen::Vector3d fmean = fsum / n;
  const double yaw_mean = yaw_sum / n;
  double v = 0.0, fv = 0.0, yv = 0.0;
  for (const CubesatTraceSample* s : used) {
    v += (s->target_p_W.head<2>() - mean).squaredNorm();
    fv += (s->fixture_f_W - fmean).squaredNorm();
    yv += std::pow(s->target_yaw_rad - yaw_mean, 2);
  }
  st.target_lateral_std_m = std::sqrt(v / n);
  st.fixture_force_std_n = std::sqrt(fv / n);
  st.target_yaw_std_rad = std::sqrt(yv / n);
  st.target_lateral_p2p_m = (hi - lo).norm();
  return st;
}

}  // namespace vsfix::studies
