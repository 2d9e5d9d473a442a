// SPDX-License-Identifier: GPL-2.0-or-later
// The guard over the task board (the shipped fixture file's walls, from `vsfix design`): it keeps
// the follower off the board except at the active step's target (001 section II's forbidden
// regions; DESIGN.md section 6). A hand presses on a button through the 250 ms TDPA-ER
// leader-follower of the study, with the fixture sequence on the leader.

#include <gtest/gtest.h>

#include <iostream>
#include <memory>

#include "vsfix/cad/task_board.h"
#include "vsfix/fixtures/fixture_sequence.h"
#include "vsfix/sim/leader_follower.h"
#include "vsfix/sim/task_board.h"
#include "vsfix/studies/taskboard/board.h"
#include "vsfix/studies/taskboard/study.h"

namespace vsfix::studies {
namespace {

struct Push {
  bool pressed = false;                ///< the button's circuit closed
  double lowest_leader_z_B_m = 1.0;    ///< the leader's lowest height over the plate
  double lowest_follower_z_B_m = 1.0;  ///< and the follower's
  double largest_force_step_n = 0.0;   ///< of the fixture force on the leader, per tick
};

// The hand starts 3 cm over button `button` and its aim goes down at 1 cm/s to 7 cm past the
// button's face (the study's operator presses 4 mm past the face and creeps on up to 6 cm
// further), then stays there for 2 s. Step 0 (the blue button, 0) is active.
Push PressButton(const TaskboardScenario& s, int button, bool walls) {
  fixtures::FixtureSequenceSpec spec = s.fixtures_B;
  if (!walls) spec.walls.clear();
  Eigen::Isometry3d X_RB = Eigen::Isometry3d::Identity();
  X_RB.linear() = Eigen::AngleAxisd(s.board_yaw_rad, Eigen::Vector3d::UnitZ()).matrix();
  X_RB.translation() = s.board_position_m;
  fixtures::FixtureSequence sequence(fixtures::Transformed(spec, X_RB, "robot"));
  const sim::TaskBoardConfig physics = BoardPhysicsOf(cad::TaskBoardDesign{}, s.board);
  sim::LeaderFollowerConfig config = s.teleop;
  config.SetRoundTrip(0.250);
  const double dt = 1.0 / config.rate_hz;
  auto owned = std::make_unique<sim::TaskBoard>(physics, X_RB, dt);
  const sim::TaskBoard* board = owned.get();
  sim::LeaderFollowerSim teleop(config, std::move(owned));
  const Eigen::Vector2d xy = physics.button_xy_m[static_cast<std::size_t>(button)];
  const Eigen::Vector3d face_B(xy.x(), xy.y(), physics.button_height_m);
  const Eigen::Vector3d start = X_RB * (face_B + Eigen::Vector3d(0, 0, 0.03));
  const Eigen::Vector3d down = -X_RB.linear().col(2);
  teleop.Reset(start);
  const double travel_m = 0.03 + 0.07, speed = 0.01;
  const auto ticks = static_cast<long>((travel_m / speed + 2.0) / dt);
  const Eigen::Isometry3d X_BR = X_RB.inverse();
  Push out;
  Eigen::Vector3d last_f = Eigen::Vector3d::Zero();
  for (long k = 0; k < ticks; ++k) {
    const double along = std::min(travel_m, speed * static_cast<double>(k) * dt);
    sim::LeaderFollowerInput in;
    in.x_hand_m = start + along * down;
    in.v_hand_m_per_s = along < travel_m ? Eigen::Vector3d(speed * down) : Eigen::Vector3d::Zero();
    in.f_fixture_n = sequence.Update(teleop.state().x_leader_m, SignalsOf(board->state())).force_n;
    out.largest_force_step_n = std::max(out.largest_force_step_n, (in.f_fixture_n - last_f).norm());
    last_f = in.f_fixture_n;
    const sim::LeaderFollowerState& st = teleop.Step(in);
    out.pressed = out.pressed || board->state().button_pressed[static_cast<std::size_t>(button)];
    out.lowest_leader_z_B_m = std::min(out.lowest_leader_z_B_m, (X_BR * st.x_leader_m).z());
    out.lowest_follower_z_B_m = std::min(out.lowest_follower_z_B_m, (X_BR * st.x_follower_m).z());
  }
  return out;
}

TEST(TaskboardWalls, TheGuardKeepsTheFollowerOffTheInactiveButtonAndOpensAtTheActiveOne) {
  const TaskboardScenario s = LoadTaskboardScenarioFile("", {});
  ASSERT_EQ(s.fixtures_B.walls.size(), 1u) << "the shipped fixture file has the guard";
  const fixtures::ForbiddenRegion& guard = s.fixtures_B.walls[0];
  const auto& box = std::get<fixtures::Box>(guard.Geometry());
  const double guard_top_m = (box.PoseWB() * box.MaxB()).z();
  const double button_top_m = cad::TaskBoardDesign{}.button_height_m;
  ASSERT_GT(guard_top_m, button_top_m);

  // Without the guard the push presses the red button (step 0 is the blue one's): the push is
  // strong enough for the check below to mean something.
  EXPECT_TRUE(PressButton(s, 1, false).pressed);

  const Push red = PressButton(s, 1, true);
  EXPECT_FALSE(red.pressed);
  // The hand's spring (400 N/m) stretched from the guard's top to the aim 7 cm past the face is
  // the most the hand pushes with inside the guard: the leader goes in by at most that force over
  // k (10 % for the slow contact's overshoot), and the follower never reaches the button's face.
  const double hand_n = s.teleop.hand_stiffness_n_per_m * (guard_top_m - button_top_m + 0.07);
  const double static_depth_m = hand_n / guard.Stiffness();
  EXPECT_GT(red.lowest_leader_z_B_m, guard_top_m - 1.1 * static_depth_m);
  EXPECT_GT(red.lowest_leader_z_B_m, button_top_m);
  EXPECT_GT(red.lowest_follower_z_B_m, button_top_m);
  // The figures the README quotes.
  std::cout << "red button, guard at " << guard_top_m * 1e3 << " mm: leader down to "
            << red.lowest_leader_z_B_m * 1e3 << " mm ("
            << (guard_top_m - red.lowest_leader_z_B_m) * 1e3 << " mm into the guard, static bound "
            << static_depth_m * 1e3 << " mm), follower down to " << red.lowest_follower_z_B_m * 1e3
            << " mm over the plate (face at " << button_top_m * 1e3 << " mm)\n";

  // At the active button the guard is open: the same push presses it, and the step's end with
  // the tool still on the button makes no wall force step (the opening is held until it leaves).
  const Push blue = PressButton(s, 0, true);
  EXPECT_TRUE(blue.pressed);
  EXPECT_LT(blue.lowest_follower_z_B_m, button_top_m);
  EXPECT_LE(blue.largest_force_step_n, 0.1 * 4.0 + 1e-9);  // C / 10 per tick (001's C = 4 N)
}

}  // namespace
}  // namespace vsfix::studies
