// SPDX-License-Identifier: GPL-2.0-or-later
// The CubeSat live graph in two processes over DDS (split.h): the graph of graph.cpp with its
// vision edges cut, each end a transport node.
#include "vsfix/studies/cubesat/split.h"

#include <chrono>
#include <memory>
#include <thread>

#include "../live_split.h"
#include "chain.h"
#include "loop_nodes.h"
#include "vsfix/core/error.h"
#include "vsfix/core/live.h"
#include "vsfix/core/rate_transition.h"
#include "vsfix/transport/nodes.h"

namespace vsfix::studies {

const char* ToString(CubesatRole role) {
  return role == CubesatRole::kVision ? "vision" : "controller";
}

namespace {

using namespace internal;

// The subscribers poll half a control period after the 1 kHz group's tick, on a thread of their
// own: neither the world's thread nor a camera's 1 kHz poll calls into DDS.
constexpr Duration kPollOffset{500'000};

transport::SimTruth TruthToWire(const SceneTruth& t) { return {t.stamp, t.X_WT, t.X_WBp}; }
SceneTruth TruthFromWire(const transport::SimTruth& t) { return {t.stamp, t.X_WT, t.X_WBp}; }
transport::StampedPose InHandToWire(const InHandEstimate& e) {
  return {e.stamp, e.found, e.X_TpSp};
}
InHandEstimate InHandFromWire(const transport::StampedPose& p) { return {p.stamp, p.valid, p.X}; }
/// What the localiser sends when its camera watchdog fires: the target lost, now.
core::TargetPose TargetLost(const core::TargetPose&, Stamp now) {
  core::TargetPose lost;
  lost.stamp = now;
  return lost;
}

using live_split::RunUntilDone;
using live_split::Seconds;

/// What the fixture did around each silence of the target topic (controller, 1 kHz, after the
/// fixture). A fall-back: the visual-servoing fixture was acting (beta_PB < 1) when the topic fell
/// silent, and the weights then reached the trajectory fixture alone (beta_PB = 1). A resumption:
/// after a fall-back, the visual-servoing fixture acting again (a new target taken up). A silence
/// that ends before the weights reach 1, or that comes while the trajectory fixture guides alone,
/// is neither.
class HandOverMonitorNode final : public core::Node {
 public:
  explicit HandOverMonitorNode(const transport::SubscribeNode<core::TargetPose>& target)
      : core::Node("handover_monitor"),
        command(DeclareInput<FixtureCommand>("command")),
        target_(target) {
    // With the subscribers, off the world's thread: a figure of the run, not part of the loop.
    RunPeriodically(kControlPeriod, kPollOffset);
  }
  void Process(const core::TickContext&) override {
    if (!command.has_value()) return;
    const double beta_pb = command.value().beta_pb;
    const int silences = target_.silences();
    if (silences > silences_seen_) {
      silences_seen_ = silences;
      if (state_ == State::kGuided && last_beta_pb_ < 1.0) state_ = State::kFallingBack;
    }
    switch (state_) {
      case State::kGuided:
        break;
      case State::kFallingBack:
        if (beta_pb >= 1.0) {
          state_ = State::kFellBack;
          fallbacks_.fetch_add(1, std::memory_order_relaxed);
        } else if (!target_.silent()) {
          state_ = State::kGuided;  // back before the hand-over ended: a short outage
        }
        break;
      case State::kFellBack:
        if (beta_pb < 1.0) {
          state_ = State::kGuided;
          resumptions_.fetch_add(1, std::memory_order_relaxed);
        }
        break;
    }
    last_beta_pb_ = beta_pb;
  }
  int fallbacks() const { return fallbacks_.load(std::memory_order_relaxed); }
  int resumptions() const { return resumptions_.load(std::memory_order_relaxed); }

  core::InputPort<FixtureCommand>& command;

 private:
  enum class State { kGuided, kFallingBack, kFellBack };
  const transport::SubscribeNode<core::TargetPose>& target_;
  int silences_seen_ = 0;
  double last_beta_pb_ = 1.0;
  State state_ = State::kGuided;
  std::atomic<int> fallbacks_{0};
  std::atomic<int> resumptions_{0};
};

CubesatSplitResult RunController(const CubesatScenario& s, const CubesatSplitOptions& o) {
  const core::SteadyClock clock;
  transport::Participant dds(o.dds);
  core::GraphBuilder b;
  WorldNode& world = b.Add<WorldNode>(s);
  auto& target_sub = b.Add<transport::SubscribeNode<core::TargetPose>>(
      "target_subscriber", dds, transport::kTargetTopic, clock, kControlPeriod, kPollOffset);
  target_sub.SetSilence(core::DurationFromSeconds(s.camera_timeout_s), &TargetLost);
  auto& in_hand_sub = b.Add<transport::SubscribeNode<InHandEstimate, transport::StampedPose>>(
      "in_hand_subscriber", dds, transport::kInHandTopic, clock, kControlPeriod, kPollOffset,
      &InHandFromWire);
  // The part of the perception chain on this side: the 30 Hz -> 1 kHz target low-pass and the
  // in-hand estimate's hold, as AddPerceptionChain adds them.
  PerceptionChain chain;
  chain.target_filter = &b.Add<core::LowPassNode<core::TargetPose>>("target_filter", kControlPeriod,
                                                                    s.target_lowpass_tau_s);
  chain.in_hand_hold = &b.Add<core::HoldNode<InHandEstimate>>("in_hand_hold", kControlPeriod);
  chain.robot_state = &world.robot_state;
  chain.target = &chain.target_filter->out;
  b.Connect(target_sub.out, chain.target_filter->in);
  b.Connect(in_hand_sub.out, chain.in_hand_hold->in);
  // Named references, not a structured binding: clang 14 (the checking builds) cannot capture a
  // binding in the lambda below.
  const ClosedLoop loop = AddClosedLoop(b, s, chain, world);
  FixtureNode& fixture = loop.fixture;
  TrialLogNode& log = loop.log;
  HandOverMonitorNode& monitor = b.Add<HandOverMonitorNode>(target_sub);
  b.Connect(fixture.command, monitor.command);
  auto& state_pub = b.Add<transport::PublishNode<core::RobotState>>(
      "robot_state_publisher", dds, transport::kRobotStateTopic, clock);
  b.Connect(world.robot_state, state_pub.in);
  auto& truth_pub = b.Add<transport::PublishNode<SceneTruth, transport::SimTruth>>(
      "truth_publisher", dds, transport::kSimTruthTopic, clock, &TruthToWire);
  b.Connect(world.truth, truth_pub.in);
  core::Graph graph = std::move(b).Build();

  core::LiveScheduler scheduler(graph, clock, live_split::Options());
  CubesatSplitResult result;
  result.role = CubesatRole::kController;
  scheduler.Start();
  std::string error;
  result.live.interrupted = RunUntilDone(scheduler, clock, o.live, [&] {
    result.live.status = log.status();
    if (o.live.on_status) o.live.on_status(result.live.status, scheduler.Report());
    error = transport::TwoWritersError(target_sub.Stats(), o.dds.domain_id, "cubesat",
                                       "vision processes", "vision");
    return world.done() || !error.empty();
  });
  if (!error.empty()) throw core::InputError(error);
  CubesatRunResult& r = result.live.run;
  r.wall_time_s = Seconds(clock);
  r.trial = world.world().result();
  r.trial.wall_time_s = r.wall_time_s;
  r.speed_x_realtime = r.wall_time_s > 0 ? r.trial.duration_s / r.wall_time_s : 0.0;
  r.trial.speed_x_realtime = r.speed_x_realtime;
  r.trace = log.trace();
  r.max_wrench_step_n = log.max_wrench_step_n();
  r.wrench = log.stats().wrench;
  log.stats().AddTo(r.faults);
  r.X_WB_true_scene = world.world().X_WB_true() * FlipX();
  result.live.status = log.status();
  result.live.report = scheduler.Report();
  result.edges = {target_sub.Stats(), in_hand_sub.Stats()};
  result.target_silences = target_sub.silences();
  result.vision_fallbacks = monitor.fallbacks();
  result.vision_resumptions = monitor.resumptions();
  return result;
}

CubesatSplitResult RunVision(const CubesatScenario& s, const CubesatSplitOptions& o,
                             const std::function<void(const CubesatVisionStatus&)>& on_status) {
  const core::SteadyClock clock;
  transport::Participant dds(o.dds);
  core::GraphBuilder b;
  auto& state_sub = b.Add<transport::SubscribeNode<core::RobotState>>(
      "robot_state_subscriber", dds, transport::kRobotStateTopic, clock, kControlPeriod,
      kPollOffset);
  transport::SubscribeNode<SceneTruth, transport::SimTruth>* truth_sub = nullptr;
  CameraNode* camera = nullptr;
  perception::CameraSourceNode* source = nullptr;
  core::OutputPort<core::ImageFrame>* image = nullptr;
  if (o.live.open_camera) {
    perception::CameraSourceNodeOptions co = o.live.camera;
    co.width_px = s.scene.camera.width_px;
    co.height_px = s.scene.camera.height_px;
    co.poll_period = kControlPeriod;
    source = &b.Add<perception::CameraSourceNode>(
        std::shared_ptr<perception::CameraSource>(o.live.open_camera(clock)), co);
    image = &source->image;
  } else {
    truth_sub = &b.Add<transport::SubscribeNode<SceneTruth, transport::SimTruth>>(
        "truth_subscriber", dds, transport::kSimTruthTopic, clock, kControlPeriod, kPollOffset,
        &TruthFromWire);
    camera = &b.Add<CameraNode>(s);
    b.Connect(truth_sub->out, camera->truth);
    image = &camera->image;
  }
  DetectorNode& detector = b.Add<DetectorNode>(s);
  LocaliserNode& localiser = b.Add<LocaliserNode>(s);
  b.Connect(*image, detector.image);
  b.Connect(state_sub.out, detector.robot_state);
  b.Connect(detector.measurement, localiser.measurement);
  b.Connect(state_sub.out, localiser.robot_state);
  auto& target_pub = b.Add<transport::PublishNode<core::TargetPose>>(
      "target_publisher", dds, transport::kTargetTopic, clock);
  b.Connect(localiser.target, target_pub.in);
  auto& in_hand_pub = b.Add<transport::PublishNode<InHandEstimate, transport::StampedPose>>(
      "in_hand_publisher", dds, transport::kInHandTopic, clock, &InHandToWire);
  b.Connect(detector.in_hand, in_hand_pub.in);
  core::Graph graph = std::move(b).Build();

  core::LiveScheduler scheduler(graph, clock, live_split::Options());
  CubesatSplitResult result;
  result.role = CubesatRole::kVision;
  auto status = [&] {
    CubesatVisionStatus v;
    v.time_s = Seconds(clock);
    v.robot_states = state_sub.Stats().received;
    v.frames = camera ? static_cast<std::uint64_t>(camera->frames()) : source->Report().frames_sent;
    v.targets_sent = target_pub.writer().written();
    v.detections_ok = localiser.detections_ok();
    return v;
  };
  scheduler.Start();
  std::string error;
  result.live.interrupted = RunUntilDone(scheduler, clock, o.live, [&] {
    result.vision = status();
    if (on_status) on_status(result.vision);
    const transport::EdgeStats states = state_sub.Stats();
    const double now_s = Seconds(clock);
    if (states.received == 0 && now_s > o.vision_wait_s) {
      error = "cubesat vision: no robot state on " + std::string(transport::kRobotStateTopic) +
              " (DDS domain " + std::to_string(o.dds.domain_id) + ") after " +
              std::to_string(static_cast<int>(o.vision_wait_s)) +
              " s: is the controller (vsfix live --role controller) running?";
      return true;
    }
    error =
        transport::TwoWritersError(states, o.dds.domain_id, "cubesat", "controllers", "controller");
    if (!error.empty()) return true;
    result.controller_gone = states.received > 0 && now_s - states.last_s > o.vision_idle_timeout_s;
    return result.controller_gone;
  });
  if (!error.empty()) throw core::InputError(error);
  result.vision = status();
  CubesatRunResult& r = result.live.run;
  r.wall_time_s = Seconds(clock);
  r.frames = static_cast<int>(result.vision.frames);
  r.detections_ok = localiser.detections_ok();
  r.target_latency_s = localiser.latencies();
  r.detections = localiser.log();
  result.live.report = scheduler.Report();
  result.edges = {state_sub.Stats()};
  if (truth_sub) result.edges.push_back(truth_sub->Stats());
  if (source) result.live.camera = source->Report();
  return result;
}

}  // namespace

CubesatSplitResult RunCubesatSplit(
    const CubesatScenario& s, const CubesatSplitOptions& o,
    const std::function<void(const CubesatVisionStatus&)>& on_vision) {
  if (s.faults.Any()) {
    throw core::InputError(
        "cubesat: the fault.* injectors sit on the edges a vision / controller split cuts; run "
        "without --role to inject them");
  }
  if (o.role == CubesatRole::kController && o.live.open_camera) {
    throw core::InputError("cubesat: a camera belongs to the vision process (--role vision)");
  }
  return o.role == CubesatRole::kController ? RunController(s, o) : RunVision(s, o, on_vision);
}

}  // namespace vsfix::studies
