// SPDX-License-Identifier: GPL-2.0-or-later
// The CubeSat fixture node run on every robot state (a recording's): a state that reaches it late
// (a fixture behind its input on the wall clock) is still run through the law, in order, and
// counted, never taken for a robot that stopped. (Its periodic form, where an old state is a
// stopped robot, is tested in cubesat_faults_test.)
#include <gtest/gtest.h>

#include <vector>

#include "cubesat/chain.h"
#include "cubesat/nodes.h"
#include "vsfix/core/replay.h"

namespace vsfix::studies::internal {
namespace {

using std::chrono::milliseconds;

// Sends at every 1 ms tick the robot state of `lag` earlier: the tool drifting sideways off the
// fixture's path at 10 mm/s, so the trajectory fixture pulls back with a growing force.
class LaggingRobot final : public core::Node {
 public:
  LaggingRobot(std::string name, core::Duration lag, core::Stamp start)
      : core::Node(std::move(name)),
        robot_state(DeclareOutput<core::RobotState>("robot_state")),
        target(DeclareOutput<core::TargetPose>("target")),
        in_hand(DeclareOutput<InHandEstimate>("in_hand")),
        lag_(lag),
        start_(start) {
    RunPeriodically(milliseconds(1));
  }
  void Process(const core::TickContext& ctx) override {
    const core::Stamp stamp = ctx.now - lag_;
    if (stamp < start_) return;
    core::RobotState s;
    s.stamp = stamp;
    s.X_WT.translation().x() += 0.010 * core::ToSeconds(stamp - start_);
    s.V_WT_W(3) = 0.010;
    robot_state.Send(s);
  }
  core::OutputPort<core::RobotState>& robot_state;
  core::OutputPort<core::TargetPose>& target;  ///< silent: no target (the trajectory fixture)
  core::OutputPort<InHandEstimate>& in_hand;   ///< silent: the designed in-hand offset

 private:
  core::Duration lag_;
  core::Stamp start_;
};

class CommandLog final : public core::Node {
 public:
  explicit CommandLog(std::string name)
      : core::Node(std::move(name)), command(DeclareInput<FixtureCommand>("command")) {
    RunOnInput(command);
  }
  void Process(const core::TickContext& ctx) override {
    commands.push_back(command.value());
    received_at.push_back(ctx.now);
  }
  core::InputPort<FixtureCommand>& command;
  std::vector<FixtureCommand> commands;
  std::vector<core::Stamp> received_at;
};

// The commands of a fixture node run on every state of a robot `lag` behind, over 0.6 s.
struct Logged {
  std::vector<FixtureCommand> commands;
  std::vector<core::Stamp> received_at;
};
Logged RunFixtureOnEveryState(const CubesatScenario& s, core::Duration lag) {
  core::GraphBuilder b;
  auto& robot = b.Add<LaggingRobot>("robot", lag, core::Stamp::FromSeconds(0.1));
  auto& fixture = b.Add<FixtureNode>(s);
  auto& log = b.Add<CommandLog>("log");
  b.Connect(robot.robot_state, fixture.robot_state);
  b.Connect(robot.target, fixture.target);
  b.Connect(robot.in_hand, fixture.in_hand);
  b.Connect(fixture.command, log.command);
  core::Graph g = std::move(b).Build();
  {
    core::ReplayScheduler replay(g);
    replay.RunUntil(core::Stamp::FromSeconds(0.6));
  }
  return {log.commands, log.received_at};
}

TEST(CubesatFixtureNode, OnEveryStateALateStateIsRunThroughTheLawAndCounted) {
  CubesatScenario s;
  s.Finalize();
  ASSERT_GT(s.fixtures.robot_state_timeout_s, 0.0);
  // 2.5 timeouts behind: the old code took every such state for a stopped robot.
  const core::Duration lag = core::DurationFromSeconds(2.5 * s.fixtures.robot_state_timeout_s);
  const Logged on_time = RunFixtureOnEveryState(s, core::Duration{0});
  const Logged late = RunFixtureOnEveryState(s, lag);
  const std::vector<FixtureCommand>& a = on_time.commands;
  const std::vector<FixtureCommand>& l = late.commands;
  ASSERT_GT(a.size(), 400u);
  ASSERT_GE(a.size(), l.size());
  ASSERT_GT(l.size(), 400u);
  // The same states, by stamp, give the same commands, however late they came.
  double peak_force_n = 0.0;
  for (std::size_t i = 0; i < l.size(); ++i) {
    ASSERT_EQ(l[i].stamp, a[i].stamp) << i;
    EXPECT_TRUE(l[i].robot_state_late) << i;
    EXPECT_FALSE(l[i].robot_state_stale) << i;
    EXPECT_FALSE(a[i].robot_state_late) << i;
    EXPECT_EQ(l[i].beta_pb, a[i].beta_pb) << i;
    EXPECT_LE((l[i].w_Tp - a[i].w_Tp).norm(), 1e-12) << i;
    EXPECT_GE(late.received_at[i] - l[i].stamp, lag);
    peak_force_n = std::max(peak_force_n, l[i].w_Tp.tail<3>().norm());
  }
  // The law ran: 5 mm off the path by the end, the trajectory fixture pulls.
  EXPECT_GT(peak_force_n, 0.1);
  CommandStats stats;
  for (const FixtureCommand& c : l) stats.Add(c);
  EXPECT_EQ(stats.robot_states_late, static_cast<int>(l.size()));
  EXPECT_EQ(stats.robot_state_stale_ticks, 0);
}

}  // namespace
}  // namespace vsfix::studies::internal
