// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix run micron [--display [--screenshot F]] [--record DIR]`: one vein-tracing trial of paper
// 003 with the fixture from vision (the hard fixture, trial 0's operator), scored against the true
// vein; with --display, the microscope's left image with the tip, the vein spline and 003's goal /
// null circles (studies/micron/display.h), at the trial's own pace.
#include <iomanip>
#include <iostream>
#include <memory>

#include "commands.h"
#include "vsfix/core/error.h"
#include "vsfix/core/report.h"
#include "vsfix/studies/micron/display.h"
#include "vsfix/studies/micron/protocol.h"

namespace vsfix::apps {

using namespace vsfix::studies;

int RunMicronRun(const CubesatRunOptions& options) {
  if (options.record_images != "png") {
    throw core::InputError("--record-images " + options.record_images +
                           ": run micron records PNG stereo frames only");
  }
  if (!options.screenshot.empty() && !options.display) {
    throw core::InputError("--screenshot " + options.screenshot + ": only with --display");
  }
  const MicronStudyConfig config = LoadMicronStudyFile(options.study_scenario, options.set);
  std::unique_ptr<MicronDisplay> display;  // first: no X display is said before any work
  if (options.display) {
    display = std::make_unique<MicronDisplay>(config.microscope.width_px,
                                              config.microscope.height_px, "vsfix run micron");
  }
  const MicronStudy study = PrepareMicronStudy(config, /*with_scope=*/true);
  MicronVeinTrialOptions o;
  o.record_dir = options.record;
  std::int64_t shown = 0;
  if (display) {
    o.on_frame = [&](const MicronDisplayFrame& f) {
      display->Show(f);
      ++shown;
    };
    o.display_pace = 1.0;  // a person watches: the trial's time at the wall clock's
  }
  std::cerr << "run micron: "
            << (config.vision_config.calibration.empty()
                    ? std::string("calibrating the cameras")
                    : "the cameras of " + config.vision_config.calibration)
            << ", then the vein trial" << (display ? " (displayed at its own pace)" : "") << "\n";
  const MicronVeinTrial t = RunMicronVeinTrial(study, o);
  const sim::MicronTrialResult& r = t.result;
  const MicronVisionStats& v = t.vision;
  std::cout << std::fixed << std::setprecision(1)
            << "run micron: vein tracing, hard fixture from vision (trial 0's operator), "
            << static_cast<double>(r.ticks) / config.trial.tool.rate_hz << " s trial in "
            << t.wall_time_s << " s wall\n"
            << "error            against the true vein raised by the standoff: RMS 3D "
            << r.rms_3d_m * 1e6 << " um, max 3D " << r.max_3d_m * 1e6 << " um, RMS 2D "
            << r.rms_2d_m * 1e6 << " um; saturated " << r.saturation_fraction * 100.0
            << " % of the time\n"
            << "vision           tip found in " << v.tip_found << " of " << v.tip_frames
            << " frames (RMS " << v.TipRms() * 1e6 << " um); vein fixture RMS " << v.VeinRms() * 1e6
            << " um over " << v.vein_updates << " updates; cameras " << std::setprecision(2)
            << v.camera_px.Rms() << " px from the true ones after " << v.registration_updates
            << " registrations (calibration " << t.calibration_truth_rms_px << " px)\n";
  core::Figures fig;
  fig.Set("trial_s", static_cast<double>(r.ticks) / config.trial.tool.rate_hz);
  fig.Set("wall_time_s", t.wall_time_s);
  fig.Set("rms_3d_m", r.rms_3d_m);
  fig.Set("max_3d_m", r.max_3d_m);
  fig.Set("rms_2d_m", r.rms_2d_m);
  fig.Set("saturation_fraction", r.saturation_fraction);
  fig.Set("vision.tip_found", v.tip_found);
  fig.Set("vision.tip_frames", v.tip_frames);
  fig.Set("vision.tip_rms_3d_m", v.TipRms());
  fig.Set("vision.fixture_rms_3d_m", v.VeinRms());
  fig.Set("vision.vein_updates", v.vein_updates);
  fig.Set("vision.camera_rms_px", v.camera_px.Rms());
  fig.Set("vision.calibration_rms_px", t.calibration_truth_rms_px);
  if (!options.record.empty()) {
    std::cout << "recorded         " << t.frames_recorded << " stereo frames to " << options.record
              << "\n";
    fig.Set("record.frames", static_cast<std::int64_t>(t.frames_recorded));
  }
  if (display) {
    fig.Set("display.frames", shown);
    if (!options.screenshot.empty()) {
      display->Screenshot(options.screenshot);
      std::cout << "screenshot       " << options.screenshot << "\n";
    }
  }
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

}  // namespace vsfix::apps
