// SPDX-License-Identifier: GPL-2.0-or-later
// A task board trial's recording (TaskboardDatasetInfo) and its replay: the board's pose from the
// recorded scene image, then the fixture sequence on the recorded points and board signals.
#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "vsfix/cad/task_board.h"
#include "vsfix/core/error.h"
#include "vsfix/core/schema.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/fixtures/fixture_file.h"
#include "vsfix/studies/taskboard/study.h"

namespace vsfix::studies {

namespace {

// The largest plate-corner distance between two board poses (the trial's measure).
double PlateCornerError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const cad::TaskBoardDesign design;
  double worst = 0.0;
  for (double x : {0.0, design.length_m}) {
    for (double y : {0.0, design.width_m}) {
      const Eigen::Vector3d p(x, y, 0.0);
      worst = std::max(worst, (a * p - b * p).norm());
    }
  }
  return worst;
}

}  // namespace

datasets::DatasetInfo TaskboardDatasetInfo(const TaskboardScenario& s, bool with_fixtures,
                                           double round_trip_ms, int participant) {
  datasets::DatasetInfo info;
  info.name = std::string("taskboard_") + (with_fixtures ? "with" : "without") + "_" +
              std::to_string(static_cast<int>(round_trip_ms)) + "ms";
  info.scenario = "taskboard";
  info.condition = with_fixtures ? "with" : "without";
  info.seed = s.seed;
  datasets::CameraInfo scene;
  scene.name = "scene";
  scene.width_px = s.camera.width_px;
  scene.height_px = s.camera.height_px;
  scene.K = s.camera.K();
  info.cameras = {scene};
  info.rates_hz = {{"control", s.teleop.rate_hz}};
  datasets::ObjectInfo board{"board",
                             Eigen::Isometry3d::Identity(),
                             {{"tag_id", static_cast<double>(s.camera.tag_id)},
                              {"tag_size_m", s.camera.tag_size_m},
                              {"tag_centre_x_m", s.camera.tag_centre_B_m.x()},
                              {"tag_centre_y_m", s.camera.tag_centre_B_m.y()},
                              {"tag_centre_z_m", s.camera.tag_centre_B_m.z()},
                              {"door_open_rad", s.door_open_rad},
                              {"round_trip_ms", round_trip_ms},
                              {"participant", static_cast<double>(participant)},
                              {"fixtures_at_follower", s.fixtures_at_follower ? 1.0 : 0.0},
                              {"task_timeout_s", s.op.task_timeout_s}}};
  datasets::ObjectInfo camera{"scene_camera",
                              s.camera.PoseRC(),
                              {{"eye_x_m", s.camera.eye_m.x()},
                               {"eye_y_m", s.camera.eye_m.y()},
                               {"eye_z_m", s.camera.eye_m.z()},
                               {"look_at_x_m", s.camera.look_at_m.x()},
                               {"look_at_y_m", s.camera.look_at_m.y()},
                               {"look_at_z_m", s.camera.look_at_m.z()}}};
  Eigen::Isometry3d X_start = Eigen::Isometry3d::Identity();
  X_start.translation() = s.start_m;
  info.objects = {board, camera, {"tool_start", X_start, {}}};
  info.streams = {{"leader", kTaskboardLeaderColumns}};
  return info;
}

TaskboardReplayResult ReplayTaskboard(const datasets::Dataset& ds, const std::string& dir,
                                      const TaskboardScenario& scenario) {
  const datasets::DatasetInfo& info = ds.info();
  const std::string yaml = dir + "/dataset.yaml";
  TaskboardReplayResult out;
  if (info.condition != "with" && info.condition != "without") {
    throw core::InputError(yaml + ": condition '" + info.condition +
                           "' is not a task board condition (with, without)");
  }
  out.with_fixtures = info.condition == "with";
  const datasets::ObjectInfo& board = datasets::FindObject(info, "board", dir);
  const datasets::ObjectInfo& camera_object = datasets::FindObject(info, "scene_camera", dir);
  out.round_trip_ms = datasets::FindParam(board, "round_trip_ms", dir);
  const auto rate = info.rates_hz.find("control");
  if (rate == info.rates_hz.end() || !(rate->second >= 100.0 && rate->second <= 20000.0)) {
    throw core::InputError(yaml + ": rates_hz.control must be in [100, 20000] Hz (the trial's)");
  }
  const double dt = 1.0 / rate->second;

  // The scene camera as recorded (its image, intrinsics, calibrated pose and the board's tag).
  if (info.cameras.size() != 1 || ds.frames().empty()) {
    throw core::InputError(yaml +
                           ": a task board recording has one camera ('scene') and its "
                           "frame 0");
  }
  BoardCameraConfig camera = scenario.camera;
  const datasets::CameraInfo& scene = info.cameras.front();
  camera.width_px = scene.width_px;
  camera.height_px = scene.height_px;
  camera.fx_px = scene.K(0, 0);
  camera.fy_px = scene.K(1, 1);
  camera.cx_px = scene.K(0, 2);
  camera.cy_px = scene.K(1, 2);
  camera.eye_m = Eigen::Vector3d(datasets::FindParam(camera_object, "eye_x_m", dir),
                                 datasets::FindParam(camera_object, "eye_y_m", dir),
                                 datasets::FindParam(camera_object, "eye_z_m", dir));
  camera.look_at_m = Eigen::Vector3d(datasets::FindParam(camera_object, "look_at_x_m", dir),
                                     datasets::FindParam(camera_object, "look_at_y_m", dir),
                                     datasets::FindParam(camera_object, "look_at_z_m", dir));
  const double tag_id = datasets::FindParam(board, "tag_id", dir);
  if (!(tag_id >= 0 && tag_id <= 586 && tag_id == std::floor(tag_id))) {
    throw core::InputError(yaml + ": objects.board.params.tag_id must be a tag36h11 id, got " +
                           core::ShortestNumber(tag_id));
  }
  camera.tag_id = static_cast<int>(tag_id);
  camera.tag_size_m = datasets::FindParam(board, "tag_size_m", dir);
  if (!(camera.tag_size_m > 0.0 && camera.tag_size_m <= 0.5)) {
    throw core::InputError(yaml + ": objects.board.params.tag_size_m must be in (0, 0.5] m, got " +
                           core::ShortestNumber(camera.tag_size_m));
  }
  if (scene.K(0, 1) != 0.0) {
    throw core::InputError(
        yaml + ": cameras.scene.K has a skew (K[1] = " + core::ShortestNumber(scene.K(0, 1)) +
        "); the board's tag pose takes a camera without one");
  }
  if (!camera.PoseRC().isApprox(camera_object.X_WO_nominal, 1e-9)) {
    throw core::InputError(yaml +
                           ": objects.scene_camera.X_WO_nominal is not the pose its eye_* "
                           "and look_at_* params give (the replay places the camera by "
                           "them)");
  }
  camera.tag_centre_B_m = Eigen::Vector3d(datasets::FindParam(board, "tag_centre_x_m", dir),
                                          datasets::FindParam(board, "tag_centre_y_m", dir),
                                          datasets::FindParam(board, "tag_centre_z_m", dir));
  if (!scene.distortion.empty() && std::any_of(scene.distortion.begin(), scene.distortion.end(),
                                               [](double d) { return d != 0.0; })) {
    throw core::InputError(yaml +
                           ": cameras.scene.distortion: the board's tag pose takes a "
                           "pinhole camera; undistorted images only");
  }
  const BoardPoseEstimate seen = EstimateBoardPose(camera, ds.LoadFrame(0).left);
  if (!seen.found) {
    throw core::InputError(dir + "/frames.csv: frame 0 does not show the board's tag " +
                           std::to_string(camera.tag_id));
  }
  bool board_truth = false;
  for (const datasets::GroundTruthSample& g : ds.ground_truth()) {
    if (g.object == "board") {
      out.figures.board_pose_error_m = PlateCornerError(seen.X_RB, g.X_FO);
      board_truth = true;
      break;
    }
  }
  if (!board_truth) {
    out.differences.push_back(
        "ground_truth.csv has no 'board' row: the board pose's error is not measured (0)");
  }

  // The settings the replay takes from the scenario, where they are not the recorded ones.
  const bool at_follower = datasets::FindParam(board, "fixtures_at_follower", dir) != 0.0;
  if (at_follower != scenario.fixtures_at_follower) {
    out.differences.push_back(std::string("the replay's fixtures_at_follower is ") +
                              (scenario.fixtures_at_follower ? "true" : "false") +
                              ", the recorded " + (at_follower ? "true" : "false") +
                              " (the sequence runs on the replay's point)");
  }
  const double task_timeout_s = datasets::FindParam(board, "task_timeout_s", dir);
  if (!(task_timeout_s > 0.0)) {
    throw core::InputError(yaml + ": objects.board.params.task_timeout_s must be > 0, got " +
                           core::ShortestNumber(task_timeout_s));
  }
  if (task_timeout_s != scenario.op.task_timeout_s) {
    out.differences.push_back("the replay's operator.task_timeout_s is " +
                              core::ShortestNumber(scenario.op.task_timeout_s) +
                              " s, the recorded " + core::ShortestNumber(task_timeout_s) +
                              " s (success is counted with the recorded)");
  }
  const double door_open_rad = datasets::FindParam(board, "door_open_rad", dir);
  if (door_open_rad != scenario.door_open_rad) {
    out.differences.push_back("the replay's fixture file opens the door at " +
                              core::ShortestNumber(scenario.door_open_rad) +
                              " rad, the recorded at " + core::ShortestNumber(door_open_rad) +
                              " (the sequence runs on the replay's file)");
  }

  // The stream, every row on the control ticks, robot.csv on the same ones.
  const auto stream = ds.streams().find("leader");
  if (stream == ds.streams().end()) {
    throw core::InputError(yaml + ": streams has no 'leader' (a task board recording has it)");
  }
  const datasets::StreamTable& leader = stream->second;
  const std::string leader_file = dir + "/streams/leader.csv";
  std::array<std::size_t, 16> c{};
  if (kTaskboardLeaderColumns.size() != c.size()) {
    throw std::logic_error("ReplayTaskboard: kTaskboardLeaderColumns changed size");
  }
  for (std::size_t i = 0; i < c.size(); ++i) {
    c[i] = leader.Column(kTaskboardLeaderColumns[i], leader_file);
  }
  const std::vector<datasets::RobotSample>& follower = ds.robot();
  // A recording cut short (killed: no recording.complete) has its tables flushed at different
  // moments; the ticks both hold are replayed, and the replay says so.
  const bool complete = datasets::IsRecordingComplete(dir);
  std::size_t n = leader.rows();
  if (!complete) {
    n = std::min(n, follower.size());
    out.differences.push_back("the recording was cut short (no recording.complete): its first " +
                              std::to_string(n) + " ticks are replayed");
  }
  if (n == 0 || (complete && follower.size() != n)) {
    throw core::InputError(dir + ": streams/leader.csv has " + std::to_string(leader.rows()) +
                           " rows and robot.csv " + std::to_string(follower.size()) +
                           ": a task board recording has one of each per control tick");
  }
  const core::Duration tick = core::PeriodOfRate(rate->second);
  for (std::size_t k = 0; k < n; ++k) {
    const core::Stamp expected = core::Stamp{} + core::Duration(tick.count() * std::int64_t(k));
    if (leader.stamps[k] != expected || follower[k].stamp != expected) {
      throw core::InputError(leader_file + ": row " + std::to_string(k + 1) +
                             " (and robot.csv's) must be at control tick " + std::to_string(k) +
                             ", stamp_ns " + std::to_string(expected.ns));
    }
    // The task at the tick's end: a whole number that rises by one (two: the insertion skipped
    // without a plug), and the last row is the tick the sequence ended in (5) or was cut in.
    const double task = leader.At(k, c[14]);
    const double before = k > 0 ? leader.At(k - 1, c[14]) : 0.0;
    const double keys = leader.At(k, c[15]);
    const bool step_ok = task == before || task == before + 1 || (before == 1 && task == 3);
    if (!(task >= 0 && task <= kTaskboardTasks && task == std::floor(task)) || !step_ok ||
        (before == kTaskboardTasks) || !(keys >= 0 && keys <= 2 && keys == std::floor(keys))) {
      throw core::InputError(leader_file + ": row " + std::to_string(k + 1) +
                             ": task must be 0-5, rise by at most one (1 -> 3: the insertion "
                             "skipped) and end the recording at 5, key_presses 0, 1 or 2; got " +
                             core::ShortestNumber(task) + ", " +
                             core::ShortestNumber(leader.At(k, c[15])));
    }
  }

  // The sequence, placed through the board's pose from the recorded image, run on the recorded
  // points and signals; the coordinator's keys where the recording pressed them.
  fixtures::FixtureSequence sequence(
      fixtures::Transformed(scenario.fixtures_B, seen.X_RB, "robot"));
  TaskboardTrialResult& r = out.figures;
  std::array<bool, kTaskboardTasks> event_seen{};
  int task = 0;
  double task_start_s = 0.0;
  Eigen::Vector3d last_x_F =
      datasets::FindObject(info, "tool_start", dir).X_WO_nominal.translation();
  for (std::size_t k = 0; k < n; ++k) {
    auto at = [&](int i) { return leader.At(k, c[static_cast<std::size_t>(i)]); };
    fixtures::BoardSignals signals;
    signals.button_pressed[0] = at(9) != 0.0;
    signals.button_pressed[1] = at(10) != 0.0;
    signals.port_occupied[0] = at(11) != 0.0;
    signals.port_occupied[1] = at(12) != 0.0;
    signals.door_angle_rad = at(13);
    const Eigen::Vector3d point = scenario.fixtures_at_follower
                                      ? Eigen::Vector3d(at(3), at(4), at(5))
                                      : Eigen::Vector3d(at(0), at(1), at(2));
    const fixtures::SequenceOutput vf = sequence.Update(point, signals);
    out.force_difference_max_n = std::max(
        out.force_difference_max_n, (vf.force_n - Eigen::Vector3d(at(6), at(7), at(8))).norm());
    for (int key = 0; key < static_cast<int>(at(15)); ++key) sequence.Skip();
    // The tasks as the trial counted them: the event seen within the task's ticks, the task ended
    // where the next tick's task is higher (two at once: the insertion was skipped without a plug).
    const double t = static_cast<double>(k) * dt;
    if (task < kTaskboardTasks)
      event_seen[task] = event_seen[task] || TaskboardTaskEvent(task, signals, door_open_rad);
    const int next = static_cast<int>(at(14));  // the task at this tick's end
    while (task < next && task < kTaskboardTasks) {
      const bool timed_out = t - task_start_s > task_timeout_s;
      r.success[task] = event_seen[task] && !timed_out;
      r.task_time_s[task] = t - task_start_s;
      task_start_s = t;
      ++task;
      if (task < next && task == 2) {  // skipped: no plug in the fingers
        r.task_time_s[2] = 0.0;
        ++task;
      }
    }
    r.distance_m += (follower[k].X_WT.translation() - last_x_F).norm();
    last_x_F = follower[k].X_WT.translation();
  }
  r.time_s = static_cast<double>(n) * dt;
  out.ticks = n;
  return out;
}

}  // namespace vsfix::studies
