// SPDX-License-Identifier: GPL-2.0-or-later
// The CubeSat scenario closed on the dataflow graph (render -> detect -> time sync -> low-pass ->
// multi-modal fixture -> teleoperated impedance arm), in simulated time.
#include <gtest/gtest.h>

#include <cstdio>

#include "vsfix/studies/cubesat/graph.h"

namespace vsfix::studies {
namespace {

CubesatScenario Scenario(const char* perturbation) {
  CubesatScenario s;
  s.perturbation = perturbation;
  s.loop.timeout_s = 30.0;
  s.Finalize();
  return s;
}

void Print(const char* label, const CubesatRunResult& r) {
  std::printf(
      "%s: success %d, lateral %.3f mm, angle %.2f deg, completion %.2f s, duration %.2f s, "
      "force mean %.2f N peak %.2f N, frames %d, detections %d, step %.3f N, %.1fx real time\n",
      label, r.trial.success, r.trial.lateral_error_m * 1e3, r.trial.angular_error_rad * 57.2958,
      r.trial.completion_time_s, r.trial.duration_s, r.trial.force_mean_n, r.trial.force_peak_n,
      r.frames, r.detections_ok, r.max_wrench_step_n, r.speed_x_realtime);
}

TEST(CubesatGraph, CentreTrialWithVisionCorrectedFixtureMates) {
  const CubesatRunResult r = RunCubesatTrial(Scenario("centre"));
  Print("centre vision_corrected", r);
  EXPECT_TRUE(r.trial.success);
  EXPECT_GT(r.frames, 30);
  EXPECT_GT(r.detections_ok, 10);
  ASSERT_FALSE(r.target_latency_s.empty());
  for (double l : r.target_latency_s) {  // modelled 15-30 ms, +1 ms of control-grid rounding
    EXPECT_GE(l, 0.015);
    EXPECT_LE(l, 0.0311);
  }
}

// The seed is the participant and the operator's noise: with the participants all alike, two
// seeds still differ by what the operator sees (a regression: the seed once never reached it).
TEST(CubesatGraph, SeedReachesTheOperator) {
  CubesatScenario s = Scenario("centre");
  s.participant_spread = 0.0;
  s.seed = 1;
  const CubesatRunResult a = RunCubesatTrial(s);
  s.seed = 2;
  const CubesatRunResult b = RunCubesatTrial(s);
  EXPECT_TRUE(a.trial.success);
  EXPECT_TRUE(b.trial.success);
  EXPECT_NE(a.trial.force_mean_n, b.trial.force_mean_n);
  // With a spread, seed 2 is another person; spread 0 is the mean person for every seed.
  s.participant_spread = 0.2;
  const sim::TeleopOperatorConfig p2 = CubesatParticipant(s);
  EXPECT_NE(p2.reaction_latency_s, s.loop.op.reaction_latency_s);
  s.participant_spread = 0.0;
  EXPECT_EQ(CubesatParticipant(s).hand_stiffness_n_per_m, s.loop.op.hand_stiffness_n_per_m);
}

// The ablation: placing the target with the pose at arrival instead of at the image stamp makes
// the world target move with the arm, so it oscillates / drifts more.
TEST(CubesatGraph, FrontTrialWithVispServoFixtureMates) {
  // The multi-modal fixture with vpServo in place of the VS fixture corrects the 5 mm the digital
  // twin is off, as the VS fixture does.
  CubesatScenario s = Scenario("front");
  s.condition = CubesatCondition::kVispServo;
  s.Finalize();
  const CubesatRunResult r = RunCubesatTrial(s);
  Print("front visp_servo", r);
  EXPECT_TRUE(r.trial.success);
  EXPECT_LT(r.trial.lateral_error_m, 0.7e-3);
}

TEST(CubesatGraph, LiveRunOnTheWallClockTicksEveryNode) {
  // Properties only (the machine is shared): every node ran, the summary has rates.
  CubesatLiveOptions options;
  options.duration_s = 1.0;
  options.status_period_s = 0.1;
  int statuses = 0;
  options.on_status = [&](const CubesatLiveStatus&, const core::LiveReport&) { ++statuses; };
  const CubesatLiveResult r = RunCubesatLive(Scenario("centre"), nullptr, options);
  EXPECT_GT(statuses, 0);
  EXPECT_FALSE(r.interrupted);
  EXPECT_GT(r.run.frames, 0);
  for (const char* node :
       {"world", "fixture", "controller", "camera", "detector", "localiser", "target_filter"}) {
    bool found = false;
    for (const core::LiveNodeStats& n : r.report.nodes) {
      if (n.node != node) continue;
      found = true;
      EXPECT_GT(n.runs, 0u) << node;
      EXPECT_GT(n.achieved_rate_hz, 0.0) << node;
    }
    EXPECT_TRUE(found) << node;
  }
  EXPECT_GT(r.status.time_s, 0.0);
}

TEST(CubesatGraph, LatencyCompensationSteadiesTheWorldTarget) {
  CubesatScenario on = Scenario("front");
  CubesatScenario off = on;
  off.latency_compensation = false;
  const CubesatRunResult r_on = RunCubesatTrial(on);
  const CubesatRunResult r_off = RunCubesatTrial(off);
  Print("compensation on", r_on);
  Print("compensation off", r_off);
  const TargetStability s_on = MeasureStability(r_on), s_off = MeasureStability(r_off);
  std::printf("target lateral std on %.4f mm off %.4f mm; p2p on %.4f off %.4f mm\n",
              s_on.target_lateral_std_m * 1e3, s_off.target_lateral_std_m * 1e3,
              s_on.target_lateral_p2p_m * 1e3, s_off.target_lateral_p2p_m * 1e3);
  ASSERT_GT(s_on.samples, 10);
  ASSERT_GT(s_off.samples, 10);
  EXPECT_GT(s_off.target_lateral_std_m, s_on.target_lateral_std_m);
}

}  // namespace
}  // namespace vsfix::studies
