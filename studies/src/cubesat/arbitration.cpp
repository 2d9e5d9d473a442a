// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/cubesat/arbitration.h"

#include <iterator>

#include "vsfix/studies/parallel_trials.h"

namespace vsfix::studies {

namespace {

// The ramps start 2 s after the trial's start, as the tool enters the hand-over band of eq. (8)
// (d from 8 cm to 3 cm, about 2.2 s to 3 s for the mean participant), so the detection degrades
// while the fixtures hand over and in the visual-servoing phase after.
constexpr double kRampStartS = 2.0;
constexpr double kBlurRampS = 4.0;
constexpr double kOcclusionRampS = 1.5;

void BlurRamp(CubesatFaults& f) {
  // Defocus: sigma 6 px smears each edge over ~+-3 sigma = 36 px, more than the connector's
  // ~30 px height at 10 cm (6 mm at 0.2 mm/px): the detection degrades, then fails.
  f.blur_ramp_start_s = kRampStartS;
  f.blur_ramp_s = kBlurRampS;
  f.blur_ramp_sigma_px = 6.0;
}
void OcclusionRamp(CubesatFaults& f) {
  // A light strip (a cable) slides over the target until it hides half its height: past the
  // detector's 25 % aspect tolerance (reached at 2.75 s, inside the band) and 000's 65 %
  // visibility, so detections degrade (a rectangle shorter than the part: its centre off by half
  // the hidden height), then stop.
  f.occlusion_ramp_start_s = kRampStartS;
  f.occlusion_ramp_s = kOcclusionRampS;
  f.occlusion_ramp_fraction = 0.5;
}
void Lens(CubesatFaults& f) {
  // The barrel lens of the lens test (k1 = -0.2, k2 = k1^2 / 2), here not in the calibration the
  // detector undistorts with: straight edges bend, the width (depth) and centre are biased.
  f.lens_unmodelled_k1 = -0.2;
}

void CameraDropout(CubesatFaults& f) {
  // Not a degraded image but no image: docs/faults.md's 1 s dropout in the visual-servoing phase,
  // where the binary rule's eq. (8) drops the visual-servoing weight at once when the watchdog
  // declares the camera lost (vision.camera_timeout_s after the last frame).
  f.camera_dropout_start_s = 3.5;
  f.camera_dropout_s = 1.0;
}

}  // namespace

const std::vector<CubesatVisionFault>& CubesatVisionFaults() {
  static const std::vector<CubesatVisionFault> faults = {{"blur_ramp", &BlurRamp},
                                                         {"occlusion_ramp", &OcclusionRamp},
                                                         {"lens", &Lens},
                                                         {"camera_dropout", &CameraDropout}};
  return faults;
}

const char* ToString(fixtures::ArbitrationRule rule) {
  return rule == fixtures::ArbitrationRule::kQuality ? "quality" : "binary";
}

CubesatArbitrationComparison RunCubesatArbitrationComparison(const CubesatScenario& base) {
  CubesatArbitrationComparison c;
  c.base = base;
  const std::size_t faults = CubesatVisionFaults().size();
  for (std::size_t f = 0; f < faults; ++f) {
    for (std::size_t r = 0; r < std::size(kArbitrationRules); ++r) {
      for (std::size_t p = 0; p < std::size(kArbitrationPerturbations); ++p) {
        for (int i = 0; i < base.trials; ++i) c.jobs.push_back({r, f, p, i});
      }
    }
  }
  c.results.resize(c.jobs.size());
  c.wall_time_s = RunTrialsInParallel(
      c.jobs.size(), base.threads, "cubesat arbitration",
      [&](std::size_t j) {
        const ArbitrationJob& job = c.jobs[j];
        CubesatScenario s = base;
        s.condition = CubesatCondition::kVisionCorrected;
        s.perturbation = kArbitrationPerturbations[job.perturbation];
        s.seed = base.seed + static_cast<std::uint64_t>(job.trial);
        s.faults = CubesatFaults{};
        CubesatVisionFaults()[job.fault].apply(s.faults);
        s.fixtures.arbitration = kArbitrationRules[job.rule];
        s.Finalize();
        const CubesatRunResult run = RunCubesatTrial(s);
        ArbitrationTrial& t = c.results[j];
        t.success = run.trial.success;
        t.force_mean_n = run.trial.force_mean_n;
        t.force_peak_n = run.trial.force_peak_n;
        t.max_force_step_n = run.wrench.max_force_step_n;
        t.completion_time_s = run.trial.completion_time_s;
        t.lateral_error_m = run.trial.lateral_error_m;
      },
      4);
  return c;
}

std::vector<ArbitrationRow> ArbitrationRows(const CubesatArbitrationComparison& c) {
  std::vector<ArbitrationRow> rows;
  for (std::size_t f = 0; f < CubesatVisionFaults().size(); ++f) {
    for (std::size_t r = 0; r < std::size(kArbitrationRules); ++r) {
      ArbitrationRow row;
      row.rule = r;
      row.fault = f;
      for (std::size_t j = 0; j < c.jobs.size(); ++j) {
        if (c.jobs[j].rule != r || c.jobs[j].fault != f) continue;
        const ArbitrationTrial& t = c.results[j];
        row.success.push_back(t.success ? 1.0 : 0.0);
        row.force_mean_n.push_back(t.force_mean_n);
        row.force_peak_n.push_back(t.force_peak_n);
        row.max_force_step_n.push_back(t.max_force_step_n);
      }
      rows.push_back(std::move(row));
    }
  }
  return rows;
}

}  // namespace vsfix::studies
