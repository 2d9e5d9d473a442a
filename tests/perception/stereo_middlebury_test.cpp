// SPDX-License-Identifier: GPL-2.0-or-later
// Our SGBM on the Middlebury 2003 pairs (cones, teddy; quarter size, ground truth = value / 4),
// measured as OpenCV's own regression test does (perception/stereo_eval.h). OpenCV's stored SGBM
// results are bad1 non-occluded ~0.14 (cones) and ~0.15 (teddy); the bounds below are those plus
// 0.01 of margin, and the WLS post-filter must not be worse than the raw matcher.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "vsfix/perception/stereo.h"
#include "vsfix/perception/stereo_eval.h"

namespace vsfix::perception {
namespace {

namespace fs = std::filesystem;

constexpr double kGtScale = 4.0;  // Middlebury 2003 quarter-size: disparity = value / 4

struct Case {
  const char* name;
  double max_bad1_nonocc;  // OpenCV's stored SGBM reference + 0.01
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class Middlebury : public ::testing::TestWithParam<Case> {};

TEST_P(Middlebury, Bad1NonOccludedAtLeastAsGoodAsOpenCvsReference) {
  const Case c = GetParam();
  const fs::path dir = fs::path(VSFIX_SHARED_DATASETS) / "middlebury" / c.name;
  if (!fs::is_regular_file(dir / "im2.png") || !fs::is_regular_file(dir / "disp6.png")) {
    GTEST_SKIP() << dir << " is absent (shared Middlebury data not installed)";
  }
  const cv::Mat left = cv::imread((dir / "im2.png").string(), cv::IMREAD_COLOR);
  const cv::Mat right = cv::imread((dir / "im6.png").string(), cv::IMREAD_COLOR);
  cv::Mat gt_l, gt_r;
  cv::imread((dir / "disp2.png").string(), cv::IMREAD_GRAYSCALE)
      .convertTo(gt_l, CV_32F, 1 / kGtScale);
  cv::imread((dir / "disp6.png").string(), cv::IMREAD_GRAYSCALE)
      .convertTo(gt_r, CV_32F, 1 / kGtScale);
  const cv::Mat nonocc = NonOccludedFromLeftRight(gt_l, gt_r);

  double bad1_raw = 0.0;
  for (StereoPostFilter post : {StereoPostFilter::kNone, StereoPostFilter::kWls}) {
    StereoMatcherConfig config;  // the Middlebury-tuned defaults
    config.post_filter = post;
    StereoMatcher matcher(config);
    const DisparityResult r = matcher.Compute(left, right);
    ASSERT_TRUE(r.ok()) << Describe(r.status);
    const DisparityErrors e = EvaluateDisparity(r.disparity_px, gt_l, nonocc);
    std::cout << c.name << " post " << ToString(post) << ": bad1_nonocc " << e.bad1_nonocc
              << " rms_nonocc_px " << e.rms_nonocc_px << " bad1_all " << e.bad1_all << " ("
              << r.seconds << " s)\n";
    EXPECT_LE(e.bad1_nonocc, c.max_bad1_nonocc) << ToString(post);
    if (post == StereoPostFilter::kNone) {
      bad1_raw = e.bad1_nonocc;
    } else {
      EXPECT_LE(e.bad1_nonocc, bad1_raw);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Pairs, Middlebury,
                         ::testing::Values(Case{"cones", 0.15}, Case{"teddy", 0.16}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace vsfix::perception
