// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix calibrate micron [--scenario F] [--set k=v] [--out F.yaml] [--json F]`: the Micron's
// stereo microscope registered as 003 II-B does it, a DLT per camera of the tip tracked in both
// images against the tool's sensed tip over the calibration motion (vision.calibration_*), written
// as the calibration file a Micron scenario reads (vision.calibration).
#include <iomanip>
#include <iostream>

#include "commands.h"
#include "vsfix/core/error.h"
#include "vsfix/core/report.h"
#include "vsfix/registration/calibration_file.h"
#include "vsfix/studies/micron/graph.h"
#include "vsfix/studies/micron/protocol.h"

namespace vsfix::apps {

int RunCalibrateMicron(const CalibrateOptions& options) {
  studies::MicronStudyConfig config = studies::LoadMicronStudyFile(options.scenario, options.set);
  config.vision_config.calibration.clear();  // this is where such a file comes from
  const studies::MicronStudy study = studies::PrepareMicronStudy(config, /*with_scope=*/true);
  const studies::MicronCalibration c = studies::CalibrateMicronCameras(
      *study.scope, config.vision_config, config.trial.tool, config.seed);
  std::cout << std::fixed << std::setprecision(3)
            << "calibrate micron: " << config.vision_config.calibration_s
            << " s calibration motion, " << c.frames << " stereo frames, " << c.correspondences
            << " with the tip in both images\n"
            << "DLT              reprojection RMS left " << c.left.reprojection_rms_px
            << " px, right " << c.right.reprojection_rms_px << " px"
            << (c.left.ok() && c.right.ok() ? "" : " (refinement did not converge)") << "\n"
            << "against truth    " << c.truth_rms_px
            << " px RMS from the simulator's true cameras over the calibration's points\n";
  core::Figures fig;
  fig.Set("frames", c.frames);
  fig.Set("correspondences", c.correspondences);
  fig.Set("left.reprojection_rms_px", c.left.reprojection_rms_px);
  fig.Set("right.reprojection_rms_px", c.right.reprojection_rms_px);
  fig.Set("truth_rms_px", c.truth_rms_px);
  if (!options.out.empty()) {
    if (!c.left.ok() || !c.right.ok()) {
      throw core::InputError(options.out + ": not written: the " +
                             (c.left.ok() ? "right" : "left") +
                             " DLT's refinement did not converge (" +
                             (c.left.ok() ? c.right.message : c.left.message) +
                             "); a longer or wider motion (vision.calibration_*) may help");
    }
    registration::CalibrationFile file;
    file.from =
        "vsfix calibrate micron: " +
        (options.scenario.empty() ? std::string("scenarios/micron.yaml") : options.scenario) +
        ", seed " + std::to_string(config.seed);
    file.SetStereoDlt(config.microscope.width_px, config.microscope.height_px, c.left, c.right,
                      c.correspondences);
    registration::WriteCalibrationFile(options.out, file);
    std::cout << "wrote            " << options.out
              << " (a Micron scenario reads it: --set vision.calibration=" << options.out << ")\n";
  }
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

}  // namespace vsfix::apps
