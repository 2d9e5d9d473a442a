// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The nodes of the CubeSat closed loop (graph.cpp) that the split into a vision and a controller
// process (split.cpp) builds the same way: the world, the controller, the trial log, the camera
// (the simulator's renderer) and the recorders.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <vector>

#include "chain.h"
#include "vsfix/core/graph.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/studies/cubesat/graph.h"

namespace vsfix::studies::internal {

// --- nodes ---

// The loop of one trial: the scenario's seed drives the participant and the operator's noise.
inline sim::CubesatLoopConfig TrialLoop(const CubesatScenario& s) {
  sim::CubesatLoopConfig loop = s.loop;
  loop.op = CubesatParticipant(s);
  loop.seed = s.seed;
  return loop;
}

// What the world node publishes besides its sensors (messages of this file's graph only).
struct WorldSensorsMessage {
  Stamp stamp;
  sim::WorldSensors sensors;
};
struct WorldCommandMessage {
  Stamp stamp;
  sim::WorldCommand command;
};
/// The world's truth at a tick, after its step: for the trial's trace and the live display.
struct WorldStatus {
  Stamp stamp;
  double time_s = 0.0;  ///< simulated trial time of the tick (1 ms per tick run, also live)
  double height_m = 0.0;
  double hand_force_n = 0.0;
  const char* phase = "reach";
  bool done = false;
};

/// The world (1 kHz): arm, mating, haptic device, operator. Each tick it publishes what its sensors
/// measure and the truth, then steps under the newest command it has (the controller's, one tick
/// old: the closing edge's delay), and publishes its status.
class WorldNode final : public core::Node {
 public:
  WorldNode(const CubesatScenario& s)
      : core::Node("world"),
        command(DeclareInput<WorldCommandMessage>("command")),
        sensors(DeclareOutput<WorldSensorsMessage>("sensors")),
        robot_state(DeclareOutput<core::RobotState>("robot_state")),
        truth(DeclareOutput<SceneTruth>("truth")),
        status(DeclareOutput<WorldStatus>("status")),
        world_(TrialLoop(s)),
        hold_(world_.HoldCommand()) {
    RunPeriodically(kControlPeriod);
  }

  void Process(const core::TickContext& ctx) override {
    if (done_) return;
    const sim::WorldSensors& ws = world_.sensors();
    const double time_s = ws.time_s;  // before the step moves the sensors on
    // Published in the insertion convention (T' = T F); the twist is of T's origin in W axes,
    // the same for T'.
    core::RobotState rs;
    rs.stamp = ctx.now;
    rs.X_WT = ws.X_WT * FlipX();
    rs.V_WT_W.head<3>() = ws.X_WT.linear() * ws.V_WT_T.head<3>();
    rs.V_WT_W.tail<3>() = ws.X_WT.linear() * ws.V_WT_T.tail<3>();
    robot_state.Send(rs);
    sensors.Send({ctx.now, ws});
    SceneTruth t;
    t.stamp = ctx.now;
    t.X_WT = ws.X_WT;
    t.X_WBp = world_.X_WB_true() * FlipX();
    truth.Send(t);
    // Before the controller's first command arrives, the arm holds its start pose.
    if (!world_.Step(command.has_value() ? command.value().command : hold_)) done_.store(true);
    WorldStatus st;
    st.stamp = ctx.now;
    st.time_s = time_s;
    st.height_m = world_.mating().state().height_m;
    st.hand_force_n = world_.op().w_hand_I().tail<3>().norm();
    st.phase = sim::ToString(world_.op().phase());
    st.done = done_.load(std::memory_order_relaxed);
    status.Send(st);
  }

  bool done() const { return done_.load(); }
  const sim::CubesatWorld& world() const { return world_; }

  core::InputPort<WorldCommandMessage>& command;
  core::OutputPort<WorldSensorsMessage>& sensors;
  core::OutputPort<core::RobotState>& robot_state;
  core::OutputPort<SceneTruth>& truth;
  core::OutputPort<WorldStatus>& status;

 private:
  sim::CubesatWorld world_;
  sim::WorldCommand hold_;
  std::atomic<bool> done_{false};
};

/// The controller (1 kHz, after the fixture in the world's rate group): the coupling of eq. (2)-(3)
/// with the fixture's wrench as the arm's feed-forward. Allocation-free.
class ControllerNode final : public core::Node {
 public:
  ControllerNode(const CubesatScenario& s)
      : core::Node("controller"),
        sensors(DeclareInput<WorldSensorsMessage>("sensors")),
        fixture(DeclareInput<FixtureCommand>("fixture")),
        command(DeclareOutput<WorldCommandMessage>("command")),
        controller_(s.loop) {  // the coupling and the arm's gains; the participant is the world's
    RunPeriodically(kControlPeriod);
  }
  void Process(const core::TickContext& ctx) override {
    if (!sensors.has_value() || sensors.value().stamp <= last_stamp_) return;
    const sim::WorldSensors& ws = sensors.value().sensors;
    if (last_stamp_ == kNever) controller_.Reset(ws);  // anchored at the world's start
    last_stamp_ = sensors.value().stamp;
    // The fixture's wrench on T' to the simulator's T (X_TT' = F).
    const core::Vector6d w_VF_T = fixture.has_value()
                                      ? core::TransformWrench(FlipX(), fixture.value().w_Tp)
                                      : core::Vector6d::Zero().eval();
    command.Send({ctx.now, controller_.Update(ws, w_VF_T)});
  }

  core::InputPort<WorldSensorsMessage>& sensors;
  core::InputPort<FixtureCommand>& fixture;
  core::OutputPort<WorldCommandMessage>& command;

 private:
  static constexpr Stamp kNever{std::numeric_limits<std::int64_t>::min()};
  sim::CubesatController controller_;
  Stamp last_stamp_ = kNever;
};

/// The trial's trace (every 10th tick), the fixture's largest hand-over step and the live status:
/// the fixture's command beside the world's status of the same tick. A sink.
class TrialLogNode final : public core::Node {
 public:
  TrialLogNode(const CubesatScenario& s)
      : core::Node("trial_log"),
        command(DeclareInput<FixtureCommand>("command")),
        robot_state(DeclareInput<core::RobotState>("robot_state")),
        world(DeclareInput<WorldStatus>("world")),
        target(DeclareInput<core::TargetPose>("target", false)) {
    RunPeriodically(kControlPeriod);
    trace_.reserve(static_cast<std::size_t>(s.loop.timeout_s * 100) + 8);
  }

  void Process(const core::TickContext&) override {
    // After the world's last tick the fixture runs on (on a robot state gone stale): not the
    // trial's any more.
    if (ended_ || !command.has_value() || !world.has_value() || !robot_state.has_value()) return;
    const FixtureCommand& c = command.value();
    if (c.stamp <= last_stamp_) return;
    last_stamp_ = c.stamp;
    const WorldStatus& w = world.value();
    ended_ = w.done;
    stats_.Add(c);
    const core::TargetPose none;
    const core::TargetPose& t = target.has_value() ? target.value() : none;
    const Eigen::Vector3d f_W = robot_state.value().X_WT.linear() * c.w_Tp.tail<3>();
    const bool handover = (c.beta_pb > 0.0 && c.beta_pb < 1.0) || c.beta_pb != last_beta_;
    if (tick_ > 0 && handover) max_step_n_ = std::max(max_step_n_, (f_W - last_f_W_).norm());
    last_f_W_ = f_W;
    last_beta_ = c.beta_pb;
    if (tick_ % 10 == 0 && trace_.size() < trace_.capacity()) {
      CubesatTraceSample s;
      s.time_s = w.time_s;
      s.target_valid = t.valid;
      s.target_p_W = t.X_WB.translation();
      s.target_yaw_rad = std::atan2(t.X_WB.linear()(1, 0), t.X_WB.linear()(0, 0));
      s.fixture_f_W = f_W;
      s.hand_force_n = w.hand_force_n;
      s.beta_pb = c.beta_pb;
      s.d_m = c.d_m;
      s.height_m = w.height_m;
      trace_.push_back(s);
    }
    // The status for a live display: published without ever waiting on the reader.
    if (tick_ % 20 == 0 || w.done) {
      std::unique_lock<std::mutex> lock(status_mutex_, std::try_to_lock);
      if (lock.owns_lock()) {
        status_.time_s = w.time_s;
        status_.phase = w.phase;
        status_.beta_pb = c.beta_pb;
        status_.d_m = c.d_m;
        status_.height_m = w.height_m;
        status_.hand_force_n = w.hand_force_n;
        status_.target_valid = t.valid;
        status_.done = w.done;
      }
    }
    ++tick_;
  }

  /// Thread-safe copy of the latest status.
  CubesatLiveStatus status() const {
    std::lock_guard<std::mutex> lock(status_mutex_);
    return status_;
  }
  const std::vector<CubesatTraceSample>& trace() const { return trace_; }
  double max_wrench_step_n() const { return max_step_n_; }
  const CommandStats& stats() const { return stats_; }

  core::InputPort<FixtureCommand>& command;
  core::InputPort<core::RobotState>& robot_state;
  core::InputPort<WorldStatus>& world;
  core::InputPort<core::TargetPose>& target;

 private:
  std::vector<CubesatTraceSample> trace_;
  Eigen::Vector3d last_f_W_ = Eigen::Vector3d::Zero();
  double last_beta_ = 1.0;
  double max_step_n_ = 0.0;
  std::int64_t tick_ = 0;
  Stamp last_stamp_{std::numeric_limits<std::int64_t>::min()};
  bool ended_ = false;
  CommandStats stats_;
  mutable std::mutex status_mutex_;
  CubesatLiveStatus status_;
};

class CameraNode final : public core::Node {
 public:
  CameraNode(const CubesatScenario& s)
      : core::Node("camera"),
        truth(DeclareInput<SceneTruth>("truth")),
        image(DeclareOutput<core::ImageFrame>("image")),
        recorded(DeclareOutput<RecordedFrame>("recorded")),
        scene_(RenderedScene(s)),
        faults_(s.faults),
        base_blur_px_(s.scene.blur_sigma_px),
        in_hand_(s.in_hand),
        seed_(s.seed * 1000003 + 17) {
    RunPeriodically(core::PeriodOfRate(s.camera_rate_hz));
  }
  void Process(const core::TickContext&) override {
    if (!truth.has_value()) return;
    const SceneTruth& t = truth.value();
    // Only a new instant is a new image: once the world stops (end of the trial, or a stalled
    // live world), re-rendering the frozen world would repeat the stamp of the last frame.
    if (t.stamp <= last_stamp_) return;
    last_stamp_ = t.stamp;
    // The exposure is the instant of the newest true pose (at most one control period before
    // this run), so the image and its stamp describe the same instant.
    const std::int64_t index = index_.load(std::memory_order_relaxed);  // only this thread writes
    core::ImageFrame f;
    f.stamp = t.stamp;
    f.index = index;
    if (index == 0) origin_ = t.stamp;
    const sim::CubesatGroundTruth truth_of_frame =
        scene_.RenderInto(t.X_WT, t.X_WBp, in_hand_, t.stamp,
                          seed_ + static_cast<std::uint64_t>(index), ConditionsAt(t.stamp), f.left);
    index_.store(index + 1, std::memory_order_relaxed);
    image.Send(f);
    recorded.Send(RecordedFrame{f, truth_of_frame});
  }
  /// Safe to read while the graph runs (a live status line).
  int frames() const { return static_cast<int>(index_.load(std::memory_order_relaxed)); }

  core::InputPort<SceneTruth>& truth;
  core::OutputPort<core::ImageFrame>& image;
  core::OutputPort<RecordedFrame>& recorded;

 private:
  /// The scene the camera draws: the scenario's, through the unmodelled lens when there is one
  /// (the detector undistorts with the scenario's camera.distortion only).
  static sim::CubesatSceneConfig RenderedScene(const CubesatScenario& s) {
    sim::CubesatSceneConfig scene = s.scene;
    const double k1 = s.faults.lens_unmodelled_k1;
    scene.camera.distortion[0] += k1;
    scene.camera.distortion[1] += 0.5 * k1 * k1;
    return scene;
  }
  /// 0 before start_s, rising linearly to 1 at start_s + ramp_s, 1 after (a step for ramp_s 0).
  static double Ramp(double t_s, double start_s, double ramp_s) {
    if (t_s < start_s) return 0.0;
    return ramp_s > 0.0 ? std::min(1.0, (t_s - start_s) / ramp_s) : 1.0;
  }
  /// The rendered faults of the frame exposed at `stamp` (seconds after the first frame).
  sim::FrameConditions ConditionsAt(Stamp stamp) const {
    const double t_s = core::ToSeconds(stamp - origin_);
    sim::FrameConditions c;
    if (faults_.blur_ramp_sigma_px > base_blur_px_) {
      c.blur_sigma_px =
          base_blur_px_ + (faults_.blur_ramp_sigma_px - base_blur_px_) *
                              Ramp(t_s, faults_.blur_ramp_start_s, faults_.blur_ramp_s);
    }
    c.occluded_fraction = faults_.occlusion_ramp_fraction *
                          Ramp(t_s, faults_.occlusion_ramp_start_s, faults_.occlusion_ramp_s);
    return c;
  }

  sim::CubesatScene scene_;
  CubesatFaults faults_;
  double base_blur_px_;
  Stamp origin_;
  sim::InHandOffset in_hand_;
  std::uint64_t seed_;
  std::atomic<std::int64_t> index_{0};  ///< frames rendered (the next frame's index)
  Stamp last_stamp_{-1};
};

/// The recording both recorder nodes write: in a live run they run on two threads.
struct SharedWriter {
  explicit SharedWriter(datasets::DatasetWriter& w) : writer(w) {}  // clang 14: no C++20 paren-init
  datasets::DatasetWriter& writer;
  std::mutex mutex;
};

/// Writes the robot poses at 1 kHz. The frame recorder holds the recording's lock for a whole PNG
/// encode, so this one only tries the lock and keeps the rows it could not write (then writes
/// them in order at its next chance, or at Finish): a slow encode delays rows, never drops them.
class RobotRecorderNode final : public core::Node {
 public:
  explicit RobotRecorderNode(SharedWriter& out)
      : core::Node("robot_recorder"),
        robot_state(DeclareInput<core::RobotState>("robot_state")),
        out_(out) {
    RunOnInput(robot_state);
    MarkDrainOnStop();
  }
  void Start() override { pending_.reserve(4096); }  // 4 s of rows behind an encode
  void Process(const core::TickContext&) override {
    datasets::RobotSample r;
    r.stamp = robot_state.value().stamp;
    r.X_WT = robot_state.value().X_WT;
    pending_.push_back(r);
    std::unique_lock<std::mutex> lock(out_.mutex, std::try_to_lock);
    if (lock.owns_lock()) WritePending();
  }
  /// After the run (every node stopped): writes the rows still waiting.
  void Finish() {
    const std::lock_guard<std::mutex> lock(out_.mutex);
    WritePending();
  }

  core::InputPort<core::RobotState>& robot_state;

 private:
  void WritePending() {
    for (const datasets::RobotSample& r : pending_) out_.writer.AddRobot(r);
    pending_.clear();
  }

  SharedWriter& out_;
  std::vector<datasets::RobotSample> pending_;
};

/// Writes every rendered image with its ground truth: triggered by each frame (a queue, drained
/// when a live run stops), so a loaded machine delays the recording but does not thin it (the
/// image and truth used to come through latest-value mailboxes, which a slow PNG encode let the
/// next frame overwrite).
class FrameRecorderNode final : public core::Node {
 public:
  explicit FrameRecorderNode(SharedWriter& out)
      : core::Node("frame_recorder"), frame(DeclareInput<RecordedFrame>("frame")), out_(out) {
    RunOnInput(frame);
    MarkDrainOnStop();
  }
  void Process(const core::TickContext&) override {
    const RecordedFrame& f = frame.value();
    const sim::CubesatGroundTruth& g = f.truth;
    const std::lock_guard<std::mutex> lock(out_.mutex);
    out_.writer.AddFrame(f.image);
    out_.writer.AddGroundTruth({g.stamp, "target", "left", g.X_CB});
    out_.writer.AddGroundTruth({g.stamp, "target", "world", g.X_WB});
    out_.writer.AddGroundTruth({g.stamp, "subsystem", "left", g.X_CS});
    for (int i = 0; i < 4; ++i) {
      out_.writer.AddKeypoint(
          {g.stamp, "target", "left", i, g.target_corners_px[i].x(), g.target_corners_px[i].y()});
    }
    // The replay splits its figures by the true visible fraction without a renderer.
    out_.writer.AddVisibility({g.stamp, "target", "left", g.visible_fraction});
  }

  core::InputPort<RecordedFrame>& frame;

 private:
  SharedWriter& out_;
};

/// The loop both closed-loop graphs (graph.cpp, split.cpp) close around the world: the fixture on
/// the chain's target, the controller (000 eq. (2)-(3)) and the trial log, in this node order.
struct ClosedLoop {
  FixtureNode& fixture;
  TrialLogNode& log;
};
inline ClosedLoop AddClosedLoop(core::GraphBuilder& b, const CubesatScenario& s,
                                const PerceptionChain& chain, WorldNode& world) {
  FixtureNode& fixture =
      AddFixture(b, s, chain, kControlPeriod, world.world().sensors().X_WT * FlipX());
  ControllerNode& controller = b.Add<ControllerNode>(s);
  b.Connect(world.sensors, controller.sensors);
  b.Connect(fixture.command, controller.fixture);
  // The closing edge: the command computed from tick k's sensors acts during tick k + 1.
  b.Connect(controller.command, world.command, kControlPeriod);
  TrialLogNode& log = b.Add<TrialLogNode>(s);
  b.Connect(fixture.command, log.command);
  b.Connect(world.robot_state, log.robot_state);
  b.Connect(world.status, log.world);
  b.Connect(chain.target_filter->out, log.target, kControlPeriod);
  return {fixture, log};
}

}  // namespace vsfix::studies::internal
