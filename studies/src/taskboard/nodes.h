// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once
// The nodes of a task board trial's graph (trial.cpp: one process, replay or live; split.cpp: the
// teleoperator cut at its network into a leader and a follower process over DDS), their messages
// and the operator's plan. Private to studies/src/taskboard.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "vsfix/cad/task_board.h"
#include "vsfix/core/error.h"
#include "vsfix/core/graph.h"
#include "vsfix/core/random.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/servo/delay_channel.h"
#include "vsfix/studies/taskboard/board.h"
#include "vsfix/studies/taskboard/study.h"

namespace vsfix::studies::taskboard_graph {

using core::Duration;
using core::InputPort;
using core::OutputPort;
using core::TickContext;

// ---- messages -----------------------------------------------------------------------------------

/// An arm's point as others see it: position, velocity and (leader) the force its PC rendered.
struct ArmSample {
  Eigen::Vector3d x_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_m_per_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d f_rendered_n = Eigen::Vector3d::Zero();
};

/// The fixture sequence's tick: its output, the force the leader renders from it (zero without
/// fixtures) and what it was given (for the recording).
struct FixtureTick {
  fixtures::SequenceOutput vf;
  Eigen::Vector3d applied_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d x_leader_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d x_follower_known_m = Eigen::Vector3d::Zero();
  fixtures::BoardSignals signals;
};

/// The board after its tick: its state and the parts' places the operator looks at (B).
struct BoardView {
  sim::TaskBoardState state;
  Eigen::Vector3d grip_centre_B_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d handle_B_m = Eigen::Vector3d::Zero();
};

/// The operator's hand on the leader.
struct HandMotion {
  Eigen::Vector3d x_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_m_per_s = Eigen::Vector3d::Zero();
};

/// The operator's side of the tick beyond the hand: the gripper, the coordinator's key presses
/// and the task (after this tick's changes).
struct OperatorStatus {
  bool gripper_closed = false;
  int key_presses = 0;
  int task = 0;
};

// ---- the operator's plan ------------------------------------------------------------------------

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
inline TaskboardOperatorConfig Participant(const TaskboardScenario& s, int participant) {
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

inline Eigen::Isometry3d BoardPose(const TaskboardScenario& s) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(s.board_yaw_rad, Eigen::Vector3d::UnitZ()).matrix();
  X.translation() = s.board_position_m;
  return X;
}

/// What a trial needs before its graph: the participant, its seed, the board and its pose from
/// the scene camera, the teleoperator at the round trip.
struct TrialSetup {
  TaskboardOperatorConfig op;
  std::uint64_t seed = 0;
  sim::TaskBoardConfig physics;
  Eigen::Isometry3d X_RB = Eigen::Isometry3d::Identity();       ///< the board's true pose
  Eigen::Isometry3d X_RB_seen = Eigen::Isometry3d::Identity();  ///< from the scene camera
  cv::Mat scene_view;
  double board_pose_error_m = 0.0;  ///< largest plate-corner error of the seen pose
  sim::LeaderFollowerConfig teleop;
};
/// Throws core::InputError when the camera does not see the tag or the teleoperator is invalid.
/// Without `see_board` the scene camera is not rendered nor the tag detected (X_RB_seen = X_RB).
TrialSetup PrepareTrial(const TaskboardScenario& s, bool with_fixtures, double round_trip_ms,
                        int participant, bool see_board = true);

inline BoardView ViewOf(const sim::TaskBoard& board) {
  return {board.state(), board.GripCentre(), board.HandlePosition()};
}

// ---- nodes --------------------------------------------------------------------------------------

// The fixture sequence, placed in R through the board pose from vision. It reads the leader's
// point (or the follower's as the force packets bring it), the board's signals and the
// coordinator's keys as they were at the start of the tick.
class FixtureNode final : public core::Node {
 public:
  FixtureNode(const TaskboardScenario& s, fixtures::FixtureSequenceSpec spec_R, bool with_fixtures,
              const BoardView& initial, double rate_hz)
      : Node("fixtures"),
        leader(DeclareInput<ArmSample>("leader", false)),
        follower_known(DeclareInput<sim::FollowerPacket>("follower_known", false)),
        board(DeclareInput<BoardView>("board", false)),
        keys(DeclareInput<OperatorStatus>("keys", false)),
        out(DeclareOutput<FixtureTick>("out")),
        sequence_(std::move(spec_R)),
        start_m_(s.start_m),
        at_follower_(s.fixtures_at_follower),
        with_fixtures_(with_fixtures),
        initial_(initial.state) {
    RunPeriodically(core::PeriodOfRate(rate_hz));
  }
  void Process(const TickContext&) override {
    if (keys.received() > keys_seen_) {
      keys_seen_ = keys.received();
      for (int i = 0; i < keys.value().key_presses; ++i) sequence_.Skip();
    }
    FixtureTick t;
    t.x_leader_m = leader.has_value() ? leader.value().x_m : start_m_;
    t.x_follower_known_m =
        follower_known.has_value() ? follower_known.value().x_follower_m : start_m_;
    t.signals = SignalsOf(board.has_value() ? board.value().state : initial_);
    t.vf = sequence_.Update(at_follower_ ? t.x_follower_known_m : t.x_leader_m, t.signals);
    if (with_fixtures_) t.applied_n = t.vf.force_n;
    out.Send(t);
  }

  InputPort<ArmSample>& leader;
  InputPort<sim::FollowerPacket>& follower_known;
  InputPort<BoardView>& board;
  InputPort<OperatorStatus>& keys;
  OutputPort<FixtureTick>& out;

 private:
  fixtures::FixtureSequence sequence_;
  Eigen::Vector3d start_m_;
  bool at_follower_;
  bool with_fixtures_;
  sim::TaskBoardState initial_;
  std::uint64_t keys_seen_ = 0;
};

// The simulated participant (study.h): the 5-step plan, the hand, the delayed video, the felt
// guidance, the grasps, the presses and the coordinator's skips. It sees the board as it was at
// the start of the tick and the follower in the video; its model of the board's design (`model`)
// answers geometry questions only (the handle's arc, the plug's length). The video is the
// follower's packets: in replay over an edge that carries its delay, live (where edges carry
// none) delayed here by `extra_video_ticks` more.
class OperatorNode final : public core::Node {
 public:
  OperatorNode(const TaskboardScenario& s, const TaskboardOperatorConfig& op,
               const sim::TaskBoardConfig& physics, const Eigen::Isometry3d& X_RB,
               const BoardView& initial, bool with_fixtures, double rate_hz, std::uint64_t seed,
               std::size_t extra_video_ticks = 0)
      : Node("operator"),
        fixture(DeclareInput<FixtureTick>("fixture")),
        board(DeclareInput<BoardView>("board", false)),
        leader(DeclareInput<ArmSample>("leader", false)),
        video(DeclareInput<sim::FollowerPacket>("video", false)),
        hand_out(DeclareOutput<HandMotion>("hand")),
        status(DeclareOutput<OperatorStatus>("status")),
        op_(op),
        hand_stiffness_n_per_m_(s.teleop.hand_stiffness_n_per_m),
        physics_(physics),
        model_(physics, X_RB, 1.0 / rate_hz),
        X_RB_(X_RB),
        with_fixtures_(with_fixtures),
        dt_(1.0 / rate_hz),
        period_ns_(core::PeriodOfRate(rate_hz).count()),
        rng_(seed),
        initial_(initial),
        settle_ticks_(static_cast<std::size_t>(std::llround(0.1 / dt_))),
        extra_video_ticks_(extra_video_ticks),
        ring_(settle_ticks_ + extra_video_ticks + 1, s.start_m),
        door_open_rad_(s.door_open_rad),
        tool_above_tip_(model_.GripAboveTip()),
        arc_end_rad_(s.door_open_rad + 0.2),  // the operator pulls a little beyond "open"
        arc_speed_rad_s_(op.speed_m_per_s / model_.HandleRadius()) {
    RunPeriodically(core::PeriodOfRate(rate_hz));
    plan_.reserve(8);  // a task's plan has at most 6 moves: no allocation at 1 kHz
    hand_.x_m = hand_.aim_m = s.start_m;
    PlanTask(0, initial_);
  }

  /// The video's delay in ticks, from the screen's image back to the follower it shows: the
  /// one-way delay plus the camera and display latency (the edge adds one tick: the image of a
  /// tick's end is on the screen from the next tick).
  static std::int64_t VideoDelayTicks(const TaskboardOperatorConfig& op, double round_trip_ms,
                                      double dt) {
    return std::llround((0.5 * round_trip_ms * 1e-3 + op.video_latency_s) / dt);
  }

  /// All five tasks ended (readable from any thread).
  bool done() const { return task() >= kTaskboardTasks; }
  /// Ticks from the operator's first to the one that ended the last task, inclusive (after
  /// done()).
  std::int64_t done_ticks() const { return done() ? done_ticks_ : 0; }
  /// The task under way (kTaskboardTasks once done; readable from any thread).
  int task() const { return task_now_.load(std::memory_order_acquire); }
  const TaskboardTrialResult& result() const { return result_; }

  void Process(const TickContext& ctx) override {
    // The tick from the run's time, not a count of runs: a live run that skipped ticks keeps
    // the operator's times (reaction, waits, time-outs) in wall time.
    const std::int64_t tick = ctx.now.ns / period_ns_;
    if (k_ < 0) k_ = tick;
    const std::int64_t k = tick - k_;
    const double t = static_cast<double>(k) * dt_;
    if (video.has_value()) {  // the screen's image at every tick once the video runs
      ring_[ring_head_] = video.value().x_follower_m;
      ring_head_ = (ring_head_ + 1) % ring_.size();
    }
    if (task_ >= kTaskboardTasks) {
      // Done: the hand rests where it is (a live run goes on until its driver sees it).
      hand_out.Send({hand_.x_m, Eigen::Vector3d::Zero()});
      status.Send({gripper_, 0, task_});
      return;
    }
    const BoardView& view = board.has_value() ? board.value() : initial_;
    const fixtures::BoardSignals signals = SignalsOf(view.state);
    const FixtureTick& fx = fixture.value();
    const Eigen::Vector3d& f_vf = fx.applied_n;
    int skips = 0;  // the coordinator's key presses this tick

    event_seen_[task_] = event_seen_[task_] || TaskboardTaskEvent(task_, signals, door_open_rad_);
    bool advance_move = false;
    if (move_ < plan_.size()) {
      const Move& m = plan_[move_];
      if (with_fixtures_ && misses_ == 0 && !overrule_ && f_vf.norm() > op_.felt_threshold_n &&
          (m.kind == MoveKind::kReach && m.use_video)) {
        // Going with the guidance: the hand gives way along the pull it feels, at a share of its
        // reach speed (the pull vanishes in the free region, where the hand then stops).
        felt_pull_ = true;
        hand_.v_m_per_s = op_.follow_guidance * op_.speed_m_per_s * f_vf.normalized();
        hand_.x_m += dt_ * hand_.v_m_per_s;
        hand_.aim_m = hand_.x_m;
        waiting_ = false;
      }
      switch (m.kind) {
        case MoveKind::kReach:
          advance_move = Reach(m, f_vf, t);
          break;
        case MoveKind::kPress:
          advance_move = Press(m, view);
          break;
        case MoveKind::kClose:
        case MoveKind::kOpen:
          advance_move = Grip(m, view, t);
          break;
        case MoveKind::kArc: {
          if (!view.state.handle_grasped) {
            // The knob slipped out: grasp again (the reach, the close, then the arc).
            gripper_ = false;
            PlanTask(3, view);
            break;
          }
          arc_angle_ = std::min(arc_angle_ + arc_speed_rad_s_ * dt_, arc_end_rad_);
          hand_.aim_m = X_RB_ * model_.HandlePositionAt(arc_angle_);
          hand_.Step(op_.speed_m_per_s, op_.brake_m, dt_);
          advance_move = event_seen_[task_] && arc_angle_ >= arc_end_rad_;
          break;
        }
      }
    }
    if (advance_move) {
      ++move_;
      felt_pull_ = false;
      overrule_ = false;
      waiting_ = false;
      if (move_ < plan_.size() && plan_[move_].lift) {
        plan_[move_].goal_m = hand_.x_m + Eigen::Vector3d(0, 0, 0.03);
      }
      if (move_ < plan_.size()) hand_.aim_m = plan_[move_].goal_m;
      if (move_ < plan_.size() && plan_[move_].kind == MoveKind::kArc) arc_angle_ = 0.0;
    }
    const bool timed_out = t - task_start_s_ > op_.task_timeout_s;
    if ((move_ >= plan_.size() && event_seen_[task_]) || timed_out) {
      result_.success[task_] = event_seen_[task_] && !timed_out;
      result_.task_time_s[task_] = t - task_start_s_;
      if (fx.vf.step == static_cast<std::size_t>(task_)) ++skips;  // the coordinator's key
      if (timed_out && gripper_ && task_ != 1) gripper_ = false;
      ++task_;
      task_start_s_ = t;
      if (task_ == 2 && !view.state.plug_grasped) {
        // No plug in the fingers: the insertion cannot be tried (001 counts it failed).
        result_.task_time_s[2] = 0.0;
        ++task_;
        ++skips;
      }
      if (task_ < kTaskboardTasks) PlanTask(task_, view);
    }
    hand_out.Send({hand_.x_m, hand_.v_m_per_s});
    status.Send({gripper_, skips, task_});
    if (task_ >= kTaskboardTasks) done_ticks_ = k + 1;  // published by the store below
    task_now_.store(task_, std::memory_order_release);
  }

  InputPort<FixtureTick>& fixture;
  InputPort<BoardView>& board;
  InputPort<ArmSample>& leader;
  InputPort<sim::FollowerPacket>& video;
  OutputPort<HandMotion>& hand_out;
  OutputPort<OperatorStatus>& status;

 private:
  Eigen::Vector3d ToR(const Eigen::Vector3d& p_B) const { return X_RB_ * p_B; }

  // The image on the screen now (ago = 0) or `ago` ticks before it.
  Eigen::Vector3d Seen(std::size_t ago) const {
    const std::size_t back = extra_video_ticks_ + std::min(ago, settle_ticks_);
    return ring_[(ring_head_ + 2 * ring_.size() - 1 - back) % ring_.size()];
  }

  // The return type is spelled out: an `auto` would return an Eigen expression that refers to its
  // own temporaries (found by AddressSanitizer: stack-use-after-return).
  Eigen::Vector3d Glance(const Eigen::Vector3d& p) {
    return p + Eigen::Vector3d(op_.see_noise_m, op_.see_noise_m, op_.depth_noise_m)
                   .cwiseProduct(core::DrawVector<3>(unit_, rng_));
  }

  Eigen::Vector3d GraspError() { return op_.grasp_noise_m * core::DrawVector<3>(unit_, rng_); }

  // The plan of each task from what the operator sees of the board (true geometry; noise enters
  // per glance).
  void PlanTask(int t, const BoardView& view) {
    plan_.clear();
    move_ = 0;
    const double up = 0.03;
    const sim::TaskBoardConfig& physics = physics_;
    if (t == 0 || t == 4) {
      const Eigen::Vector2d xy = physics.button_xy_m[t == 0 ? 0 : 1];
      const Eigen::Vector3d face(xy.x(), xy.y(), physics.button_height_m);
      plan_.push_back({MoveKind::kReach, ToR(face + Eigen::Vector3d(0, 0, up)), 0.01, false});
      plan_.push_back(
          {MoveKind::kReach, ToR(face + Eigen::Vector3d(0, 0, 0.003)), op_.tolerance_m, true});
      plan_.push_back(
          {MoveKind::kPress, ToR(face - Eigen::Vector3d(0, 0, op_.press_depth_m)), 0.0, false});
      plan_.push_back({MoveKind::kReach, ToR(face + Eigen::Vector3d(0, 0, up)), 0.01, false});
    } else if (t == 1) {
      // Where the fingers are meant to close: the grip, missed by the grasp error.
      const Eigen::Vector3d grip = view.grip_centre_B_m + GraspError();
      plan_.push_back({MoveKind::kReach, ToR(grip + Eigen::Vector3d(0, 0, up)), 0.01, false});
      plan_.push_back({MoveKind::kReach, ToR(grip), op_.tolerance_m, true});
      plan_.push_back({MoveKind::kClose, ToR(grip), 0.0, false});
      plan_.push_back({MoveKind::kPress, ToR(grip + Eigen::Vector3d(0, 0, 0.04)), 0.0, false});
    } else if (t == 2) {
      // The tool over port 1 so that the peg's tip is over the bore, the seen grasp offset
      // partly compensated.
      const Eigen::Vector2d xy = physics.port_xy_m[1];
      const Eigen::Vector3d offset_seen = op_.grasp_compensation * view.state.grasp_offset_m;
      const Eigen::Vector3d over(xy.x(), xy.y(), physics.port_height_m + 0.005 + tool_above_tip_);
      const Eigen::Vector3d aim_B = over + offset_seen;
      plan_.push_back({MoveKind::kReach, ToR(aim_B + Eigen::Vector3d(0, 0, 0.02)), 0.01, false});
      plan_.push_back({MoveKind::kReach, ToR(aim_B), op_.insert_tolerance_m, true, false, true});
      const double seat = physics.port_height_m - physics.hole_depth_m;
      plan_.push_back({MoveKind::kPress,
                       ToR(Eigen::Vector3d(aim_B.x(), aim_B.y(), seat + tool_above_tip_ - 0.003)),
                       0.0, false});
      plan_.push_back({MoveKind::kOpen, Eigen::Vector3d::Zero(), 0.0, false});
      plan_.push_back({MoveKind::kReach, ToR(aim_B + Eigen::Vector3d(0, 0, 0.03)), 0.01, false});
    } else if (t == 3) {
      const Eigen::Vector3d handle = view.handle_B_m + GraspError();
      plan_.push_back({MoveKind::kReach, ToR(handle + Eigen::Vector3d(0, 0, up)), 0.01, false});
      plan_.push_back({MoveKind::kReach, ToR(handle), op_.tolerance_m, true});
      plan_.push_back({MoveKind::kClose, ToR(handle), 0.0, false});
      plan_.push_back({MoveKind::kArc, Eigen::Vector3d::Zero(), 0.0, false});
      plan_.push_back({MoveKind::kOpen, Eigen::Vector3d::Zero(), 0.0, false});
      plan_.push_back({MoveKind::kReach, Eigen::Vector3d::Zero(), 0.01, false, true});
    }
    if (!plan_.empty()) hand_.aim_m = plan_[0].goal_m;
    press_dir_.setZero();
    misses_ = 0;
  }

  bool Reach(const Move& m, const Eigen::Vector3d& f_vf, double t) {
    const bool there = hand_.Step(op_.speed_m_per_s, op_.brake_m, dt_);
    if (!m.use_video) return there;
    if (!there) return false;
    // Pulled into the fixture's free region, the operator feels it is there and goes on without
    // waiting for the video (after a missed grasp it looks again).
    const bool by_feel = felt_pull_ && with_fixtures_ && f_vf.norm() < 0.1 * op_.felt_threshold_n;
    const Eigen::Vector3d now = Seen(0), before = Seen(settle_ticks_);
    if (by_feel && misses_ == 0) return true;  // trusted: the free region is the target's
    const bool settled = (now - before).norm() / 0.1 < op_.settle_speed_m_per_s;
    if (!waiting_ && settled) {
      waiting_ = true;
      wait_until_s_ = t + op_.reaction_s;
    }
    if (!waiting_ || t < wait_until_s_) return false;
    waiting_ = false;
    // Look: the goal against the follower in the same (delayed) image, one judgement of their
    // offset with one glance's error (not two independent errors).
    const Eigen::Vector3d e = Glance(m.goal_m - Seen(0));
    const Eigen::Vector3d normal_R = X_RB_.linear().col(2);
    const Eigen::Vector3d judged = m.across_only ? e - e.dot(normal_R) * normal_R : e;
    if (judged.norm() < m.tolerance_m) return true;
    // Not there although the guidance said so: the operator overrules it for the rest of this
    // move and leans against the pull it feels (the leader settles where the hand's spring
    // balances the fixture).
    hand_.aim_m += e;
    if (with_fixtures_ && f_vf.norm() > op_.felt_threshold_n) {
      overrule_ = true;
      hand_.aim_m -= f_vf / hand_stiffness_n_per_m_;
    } else if (felt_pull_) {
      overrule_ = true;
    }
    return false;
  }

  bool Press(const Move& m, const BoardView& view) {
    // Towards the goal, then pushing on (the aim creeps on at 1 cm/s, up to 6 cm beyond it: 24 N
    // through the hand's spring) until the board reports the press, the removal or the seating.
    if (press_dir_.squaredNorm() == 0.0) press_dir_ = (m.goal_m - hand_.x_m).normalized();
    if (hand_.Step(0.5 * op_.speed_m_per_s, op_.brake_m, dt_) && !event_seen_[task_] &&
        (hand_.aim_m - m.goal_m).norm() < 0.06) {
      hand_.aim_m += 0.01 * dt_ * press_dir_;
    }
    const bool in_bore = view.state.plug_in_bore;
    const Eigen::Vector3d f_rendered =
        leader.has_value() ? leader.value().f_rendered_n : Eigen::Vector3d::Zero();
    const bool blocked = task_ == 2 && !in_bore && f_rendered.norm() > 2.0;
    blocked_s_ = blocked ? blocked_s_ + dt_ : 0.0;
    if (blocked_s_ > 1.0) {
      // Stuck on the housing: lift, look again, and go down where it looks right.
      blocked_s_ = 0.0;
      const Eigen::Vector2d xy = physics_.port_xy_m[1];
      const Eigen::Vector3d tip_seen =
          Glance(Seen(0)) -
          X_RB_.linear() * (view.state.grasp_offset_m + Eigen::Vector3d(0, 0, tool_above_tip_));
      const Eigen::Vector3d axis_R = ToR(Eigen::Vector3d(xy.x(), xy.y(), 0.0));
      Eigen::Vector3d shift = axis_R - tip_seen;
      shift.z() = 0.0;
      plan_[move_].goal_m += shift;
      hand_.aim_m = plan_[move_].goal_m;
      hand_.x_m += Eigen::Vector3d(0, 0, 0.003);
    }
    // Done on the board's event (the click, the plug out and lifted, the plug seated).
    const bool done =
        event_seen_[task_] && (task_ != 1 || (hand_.x_m - m.goal_m).dot(press_dir_) > -0.005);
    if (done) press_dir_.setZero();
    return done;
  }

  bool Grip(const Move& m, const BoardView& view, double t) {
    if (!waiting_) {
      gripper_ = m.kind == MoveKind::kClose;
      waiting_ = true;
      wait_until_s_ = t + 0.3;
      return false;
    }
    if (t < wait_until_s_) return false;
    waiting_ = false;
    const bool missed =
        m.kind == MoveKind::kClose && !view.state.plug_grasped && !view.state.handle_grasped;
    if (!missed) return true;
    // Nothing in the fingers (seen in the video): open and reach again for the part, aiming
    // afresh and by the video (no longer going with the guidance).
    ++misses_;
    gripper_ = false;
    move_ = std::max<std::size_t>(move_, 1) - 1;
    const Eigen::Vector3d part_B = task_ == 1 ? view.grip_centre_B_m : view.handle_B_m;
    plan_[move_].goal_m = ToR(part_B + GraspError());
    hand_.aim_m = plan_[move_].goal_m;
    return false;
  }

  TaskboardOperatorConfig op_;
  double hand_stiffness_n_per_m_;
  sim::TaskBoardConfig physics_;
  sim::TaskBoard model_;  // geometry only: never stepped
  Eigen::Isometry3d X_RB_;
  bool with_fixtures_;
  double dt_;
  std::int64_t period_ns_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_{0.0, 1.0};
  BoardView initial_;
  std::size_t settle_ticks_;
  std::size_t extra_video_ticks_;
  std::vector<Eigen::Vector3d> ring_;  // the last settle + extra + 1 images of the follower
  std::size_t ring_head_ = 0;          // where the next image goes
  double door_open_rad_;
  double tool_above_tip_;
  double arc_end_rad_;
  double arc_speed_rad_s_;

  Hand hand_;
  std::vector<Move> plan_;
  std::size_t move_ = 0;
  int task_ = 0;
  double task_start_s_ = 0.0, wait_until_s_ = 0.0;
  bool waiting_ = false, felt_pull_ = false, gripper_ = false;
  double blocked_s_ = 0.0;
  int misses_ = 0;         // failed grasps in this task
  bool overrule_ = false;  // the operator no longer goes with the guidance in this move
  Eigen::Vector3d press_dir_ = Eigen::Vector3d::Zero();
  std::array<bool, kTaskboardTasks> event_seen_{};
  double arc_angle_ = 0.0;
  std::int64_t k_ = -1;  // the first run's tick (from its time)
  std::int64_t done_ticks_ = 0;
  std::atomic<int> task_now_{0};  // task_, for other threads
  TaskboardTrialResult result_;
};

// The leader arm: the operator's hand, the fixture force and the newest follower packet in, its
// packet out (sim::LeaderArm).
class LeaderNode final : public core::Node {
 public:
  LeaderNode(const sim::LeaderFollowerConfig& config, const Eigen::Vector3d& start_m)
      : Node("leader"),
        hand(DeclareInput<HandMotion>("hand")),
        fixture(DeclareInput<FixtureTick>("fixture")),
        from_follower(DeclareInput<sim::FollowerPacket>("from_follower", false)),
        packet(DeclareOutput<sim::LeaderPacket>("packet")),
        state(DeclareOutput<ArmSample>("state")),
        arm_(config) {
    RunPeriodically(core::PeriodOfRate(config.rate_hz));
    arm_.Reset(start_m, s_);
  }
  void Process(const TickContext&) override {
    sim::LeaderFollowerInput in;
    // No hand yet (a live run's first tick): it holds the leader where it is.
    in.x_hand_m = hand.has_value() ? hand.value().x_m : s_.x_leader_m;
    in.v_hand_m_per_s = hand.has_value() ? hand.value().v_m_per_s : s_.v_leader_m_per_s;
    in.f_fixture_n = fixture.value().applied_n;
    packet.Send(arm_.Step(from_follower.has_value() ? from_follower.value() : sim::FollowerPacket{},
                          in, s_));
    state.Send({s_.x_leader_m, s_.v_leader_m_per_s, s_.leader.f_rendered_n});
  }

  InputPort<HandMotion>& hand;
  InputPort<FixtureTick>& fixture;
  InputPort<sim::FollowerPacket>& from_follower;
  OutputPort<sim::LeaderPacket>& packet;
  OutputPort<ArmSample>& state;

 private:
  sim::LeaderArm arm_;
  sim::LeaderFollowerState s_;  // the leader's fields
};

// The network's packets (servo::DelayChannel on ticks: delay, jitter, losses, no reordering). In
// replay its input edge carries the least delay a packet can have (EdgeTicks), so a packet sent at
// tick j reaches it at j + edge and is handed on at j + round((delay + jitter u) / dt), as the
// channel alone would; a pass-through without jitter or losses. Live, where edges carry no delay,
// edge_ticks is 0 and it holds the packets for the whole delay: an emulated network on top of the
// real one. Runs every tick after its sender's packets arrive.
template <class Packet>
class LinkNode final : public core::Node {
 public:
  LinkNode(const std::string& name, const servo::DelayChannelConfig& network, double rate_hz,
           const std::string& prefix, std::int64_t edge_ticks)
      : Node(name),
        in(DeclareInput<Packet>("in", false)),
        out(DeclareOutput<Packet>("out")),
        channel_(network, 1.0 / rate_hz, prefix),
        period_ns_(core::PeriodOfRate(rate_hz).count()),
        edge_ticks_(edge_ticks) {
    RunPeriodically(core::PeriodOfRate(rate_hz));
  }
  /// The least delay of a packet, round((delay - jitter) / dt) ticks, and at least `min_ticks`:
  /// the delay of the edge into the link in replay.
  static std::int64_t EdgeTicks(const servo::DelayChannelConfig& network, double rate_hz,
                                std::int64_t min_ticks) {
    const double dt = 1.0 / rate_hz;  // the channel's period, the same arithmetic as its draws
    return std::max<std::int64_t>(min_ticks,
                                  std::llround((network.delay_s - network.jitter_s) / dt));
  }
  void Process(const TickContext& ctx) override {
    const std::int64_t k = ctx.now.ns / period_ns_;
    if (in.received() > in_seen_) {
      in_seen_ = in.received();
      channel_.Send(k - edge_ticks_, in.value());  // the sender's tick
    }
    const servo::Delivery<Packet>& d = channel_.Receive(k);
    if (d.fresh) out.Send(d.packet);
  }

  InputPort<Packet>& in;
  OutputPort<Packet>& out;

 private:
  servo::DelayChannel<Packet> channel_;
  std::int64_t period_ns_;
  std::int64_t edge_ticks_;
  std::uint64_t in_seen_ = 0;
};

// The follower arm: the newest leader packet and the board's contact force in, its packet and
// state out (sim::FollowerArm).
class FollowerNode final : public core::Node {
 public:
  FollowerNode(const sim::LeaderFollowerConfig& config, const Eigen::Vector3d& start_m)
      : Node("follower"),
        from_leader(DeclareInput<sim::LeaderPacket>("from_leader", false)),
        contact(DeclareInput<Eigen::Vector3d>("contact")),
        packet(DeclareOutput<sim::FollowerPacket>("packet")),
        state(DeclareOutput<ArmSample>("state")),
        arm_(config) {
    RunPeriodically(core::PeriodOfRate(config.rate_hz));
    arm_.Reset(start_m, s_);
  }
  void Process(const TickContext&) override {
    const bool received = from_leader.has_value();
    packet.Send(arm_.Step(received ? from_leader.value() : sim::LeaderPacket{}, received,
                          contact.value(), s_));
    state.Send({s_.x_follower_m, s_.v_follower_m_per_s, Eigen::Vector3d::Zero()});
  }

  InputPort<sim::LeaderPacket>& from_leader;
  InputPort<Eigen::Vector3d>& contact;
  OutputPort<sim::FollowerPacket>& packet;
  OutputPort<ArmSample>& state;

 private:
  sim::FollowerArm arm_;
  sim::LeaderFollowerState s_;  // the follower's fields
};

// The board (sim::TaskBoard): the gripper from the operator, the follower's point from the start
// of the tick; its contact force on the follower and its state out.
class BoardNode final : public core::Node {
 public:
  BoardNode(const sim::TaskBoardConfig& physics, const Eigen::Isometry3d& X_RB, double rate_hz,
            const Eigen::Vector3d& start_m)
      : Node("board"),
        follower(DeclareInput<ArmSample>("follower", false)),
        gripper(DeclareInput<OperatorStatus>("gripper")),
        contact(DeclareOutput<Eigen::Vector3d>("contact")),
        view(DeclareOutput<BoardView>("view")),
        board_(physics, X_RB, 1.0 / rate_hz),
        start_m_(start_m) {
    RunPeriodically(core::PeriodOfRate(rate_hz));
  }
  const sim::TaskBoard& board() const { return board_; }
  void Process(const TickContext&) override {
    // Open until the operator's first command (a live follower starts before its leader).
    board_.SetGripperClosed(gripper.has_value() && gripper.value().gripper_closed);
    contact.Send(follower.has_value()
                     ? board_.Force(follower.value().x_m, follower.value().v_m_per_s)
                     : board_.Force(start_m_, Eigen::Vector3d::Zero()));
    view.Send(ViewOf(board_));
  }

  InputPort<ArmSample>& follower;
  InputPort<OperatorStatus>& gripper;
  OutputPort<Eigen::Vector3d>& contact;
  OutputPort<BoardView>& view;

 private:
  sim::TaskBoard board_;
  Eigen::Vector3d start_m_;
};

// The trial's figures (the follower's distance, the jam force, the decimated path) and, with a
// recorder, the tick's row of the `leader` stream and the follower's point.
class LogNode final : public core::Node {
 public:
  /// `max_ticks`: the most a trial runs (the path's points are reserved for it).
  LogNode(const TaskboardScenario& s, const Eigen::Isometry3d& X_BR, double rate_hz,
          std::int64_t max_ticks, datasets::DatasetWriter* recorder, TaskboardTrialResult& result)
      : Node("log"),
        fixture(DeclareInput<FixtureTick>("fixture")),
        status(DeclareInput<OperatorStatus>("status")),
        follower(DeclareInput<sim::FollowerPacket>("follower", false)),
        board(DeclareInput<BoardView>("board", false)),
        X_BR_(X_BR),
        period_(core::PeriodOfRate(rate_hz)),
        trace_every_(s.trace_every_ticks),
        recorder_(recorder),
        result_(result),
        last_x_F_(s.start_m) {
    RunPeriodically(period_);
    result_.follower_B.reserve(static_cast<std::size_t>(max_ticks / trace_every_ + 1));
  }
  void Process(const TickContext&) override {
    // The tick that ended the last task is the trial's last (a live run goes on until its driver
    // sees it).
    if (finished_) return;
    finished_ = status.value().task >= kTaskboardTasks;
    const FixtureTick& fx = fixture.value();
    const Eigen::Vector3d& x_F = follower.has_value() ? follower.value().x_follower_m : last_x_F_;
    if (recorder_ != nullptr) {
      const fixtures::BoardSignals& signals = fx.signals;
      const double row[] = {fx.x_leader_m.x(),
                            fx.x_leader_m.y(),
                            fx.x_leader_m.z(),
                            fx.x_follower_known_m.x(),
                            fx.x_follower_known_m.y(),
                            fx.x_follower_known_m.z(),
                            fx.vf.force_n.x(),
                            fx.vf.force_n.y(),
                            fx.vf.force_n.z(),
                            signals.button_pressed[0] ? 1.0 : 0.0,
                            signals.button_pressed[1] ? 1.0 : 0.0,
                            signals.port_occupied[0] ? 1.0 : 0.0,
                            signals.port_occupied[1] ? 1.0 : 0.0,
                            signals.door_angle_rad,
                            static_cast<double>(status.value().task),
                            static_cast<double>(status.value().key_presses)};
      const core::Stamp stamp = core::Stamp::FromNanoseconds(k_ * period_.count());
      recorder_->AddStreamRow("leader", stamp, row, std::size(row));
      datasets::RobotSample r;
      r.stamp = stamp;
      r.X_WT.translation() = x_F;
      recorder_->AddRobot(r);
    }
    result_.distance_m += (x_F - last_x_F_).norm();
    last_x_F_ = x_F;
    if (board.has_value()) {
      result_.max_jam_n = std::max(result_.max_jam_n, board.value().state.jam_force_n);
      result_.handle_slips = board.value().state.handle_slips;
    }
    if (k_ % trace_every_ == 0) result_.follower_B.push_back((X_BR_ * x_F).cast<float>());
    ++k_;
  }

  InputPort<FixtureTick>& fixture;
  InputPort<OperatorStatus>& status;
  InputPort<sim::FollowerPacket>& follower;
  InputPort<BoardView>& board;

 private:
  Eigen::Isometry3d X_BR_;
  Duration period_;
  std::int64_t trace_every_;
  datasets::DatasetWriter* recorder_;
  TaskboardTrialResult& result_;
  Eigen::Vector3d last_x_F_;
  std::int64_t k_ = 0;
  bool finished_ = false;
};

}  // namespace vsfix::studies::taskboard_graph
