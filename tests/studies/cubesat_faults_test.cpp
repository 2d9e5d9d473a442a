// SPDX-License-Identifier: GPL-2.0-or-later
// Faults in the CubeSat loop (issue 10, item 5): each fault class injected at a node boundary of
// the closed-loop graph, detected by the pipeline's own checks, reported with the count the
// injected parameters imply; the fixture falls back to the trajectory fixture, its wrench changes
// by at most the slew limit per tick and stays inside the force and torque limits at every tick.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/studies/cubesat/graph.h"
#include "vsfix/studies/cubesat/replay.h"

namespace vsfix::studies {
namespace {

// The limits under test (the scenario's, set here): the paper gives none; 0.1 N per tick is the
// issue's bound on a step the operator could feel.
constexpr double kMaxForceStepN = 0.1;
constexpr double kMaxTorqueStepNm = 0.01;
constexpr double kMaxForceN = 25.0;
constexpr double kMaxTorqueNm = 2.0;
constexpr double kBetaRatePerS = 2.0;  // the arbitrator's slew limit: 0.5 s from VS to PB
constexpr double kTolN = 1e-9;         // rounding of the limiter's arithmetic
constexpr double kFaultAtS = 3.5;      // inside the visual-servoing phase of the trials below
constexpr double kControlPeriodS = 1e-3;

CubesatScenario Scenario() {
  CubesatScenario s;
  s.perturbation = "front";  // the twin 5 mm off: the two fixtures disagree, the fallback matters
  s.seed = 1;
  s.loop.timeout_s = 20.0;
  s.fixtures.max_force_step_n = kMaxForceStepN;
  s.fixtures.max_torque_step_nm = kMaxTorqueStepNm;
  s.fixtures.max_force_n = kMaxForceN;
  s.fixtures.max_torque_nm = kMaxTorqueNm;
  s.fixtures.max_beta_rate_per_s = kBetaRatePerS;
  s.faults.camera_dropout_start_s = kFaultAtS;
  s.faults.detector_nan_start_s = kFaultAtS;
  s.faults.robot_state_stop_start_s = kFaultAtS;
  s.faults.stamp_jump_at_s = kFaultAtS;
  s.faults.target_jump_at_s = kFaultAtS;
  return s;
}

CubesatRunResult RunFaulted(CubesatScenario s, const char* label) {
  s.Finalize();
  const CubesatRunResult r = RunCubesatTrial(s);
  const CubesatFaultReport& f = r.faults;
  std::printf(
      "%s: success %d, duration %.2f s, frames %d; detected: dropped %d, duplicates %d, stamps "
      "%d, nan %d, camera lost %d x %.3f s, stale ticks %d, target jumps %d; injected: withheld "
      "%d, dropped %d (trailing %d), duplicated %d, stamps %d, nan %d, frozen %d, jumped %d; "
      "wrench: step %.4f N / %.5f N m, peak %.2f N / %.3f N m, non-finite %lld\n",
      label, r.trial.success, r.trial.duration_s, r.frames, f.frames_dropped,
      f.frames_duplicate_rejected, f.stamps_rejected, f.nan_detections_rejected, f.camera_losses,
      f.camera_lost_s, f.robot_state_stale_ticks, f.target_jumps_rejected,
      f.injected.frames_withheld, f.injected.frames_dropped, f.injected.frames_undeliverable,
      f.injected.frames_duplicated, f.injected.stamps_jumped, f.injected.nan_detections,
      f.injected.robot_states_frozen, f.injected.target_jump_samples, r.wrench.max_force_step_n,
      r.wrench.max_torque_step_nm, r.wrench.peak_force_n, r.wrench.peak_torque_nm,
      static_cast<long long>(r.wrench.nonfinite));
  return r;
}

// What every faulted run must show: the limits held at every tick, no NaN reached the wrench.
void ExpectLimitsHeld(const CubesatRunResult& r) {
  EXPECT_GT(r.wrench.ticks, 1000);
  EXPECT_LE(r.wrench.max_force_step_n, kMaxForceStepN + kTolN);
  EXPECT_LE(r.wrench.max_torque_step_nm, kMaxTorqueStepNm + kTolN);
  EXPECT_LE(r.wrench.peak_force_n, kMaxForceN + kTolN);
  EXPECT_LE(r.wrench.peak_torque_nm, kMaxTorqueNm + kTolN);
  EXPECT_EQ(r.wrench.nonfinite, 0);
  EXPECT_EQ(r.faults.nonfinite_wrenches, 0);  // nothing non-finite even reached the limiter
  for (const CubesatTraceSample& t : r.trace) ASSERT_TRUE(t.fixture_f_W.allFinite()) << t.time_s;
}

// Frames the consumers can see as missing: every frame not delivered, except those after the
// last delivered one (no later index reveals the gap).
int VisibleMissingFrames(const CubesatFaultInjections& i) {
  return i.frames_withheld + i.frames_dropped - i.frames_undeliverable;
}

// Whether the visual-servoing fixture was acting before `t_s` (the fallback is then a change).
bool VisionActedBefore(const CubesatRunResult& r, double t_s) {
  for (const CubesatTraceSample& s : r.trace) {
    if (s.time_s < t_s && s.beta_pb < 1.0) return true;
  }
  return false;
}

TEST(CubesatFaults, NoFaultConfiguredNothingReported) {
  const CubesatRunResult r = RunFaulted(Scenario(), "none");
  EXPECT_TRUE(r.trial.success);
  const CubesatFaultReport& f = r.faults;
  EXPECT_EQ(f.frames_dropped + f.frames_duplicate_rejected + f.stamps_rejected +
                f.nan_detections_rejected + f.camera_losses + f.robot_state_stale_ticks +
                f.target_jumps_rejected,
            0);
  EXPECT_EQ(f.camera_lost_s, 0.0);
  EXPECT_TRUE(VisionActedBefore(r, kFaultAtS));  // the faults below hit the VS phase
  ExpectLimitsHeld(r);
}

class CameraDropout : public ::testing::TestWithParam<double> {};

TEST_P(CameraDropout, DeclaredLostAfterTheTimeoutAndTheTrajectoryFixtureTakesOver) {
  const double dropout_s = GetParam();
  CubesatScenario s = Scenario();
  s.faults.camera_dropout_s = dropout_s;
  char label[32];
  std::snprintf(label, sizeof(label), "dropout %.1f s", dropout_s);
  const CubesatRunResult r = RunFaulted(s, label);
  ExpectLimitsHeld(r);
  const CubesatFaultReport& f = r.faults;
  const double frame_period_s = 1.0 / s.camera_rate_hz;
  const double end_s = std::min(kFaultAtS + dropout_s, r.trial.duration_s);
  // The frames exposed in the window were withheld (the camera's stamps lie on the 1 ms grid).
  EXPECT_NEAR(f.injected.frames_withheld, (end_s - kFaultAtS) / frame_period_s, 1.0 + 1e-9);
  EXPECT_EQ(f.frames_dropped, VisibleMissingFrames(f.injected));
  // Lost once the camera has been silent for the timeout: from the last measurement before the
  // window (at most a frame period + the latency spread off) to the first after it.
  const double slack_s = frame_period_s + (s.latency_max_s - s.latency_min_s) + 2e-3;
  if (dropout_s + frame_period_s < s.camera_timeout_s) {
    EXPECT_EQ(f.camera_losses, 0);
    EXPECT_EQ(f.camera_lost_s, 0.0);
    return;
  }
  EXPECT_EQ(f.camera_losses, 1);
  if (kFaultAtS + dropout_s < r.trial.duration_s) {
    EXPECT_NEAR(f.camera_lost_s, dropout_s - s.camera_timeout_s, slack_s);
  }
  // The trajectory fixture alone from the loss (+ the arbitrator's ramp) to the first image after
  // the window, or the trial's end.
  ASSERT_TRUE(VisionActedBefore(r, kFaultAtS));
  const double from_s =
      kFaultAtS + s.latency_max_s + s.camera_timeout_s + 1.0 / kBetaRatePerS + 2 * kControlPeriodS;
  const double to_s = kFaultAtS + dropout_s + s.latency_min_s;
  int checked = 0;
  for (const CubesatTraceSample& t : r.trace) {
    if (t.time_s < from_s || t.time_s >= to_s) continue;
    EXPECT_EQ(t.beta_pb, 1.0) << "at " << t.time_s << " s";
    ++checked;
  }
  EXPECT_GT(checked, 0);
}

INSTANTIATE_TEST_SUITE_P(Durations, CameraDropout, ::testing::Values(0.1, 1.0, 5.0));

TEST(CubesatFaults, FrameDropsAndDuplicatesAreCountedFromTheIndicesAndStamps) {
  CubesatScenario s = Scenario();
  s.faults.frame_drop_rate = 0.2;
  s.faults.frame_duplicate_rate = 0.2;
  const CubesatRunResult r = RunFaulted(s, "drops + duplicates");
  ExpectLimitsHeld(r);
  const CubesatFaultReport& f = r.faults;
  EXPECT_EQ(f.frames_dropped, VisibleMissingFrames(f.injected));
  EXPECT_EQ(f.frames_duplicate_rejected, f.injected.frames_duplicated);
  EXPECT_EQ(f.stamps_rejected, 0);
  EXPECT_EQ(f.camera_losses, 0);  // 20 % drops never silence the camera for 0.2 s here
  // The draws are Bernoulli(0.2) per frame: within 4 sigma of the rate.
  const double n = r.frames;
  const double sigma = std::sqrt(n * 0.2 * 0.8);
  EXPECT_NEAR(f.injected.frames_dropped, 0.2 * n, 4 * sigma + 1);
  const double delivered = n - f.injected.frames_dropped;
  EXPECT_NEAR(f.injected.frames_duplicated, 0.2 * delivered, 4 * std::sqrt(delivered * 0.16) + 1);
}

TEST(CubesatFaults, NanDetectionsAreRejectedBeforeTheTracker) {
  CubesatScenario s = Scenario();
  s.faults.detector_nan_s = 1.0;
  const CubesatRunResult r = RunFaulted(s, "detector NaN 1 s");
  ExpectLimitsHeld(r);
  const CubesatFaultReport& f = r.faults;
  // Every measurement of the frames whose detection ends in the window (30 Hz).
  EXPECT_NEAR(f.injected.nan_detections, s.faults.detector_nan_s * s.camera_rate_hz, 1.0 + 1e-9);
  EXPECT_EQ(f.nan_detections_rejected, f.injected.nan_detections);
  for (const CubesatTraceSample& t : r.trace) {
    if (t.target_valid) {
      ASSERT_TRUE(t.target_p_W.allFinite()) << t.time_s;
    }
  }
}

TEST(CubesatFaults, RobotStateThatStopsIsDetectedByItsAgeAndTheWrenchFadesOut) {
  CubesatScenario s = Scenario();
  s.faults.robot_state_stop_s = 0.5;
  const CubesatRunResult r = RunFaulted(s, "robot state stops 0.5 s");
  ExpectLimitsHeld(r);
  const CubesatFaultReport& f = r.faults;
  EXPECT_NEAR(f.injected.robot_states_frozen, s.faults.robot_state_stop_s / kControlPeriodS, 1.0);
  // The k-th repeated state (k = 0, 1, ...) is (k + 1) ms old: stale once older than the timeout.
  const int fresh_ticks =
      static_cast<int>(std::lround(s.fixtures.robot_state_timeout_s / kControlPeriodS));
  EXPECT_EQ(f.robot_state_stale_ticks, f.injected.robot_states_frozen - fresh_ticks);
  // While stale the arbitration did not run: the logged weights are held where they were.
  double before = -1.0;
  int held = 0, moved = 0;
  const double stale_from = kFaultAtS + s.fixtures.robot_state_timeout_s + 2 * kControlPeriodS;
  const double stale_to = kFaultAtS + s.faults.robot_state_stop_s - kControlPeriodS;
  for (const CubesatTraceSample& t : r.trace) {
    if (t.time_s < kFaultAtS) before = t.beta_pb;
    if (t.time_s > stale_from && t.time_s < stale_to) (t.beta_pb == before ? held : moved) += 1;
  }
  ASSERT_GE(before, 0.0);
  EXPECT_GT(held, 10);
  EXPECT_EQ(moved, 0);
}

TEST(CubesatFaults, StampThatJumpsBackIsRejected) {
  CubesatScenario s = Scenario();
  s.faults.stamp_jump_back_ms = 100.0;  // > one frame period: the stamp goes backwards
  const CubesatRunResult r = RunFaulted(s, "stamp jumps back 100 ms");
  ExpectLimitsHeld(r);
  const CubesatFaultReport& f = r.faults;
  EXPECT_EQ(f.injected.stamps_jumped, 1);
  EXPECT_EQ(f.stamps_rejected, 1);
  EXPECT_EQ(f.frames_dropped, 0);  // the frame arrived; it was refused, not lost
  EXPECT_EQ(f.frames_duplicate_rejected, 0);
}

TEST(CubesatFaults, TargetThatJumpsFiveCentimetresIsRejectedByThePlausibilityGate) {
  CubesatScenario s = Scenario();
  s.faults.target_jump_m = 0.05;
  s.faults.target_jump_s = 1.0;
  ASSERT_LT(s.fixtures.target_jump_gate_m, s.faults.target_jump_m);
  const CubesatRunResult r = RunFaulted(s, "target jumps 5 cm for 1 s");
  ExpectLimitsHeld(r);
  const CubesatFaultReport& f = r.faults;
  // One valid target a control tick through the window.
  EXPECT_NEAR(f.injected.target_jump_samples, s.faults.target_jump_s / kControlPeriodS, 2.0);
  EXPECT_EQ(f.target_jumps_rejected, f.injected.target_jump_samples);
  ASSERT_TRUE(VisionActedBefore(r, kFaultAtS));
  int checked = 0;
  for (const CubesatTraceSample& t : r.trace) {
    if (t.time_s < kFaultAtS + 1.0 / kBetaRatePerS + 3 * kControlPeriodS ||
        t.time_s >= kFaultAtS + s.faults.target_jump_s) {
      continue;
    }
    EXPECT_EQ(t.beta_pb, 1.0) << "at " << t.time_s << " s";
    ++checked;
  }
  EXPECT_GT(checked, 0);
}

// A target that is off from the very first sample is judged against the digital twin (the true
// target lies within millimetres of it): refused until the jump ends, then the real one is taken.
TEST(CubesatFaults, TargetOffFromTheStartIsRejectedAgainstTheTwin) {
  CubesatScenario s = Scenario();
  s.faults.target_jump_at_s = 0.0;
  s.faults.target_jump_s = 2.5;  // the first targets come while the jump lasts
  s.faults.target_jump_m = 0.05;
  const CubesatRunResult r = RunFaulted(s, "target 5 cm off from the start for 2.5 s");
  ExpectLimitsHeld(r);
  EXPECT_GT(r.faults.injected.target_jump_samples, 0);
  EXPECT_EQ(r.faults.target_jumps_rejected, r.faults.injected.target_jump_samples);
  // The real target was accepted afterwards: the visual-servoing fixture acted.
  bool acted_after = false;
  for (const CubesatTraceSample& t : r.trace) {
    acted_after = acted_after || (t.time_s >= s.faults.target_jump_s && t.beta_pb < 1.0);
  }
  EXPECT_TRUE(acted_after);
}

// Replay injects the camera-side faults on a recording the same way (the injectors sit on the
// replay graph's edges): the counts follow from the parameters as in the closed loop.
TEST(CubesatFaults, ReplayOfARecordingInjectsAndReportsTheCameraFaults) {
  namespace fs = std::filesystem;
  CubesatScenario rec = Scenario();
  rec.Finalize();
  const fs::path dir = fs::path(VSFIX_TEST_TMP) / "cubesat_faults" / "recording";
  fs::remove_all(dir);
  fs::create_directories(dir.parent_path());
  {
    datasets::DatasetWriter writer(dir, CubesatDatasetInfo(rec), datasets::ImageFormat::kNetpbm);
    RunCubesatTrial(rec, &writer);
    writer.Close();
  }
  const std::unique_ptr<datasets::Dataset> ds = datasets::OpenDataset(dir);
  CubesatScenario tuning = Scenario();
  tuning.faults.camera_dropout_s = 1.0;
  tuning.faults.stamp_jump_at_s = 1.0;
  tuning.faults.stamp_jump_back_ms = 100.0;
  tuning.faults.detector_nan_start_s = 5.0;
  tuning.faults.detector_nan_s = 0.5;
  tuning.Finalize();
  const CubesatReplayResult r = ReplayCubesat(*ds, dir.string(), tuning);
  const CubesatFaultReport& f = r.faults;
  std::printf("replay: withheld %d, dropped %d, stamps %d, nan %d, lost %d x %.3f s, step %.4f N\n",
              f.injected.frames_withheld, f.frames_dropped, f.stamps_rejected,
              f.nan_detections_rejected, f.camera_losses, f.camera_lost_s,
              r.wrench.max_force_step_n);
  const double frame_period_s = 1.0 / tuning.camera_rate_hz;
  EXPECT_NEAR(f.injected.frames_withheld, 1.0 / frame_period_s, 1.0 + 1e-9);
  EXPECT_EQ(f.frames_dropped, VisibleMissingFrames(f.injected));
  EXPECT_EQ(f.stamps_rejected, 1);
  EXPECT_NEAR(f.injected.nan_detections, 0.5 / frame_period_s, 1.0 + 1e-9);
  EXPECT_EQ(f.nan_detections_rejected, f.injected.nan_detections);
  EXPECT_EQ(f.camera_losses, 1);
  EXPECT_NEAR(f.camera_lost_s, 1.0 - tuning.camera_timeout_s,
              frame_period_s + (tuning.latency_max_s - tuning.latency_min_s) + 2e-3);
  EXPECT_GT(r.wrench.ticks, 1000);
  EXPECT_LE(r.wrench.max_force_step_n, kMaxForceStepN + kTolN);
  EXPECT_LE(r.wrench.peak_force_n, kMaxForceN + kTolN);
  EXPECT_LE(r.wrench.peak_torque_nm, kMaxTorqueNm + kTolN);
  EXPECT_EQ(r.wrench.nonfinite, 0);
  EXPECT_EQ(f.nonfinite_wrenches, 0);
}

}  // namespace
}  // namespace vsfix::studies
