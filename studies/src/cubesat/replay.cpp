// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/cubesat/replay.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <numbers>
#include <sstream>
#include <thread>

#include "chain.h"
#include "display_tap.h"
#include "vsfix/core/clock.h"
#include "vsfix/core/error.h"
#include "vsfix/core/live.h"
#include "vsfix/core/rate_transition.h"
#include "vsfix/core/replay.h"
#include "vsfix/core/transform.h"
#include "vsfix/datasets/prefetch.h"
#include "vsfix/studies/cubesat/display.h"

namespace vsfix::studies {
namespace {

using namespace internal;

double YawInImage(const core::Isometry3d& X) {
  return std::atan2(X.linear()(1, 0), X.linear()(0, 0));
}

CubesatCondition ParseCondition(const std::string& name, const std::string& where) {
  for (const CubesatCondition c : kCubesatConditions) {
    if (name == ToString(c)) return c;
  }
  std::string known;
  for (const CubesatCondition c : kCubesatConditions) known += std::string(" ") + ToString(c);
  throw core::InputError(where + "/dataset.yaml: condition '" + name +
                         "' is not a CubeSat condition (expected one of:" + known +
                         "; a recording made before the condition was recorded needs "
                         "`condition: vision_corrected` added by hand if that is what it is)");
}

// --- the dataset's sources: robot.csv and the frames, played at their stamps ---

/// Maps the recording's stamps onto the scheduler's clock, the same for every source: shift =
/// scheduler start - recording start, set by the first source run (a source's first run is at
/// scheduler start + its offset). 0 in replay (the scheduler starts at the recording's start);
/// in live, the wall clock's start.
class PlaybackClock {
 public:
  explicit PlaybackClock(Stamp recording_start) : recording_start_(recording_start) {}
  Duration Shift(Stamp now, Duration node_offset) {
    std::int64_t expected = kUnset;
    const std::int64_t shift = (now - node_offset - recording_start_).count();
    shift_.compare_exchange_strong(expected, shift);
    return Duration(shift_.load());
  }
  /// The shift once a source has run (0 before).
  Duration shift() const {
    const std::int64_t s = shift_.load();
    return Duration(s == kUnset ? 0 : s);
  }

 private:
  static constexpr std::int64_t kUnset = std::numeric_limits<std::int64_t>::min();
  Stamp recording_start_;
  std::atomic<std::int64_t> shift_{kUnset};
};

/// Plays robot.csv: every sample at its stamp (polled at the control rate), with the twist
/// estimated by a backward difference of the recorded poses (robot.csv holds no twist).
class RobotSourceNode final : public core::Node {
 public:
  RobotSourceNode(const std::vector<datasets::RobotSample>& robot, Duration offset,
                  PlaybackClock& playback)
      : core::Node("robot"),
        robot_state(DeclareOutput<core::RobotState>("robot_state")),
        robot_(robot),
        offset_(offset),
        playback_(playback) {
    RunPeriodically(kControlPeriod, offset);
  }
  void Process(const core::TickContext& ctx) override {
    const Duration shift = playback_.Shift(ctx.now, offset_);
    while (next_ < robot_.size() && robot_[next_].stamp + shift <= ctx.now) {
      const datasets::RobotSample& r = robot_[next_];
      core::RobotState s;
      s.stamp = r.stamp + shift;
      s.X_WT = r.X_WT;
      if (next_ > 0) {
        const datasets::RobotSample& p = robot_[next_ - 1];
        const double h = core::ToSeconds(r.stamp - p.stamp);
        s.V_WT_W.tail<3>() = (r.X_WT.translation() - p.X_WT.translation()) / h;
        s.V_WT_W.head<3>() = core::LogSO3(r.X_WT.linear() * p.X_WT.linear().transpose()) / h;
      }
      robot_state.Send(s);
      next_.store(next_.load() + 1);
    }
  }
  bool done() const { return next_.load() >= robot_.size(); }
  std::size_t sent() const { return next_.load(); }

  core::OutputPort<core::RobotState>& robot_state;

 private:
  const std::vector<datasets::RobotSample>& robot_;
  Duration offset_;
  PlaybackClock& playback_;
  std::atomic<std::size_t> next_{0};
};

/// Plays the frames at their exposure stamps (polled at the control rate), decoded ahead on
/// worker threads (datasets::FramePrefetcher: a few frames in flight). Checks each image against
/// the camera it claims to come from before perception sees it.
class DatasetCameraNode final : public core::Node {
 public:
  DatasetCameraNode(const datasets::Dataset& ds, const std::string& where, Duration offset,
                    PlaybackClock& playback)
      : core::Node("camera"),
        image(DeclareOutput<core::ImageFrame>("image")),
        ds_(ds),
        where_(where),
        offset_(offset),
        playback_(playback),
        prefetch_(ds) {
    RunPeriodically(kControlPeriod, offset);
  }
  void Process(const core::TickContext& ctx) override {
    const Duration shift = playback_.Shift(ctx.now, offset_);
    while (true) {
      if (!pending_) {
        if (next_ >= ds_.frames().size()) return;
        // Not due yet: do not wait on the decoder (it would stall the 1 kHz group in live runs).
        if (ds_.frames()[next_].stamp + shift > ctx.now) return;
        pending_ = prefetch_.Next();
        if (!pending_) return;
        Check(*pending_, ds_.frames()[next_]);
        pending_->stamp += shift;
        ++next_;
      }
      if (pending_->stamp > ctx.now) return;
      image.Send(*pending_);
      sent_.store(sent_.load() + 1);
      pending_.reset();
    }
  }
  std::size_t sent() const { return sent_.load(); }

  core::OutputPort<core::ImageFrame>& image;

 private:
  void Check(const core::ImageFrame& f, const datasets::FrameRecord& record) const {
    const datasets::CameraInfo& cam = ds_.info().cameras[0];
    if (f.left.cols != cam.width_px || f.left.rows != cam.height_px) {
      throw core::InputError(where_ + "/" + record.left_path + ": image is " +
                             std::to_string(f.left.cols) + "x" + std::to_string(f.left.rows) +
                             " but the intrinsics are for " + std::to_string(cam.width_px) + "x" +
                             std::to_string(cam.height_px));
    }
    if (f.left.type() != CV_8UC1) {
      throw core::InputError(where_ + "/" + record.left_path + ": expected 8-bit grey");
    }
  }

  const datasets::Dataset& ds_;
  std::string where_;
  Duration offset_;
  PlaybackClock& playback_;
  datasets::FramePrefetcher prefetch_;
  std::optional<core::ImageFrame> pending_;
  std::size_t next_ = 0;
  std::atomic<std::size_t> sent_{0};
};

/// The condition's fixture on the recorded tool pose, one run per robot sample: what the operator
/// would have felt at that pose with this perception.
/// Collects the fixture's wrench (every 10th tick) and its peak: a sink, read after the run.
class WrenchLogNode final : public core::Node {
 public:
  explicit WrenchLogNode(std::size_t ticks)
      : core::Node("wrench_log"), command(DeclareInput<FixtureCommand>("command")) {
    RunOnInput(command);
    rows_.reserve(ticks / 10 + 2);
  }
  void Process(const core::TickContext&) override {
    const FixtureCommand& c = command.value();
    max_force_n_ = std::max(max_force_n_, c.w_Tp.tail<3>().norm());
    stats_.Add(c);
    if (tick_++ % 10 == 0) {
      rows_.push_back({c.stamp.seconds(), c.beta_pb, c.d_m, c.w_Tp(3), c.w_Tp(4), c.w_Tp(5),
                       c.w_Tp(0), c.w_Tp(1), c.w_Tp(2)});
    }
  }
  std::vector<std::vector<double>>& rows() { return rows_; }
  double max_force_n() const { return max_force_n_; }
  const CommandStats& stats() const { return stats_; }

  core::InputPort<FixtureCommand>& command;

 private:
  CommandStats stats_;
  std::vector<std::vector<double>> rows_;
  double max_force_n_ = 0.0;
  std::int64_t tick_ = 0;
};

/// The replay graph of a recording: built once for either scheduler.
struct ReplayGraph {
  CubesatScenario scenario;
  std::vector<std::string> warnings;  ///< what the recording lacks, said in the report
  std::string where;                  ///< the recording, as errors and warnings name it
  Stamp start;
  std::unique_ptr<PlaybackClock> playback;
  PerceptionChain chain;  // before the graph: its fault clock outlives the nodes
  std::optional<core::Graph> graph;
  RobotSourceNode* robot = nullptr;
  DatasetCameraNode* camera = nullptr;                    // the recording's frames, or
  perception::CameraSourceNode* camera_source = nullptr;  // a camera outside it (live only)
  LocaliserNode* localiser = nullptr;
  FixtureNode* fixture = nullptr;
  WrenchLogNode* log = nullptr;
  DisplayTapNode* display_tap = nullptr;
};

}  // namespace

CubesatScenario CubesatReplayScenario(const datasets::Dataset& ds, const std::string& where,
                                      const CubesatScenario& tuning,
                                      std::vector<std::string>* warnings_out) {
  const datasets::DatasetInfo& info = ds.info();
  if (ds.robot().empty()) {
    throw core::InputError(where +
                           "/robot.csv: no robot poses; replay needs X_WT to place the target in "
                           "the world");
  }
  if (info.cameras.empty() || !info.cameras[0].X_TC) {
    throw core::InputError(where + "/dataset.yaml: cameras[0] needs X_TC (in-hand camera)");
  }
  if (info.tool_frame != "insertion") {
    throw core::InputError(
        where + "/dataset.yaml: tool_frame is " +
        (info.tool_frame.empty() ? std::string("missing") : "'" + info.tool_frame + "'") +
        ", expected 'insertion' (robot.csv's T with z along the insertion direction; a CubeSat "
        "recording without it holds the simulator's old tool frame: record it again with "
        "`vsfix run --record`)");
  }
  if (info.condition.empty()) {
    throw core::InputError(where + "/dataset.yaml: condition missing (the fixture to replay: " +
                           "vision_corrected, static, rotational or visp_servo)");
  }
  const datasets::CameraInfo& cam = info.cameras[0];
  const datasets::ObjectInfo& target = datasets::FindObject(info, "target", where);
  const datasets::ObjectInfo& subsystem = datasets::FindObject(info, "subsystem", where);

  // The scenario the graph's nodes are built from: tuning (detector, tracker, fixture gains,
  // latency) from `tuning`; geometry, camera, condition and seed from the recording.
  CubesatScenario s = tuning;
  s.condition = ParseCondition(info.condition, where);
  s.seed = info.seed;
  s.scene.camera.width_px = cam.width_px;
  s.scene.camera.height_px = cam.height_px;
  s.scene.camera.fx_px = cam.K(0, 0);
  s.scene.camera.fy_px = cam.K(1, 1);
  s.scene.camera.cx_px = cam.K(0, 2);
  s.scene.camera.cy_px = cam.K(1, 2);
  // The detector undistorts each image with the declared lens (OpenCV's model). Of the 0, 4, 5,
  // 8, 12 or 14 terms the reader takes, it uses the radial-tangential k1 k2 p1 p2 [k3] only.
  if (cam.distortion.size() > 5) {
    throw core::InputError(
        where + "/dataset.yaml: cameras[0].distortion has " +
        std::to_string(cam.distortion.size()) +
        " coefficients; the CubeSat detector takes 0, 4 or 5 (k1 k2 p1 p2 [k3])");
  }
  s.scene.camera.distortion.setZero();
  for (std::size_t i = 0; i < cam.distortion.size(); ++i) {
    s.scene.camera.distortion[static_cast<int>(i)] = cam.distortion[i];
  }
  s.X_TpC = *cam.X_TC;
  s.scene.X_CS_nominal = subsystem.X_WO_nominal;
  s.X_WBp_twin = target.X_WO_nominal;
  std::vector<std::string> warnings;
  const auto size = [&](const char* key, double& v) {
    if (const auto it = target.params.find(key); it != target.params.end()) {
      v = it->second;
      return;
    }
    std::ostringstream w;
    w << where << "/dataset.yaml: object 'target' has no params." << key << "; the scenario's "
      << v * 1e3 << " mm is assumed (a part of another size is detected off by the difference)";
    warnings.push_back(w.str());
  };
  size("width_m", s.scene.connector_width_m);
  size("height_m", s.scene.connector_height_m);
  SubsystemModelOf(s.scene).connector.Validate();

  if (warnings_out) *warnings_out = std::move(warnings);
  return s;
}

namespace {

std::unique_ptr<ReplayGraph> BuildReplayGraph(
    const datasets::Dataset& ds, const std::string& where, const CubesatScenario& tuning,
    std::shared_ptr<perception::CameraSource> camera_source = nullptr,
    perception::CameraSourceNodeOptions camera_options = {}, bool display_tap = false) {
  std::vector<std::string> warnings;
  const CubesatScenario s = CubesatReplayScenario(ds, where, tuning, &warnings);
  const datasets::CameraInfo& cam = ds.info().cameras[0];
  const auto& robot = ds.robot();
  const auto& frames = ds.frames();
  // Frames without a robot pose around them get no expected-pose gate and no pose at their
  // exposure: none covered is an error, some a warning.
  std::size_t uncovered = 0;
  for (const datasets::FrameRecord& f : frames) {
    if (f.stamp < robot.front().stamp || f.stamp > robot.back().stamp) ++uncovered;
  }
  if (!frames.empty() && uncovered == frames.size()) {
    throw core::InputError(where + "/robot.csv: its stamps (" +
                           std::to_string(robot.front().stamp.seconds()) + " to " +
                           std::to_string(robot.back().stamp.seconds()) +
                           " s) cover none of the frames' exposures; replay needs the tool pose "
                           "at each image");
  }
  if (uncovered > 0) {
    warnings.push_back(where + "/robot.csv: " + std::to_string(uncovered) + " of " +
                       std::to_string(frames.size()) +
                       " frames lie outside its stamps; they have no tool pose at their exposure "
                       "(no expected-pose gate, no place in the world)");
  }
  auto g = std::make_unique<ReplayGraph>();
  g->scenario = s;
  g->warnings = std::move(warnings);
  g->where = where;
  g->start = robot.front().stamp;
  if (!frames.empty()) g->start = std::min(g->start, frames.front().stamp);
  g->playback = std::make_unique<PlaybackClock>(g->start);

  core::GraphBuilder b;
  RobotSourceNode& robot_source =
      b.Add<RobotSourceNode>(robot, robot.front().stamp - g->start, *g->playback);
  core::OutputPort<core::ImageFrame>* image = nullptr;
  if (camera_source) {
    camera_options.width_px = cam.width_px;
    camera_options.height_px = cam.height_px;
    camera_options.poll_period = kControlPeriod;
    g->camera_source =
        &b.Add<perception::CameraSourceNode>(std::move(camera_source), camera_options);
    image = &g->camera_source->image;
  } else {
    g->camera = &b.Add<DatasetCameraNode>(
        ds, where, frames.empty() ? Duration{0} : frames.front().stamp - g->start, *g->playback);
    image = &g->camera->image;
  }
  PerceptionChain chain =
      AddPerceptionChain(b, s, *image, robot_source.robot_state, frames.size() + 1);
  FixtureNode& fixture = AddFixture(b, s, chain);
  WrenchLogNode& log = b.Add<WrenchLogNode>(robot.size());
  b.Connect(fixture.command, log.command);
  if (display_tap) g->display_tap = &AddDisplayTap(b, s, *image, chain, fixture.command);
  g->graph.emplace(std::move(b).Build());
  g->robot = &robot_source;
  g->localiser = chain.localiser;
  g->chain = std::move(chain);
  g->fixture = &fixture;
  g->log = &log;
  return g;
}

// Perception against the recording's ground truth, per measurement the localiser used. Stamps of
// the graph's messages are on the scheduler's clock: `shift` maps them back to the recording's.
CubesatReplayResult Collect(const datasets::Dataset& ds, ReplayGraph& g, Duration shift) {
  const datasets::CameraInfo& cam = ds.info().cameras[0];
  std::map<std::int64_t, core::Isometry3d> gt_X_CB;
  std::map<std::int64_t, double> gt_visible;
  for (const auto& gt : ds.ground_truth()) {
    if (gt.object == "target" && gt.frame == cam.name) gt_X_CB[gt.stamp.ns] = gt.X_FO;
  }
  for (const auto& v : ds.visibility()) {
    if (v.object == "target" && v.camera == cam.name) gt_visible[v.stamp.ns] = v.visible_fraction;
  }
  CubesatReplayResult out;
  out.condition = g.scenario.condition;
  out.warnings = g.warnings;
  if (gt_X_CB.empty()) {
    out.warnings.push_back(g.where +
                           "/ground_truth.csv: no ground truth of object 'target' in "
                           "camera '" +
                           cam.name + "': the connector's accuracy is not measured");
  }
  if (gt_visible.empty()) {
    out.warnings.push_back(
        g.where + "/visibility.csv: no true visible fraction of 'target' in camera '" + cam.name +
        "': the detection rate over frames >= 65 % visible is not measured");
  }
  out.has_pose_truth = !gt_X_CB.empty();
  out.has_visible_truth = !gt_visible.empty();
  out.frames = ds.frames().size();
  out.robot_poses = ds.robot().size();
  out.detections = g.localiser->log();
  for (CubesatDetectionSample& d : out.detections) {
    d.stamp -= shift;
    d.target.stamp -= shift;
    const auto visible_it = gt_visible.find(d.stamp.ns);
    const double visible = visible_it != gt_visible.end() ? visible_it->second : -1.0;
    const bool ok = d.status == core::DetectionStatus::kOk;
    if (visible >= 0.65) {
      ++out.eligible_frames;
      if (ok) ++out.detected_eligible_frames;
    }
    double e_lat = -1, e_yaw = -1;
    const auto gt_it = gt_X_CB.find(d.stamp.ns);
    if (ok && gt_it != gt_X_CB.end()) {
      const core::Isometry3d& X_CB = gt_it->second;
      e_lat = (d.X_CB.translation() - X_CB.translation()).head<2>().norm();
      e_yaw = std::abs(std::remainder(YawInImage(d.X_CB) - YawInImage(X_CB), 2 * std::numbers::pi));
      out.lateral_m.Add(e_lat);
      out.yaw_rad.Add(e_yaw);
      if (visible >= 0.65) {
        out.lateral_visible65_m.Add(e_lat);
        out.yaw_visible65_rad.Add(e_yaw);
      }
    }
    if (ok) out.target_latency_s.push_back(d.latency_s);
    out.frame_rows.push_back({static_cast<double>(d.frame_index), d.stamp.seconds(),
                              static_cast<double>(static_cast<int>(d.status)), visible,
                              d.visible_fraction, e_lat, e_yaw});
  }
  out.frames_sent =
      g.camera ? g.camera->sent() : static_cast<std::size_t>(g.camera_source->Report().frames_sent);
  out.wrench_rows = std::move(g.log->rows());
  for (auto& row : out.wrench_rows) row[0] -= core::ToSeconds(shift);
  out.max_force_n = g.log->max_force_n();
  out.wrench = g.log->stats().wrench;
  out.faults = g.chain.Report();
  g.log->stats().AddTo(out.faults);
  out.recording_s = core::ToSeconds(ds.robot().back().stamp - g.start);
  return out;
}

}  // namespace

CubesatReplayResult ReplayCubesat(const datasets::Dataset& ds, const std::string& where,
                                  const CubesatScenario& tuning) {
  const core::SteadyClock clock;
  const core::Stamp wall0 = clock.Now();
  const std::unique_ptr<ReplayGraph> g = BuildReplayGraph(ds, where, tuning);
  {
    core::ReplayScheduler scheduler(*g->graph, g->start);
    scheduler.RunUntil(ds.robot().back().stamp);
  }
  CubesatReplayResult out = Collect(ds, *g, Duration{0});
  out.wall_time_s = core::ToSeconds(clock.Now() - wall0);
  return out;
}

CubesatSourceLiveResult RunCubesatLiveFromDataset(const datasets::Dataset& ds,
                                                  const std::string& where,
                                                  const CubesatScenario& tuning,
                                                  const CubesatSourceLiveOptions& options) {
  const core::SteadyClock clock;
  std::shared_ptr<perception::CameraSource> camera;
  if (options.open_camera) camera = options.open_camera(clock);
  const std::unique_ptr<ReplayGraph> g = BuildReplayGraph(
      ds, where, tuning, std::move(camera), options.camera, static_cast<bool>(options.on_frame));
  core::LiveOptions lo;
  lo.trigger_queue_capacity = 512;  // the 1 kHz robot states ride out a slow detection
  core::LiveScheduler scheduler(*g->graph, clock, lo);
  CubesatSourceLiveResult result;
  const Stamp t0 = clock.Now();
  scheduler.Start();
  const double period_s = options.on_frame
                              ? std::min(options.status_period_s, options.display_period_s)
                              : options.status_period_s;
  const auto period = std::chrono::duration<double>(period_s);
  const double recording_s = core::ToSeconds(ds.robot().back().stamp - g->start);
  CubesatDisplayFrame frame;
  std::uint64_t frame_seen = 0;
  Stamp next_status = t0;
  while (true) {
    std::this_thread::sleep_for(period);
    if (g->display_tap && g->display_tap->Take(frame, frame_seen)) options.on_frame(frame);
    if (clock.Now() < next_status) continue;
    next_status = clock.Now() + core::DurationFromSeconds(options.status_period_s);
    result.status = g->fixture->status();
    result.status.time_s = std::min(core::ToSeconds(clock.Now() - t0), recording_s);
    result.status.done = g->robot->done();
    if (options.on_status) options.on_status(result.status, scheduler.Report());
    if (result.status.done || scheduler.failed()) break;
    if (options.duration_s > 0 && core::ToSeconds(clock.Now() - t0) >= options.duration_s) break;
    if (options.stop_requested && options.stop_requested()) {
      result.interrupted = true;
      break;
    }
  }
  // Let the last detections through (the modelled latency is replay's; here it is real).
  if (!scheduler.failed()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  scheduler.Stop();  // rethrows a node's error (a corrupt frame: InputError naming the file)
  result.report = scheduler.Report();
  const Duration shift = g->playback->shift();
  result.replay = Collect(ds, *g, shift);
  result.replay.recording_s =
      core::ToSeconds(ds.robot()[std::max<std::size_t>(g->robot->sent(), 1) - 1].stamp - g->start);
  result.replay.wall_time_s = result.report.elapsed_s;
  if (g->camera_source) result.camera = g->camera_source->Report();
  return result;
}

}  // namespace vsfix::studies
