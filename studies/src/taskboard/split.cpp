// SPDX-License-Identifier: GPL-2.0-or-later
// The task board's teleoperator in two processes over DDS (split.h): the trial's nodes on the
// wall clock, the packet edges carried by transport/ (rt/vsfix/teleop/*), each packet a
// vsfix_msgs/Packet of doubles in the layouts below (docs/dds.md).
#include "vsfix/studies/taskboard/split.h"

#include <chrono>
#include <cmath>
#include <thread>

#include "../live_split.h"
#include "nodes.h"
#include "vsfix/core/error.h"
#include "vsfix/transport/nodes.h"

namespace vsfix::studies {

using namespace taskboard_graph;

const char* ToString(TaskboardRole role) {
  return role == TaskboardRole::kLeader ? "leader" : "follower";
}

namespace {

using transport::Packet;

// ---- the packets' layouts (docs/dds.md) ---------------------------------------------------------

class Packer {
 public:
  explicit Packer(Packet& p) : p_(p) { p_.size = 0; }
  void Put(double v) { p_.values[p_.size++] = v; }
  void Put(const Eigen::Vector3d& v) {
    for (int i = 0; i < 3; ++i) Put(v[i]);
  }

 private:
  Packet& p_;
};

// Reads in order. A packet of another size than its layout (another build's) is refused: the
// node that takes it throws, and the scheduler stops the run with that line.
class Unpacker {
 public:
  Unpacker(const Packet& p, std::uint32_t size, const char* topic) : p_(p) {
    if (p.size != size) {
      std::string e = "taskboard: a packet of ";
      e += std::to_string(p.size) + " values on " + topic + ", expected " + std::to_string(size) +
           " (both processes must run the same build)";
      throw core::InputError(e);
    }
  }
  double Get() { return i_ < p_.size ? p_.values[i_++] : 0.0; }
  Eigen::Vector3d Get3() {
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) v[k] = Get();
    return v;
  }

 private:
  const Packet& p_;
  std::uint32_t i_ = 0;
};

// rt/vsfix/teleop/leader: v_L (3), x_L (3), E_L_in, R_L.
Packet PackLeader(const sim::LeaderPacket& m) {
  Packet p;
  Packer w(p);
  w.Put(m.v_leader_m_per_s);
  w.Put(m.x_leader_m);
  w.Put(m.e_in_j);
  w.Put(m.reflected_j);
  return p;
}
sim::LeaderPacket UnpackLeader(const Packet& p) {
  Unpacker r(p, 8, transport::kTeleopLeaderTopic);
  sim::LeaderPacket m;
  m.v_leader_m_per_s = r.Get3();
  m.x_leader_m = r.Get3();
  m.e_in_j = r.Get();
  m.reflected_j = r.Get();
  return m;
}

// rt/vsfix/teleop/follower: F_e (3), E_F_in, R_F, x_F (3).
Packet PackFollower(const sim::FollowerPacket& m) {
  Packet p;
  Packer w(p);
  w.Put(m.f_measured_n);
  w.Put(m.e_in_j);
  w.Put(m.reflected_j);
  w.Put(m.x_follower_m);
  return p;
}
sim::FollowerPacket UnpackFollower(const Packet& p) {
  Unpacker r(p, 8, transport::kTeleopFollowerTopic);
  sim::FollowerPacket m;
  m.f_measured_n = r.Get3();
  m.e_in_j = r.Get();
  m.reflected_j = r.Get();
  m.x_follower_m = r.Get3();
  return m;
}

// rt/vsfix/teleop/gripper: closed (0 / 1), the coordinator's key presses, the task.
Packet PackStatus(const OperatorStatus& m) {
  Packet p;
  Packer w(p);
  w.Put(m.gripper_closed ? 1.0 : 0.0);
  w.Put(m.key_presses);
  w.Put(m.task);
  return p;
}
OperatorStatus UnpackStatus(const Packet& p) {
  Unpacker r(p, 3, transport::kTeleopGripperTopic);
  OperatorStatus m;
  m.gripper_closed = r.Get() > 0.5;
  m.key_presses = static_cast<int>(std::lround(r.Get()));
  m.task = static_cast<int>(std::lround(r.Get()));
  return m;
}

// rt/vsfix/teleop/board: buttons pressed (2), ports occupied (2), plug grasped, plug in a bore,
// plug tip (3), grasp offset (3), handle grasped, door angle, handle slips, jam force, grip
// centre (3), handle (3); 0 / 1 for the flags, the board frame B.
Packet PackBoard(const BoardView& m) {
  Packet p;
  Packer w(p);
  const sim::TaskBoardState& s = m.state;
  for (bool b : s.button_pressed) w.Put(b ? 1.0 : 0.0);
  for (bool b : s.port_occupied) w.Put(b ? 1.0 : 0.0);
  w.Put(s.plug_grasped ? 1.0 : 0.0);
  w.Put(s.plug_in_bore ? 1.0 : 0.0);
  w.Put(s.plug_tip_m);
  w.Put(s.grasp_offset_m);
  w.Put(s.handle_grasped ? 1.0 : 0.0);
  w.Put(s.door_angle_rad);
  w.Put(s.handle_slips);
  w.Put(s.jam_force_n);
  w.Put(m.grip_centre_B_m);
  w.Put(m.handle_B_m);
  return p;
}
BoardView UnpackBoard(const Packet& p) {
  Unpacker r(p, 22, transport::kTeleopBoardTopic);
  BoardView m;
  sim::TaskBoardState& s = m.state;
  for (bool& b : s.button_pressed) b = r.Get() > 0.5;
  for (bool& b : s.port_occupied) b = r.Get() > 0.5;
  s.plug_grasped = r.Get() > 0.5;
  s.plug_in_bore = r.Get() > 0.5;
  s.plug_tip_m = r.Get3();
  s.grasp_offset_m = r.Get3();
  s.handle_grasped = r.Get() > 0.5;
  s.door_angle_rad = r.Get();
  s.handle_slips = static_cast<int>(std::lround(r.Get()));
  s.jam_force_n = r.Get();
  m.grip_centre_B_m = r.Get3();
  m.handle_B_m = r.Get3();
  return m;
}

// ---- the two processes --------------------------------------------------------------------------

using live_split::RunUntilDone;
using live_split::Seconds;

TaskboardSplitResult RunLeader(const TaskboardScenario& s, const TaskboardSplitOptions& o) {
  const bool with_fixtures = s.run_with_fixtures;
  const TrialSetup setup = PrepareTrial(s, with_fixtures, s.run_round_trip_ms, s.run_participant);
  const sim::LeaderFollowerConfig& teleop = setup.teleop;
  const double rate = teleop.rate_hz;
  const core::Duration tick = core::PeriodOfRate(rate);
  const core::SteadyClock clock;
  transport::Participant dds(o.dds);
  {
    // The trial starts with the follower there: its first packet (it publishes from its start).
    transport::Reader<Packet> probe(dds, transport::kTeleopFollowerTopic, clock, 1);
    Packet p;
    while (!probe.Take(p)) {
      if (Seconds(clock) > o.wait_s) {
        throw core::InputError(
            "taskboard leader: no follower packet on " +
            std::string(transport::kTeleopFollowerTopic) + " (DDS domain " +
            std::to_string(o.dds.domain_id) + ") after " +
            std::to_string(static_cast<int>(o.wait_s)) +
            " s: is the follower (vsfix run taskboard --role follower) running?");
      }
      if (o.stop_requested && o.stop_requested()) {
        TaskboardSplitResult stopped;
        stopped.interrupted = true;
        return stopped;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  TaskboardSplitResult result;
  result.role = TaskboardRole::kLeader;
  result.trial.board_pose_error_m = setup.board_pose_error_m;
  const sim::TaskBoard design_board(setup.physics, setup.X_RB, 1.0 / rate);
  const BoardView initial = ViewOf(design_board);
  // The video: the emulated one-way delay and the camera's latency, held by the operator.
  const auto video_ticks = static_cast<std::size_t>(
      OperatorNode::VideoDelayTicks(setup.op, s.run_round_trip_ms, 1.0 / rate));

  core::GraphBuilder b;
  auto& follower_sub = b.Add<transport::SubscribeNode<sim::FollowerPacket, Packet>>(
      "follower_subscriber", dds, transport::kTeleopFollowerTopic, clock, tick, core::Duration{0},
      &UnpackFollower);
  auto& board_sub = b.Add<transport::SubscribeNode<BoardView, Packet>>(
      "board_subscriber", dds, transport::kTeleopBoardTopic, clock, tick, core::Duration{0},
      &UnpackBoard);
  auto& link_bwd = b.Add<LinkNode<sim::FollowerPacket>>("link_bwd", teleop.backward, rate,
                                                        "leader_follower.backward", 0);
  auto& fixture =
      b.Add<FixtureNode>(s, fixtures::Transformed(s.fixtures_B, setup.X_RB_seen, "robot"),
                         with_fixtures, initial, rate);
  auto& op_node = b.Add<OperatorNode>(s, setup.op, setup.physics, setup.X_RB, initial,
                                      with_fixtures, rate, setup.seed, video_ticks);
  auto& leader = b.Add<LeaderNode>(teleop, s.start_m);
  const double max_s = kTaskboardTasks * setup.op.task_timeout_s + 10.0;
  auto& log = b.Add<LogNode>(s, setup.X_RB.inverse(), rate, static_cast<std::int64_t>(max_s * rate),
                             nullptr, result.trial);
  auto& leader_pub = b.Add<transport::PublishNode<sim::LeaderPacket, Packet>>(
      "leader_publisher", dds, transport::kTeleopLeaderTopic, clock, &PackLeader);
  auto& gripper_pub = b.Add<transport::PublishNode<OperatorStatus, Packet>>(
      "gripper_publisher", dds, transport::kTeleopGripperTopic, clock, &PackStatus);
  b.Connect(follower_sub.out, link_bwd.in);
  b.Connect(link_bwd.out, leader.from_follower);
  b.Connect(link_bwd.out, fixture.follower_known, tick);
  b.Connect(fixture.out, op_node.fixture);
  b.Connect(fixture.out, leader.fixture);
  b.Connect(op_node.hand_out, leader.hand);
  // Edges that read the start of the tick: their delay is replay's, ignored live, where the
  // consumer runs before the producer in the tick anyway. (link_bwd -> fixtures above runs the
  // other way: live, the fixtures see this tick's packet, one tick fresher than in replay.)
  b.Connect(leader.state, fixture.leader, tick);
  b.Connect(op_node.status, fixture.keys, tick);
  b.Connect(leader.state, op_node.leader, tick);
  b.Connect(board_sub.out, fixture.board);
  b.Connect(board_sub.out, op_node.board);
  b.Connect(follower_sub.out, op_node.video);
  b.Connect(leader.packet, leader_pub.in);
  b.Connect(op_node.status, gripper_pub.in);
  b.Connect(fixture.out, log.fixture);
  b.Connect(op_node.status, log.status);
  b.Connect(follower_sub.out, log.follower);
  b.Connect(board_sub.out, log.board);
  core::Graph graph = std::move(b).Build();

  core::LiveScheduler scheduler(graph, clock, live_split::Options());
  scheduler.Start();
  const double started_s = Seconds(clock);
  TaskboardSplitOptions run = o;  // --duration counts from the trial's start, not the wait's
  if (run.duration_s > 0) run.duration_s += started_s;
  std::string error;
  result.interrupted = RunUntilDone(scheduler, clock, run, [&] {
    const transport::EdgeStats follower = follower_sub.Stats();
    if (o.on_status) {
      o.on_status({Seconds(clock) - started_s, op_node.task(), follower.received});
    }
    error =
        transport::TwoWritersError(follower, o.dds.domain_id, "taskboard", "followers", "follower");
    const double now_s = Seconds(clock);
    const bool silent = follower.received > 0 ? now_s - follower.last_s > o.idle_timeout_s
                                              : now_s - started_s > o.wait_s;
    if (error.empty() && silent) {
      const double for_s = follower.received > 0 ? o.idle_timeout_s : o.wait_s;
      error = "taskboard leader: no follower packet on " + follower.topic + " for over " +
              std::to_string(static_cast<int>(for_s)) + " s: the follower ended";
    }
    return op_node.done() || !error.empty() || Seconds(clock) - started_s > max_s;
  });
  if (!error.empty()) throw core::InputError(error);
  result.report = scheduler.Report();
  result.completed = op_node.done();
  const TaskboardTrialResult& by_operator = op_node.result();
  result.trial.success = by_operator.success;
  result.trial.task_time_s = by_operator.task_time_s;
  // The ticks up to the last task's end (the nodes ran on until the status loop saw it).
  result.trial.time_s =
      result.completed ? static_cast<double>(op_node.done_ticks()) / rate : result.report.elapsed_s;
  result.edges = {follower_sub.Stats(), board_sub.Stats()};
  return result;
}

TaskboardSplitResult RunFollower(const TaskboardScenario& s, const TaskboardSplitOptions& o) {
  // The follower needs the board and the teleoperator, not the board's pose from the camera.
  const TrialSetup setup =
      PrepareTrial(s, s.run_with_fixtures, s.run_round_trip_ms, s.run_participant, false);
  const sim::LeaderFollowerConfig& teleop = setup.teleop;
  const double rate = teleop.rate_hz;
  const core::Duration tick = core::PeriodOfRate(rate);
  const core::SteadyClock clock;
  transport::Participant dds(o.dds);

  core::GraphBuilder b;
  auto& leader_sub = b.Add<transport::SubscribeNode<sim::LeaderPacket, Packet>>(
      "leader_subscriber", dds, transport::kTeleopLeaderTopic, clock, tick, core::Duration{0},
      &UnpackLeader);
  auto& gripper_sub = b.Add<transport::SubscribeNode<OperatorStatus, Packet>>(
      "gripper_subscriber", dds, transport::kTeleopGripperTopic, clock, tick, core::Duration{0},
      &UnpackStatus);
  auto& link_fwd = b.Add<LinkNode<sim::LeaderPacket>>("link_fwd", teleop.forward, rate,
                                                      "leader_follower.forward", 0);
  auto& board = b.Add<BoardNode>(setup.physics, setup.X_RB, rate, s.start_m);
  auto& follower = b.Add<FollowerNode>(teleop, s.start_m);
  auto& follower_pub = b.Add<transport::PublishNode<sim::FollowerPacket, Packet>>(
      "follower_publisher", dds, transport::kTeleopFollowerTopic, clock, &PackFollower);
  auto& board_pub = b.Add<transport::PublishNode<BoardView, Packet>>(
      "board_publisher", dds, transport::kTeleopBoardTopic, clock, &PackBoard);
  b.Connect(leader_sub.out, link_fwd.in);
  b.Connect(link_fwd.out, follower.from_leader);
  b.Connect(gripper_sub.out, board.gripper);
  b.Connect(follower.state, board.follower, tick);
  b.Connect(board.contact, follower.contact);
  b.Connect(follower.packet, follower_pub.in);
  b.Connect(board.view, board_pub.in);
  core::Graph graph = std::move(b).Build();

  core::LiveScheduler scheduler(graph, clock, live_split::Options());
  TaskboardSplitResult result;
  result.role = TaskboardRole::kFollower;
  scheduler.Start();
  std::string error;
  result.interrupted = RunUntilDone(scheduler, clock, o, [&] {
    const transport::EdgeStats leader = leader_sub.Stats();
    const double now_s = Seconds(clock);
    if (o.on_status) o.on_status({now_s, -1, leader.received});
    if (leader.received == 0 && now_s > o.wait_s) {
      error = "taskboard follower: no leader packet on " +
              std::string(transport::kTeleopLeaderTopic) + " (DDS domain " +
              std::to_string(o.dds.domain_id) + ") after " +
              std::to_string(static_cast<int>(o.wait_s)) +
              " s: is the leader (vsfix run taskboard --role leader) running?";
      return true;
    }
    error = transport::TwoWritersError(leader, o.dds.domain_id, "taskboard", "leaders", "leader");
    if (!error.empty()) return true;
    result.leader_gone = leader.received > 0 && now_s - leader.last_s > o.idle_timeout_s;
    return result.leader_gone;
  });
  if (!error.empty()) throw core::InputError(error);
  result.report = scheduler.Report();
  result.edges = {leader_sub.Stats(), gripper_sub.Stats()};
  return result;
}

}  // namespace

TaskboardSplitResult RunTaskboardSplit(const TaskboardScenario& s, const TaskboardSplitOptions& o) {
  if (!(o.status_period_s > 0.0)) {
    throw core::InputError("taskboard split: status_period_s must be > 0");
  }
  return o.role == TaskboardRole::kLeader ? RunLeader(s, o) : RunFollower(s, o);
}

}  // namespace vsfix::studies
