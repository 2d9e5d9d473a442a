// SPDX-License-Identifier: GPL-2.0-or-later
//
// One task board trial as a dataflow graph (DESIGN.md section 3), run by the ReplayScheduler at
// the control rate. The edges:
//
//   fixtures -> operator, leader            the fixture force, this tick
//   operator -> leader, board               the hand, the gripper, this tick
//   leader -> link_fwd -> follower          the leader's packets, over the forward delay
//   follower -> link_bwd -> leader          the follower's packets, over the backward delay
//   board -> follower                       the contact force, this tick
//   follower -> operator                    the video: one-way delay + camera latency + 1 tick
//   leader, link_bwd, board, operator       (state, known follower point, view, keys) -> fixtures
//   leader, board -> operator               and follower -> board: over one tick
//   fixtures, operator, follower, board     -> log (the recording and the trial's figures)
//
// The packet edges carry the least delay a packet can have; the link nodes draw the rest (jitter,
// losses) and are pass-throughs without them. What reads a state "from the start of the tick"
// reads it over a one-tick edge.
#include <algorithm>
#include <cmath>
#include <vector>

#include "nodes.h"
#include "vsfix/core/replay.h"

namespace vsfix::studies {

using namespace taskboard_graph;

namespace taskboard_graph {

TrialSetup PrepareTrial(const TaskboardScenario& s, bool with_fixtures, double round_trip_ms,
                        int participant, bool see_board) {
  TrialSetup t;
  t.op = Participant(s, participant);
  t.seed = s.seed * 1000003 + static_cast<std::uint64_t>(participant) * 104729 +
           static_cast<std::uint64_t>(round_trip_ms) * 13 + (with_fixtures ? 7 : 0);
  // The board and its pose from the scene camera.
  const cad::TaskBoardDesign design;
  t.physics = BoardPhysicsOf(design, s.board);
  t.X_RB = BoardPose(s);
  t.X_RB_seen = t.X_RB;
  t.teleop = s.teleop;
  t.teleop.SetRoundTrip(round_trip_ms * 1e-3);
  t.teleop.Validate();
  if (!see_board) return t;
  t.scene_view = RenderBoardView(s.camera, t.X_RB, t.seed);
  const BoardPoseEstimate seen_board = EstimateBoardPose(s.camera, t.scene_view);
  if (!seen_board.found) {
    throw core::InputError("taskboard: the scene camera does not see the board's tag (camera.*)");
  }
  t.X_RB_seen = seen_board.X_RB;
  for (double x : {0.0, design.length_m}) {
    for (double y : {0.0, design.width_m}) {
      const Eigen::Vector3d p(x, y, 0.0);
      t.board_pose_error_m = std::max(t.board_pose_error_m, (t.X_RB_seen * p - t.X_RB * p).norm());
    }
  }
  return t;
}

}  // namespace taskboard_graph

TaskboardTrialResult RunTaskboardTrial(const TaskboardScenario& s, bool with_fixtures,
                                       double round_trip_ms, int participant,
                                       datasets::DatasetWriter* recorder) {
  const TrialSetup setup = PrepareTrial(s, with_fixtures, round_trip_ms, participant);
  const TaskboardOperatorConfig& op = setup.op;
  const std::uint64_t seed = setup.seed;
  const sim::TaskBoardConfig& physics = setup.physics;
  const Eigen::Isometry3d& X_RB = setup.X_RB;
  if (recorder != nullptr) {
    core::ImageFrame frame;
    frame.left = setup.scene_view;
    recorder->AddFrame(frame);
    datasets::GroundTruthSample g;
    g.object = "board";
    g.X_FO = X_RB;
    recorder->AddGroundTruth(g);
  }
  TaskboardTrialResult result;
  result.board_pose_error_m = setup.board_pose_error_m;

  const sim::LeaderFollowerConfig& teleop = setup.teleop;
  const double rate = teleop.rate_hz;
  const double dt = 1.0 / rate;
  const Duration tick = core::PeriodOfRate(rate);

  // The network: the one-way delays on the packet edges (each the least delay a packet can have;
  // the links draw the rest). The follower's packets reach the leader a tick later at least:
  // the old loop's leader ran first in a tick, so a packet sent at once arrived at the next.
  const std::int64_t fwd_ticks = LinkNode<sim::LeaderPacket>::EdgeTicks(teleop.forward, rate, 0);
  const std::int64_t bwd_ticks = LinkNode<sim::FollowerPacket>::EdgeTicks(teleop.backward, rate, 1);
  const double max_s = kTaskboardTasks * op.task_timeout_s + 10.0;
  const auto max_ticks = static_cast<std::int64_t>(max_s / dt);

  core::GraphBuilder b;
  auto& board = b.Add<BoardNode>(physics, X_RB, rate, s.start_m);
  const BoardView initial = ViewOf(board.board());
  auto& fixture =
      b.Add<FixtureNode>(s, fixtures::Transformed(s.fixtures_B, setup.X_RB_seen, "robot"),
                         with_fixtures, initial, rate);
  auto& op_node = b.Add<OperatorNode>(s, op, physics, X_RB, initial, with_fixtures, rate, seed);
  auto& leader = b.Add<LeaderNode>(teleop, s.start_m);
  auto& link_fwd = b.Add<LinkNode<sim::LeaderPacket>>("link_fwd", teleop.forward, rate,
                                                      "leader_follower.forward", fwd_ticks);
  auto& follower = b.Add<FollowerNode>(teleop, s.start_m);
  auto& link_bwd = b.Add<LinkNode<sim::FollowerPacket>>("link_bwd", teleop.backward, rate,
                                                        "leader_follower.backward", bwd_ticks);
  auto& log = b.Add<LogNode>(s, X_RB.inverse(), rate, max_ticks, recorder, result);

  b.Connect(leader.packet, link_fwd.in, fwd_ticks * tick);
  b.Connect(link_fwd.out, follower.from_leader);
  b.Connect(follower.packet, link_bwd.in, bwd_ticks * tick);
  b.Connect(link_bwd.out, leader.from_follower);
  // The haptic loop on the leader's side.
  b.Connect(fixture.out, op_node.fixture);
  b.Connect(fixture.out, leader.fixture);
  b.Connect(op_node.hand_out, leader.hand);
  b.Connect(leader.state, fixture.leader, tick);
  b.Connect(link_bwd.out, fixture.follower_known, tick);
  b.Connect(op_node.status, fixture.keys, tick);
  b.Connect(leader.state, op_node.leader, tick);
  // The board: the gripper now, the follower's point from the start of the tick.
  b.Connect(op_node.status, board.gripper);
  b.Connect(follower.state, board.follower, tick);
  b.Connect(board.contact, follower.contact);
  b.Connect(board.view, fixture.board, tick);
  b.Connect(board.view, op_node.board, tick);
  // The video of the follower on the operator's screen.
  b.Connect(follower.packet, op_node.video,
            (OperatorNode::VideoDelayTicks(op, round_trip_ms, dt) + 1) * tick);
  b.Connect(fixture.out, log.fixture);
  b.Connect(op_node.status, log.status);
  b.Connect(follower.packet, log.follower);
  b.Connect(board.view, log.board);
  core::Graph graph = std::move(b).Build();

  core::ReplayScheduler scheduler(graph);
  std::int64_t k = 0;
  for (; k < max_ticks && !op_node.done(); ++k) {
    scheduler.RunUntil(core::Stamp::FromNanoseconds(k * tick.count()));
  }
  const TaskboardTrialResult& by_operator = op_node.result();
  result.success = by_operator.success;
  result.task_time_s = by_operator.task_time_s;
  result.time_s = static_cast<double>(k) * dt;
  return result;
}

}  // namespace vsfix::studies
