// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/taskboard/study.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <random>

#include "vsfix/cad/task_board.h"
#include "vsfix/core/error.h"
#include "vsfix/core/random.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/fixtures/fixture_file.h"
#include "vsfix/studies/parallel_trials.h"
#include "vsfix/studies/taskboard/board.h"
#include "vsfix/studies/taskboard/passivity.h"

namespace vsfix::studies {

bool TaskboardTaskEvent(int task, const fixtures::BoardSignals& board, double door_open_rad) {
  switch (task) {
    case 0:
      return board.button_pressed[0];
    case 1:
      return !board.port_occupied[0];
    case 2:
      return board.port_occupied[1];
    case 3:
      return board.door_angle_rad > door_open_rad;
    case 4:
      return board.button_pressed[1];
  }
  return false;
}

const char* TaskboardTaskName(int task) {
  static constexpr const char* kNames[kTaskboardTasks] = {"press_blue", "remove_plug",
                                                          "insert_plug", "open_door", "press_red"};
  return task >= 0 && task < kTaskboardTasks ? kNames[task] : "?";
}

void TaskboardScenario::Finalize() {
  CheckRoundTripTeleop(teleop, std::min(round_trips_ms.minCoeff(), run_round_trip_ms));
  board.Validate("board");
}

double CheckTaskboardFixtures(const fixtures::FixtureSequenceSpec& spec, const std::string& file) {
  if (spec.frame != "model" && spec.frame != "board") {
    throw core::InputError(file +
                           ": $.frame: expected \"model\" or \"board\" (the fixtures are "
                           "placed through the board's pose), got \"" +
                           spec.frame + "\"");
  }
  if (spec.steps.size() != kTaskboardTasks) {
    throw core::InputError(file + ": $.steps: the task board sequence has " +
                           std::to_string(kTaskboardTasks) + " steps, got " +
                           std::to_string(spec.steps.size()));
  }
  double door_open_rad = -1.0;
  for (std::size_t i = 0; i < spec.steps.size(); ++i) {
    const fixtures::StepEvent& e = spec.steps[i].advance;
    const bool indexed = fixtures::TakesIndex(e.kind);
    if (indexed && e.index >= 2) {
      throw core::InputError(file + ": $.steps[" + std::to_string(i) +
                             "].advance.index: the board has buttons and ports 0 and 1, got " +
                             std::to_string(e.index));
    }
    if (e.kind == fixtures::StepEventKind::kDoorAngleAbove) door_open_rad = e.threshold_rad;
  }
  if (!(door_open_rad > 0.0)) {
    throw core::InputError(file +
                           ": $.steps: no door_angle_above step with a threshold > 0 (the "
                           "door task ends on it)");
  }
  return door_open_rad;
}

TaskboardScenario LoadTaskboardScenarioFile(const std::string& path,
                                            const std::vector<std::string>& overrides) {
  const std::string file =
      path.empty() ? std::string(VSFIX_SCENARIOS_DIR) + "/taskboard.yaml" : path;
  TaskboardScenario s = core::LoadSchemaFile<TaskboardScenario>(file, overrides);
  const std::filesystem::path f(s.fixtures_file);
  s.fixtures_path =
      f.is_absolute() ? f.string() : (std::filesystem::path(file).parent_path() / f).string();
  s.fixtures_B = fixtures::ReadFixtureFile(s.fixtures_path);
  s.door_open_rad = CheckTaskboardFixtures(s.fixtures_B, s.fixtures_path);
  return s;
}

namespace {

enum class MoveKind { kReach, kPress, kClose, kOpen, kArc };

/// One step of the operator's plan for a task, in the robot frame R.
struct Move {
  MoveKind kind = MoveKind::kReach;
  Eigen::Vector3d goal_m = Eigen::Vector3d::Zero();  ///< the tool point's goal
  double tolerance_m = 0.003;
  bool use_video = true;  ///< kReach: correct the aim from the video until within tolerance
  bool lift = false;      ///< kReach: the goal is 3 cm above wherever the move starts
  /// kReach: only the offset across the board's normal is judged (lining a peg up over a bore:
  /// the height above it is the next move's business, and a glance's depth error is the largest).
  bool across_only = false;
};

/// The operator's hand: moves towards an aim, corrected from the delayed video.
struct Hand {
  Eigen::Vector3d x_m = Eigen::Vector3d::Zero();  ///< the intended hand position (leader side)
  Eigen::Vector3d v_m_per_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d aim_m = Eigen::Vector3d::Zero();

  /// Moves towards the aim at most at `speed`, slowing within `brake`; true once there.
  bool Step(double speed, double brake, double dt) {
    const Eigen::Vector3d e = aim_m - x_m;
    const double d = e.norm();
    if (d < 1e-5) {
      v_m_per_s.setZero();
      return true;
    }
    const double v = speed * std::min(1.0, d / brake + 0.05);
    const double step = std::min(d, v * dt);
    v_m_per_s = (step / dt / d) * e;
    x_m += step / d * e;
    return d - step < 5e-4;
  }
};

/// A participant: the scenario's operator scaled by person-specific factors (seeded).
TaskboardOperatorConfig Participant(const TaskboardScenario& s, int participant) {
  TaskboardOperatorConfig op = s.op;
  if (!(s.participant_spread > 0.0)) return op;
  std::mt19937_64 rng(s.seed * 1000003 + static_cast<std::uint64_t>(participant) * 7919 + 29);
  std::normal_distribution<double> n(0.0, s.participant_spread);
  op.speed_m_per_s *= std::exp(n(rng));
  op.reaction_s *= std::exp(n(rng));
  op.see_noise_m *= std::exp(n(rng));
  op.grasp_noise_m *= std::exp(n(rng));
  return op;
}

Eigen::Isometry3d BoardPose(const TaskboardScenario& s) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(s.board_yaw_rad, Eigen::Vector3d::UnitZ()).matrix();
  X.translation() = s.board_position_m;
  return X;
}

}  // namespace

TaskboardTrialResult RunTaskboardTrial(const TaskboardScenario& s, bool with_fixtures,
                                       double round_trip_ms, int participant,
                                       datasets::DatasetWriter* recorder) {
  const TaskboardOperatorConfig op = Participant(s, participant);
  const std::uint64_t seed = s.seed * 1000003 + static_cast<std::uint64_t>(participant) * 104729 +
                             static_cast<std::uint64_t>(round_trip_ms) * 13 +
                             (with_fixtures ? 7 : 0);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> unit(0.0, 1.0);

  // The board and its pose from the scene camera.
  const cad::TaskBoardDesign design;
  const sim::TaskBoardConfig physics = BoardPhysicsOf(design, s.board);
  const Eigen::Isometry3d X_RB = BoardPose(s);
  const Eigen::Isometry3d X_BR = X_RB.inverse();
  const cv::Mat scene_view = RenderBoardView(s.camera, X_RB, seed);
  const BoardPoseEstimate seen_board = EstimateBoardPose(s.camera, scene_view);
  if (!seen_board.found) {
    throw core::InputError("taskboard: the scene camera does not see the board's tag (camera.*)");
  }
  if (recorder != nullptr) {
    core::ImageFrame frame;
    frame.left = scene_view;
    recorder->AddFrame(frame);
    datasets::GroundTruthSample g;
    g.object = "board";
    g.X_FO = X_RB;
    recorder->AddGroundTruth(g);
  }
  TaskboardTrialResult result;
  for (double x : {0.0, design.length_m}) {
    for (double y : {0.0, design.width_m}) {
      const Eigen::Vector3d p(x, y, 0.0);
      result.board_pose_error_m =
          std::max(result.board_pose_error_m, (seen_board.X_RB * p - X_RB * p).norm());
    }
  }
  const double door_open_rad = s.door_open_rad;
  fixtures::FixtureSequence sequence(fixtures::Transformed(s.fixtures_B, seen_board.X_RB, "robot"));

  // The teleoperator and the board.
  sim::LeaderFollowerConfig teleop_config = s.teleop;
  teleop_config.SetRoundTrip(round_trip_ms * 1e-3);
  const double dt = 1.0 / teleop_config.rate_hz;
  auto board_owned = std::make_unique<sim::TaskBoard>(physics, X_RB, dt);
  sim::TaskBoard* board = board_owned.get();  // observer: the simulator owns it
  sim::LeaderFollowerSim teleop(teleop_config, std::move(board_owned));
  teleop.Reset(s.start_m);

  // The video: the follower as the operator sees it, one-way delay + camera/display late. The
  // ring holds that delay plus the 0.1 s the settle check looks back over.
  const auto video_delay_ticks = static_cast<std::size_t>(
      std::llround((0.5 * round_trip_ms * 1e-3 + op.video_latency_s) / dt));
  const auto settle_ticks = static_cast<std::size_t>(std::llround(0.1 / dt));
  std::vector<Eigen::Vector3d> video(video_delay_ticks + settle_ticks + 1, s.start_m);
  std::size_t video_head = 0;  // where the next sample goes; the newest is at head - 1
  // The image on the screen now (ago = 0) or `ago` ticks before it.
  auto seen = [&](std::size_t ago) {
    const std::size_t back = video_delay_ticks + std::min(ago, settle_ticks);
    return video[(video_head + 2 * video.size() - 1 - back) % video.size()];
  };
  // The return type is spelled out: an `auto` lambda would return an Eigen expression that refers
  // to its own temporaries (found by AddressSanitizer: stack-use-after-return).
  auto glance = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return p + Eigen::Vector3d(op.see_noise_m, op.see_noise_m, op.depth_noise_m)
                   .cwiseProduct(core::DrawVector<3>(unit, rng));
  };

  Hand hand;
  hand.x_m = hand.aim_m = s.start_m;
  const auto to_R = [&](const Eigen::Vector3d& p_B) { return X_RB * p_B; };
  const double tool_above_tip = board->GripAboveTip();
  const double max_s = kTaskboardTasks * op.task_timeout_s + 10.0;
  const auto max_ticks = static_cast<long>(max_s / dt);

  int task = 0;
  std::vector<Move> plan;
  std::size_t move = 0;
  double task_start_s = 0.0, wait_until_s = 0.0;
  bool waiting = false, felt_pull = false, gripper = false;
  double blocked_s = 0.0;
  int misses = 0;         // failed grasps in this task
  bool overrule = false;  // the operator no longer goes with the guidance in this move
  Eigen::Vector3d press_dir = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_x_F = s.start_m;

  // The plan of each task from what the operator sees of the board (true geometry; noise enters
  // per glance).
  auto plan_task = [&](int t) {
    plan.clear();
    move = 0;
    const double up = 0.03;
    if (t == 0 || t == 4) {
      const Eigen::Vector2d xy = physics.button_xy_m[t == 0 ? 0 : 1];
      const Eigen::Vector3d face(xy.x(), xy.y(), physics.button_height_m);
      plan.push_back({MoveKind::kReach, to_R(face + Eigen::Vector3d(0, 0, up)), 0.01, false});
      plan.push_back(
          {MoveKind::kReach, to_R(face + Eigen::Vector3d(0, 0, 0.003)), op.tolerance_m, true});
      plan.push_back(
          {MoveKind::kPress, to_R(face - Eigen::Vector3d(0, 0, op.press_depth_m)), 0.0, false});
      plan.push_back({MoveKind::kReach, to_R(face + Eigen::Vector3d(0, 0, up)), 0.01, false});
    } else if (t == 1) {
      // Where the fingers are meant to close: the grip, missed by the grasp error.
      const Eigen::Vector3d grip =
          board->GripCentre() + op.grasp_noise_m * core::DrawVector<3>(unit, rng);
      plan.push_back({MoveKind::kReach, to_R(grip + Eigen::Vector3d(0, 0, up)), 0.01, false});
      plan.push_back({MoveKind::kReach, to_R(grip), op.tolerance_m, true});
      plan.push_back({MoveKind::kClose, to_R(grip), 0.0, false});
      plan.push_back({MoveKind::kPress, to_R(grip + Eigen::Vector3d(0, 0, 0.04)), 0.0, false});
    } else if (t == 2) {
      // The tool over port 1 so that the peg's tip is over the bore, the seen grasp offset
      // partly compensated.
      const Eigen::Vector2d xy = physics.port_xy_m[1];
      const Eigen::Vector3d offset_seen = op.grasp_compensation * board->state().grasp_offset_m;
      const Eigen::Vector3d over(xy.x(), xy.y(), physics.port_height_m + 0.005 + tool_above_tip);
      const Eigen::Vector3d aim_B = over + offset_seen;
      plan.push_back({MoveKind::kReach, to_R(aim_B + Eigen::Vector3d(0, 0, 0.02)), 0.01, false});
      plan.push_back({MoveKind::kReach, to_R(aim_B), op.insert_tolerance_m, true, false, true});
      const double seat = physics.port_height_m - physics.hole_depth_m;
      plan.push_back({MoveKind::kPress,
                      to_R(Eigen::Vector3d(aim_B.x(), aim_B.y(), seat + tool_above_tip - 0.003)),
                      0.0, false});
      plan.push_back({MoveKind::kOpen, Eigen::Vector3d::Zero(), 0.0, false});
      plan.push_back({MoveKind::kReach, to_R(aim_B + Eigen::Vector3d(0, 0, 0.03)), 0.01, false});
    } else if (t == 3) {
      const Eigen::Vector3d handle =
          board->HandlePosition() + op.grasp_noise_m * core::DrawVector<3>(unit, rng);
      plan.push_back({MoveKind::kReach, to_R(handle + Eigen::Vector3d(0, 0, up)), 0.01, false});
      plan.push_back({MoveKind::kReach, to_R(handle), op.tolerance_m, true});
      plan.push_back({MoveKind::kClose, to_R(handle), 0.0, false});
      plan.push_back({MoveKind::kArc, Eigen::Vector3d::Zero(), 0.0, false});
      plan.push_back({MoveKind::kOpen, Eigen::Vector3d::Zero(), 0.0, false});
      plan.push_back({MoveKind::kReach, Eigen::Vector3d::Zero(), 0.01, false, true});
    }
    if (!plan.empty()) hand.aim_m = plan[0].goal_m;
    press_dir.setZero();
    misses = 0;
  };
  std::array<bool, kTaskboardTasks> event_seen{};
  plan_task(0);

  const double arc_end_rad = door_open_rad + 0.2;  // the operator pulls a little beyond "open"
  const double arc_speed_rad_s = op.speed_m_per_s / board->HandleRadius();
  double arc_angle = 0.0;
  long k = 0;
  for (; k < max_ticks && task < kTaskboardTasks; ++k) {
    const double t = k * dt;
    // What the leader side knows of the follower (the force packet carries its position).
    const Eigen::Vector3d x_F_known = teleop.backward().held().received
                                          ? teleop.backward().held().packet.x_follower_m
                                          : s.start_m;
    const Eigen::Vector3d x_leader = teleop.state().x_leader_m;
    const Eigen::Vector3d fixture_point = s.fixtures_at_follower ? x_F_known : x_leader;
    const fixtures::BoardSignals signals = SignalsOf(board->state());
    const fixtures::SequenceOutput vf = sequence.Update(fixture_point, signals);
    const Eigen::Vector3d f_vf = with_fixtures ? vf.force_n : Eigen::Vector3d::Zero();
    int skips = 0;  // the coordinator's key presses this tick (for the recording)

    // The operator.
    event_seen[task] = event_seen[task] || TaskboardTaskEvent(task, signals, door_open_rad);
    bool advance_move = false;
    if (move < plan.size()) {
      const Move& m = plan[move];
      if (with_fixtures && misses == 0 && !overrule && f_vf.norm() > op.felt_threshold_n &&
          (m.kind == MoveKind::kReach && m.use_video)) {
        // Going with the guidance: the hand gives way along the pull it feels, at a share of its
        // reach speed (the pull vanishes in the free region, where the hand then stops).
        felt_pull = true;
        hand.v_m_per_s = op.follow_guidance * op.speed_m_per_s * f_vf.normalized();
        hand.x_m += dt * hand.v_m_per_s;
        hand.aim_m = hand.x_m;
        waiting = false;
      }
      switch (m.kind) {
        case MoveKind::kReach: {
          const bool there = hand.Step(op.speed_m_per_s, op.brake_m, dt);
          if (!m.use_video) {
            advance_move = there;
            break;
          }
          if (!there) break;
          // Pulled into the fixture's free region, the operator feels it is there and goes on
          // without waiting for the video (after a missed grasp it looks again).
          const bool by_feel =
              felt_pull && with_fixtures && f_vf.norm() < 0.1 * op.felt_threshold_n;
          const Eigen::Vector3d now = seen(0), before = seen(settle_ticks);
          if (by_feel && misses == 0) {
            advance_move = true;  // trusted: the free region is the target's (001 Table I)
            break;
          }
          const bool settled = (now - before).norm() / 0.1 < op.settle_speed_m_per_s;
          if (!waiting && settled) {
            waiting = true;
            wait_until_s = t + op.reaction_s;
          }
          if (waiting && t >= wait_until_s) {
            waiting = false;
            // Look: the goal against the follower in the same (delayed) image, one judgement of
            // their offset with one glance's error (not two independent errors).
            const Eigen::Vector3d e = glance(m.goal_m - seen(0));
            const Eigen::Vector3d normal_R = X_RB.linear().col(2);
            const Eigen::Vector3d judged = m.across_only ? e - e.dot(normal_R) * normal_R : e;
            if (judged.norm() < m.tolerance_m) {
              advance_move = true;
            } else {
              // Not there although the guidance said so: the operator overrules it for the rest
              // of this move and leans against the pull it feels (the leader settles where the
              // hand's spring balances the fixture).
              hand.aim_m += e;
              if (with_fixtures && f_vf.norm() > op.felt_threshold_n) {
                overrule = true;
                hand.aim_m -= f_vf / s.teleop.hand_stiffness_n_per_m;
              } else if (felt_pull) {
                overrule = true;
              }
            }
          }
          break;
        }
        case MoveKind::kPress: {
          // Towards the goal, then pushing on (the aim creeps on at 1 cm/s, up to 6 cm beyond
          // it: 24 N through the hand's spring) until the board reports the press, the removal or
          // the seating.
          if (press_dir.squaredNorm() == 0.0) press_dir = (m.goal_m - hand.x_m).normalized();
          if (hand.Step(0.5 * op.speed_m_per_s, op.brake_m, dt) && !event_seen[task] &&
              (hand.aim_m - m.goal_m).norm() < 0.06) {
            hand.aim_m += 0.01 * dt * press_dir;
          }
          const bool in_bore = board->state().plug_in_bore;
          const bool blocked =
              task == 2 && !in_bore && teleop.state().leader.f_rendered_n.norm() > 2.0;
          blocked_s = blocked ? blocked_s + dt : 0.0;
          if (blocked_s > 1.0) {
            // Stuck on the housing: lift, look again, and go down where it looks right.
            blocked_s = 0.0;
            const Eigen::Vector2d xy = physics.port_xy_m[1];
            const Eigen::Vector3d tip_seen =
                glance(seen(0)) - X_RB.linear() * (board->state().grasp_offset_m +
                                                   Eigen::Vector3d(0, 0, tool_above_tip));
            const Eigen::Vector3d axis_R = to_R(Eigen::Vector3d(xy.x(), xy.y(), 0.0));
            Eigen::Vector3d shift = axis_R - tip_seen;
            shift.z() = 0.0;
            plan[move].goal_m += shift;
            hand.aim_m = plan[move].goal_m;
            hand.x_m += Eigen::Vector3d(0, 0, 0.003);
          }
          // Done on the board's event (the click, the plug out and lifted, the plug seated).
          advance_move =
              event_seen[task] && (task != 1 || (hand.x_m - m.goal_m).dot(press_dir) > -0.005);
          if (advance_move) press_dir.setZero();
          break;
        }
        case MoveKind::kClose:
        case MoveKind::kOpen: {
          if (!waiting) {
            gripper = m.kind == MoveKind::kClose;
            board->SetGripperClosed(gripper);
            waiting = true;
            wait_until_s = t + 0.3;
          } else if (t >= wait_until_s) {
            waiting = false;
            const bool missed = m.kind == MoveKind::kClose && !board->state().plug_grasped &&
                                !board->state().handle_grasped;
            if (missed) {
              // Nothing in the fingers (seen in the video): open and reach again for the part,
              // aiming afresh and by the video (no longer going with the guidance).
              ++misses;
              board->SetGripperClosed(false);
              gripper = false;
              move = std::max<std::size_t>(move, 1) - 1;
              const Eigen::Vector3d part_B =
                  task == 1 ? board->GripCentre() : board->HandlePosition();
              plan[move].goal_m = to_R(part_B + op.grasp_noise_m * core::DrawVector<3>(unit, rng));
              hand.aim_m = plan[move].goal_m;
            } else {
              advance_move = true;
            }
          }
          break;
        }
        case MoveKind::kArc: {
          if (!board->state().handle_grasped) {
            // The knob slipped out: grasp again (the reach, the close, then the arc).
            board->SetGripperClosed(false);
            gripper = false;
            plan_task(3);
            break;
          }
          arc_angle = std::min(arc_angle + arc_speed_rad_s * dt, arc_end_rad);
          hand.aim_m = to_R(board->HandlePositionAt(arc_angle));
          hand.Step(op.speed_m_per_s, op.brake_m, dt);
          advance_move = event_seen[task] && arc_angle >= arc_end_rad;
          break;
        }
      }
    }
    if (advance_move) {
      ++move;
      felt_pull = false;
      overrule = false;
      waiting = false;
      if (move < plan.size() && plan[move].lift) {
        plan[move].goal_m = hand.x_m + Eigen::Vector3d(0, 0, 0.03);
      }
      if (move < plan.size()) hand.aim_m = plan[move].goal_m;
      if (move < plan.size() && plan[move].kind == MoveKind::kArc) arc_angle = 0.0;
    }
    const bool timed_out = t - task_start_s > op.task_timeout_s;
    if ((move >= plan.size() && event_seen[task]) || timed_out) {
      result.success[task] = event_seen[task] && !timed_out;
      result.task_time_s[task] = t - task_start_s;
      if (vf.step == static_cast<std::size_t>(task)) {
        sequence.Skip();  // the coordinator's key
        ++skips;
      }
      if (timed_out && gripper && task != 1) {
        board->SetGripperClosed(false);
        gripper = false;
      }
      ++task;
      task_start_s = t;
      if (task == 2 && !board->state().plug_grasped) {
        // No plug in the fingers: the insertion cannot be tried (001 counts it failed).
        result.task_time_s[2] = 0.0;
        ++task;
        sequence.Skip();
        ++skips;
      }
      if (task < kTaskboardTasks) plan_task(task);
    }

    sim::LeaderFollowerInput in;
    in.x_hand_m = hand.x_m;
    in.v_hand_m_per_s = hand.v_m_per_s;
    in.f_fixture_n = f_vf;
    const sim::LeaderFollowerState& st = teleop.Step(in);
    if (recorder != nullptr) {
      const double row[] = {x_leader.x(),
                            x_leader.y(),
                            x_leader.z(),
                            x_F_known.x(),
                            x_F_known.y(),
                            x_F_known.z(),
                            vf.force_n.x(),
                            vf.force_n.y(),
                            vf.force_n.z(),
                            signals.button_pressed[0] ? 1.0 : 0.0,
                            signals.button_pressed[1] ? 1.0 : 0.0,
                            signals.port_occupied[0] ? 1.0 : 0.0,
                            signals.port_occupied[1] ? 1.0 : 0.0,
                            signals.door_angle_rad,
                            static_cast<double>(task),  // after this tick's task changes
                            static_cast<double>(skips)};
      const core::Stamp stamp = core::Stamp::FromNanoseconds(
          static_cast<std::int64_t>(k) * core::PeriodOfRate(teleop_config.rate_hz).count());
      recorder->AddStreamRow("leader", stamp, row, std::size(row));
      datasets::RobotSample r;
      r.stamp = stamp;
      r.X_WT.translation() = st.x_follower_m;
      recorder->AddRobot(r);
    }
    video[video_head] = st.x_follower_m;
    video_head = (video_head + 1) % video.size();
    result.distance_m += (st.x_follower_m - last_x_F).norm();
    last_x_F = st.x_follower_m;
    result.max_jam_n = std::max(result.max_jam_n, board->state().jam_force_n);
    if (k % s.trace_every_ticks == 0) {
      result.follower_B.push_back((X_BR * st.x_follower_m).cast<float>());
    }
  }
  result.time_s = k * dt;
  result.handle_slips = board->state().handle_slips;
  return result;
}

std::vector<TaskboardJob> TaskboardJobs(const TaskboardScenario& s) {
  std::vector<TaskboardJob> jobs;
  for (int f = 0; f < 2; ++f) {
    for (int d = 0; d < 3; ++d) {
      for (int p = 0; p < s.trials; ++p) jobs.push_back({f == 1, d, p});
    }
  }
  return jobs;
}

TaskboardStudy RunTaskboardStudy(const TaskboardScenario& s, int shard, int shards) {
  if (shards < 1 || shard < 0 || shard >= shards) {
    throw core::InputError("taskboard shard " + std::to_string(shard) + "/" +
                           std::to_string(shards) + ": expected 0 <= i < n");
  }
  TaskboardStudy study;
  study.scenario = s;
  study.jobs = TaskboardJobs(s);
  study.results.resize(study.jobs.size());
  study.ran.assign(study.jobs.size(), 0);
  std::vector<std::size_t> mine;
  for (std::size_t j = 0; j < study.jobs.size(); ++j) {
    if (static_cast<int>(j % static_cast<std::size_t>(shards)) == shard) mine.push_back(j);
  }
  study.wall_time_s = RunTrialsInParallel(mine.size(), s.threads, "taskboard", [&](std::size_t k) {
    const std::size_t j = mine[k];
    const TaskboardJob& job = study.jobs[j];
    study.results[j] =
        RunTaskboardTrial(s, job.with_fixtures, s.round_trips_ms[job.delay], job.participant);
    study.ran[j] = 1;
  });
  return study;
}

}  // namespace vsfix::studies
