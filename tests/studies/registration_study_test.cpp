// SPDX-License-Identifier: GPL-2.0-or-later
// The registration study on scenarios/registration.yaml: issue 14 item 5's goal for the
// physically parameterised registration, under 0.5 px and under the paper's LMS on the same run.
#include <gtest/gtest.h>

#include "vsfix/studies/registration/drift_study.h"

namespace vsfix::studies {
namespace {

TEST(RegistrationStudy, IntrinsicsWindowBeatsLmsAndStaysUnderHalfAPixel) {
  const RegistrationStudyConfig config = LoadRegistrationStudyFile("", {});
  const RegistrationStudy study = RunRegistrationStudy(config, "registration.yaml");
  const std::size_t all = study.windows;
  const double lms_px = study.methods[1].reproj_px[all].Rms();
  const double intrinsics_px = study.methods[3].reproj_px[all].Rms();
  const double lms_m = study.methods[1].tip_m[all].Rms();
  const double intrinsics_m = study.methods[3].tip_m[all].Rms();
  std::cout << "reprojection RMS: LMS " << lms_px << " px, intrinsics " << intrinsics_px
            << " px; tip RMS: LMS " << lms_m * 1e6 << " um, intrinsics " << intrinsics_m * 1e6
            << " um\n";
  EXPECT_LT(intrinsics_px, 0.5);
  EXPECT_LT(intrinsics_px, lms_px);
  EXPECT_LT(intrinsics_m, lms_m);
  // Every window after calibration, not only on average: the model follows the drift.
  for (std::size_t w = 0; w < study.windows; ++w) {
    EXPECT_LT(study.methods[3].reproj_px[w].Rms(), 0.5) << "window " << w;
  }
}

}  // namespace
}  // namespace vsfix::studies
