// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The task board study of paper 001 (section IV-V): a simulated teleoperator runs the 5-step
// sequence (press the blue button, remove the plug, insert it in the second port, open the door,
// press the red button) on the leader of a leader-follower pair over a delayed channel (TDPA-ER
// with drift compensation), with or without the CAD-derived fixtures of `vsfix design`, which
// are placed in the robot frame through the board's pose from the scene camera's AprilTag.
//
// The operator (ours, from motor parameters, not fitted to 001's figures):
//   - moves the hand by proprioception towards an aim at a participant's speed (minimum-jerk
//     like: the aim is approached at most at `speed_m_per_s`, decelerating over `brake_m`);
//   - corrects the aim from the video, which shows the follower `video_latency_s` plus the
//     one-way delay late, with a glance's noise (`see_noise_m` across the view, `depth_noise_m`
//     along it): move, wait until the seen follower has come to rest, look, correct, until the
//     seen error is within the move's tolerance (move-and-wait under delay);
//   - with fixtures, goes with the guidance it feels: a felt pull moves the hand along it, and
//     once pulled into a free region it takes that as "there" without waiting for the video;
//   - grasps with an error (`grasp_noise_m`) and compensates the plug's offset in the gripper by
//     what it sees (`grasp_compensation`);
//   - presses by aiming `press_depth_m` below a face; a task not done in `task_timeout_s` is
//     skipped (001: after 60 s), and the coordinator advances the sequence.
// Metrics as 001: success per task, execution time (sequence start to the last task's end) and
// the follower's total distance travelled.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "vsfix/core/schema.h"
#include "vsfix/datasets/dataset.h"
#include "vsfix/fixtures/fixture_sequence.h"
#include "vsfix/sim/leader_follower.h"
#include "vsfix/sim/task_board.h"
#include "vsfix/studies/taskboard/board_vision.h"

namespace vsfix::datasets {
class DatasetWriter;
}

namespace vsfix::studies {

inline constexpr int kTaskboardTasks = 5;
/// Whether the board's signals show task `task`'s event: the blue button pressed, the plug out of
/// port 0, a plug seated in port 1, the door past `door_open_rad`, the red button pressed.
bool TaskboardTaskEvent(int task, const fixtures::BoardSignals& board, double door_open_rad);
/// "press_blue", "remove_plug", "insert_plug", "open_door", "press_red".
const char* TaskboardTaskName(int task);

struct TaskboardOperatorConfig {
  double speed_m_per_s = 0.08;          ///< hand speed of a deliberate reach
  double brake_m = 0.02;                ///< slows down linearly within this of the aim
  double reaction_s = 0.25;             ///< from seeing to acting
  double video_latency_s = 0.05;        ///< camera + display, on top of the network delay
  double settle_speed_m_per_s = 0.004;  ///< "the follower has stopped" in the video
  double see_noise_m = 0.001;           ///< a glance's error across the view (per axis)
  double depth_noise_m = 0.002;         ///< and along it (vertical here)
  double tolerance_m = 0.003;           ///< reach accuracy the operator aims for before acting
  double insert_tolerance_m = 0.001;    ///< aligning the peg over a bore
  double grasp_noise_m = 0.002;         ///< where the fingers close relative to the aim (per axis)
  double grasp_compensation = 0.7;      ///< share of the seen grasp offset the aim corrects
  double press_depth_m = 0.004;         ///< aims this far below a face to press it
  double follow_guidance = 0.8;         ///< share of a felt fixture pull the hand goes with
  double felt_threshold_n = 0.3;        ///< a pull felt as guidance
  double task_timeout_s = 60.0;         ///< 001: skip after 60 s

  template <class Archive>
  void Serialize(Archive& a) {
    a.Field("speed_m_per_s", speed_m_per_s, core::AboveUpTo(0.0, 1.0), "hand reach speed (m/s)");
    a.Field("brake_m", brake_m, core::AboveUpTo(0.0, 0.2), "slow-down distance (m)");
    a.Field("reaction_s", reaction_s, core::In(0.0, 2.0), "see-to-act time (s)");
    a.Field("video_latency_s", video_latency_s, core::In(0.0, 1.0), "camera + display (s)");
    a.Field("settle_speed_m_per_s", settle_speed_m_per_s, core::AboveUpTo(0.0, 0.1),
            "seen at rest below this (m/s)");
    a.Field("see_noise_m", see_noise_m, core::In(0.0, 0.05), "glance error across (m)");
    a.Field("depth_noise_m", depth_noise_m, core::In(0.0, 0.05), "glance error along (m)");
    a.Field("tolerance_m", tolerance_m, core::AboveUpTo(0.0, 0.05), "reach accuracy (m)");
    a.Field("insert_tolerance_m", insert_tolerance_m, core::AboveUpTo(0.0, 0.05),
            "peg-over-bore accuracy (m)");
    a.Field("grasp_noise_m", grasp_noise_m, core::In(0.0, 0.02), "grasp error per axis (m)");
    a.Field("grasp_compensation", grasp_compensation, core::In(0.0, 1.0),
            "share of the seen grasp offset corrected");
    a.Field("press_depth_m", press_depth_m, core::AboveUpTo(0.0, 0.02), "aim below a face (m)");
    a.Field("follow_guidance", follow_guidance, core::In(0.0, 1.0),
            "share of a felt fixture pull followed");
    a.Field("felt_threshold_n", felt_threshold_n, core::In(0.0, 10.0), "pull felt as guidance");
    a.Field("task_timeout_s", task_timeout_s, core::AboveUpTo(1.0, 600.0), "skip a task after");
  }
};

struct TaskboardScenario {
  int trials = 8;  ///< simulated participants (001: 8), each in every condition
  std::uint64_t seed = 1;
  int threads = 2;
  Eigen::Vector3d round_trips_ms = Eigen::Vector3d(0.0, 100.0, 250.0);
  sim::LeaderFollowerConfig teleop;
  sim::TaskBoardConfig board;
  Eigen::Vector3d board_position_m = Eigen::Vector3d(0.40, -0.10, 0.0);  ///< in the robot frame
  double board_yaw_rad = 0.03;
  BoardCameraConfig camera;
  std::string fixtures_file = "taskboard_fixtures.json";  ///< next to the scenario
  TaskboardOperatorConfig op;
  double participant_spread = 0.2;  ///< between-person log-sd of speed and noises
  Eigen::Vector3d start_m = Eigen::Vector3d(0.50, 0.0, 0.12);  ///< tool at rest here (R)
  /// Where the fixtures are evaluated: at the leader's own point (a local, undelayed and so
  /// passive haptic loop: the arms are alike and share the frame) or at the follower's point as
  /// the force packets bring it (001: "the Follower robot EE is evaluated", delayed by the
  /// one-way delay: a delayed spring on the leader).
  bool fixtures_at_follower = false;
  int trace_every_ticks = 20;
  /// `vsfix run taskboard`: the one trial it runs (and records).
  bool run_with_fixtures = true;
  double run_round_trip_ms = 250.0;
  int run_participant = 0;

  template <class Archive>
  void Serialize(Archive& a) {
    a.Field("trials", trials, core::In(1, 1000), "simulated participants");
    a.Field("seed", seed, core::NonNegative(), "participant i's draws are seeded from (seed, i)");
    a.Field("threads", threads, core::In(1, 64), "worker threads (results do not depend on it)");
    a.Field("round_trips_ms", round_trips_ms, core::In(0.0, 2000.0), "001's three delays (ms)");
    a.Section("teleop", [&](auto& s) { teleop.Serialize(s); });
    a.Section("board", [&](auto& s) { board.Serialize(s); });
    a.Field("board_position_m", board_position_m, core::Finite(), "board origin in R (m)");
    a.Field("board_yaw_rad", board_yaw_rad, core::In(-3.2, 3.2), "board yaw in R (rad)");
    a.Section("camera", [&](auto& s) { camera.Serialize(s); });
    a.Field("fixtures_file", fixtures_file, "fixture file from vsfix design (board frame)");
    a.Section("operator", [&](auto& s) {
      op.Serialize(s);
      s.Field("participant_spread", participant_spread, core::In(0.0, 1.0),
              "between-person log-sd of speed and noises");
    });
    a.Field("start_m", start_m, core::Finite(), "tool start (m, R)");
    a.Field("fixtures_at_follower", fixtures_at_follower,
            "evaluate the fixtures at the delayed follower point instead of the leader's");
    a.Field("trace_every_ticks", trace_every_ticks, core::In(1, 100000), "trace decimation");
    a.Section("run", [&](auto& r) {
      r.Field("with_fixtures", run_with_fixtures, "`vsfix run taskboard`: with the fixtures");
      r.Field("round_trip_ms", run_round_trip_ms, core::In(0.0, 2000.0),
              "`vsfix run taskboard`: the channel's round trip (ms)");
      r.Field("participant", run_participant, core::In(0, 999),
              "`vsfix run taskboard`: the simulated participant (as trial i of the study)");
    });
  }
  void Finalize();
  /// Where fixtures_file resolves (relative to the scenario's folder), the sequence read from it
  /// and its door step's angle: set by the loader, once.
  std::string fixtures_path;
  fixtures::FixtureSequenceSpec fixtures_B;
  double door_open_rad = 0.0;
};

/// scenarios/taskboard.yaml (or `path`) with `key=value` overrides; the fixture file is read and
/// checked too (CheckTaskboardFixtures). Throws core::InputError naming the file and key.
TaskboardScenario LoadTaskboardScenarioFile(const std::string& path,
                                            const std::vector<std::string>& overrides);

/// The fixture file fits this board: frame "model" or "board" (it is placed through the board's
/// pose), 5 steps, button and port events on items 0-1, a door step. Returns the door step's
/// angle. Throws core::InputError naming `file` and the JSON path.
double CheckTaskboardFixtures(const fixtures::FixtureSequenceSpec& spec, const std::string& file);

struct TaskboardTrialResult {
  std::array<bool, kTaskboardTasks> success{};
  std::array<double, kTaskboardTasks> task_time_s{};
  double time_s = 0.0;              ///< the whole sequence
  double distance_m = 0.0;          ///< follower path length
  double board_pose_error_m = 0.0;  ///< largest plate-corner error of the vision pose
  int handle_slips = 0;
  double max_jam_n = 0.0;
  std::vector<Eigen::Vector3f> follower_B;  ///< decimated follower path in the board frame
};

/// One trial. With `recorder` (opened with TaskboardDatasetInfo): the scene camera's image of the
/// board (frame 0) and its true pose (ground truth `board`), then every control tick: the stream
/// `leader` (kTaskboardLeaderColumns: the leader's point, the follower's point as the leader knows
/// it, the fixture sequence's force, the board's signals it was given, the task at the tick's end,
/// the coordinator's key presses) and the follower's point in robot.csv.
TaskboardTrialResult RunTaskboardTrial(const TaskboardScenario& s, bool with_fixtures,
                                       double round_trip_ms, int participant,
                                       datasets::DatasetWriter* recorder = nullptr);

inline const std::vector<std::string> kTaskboardLeaderColumns = {
    "leader_x_m",         "leader_y_m",         "leader_z_m",
    "follower_known_x_m", "follower_known_y_m", "follower_known_z_m",
    "fixture_fx_n",       "fixture_fy_n",       "fixture_fz_n",
    "button0_pressed",    "button1_pressed",    "port0_occupied",
    "port1_occupied",     "door_angle_rad",     "task",
    "key_presses"};

/// The dataset.yaml of a recorded trial: scenario "taskboard", condition "with" / "without"
/// (fixtures), the scene camera "scene" (K, size; no distortion), rates_hz.control, objects
/// "board" (params: the tag's id, size and centre on the board, the door step's angle, the round
/// trip, the participant, fixtures_at_follower), "scene_camera" (X_WO_nominal = X_RC, params
/// eye / look-at) and "tool_start" (X_WO_nominal: where the tool rests at the start), and the
/// stream "leader".
datasets::DatasetInfo TaskboardDatasetInfo(const TaskboardScenario& s, bool with_fixtures,
                                           double round_trip_ms, int participant);

/// `vsfix replay` of a task board recording: the board's pose from the recorded scene image (the
/// project's AprilTag detector, as in the trial), the scenario's fixture sequence placed through
/// it, and the sequence run on the recorded points and board signals with the recorded key
/// presses. Success and time per task, execution time and distance from the recording.
struct TaskboardReplayResult {
  TaskboardTrialResult figures;
  bool with_fixtures = false;
  double round_trip_ms = 0.0;
  std::size_t ticks = 0;
  /// The replayed sequence's force against the recorded one, largest |difference| (N): 0 when
  /// the replay's fixtures and board pose are the recorded ones.
  double force_difference_max_n = 0.0;
  /// Warnings, one sentence each: settings that are not the recorded ones, a recording cut
  /// short (the ticks every table holds are replayed).
  std::vector<std::string> differences;
};
/// Throws core::InputError naming the file and field for a recording that is not a task board
/// trial's (no scene frame, a missing object param or stream column, ticks that do not line up,
/// a board the scene image does not show).
TaskboardReplayResult ReplayTaskboard(const datasets::Dataset& ds, const std::string& dir,
                                      const TaskboardScenario& s);

struct TaskboardJob {
  bool with_fixtures = false;
  int delay = 0;  ///< index into round_trips_ms
  int participant = 0;
};
struct TaskboardStudy {
  TaskboardScenario scenario;
  std::vector<TaskboardJob> jobs;
  std::vector<TaskboardTrialResult> results;
  std::vector<char> ran;  ///< by job: 1 when this run computed it (a shard runs some)
  double wall_time_s = 0.0;
};
/// Every job, or with `shards` > 1 only the jobs j with j % shards == shard (the others keep
/// default results and ran[j] = 0): a shard of the study, for running it across machines. A
/// trial depends only on the scenario and its job, so the shards' results are the unsharded
/// run's.
TaskboardStudy RunTaskboardStudy(const TaskboardScenario& s, int shard = 0, int shards = 1);
/// The study's trials in their order: with / without fixtures x round trips x participants.
std::vector<TaskboardJob> TaskboardJobs(const TaskboardScenario& s);

}  // namespace vsfix::studies
