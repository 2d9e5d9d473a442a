// SPDX-License-Identifier: GPL-2.0-or-later
// Vision-quality-aware arbitration on the CubeSat loop (issue 14 item 7): the quality rule
// (beta_VS = (1 - beta_PB(d)) g(q)) beside 000's binary rule with a detection that degrades in the
// rendered pixels (blur ramp, occlusion ramp, unmodelled lens) at the +-5 mm perturbations.
//
// What the closed loop shows (and these tests hold): the binary rule never switches under these
// faults, because the tracker keeps the last target it had (000: no update below 65 % visible),
// so its largest per-tick force step is the hand-over's. The quality rule therefore cannot have a
// smaller one; what it adds is bounded by the arbitrator's slew limit. The claim of the issue
// ("the quality rule's largest force step is smaller") is not what these runs give, and no test
// asserts it (see the README's comparison).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "vsfix/studies/cubesat/arbitration.h"
#include "vsfix/studies/cubesat/graph.h"

namespace vsfix::studies {
namespace {

constexpr double kBetaRatePerS = 2.0;  // the slew limit of the faults test: 0.5 s from VS to PB
constexpr double kControlPeriodS = 1e-3;
constexpr double kTwinErrorM = 0.005;  // 000's perturbation: the two fixtures' targets differ by it
constexpr double kStiffnessNPerM = 4000.0;

std::size_t FaultIndex(const char* name) {
  const auto& faults = CubesatVisionFaults();
  for (std::size_t i = 0; i < faults.size(); ++i) {
    if (std::string(faults[i].name) == name) return i;
  }
  ADD_FAILURE() << "no fault " << name;
  return 0;
}

CubesatScenario Scenario(const char* perturbation, const char* fault,
                         fixtures::ArbitrationRule rule) {
  CubesatScenario s;
  s.perturbation = perturbation;
  s.seed = 1;
  s.loop.timeout_s = 30.0;
  s.fixtures.max_beta_rate_per_s = kBetaRatePerS;
  if (fault != nullptr) CubesatVisionFaults()[FaultIndex(fault)].apply(s.faults);
  s.fixtures.arbitration = rule;
  s.Finalize();
  return s;
}

CubesatRunResult RunTrial(const char* perturbation, const char* fault,
                          fixtures::ArbitrationRule rule) {
  const CubesatRunResult r = RunCubesatTrial(Scenario(perturbation, fault, rule));
  double lowest_q = 1.0, highest_residual_px = 0.0;
  for (const CubesatDetectionSample& d : r.detections) {
    if (d.status != core::DetectionStatus::kOk) continue;
    lowest_q = std::min(lowest_q, d.quality);
    highest_residual_px = std::max(highest_residual_px, d.residual_px);
  }
  std::printf(
      "[ figure ] %s %s %s: success %d, lateral %.3f mm, duration %.2f s, hand force "
      "mean %.2f N peak %.2f N, largest fixture force step %.4f N; detections used %d, lowest q "
      "%.3f, highest edge-fit residual %.3f px\n",
      fault ? fault : "no_fault", ToString(rule), perturbation, r.trial.success,
      r.trial.lateral_error_m * 1e3, r.trial.duration_s, r.trial.force_mean_n, r.trial.force_peak_n,
      r.wrench.max_force_step_n, r.detections_ok, lowest_q, highest_residual_px);
  return r;
}

// A clean detection rates q >= quality_full from its first second of track on, so g = 1 wherever
// eq. (8) gives the visual-servoing fixture a share: the quality rule is the paper's rule there,
// tick for tick (the same seed runs the same loop).
TEST(CubesatArbitration, CleanVisionMakesTheQualityRuleThePapersRule) {
  const CubesatRunResult binary = RunTrial("front", nullptr, fixtures::ArbitrationRule::kBinary);
  const CubesatRunResult quality = RunTrial("front", nullptr, fixtures::ArbitrationRule::kQuality);
  ASSERT_TRUE(binary.trial.success);
  EXPECT_EQ(quality.trial.success, binary.trial.success);
  EXPECT_EQ(quality.trial.lateral_error_m, binary.trial.lateral_error_m);
  EXPECT_EQ(quality.trial.force_mean_n, binary.trial.force_mean_n);
  EXPECT_EQ(quality.wrench.max_force_step_n, binary.wrench.max_force_step_n);
  ASSERT_EQ(quality.trace.size(), binary.trace.size());
  for (std::size_t i = 0; i < quality.trace.size(); ++i) {
    ASSERT_EQ(quality.trace[i].beta_pb, binary.trace[i].beta_pb) << quality.trace[i].time_s;
  }
}

// The strip on the backplane shortens the rectangle the detector fits: the quality of the
// detections used falls while it slides over the target (at 14 % of the height hidden q_v is
// already below quality_full = 0.6; the detector keeps such detections up to its 25 % aspect
// tolerance), and every detection used before it arrives rates at least quality_full.
TEST(CubesatArbitration, QualityFallsWhileTheStripHidesTheTarget) {
  const CubesatScenario s =
      Scenario("front", "occlusion_ramp", fixtures::ArbitrationRule::kQuality);
  const CubesatRunResult r = RunCubesatTrial(s);
  const double start_s = s.faults.occlusion_ramp_start_s;
  const double end_s = start_s + s.faults.occlusion_ramp_s;
  int before = 0, during = 0;
  double lowest_before = 1.0, lowest_during = 1.0;
  for (const CubesatDetectionSample& d : r.detections) {
    if (d.status != core::DetectionStatus::kOk) continue;
    const double t_s = 1e-9 * static_cast<double>(d.stamp.ns);
    if (t_s < start_s) {
      ++before;
      lowest_before = std::min(lowest_before, d.quality);
    } else if (t_s < end_s) {
      ++during;
      lowest_during = std::min(lowest_during, d.quality);
    }
  }
  std::printf(
      "[ figure ] detections used: %d before the strip (lowest q %.3f), %d while it "
      "slides in (lowest q %.3f)\n",
      before, lowest_before, during, lowest_during);
  ASSERT_GT(before, 5);
  ASSERT_GT(during, 5);
  EXPECT_GE(lowest_before, s.arbitrator.quality_full);
  EXPECT_LT(lowest_during, s.arbitrator.quality_full);
}

// Both rules at 000's +-5 mm with each degraded-vision fault: the quality rule mates whenever the
// binary rule does, and its largest per-tick force step exceeds the binary rule's by no more than
// the slew limit lets the weight move the two fixtures' difference: their targets are the twin's
// error apart (5 mm at K = 4000 N/m: 20 N), times rate * period = 0.002 per tick, 0.04 N.
TEST(CubesatArbitration, QualityRuleMatesAsOftenAndStepsWithinTheSlewBound) {
  constexpr double kExtraStepN = kStiffnessNPerM * kTwinErrorM * kBetaRatePerS * kControlPeriodS;
  for (const CubesatVisionFault& fault : CubesatVisionFaults()) {
    for (const char* perturbation : kArbitrationPerturbations) {
      const CubesatRunResult b =
          RunTrial(perturbation, fault.name, fixtures::ArbitrationRule::kBinary);
      const CubesatRunResult q =
          RunTrial(perturbation, fault.name, fixtures::ArbitrationRule::kQuality);
      EXPECT_GE(q.trial.success, b.trial.success) << fault.name << " " << perturbation;
      EXPECT_LE(q.wrench.max_force_step_n, b.wrench.max_force_step_n + kExtraStepN)
          << fault.name << " " << perturbation;
      EXPECT_EQ(q.wrench.nonfinite, 0);
    }
  }
}

// The camera silent for 1 s in the visual-servoing phase, no slew limit (eq. (8) as the paper has
// it): the binary rule drops the visual-servoing weight in one tick when the watchdog declares the
// camera lost, a step of the two fixtures' difference (the twin 5 mm off: of the order of
// K * 5 mm = 20 N; asserted at half of it). The quality rule has faded the weight out by then:
// the target's quality sent falls to 0 two low-pass time constants before the timeout, and the
// 1 kHz low-pass moves the fixture's quality by at most a = 1 - exp(-period / tau) per tick, so g
// by at most a * 1.5 / (quality_full - quality_off) and the combined force by that times the
// 20 N, on top of what the loop steps without the fault.
TEST(CubesatArbitration, QualityRuleFadesOutBeforeTheCameraIsDeclaredLost) {
  auto run = [](const char* fault, fixtures::ArbitrationRule rule) {
    CubesatScenario s = Scenario("front", fault, rule);
    s.fixtures.max_beta_rate_per_s = 0.0;
    s.Finalize();
    const CubesatRunResult r = RunCubesatTrial(s);
    std::printf(
        "[ figure ] %s %s front, no slew limit: success %d, largest fixture force step "
        "%.4f N, camera losses %d\n",
        fault ? fault : "no_fault", ToString(rule), r.trial.success, r.wrench.max_force_step_n,
        r.faults.camera_losses);
    return std::make_pair(s, r);
  };
  const auto [s, clean] = run(nullptr, fixtures::ArbitrationRule::kBinary);
  const auto binary = run("camera_dropout", fixtures::ArbitrationRule::kBinary).second;
  const auto quality = run("camera_dropout", fixtures::ArbitrationRule::kQuality).second;
  ASSERT_EQ(binary.faults.camera_losses, 1);
  ASSERT_EQ(quality.faults.camera_losses, 1);
  EXPECT_GT(binary.wrench.max_force_step_n, 0.5 * kStiffnessNPerM * kTwinErrorM);
  const double a = 1.0 - std::exp(-kControlPeriodS / s.target_lowpass_tau_s);
  const double g_per_tick = a * 1.5 / (s.arbitrator.quality_full - s.arbitrator.quality_off);
  const double bound_n = clean.wrench.max_force_step_n + kStiffnessNPerM * kTwinErrorM * g_per_tick;
  std::printf("[ figure ] bound on the quality rule's step: %.3f N\n", bound_n);
  EXPECT_LE(quality.wrench.max_force_step_n, bound_n);
  EXPECT_GE(quality.trial.success, binary.trial.success);
}

}  // namespace
}  // namespace vsfix::studies
