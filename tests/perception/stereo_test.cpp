// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/perception/stereo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include "vsfix/core/error.h"
#include "vsfix/perception/stereo_eval.h"

namespace vsfix::perception {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr double kDisparityTolPx = 1.0;  // the Middlebury / OpenCV bad-pixel threshold
constexpr double kMinGoodFraction = 0.95;

// A random texture seen by two cameras with a horizontal baseline: left(x) = right(x - d).
struct ShiftedPair {
  cv::Mat left, right;
};
ShiftedPair MakeShiftedPair(int width, int height, int disparity_px, int channels,
                            std::uint64_t seed) {
  cv::Mat texture(height, width + disparity_px, CV_8UC(channels));
  cv::RNG rng(seed);
  rng.fill(texture, cv::RNG::UNIFORM, 0, 256);
  return {texture.colRange(0, width).clone(),
          texture.colRange(disparity_px, width + disparity_px).clone()};
}

// Fraction of valid interior pixels within tolerance of `disparity_px`, and the valid fraction.
std::pair<double, double> Score(const DisparityResult& r, int disparity_px, int border_px) {
  int valid = 0, good = 0, total = 0;
  for (int y = border_px; y < r.disparity_px.rows - border_px; ++y) {
    for (int x = disparity_px + border_px; x < r.disparity_px.cols - border_px; ++x) {
      ++total;
      if (r.valid_mask.at<std::uint8_t>(y, x) == 0) continue;
      ++valid;
      if (std::abs(r.disparity_px.at<float>(y, x) - disparity_px) <= kDisparityTolPx) ++good;
    }
  }
  return {valid > 0 ? static_cast<double>(good) / valid : 0.0, static_cast<double>(valid) / total};
}

class ShiftedTexture : public ::testing::TestWithParam<std::tuple<StereoMode, StereoPostFilter>> {};

TEST_P(ShiftedTexture, RecoversKnownDisparity) {
  constexpr int kDisparityPx = 13;
  constexpr int kBorderPx = 10;
  for (int channels : {1, 3}) {
    const ShiftedPair pair = MakeShiftedPair(320, 240, kDisparityPx, channels, 7);
    StereoMatcherConfig config;
    config.mode = std::get<0>(GetParam());
    config.post_filter = std::get<1>(GetParam());
    StereoMatcher matcher(config);
    const DisparityResult r = matcher.Compute(pair.left, pair.right);
    ASSERT_TRUE(r.ok()) << Describe(r.status);
    ASSERT_EQ(r.disparity_px.type(), CV_32F);
    ASSERT_EQ(r.disparity_px.size(), pair.left.size());
    const auto [good, valid] = Score(r, kDisparityPx, kBorderPx);
    std::cout << "mode " << ToString(config.mode) << ", post " << ToString(config.post_filter)
              << ", " << channels << " ch: " << good * 100 << " % within 1 px, " << valid * 100
              << " % valid\n";
    EXPECT_GT(good, kMinGoodFraction) << channels << " channels";
    EXPECT_GT(valid, 0.9) << channels << " channels";
    EXPECT_GT(r.seconds, 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Modes, ShiftedTexture,
    ::testing::Combine(::testing::Values(StereoMode::kSgbm, StereoMode::kHh, StereoMode::kSgbm3Way),
                       ::testing::Values(StereoPostFilter::kNone, StereoPostFilter::kWls)));

TEST(StereoMatcher, LeftBorderMatchedOnlyWhenExtended) {
  constexpr int kDisparityPx = 13;
  const ShiftedPair pair = MakeShiftedPair(320, 240, kDisparityPx, 1, 11);
  StereoMatcherConfig config;
  for (bool extend : {false, true}) {
    config.extend_left_border = extend;
    StereoMatcher matcher(config);
    const DisparityResult r = matcher.Compute(pair.left, pair.right);
    ASSERT_TRUE(r.ok());
    // Column 40 lies inside the band [0, num_disparities) that plain SGBM leaves unmatched.
    const cv::Mat band = r.valid_mask(cv::Rect(40, 10, 1, 220));
    const double valid = cv::countNonZero(band) / 220.0;
    if (extend) {
      EXPECT_GT(valid, 0.9);
    } else {
      EXPECT_EQ(valid, 0.0);
    }
  }
}

TEST(StereoMatcher, BadPairsGiveAStatusNotACrash) {
  StereoMatcher matcher(StereoMatcherConfig{});
  const cv::Mat a(240, 320, CV_8UC1, cv::Scalar(10));
  EXPECT_EQ(matcher.Compute(a, cv::Mat(240, 300, CV_8UC1)).status, StereoStatus::kSizeMismatch);
  EXPECT_EQ(matcher.Compute(a, cv::Mat(240, 320, CV_8UC3)).status, StereoStatus::kTypeMismatch);
  EXPECT_EQ(matcher.Compute(a, cv::Mat()).status, StereoStatus::kEmptyImage);
  EXPECT_EQ(matcher.Compute(cv::Mat(), a).status, StereoStatus::kEmptyImage);
  const cv::Mat wide16(240, 320, CV_16UC1, cv::Scalar(0));
  EXPECT_EQ(matcher.Compute(wide16, wide16).status, StereoStatus::kUnsupportedType);
  const cv::Mat narrow(240, 60, CV_8UC1, cv::Scalar(0));
  EXPECT_EQ(matcher.Compute(narrow, narrow).status, StereoStatus::kTooNarrow);
  const DisparityResult r = matcher.Compute(a, cv::Mat(240, 300, CV_8UC1));
  EXPECT_TRUE(r.disparity_px.empty());
  EXPECT_EQ(Describe(r.status), "left and right images differ in size");
  // The matcher is still usable after bad pairs.
  EXPECT_TRUE(matcher.Compute(a, a).ok());
}

std::string ValidationMessage(const StereoMatcherConfig& c) {
  try {
    c.Validate();
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(StereoMatcherConfig, ValidateNamesTheFieldAndValue) {
  EXPECT_EQ(ValidationMessage(StereoMatcherConfig{}), "");
  StereoMatcherConfig c;
  c.num_disparities = 20;
  EXPECT_EQ(ValidationMessage(c),
            "stereo.num_disparities must be a positive multiple of 16, got 20");
  c = {};
  c.num_disparities = 0;
  EXPECT_EQ(ValidationMessage(c),
            "stereo.num_disparities must be a positive multiple of 16, got 0");
  c = {};
  c.block_size = 4;
  EXPECT_EQ(ValidationMessage(c), "stereo.block_size must be odd and >= 1, got 4");
  c = {};
  c.p1 = 100;
  c.p2 = 50;
  EXPECT_EQ(ValidationMessage(c), "stereo.p2 must be > p1 = 100, got 50");
  c = {};
  c.uniqueness_ratio = 101;
  EXPECT_EQ(ValidationMessage(c), "stereo.uniqueness_ratio must be in [0, 100], got 101");
  c = {};
  c.pre_filter_cap = 0;
  EXPECT_EQ(ValidationMessage(c), "stereo.pre_filter_cap must be in [1, 63], got 0");
  c = {};
  c.wls_lambda = -1.0;
  EXPECT_EQ(ValidationMessage(c), "stereo.wls_lambda must be > 0, got -1");
  c = {};
  c.num_disparities = 20;
  EXPECT_THROW(StereoMatcher{c}, core::InputError);
}

TEST(StereoMatcherConfig, ReadsFromConfigAndRejectsBadValues) {
  const core::Config doc = core::Config::FromString(
      "stereo:\n  num_disparities: 32\n  mode: hh\n  post_filter: wls\n", "s.yaml");
  const StereoMatcherConfig c = ReadStereoMatcherConfig(doc.Section("stereo"));
  EXPECT_EQ(c.num_disparities, 32);
  EXPECT_EQ(c.mode, StereoMode::kHh);
  EXPECT_EQ(c.post_filter, StereoPostFilter::kWls);
  EXPECT_EQ(c.block_size, StereoMatcherConfig{}.block_size);
  const core::Config bad = core::Config::FromString("stereo:\n  mode: fast\n", "b.yaml");
  try {
    ReadStereoMatcherConfig(bad.Section("stereo"));
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("stereo.mode must be one of sgbm, hh, 3way, hh4"),
              std::string::npos)
        << e.what();
  }
}

TEST(FillInvalidDisparity, InterpolatesLinearlyBetweenKnownValues) {
  cv::Mat d = (cv::Mat_<float>(3, 7) << 1, kNaN, kNaN, 4, 4, kNaN, 10,  //
               kNaN, kNaN, 2, 5, kNaN, kNaN, kNaN,                      //
               kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN);
  const int filled = FillInvalidDisparity(d, cv::Mat());
  const float expected_row0[] = {1, 2, 3, 4, 4, 7, 10};
  for (int x = 0; x < 7; ++x) EXPECT_EQ(d.at<float>(0, x), expected_row0[x]) << "x = " << x;
  // Runs at the border take their one valid neighbour's value.
  const float expected_row1[] = {2, 2, 2, 5, 5, 5, 5};
  for (int x = 0; x < 7; ++x) EXPECT_EQ(d.at<float>(1, x), expected_row1[x]) << "x = " << x;
  for (int x = 0; x < 7; ++x) EXPECT_TRUE(std::isnan(d.at<float>(2, x)));
  EXPECT_EQ(filled, 3 + 5);
}

TEST(FillInvalidDisparity, UsesTheMaskAndIsExactOnARamp) {
  // A ramp d = 0.25 x with a masked-out patch: interpolation reproduces it exactly.
  cv::Mat d(4, 40, CV_32F);
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x) d.at<float>(y, x) = 0.25f * x;
  const cv::Mat truth = d.clone();
  cv::Mat mask(d.size(), CV_8U, cv::Scalar(255));
  mask(cv::Rect(5, 1, 17, 2)).setTo(0);
  d(cv::Rect(5, 1, 17, 2)).setTo(-100.0f);  // garbage under the mask
  EXPECT_EQ(FillInvalidDisparity(d, mask), 34);
  EXPECT_EQ(cv::norm(d, truth, cv::NORM_INF), 0.0);
  cv::Mat wrong(3, 3, CV_8U);
  EXPECT_THROW(FillInvalidDisparity(d, wrong), core::InputError);
}

TEST(ReprojectToPoints, DepthIsFocalTimesBaselineOverDisparity) {
  constexpr double kF = 700.0, kB = 0.05, kCx = 160.0, kCy = 120.0;
  Eigen::Matrix4d Q;
  Q << 1, 0, 0, -kCx, 0, 1, 0, -kCy, 0, 0, 0, kF, 0, 0, 1.0 / kB, 0;
  cv::Mat d(240, 320, CV_32F, cv::Scalar(14.0f));
  d.at<float>(5, 7) = kNaN;
  d.at<float>(6, 7) = 0.0f;
  d.at<float>(100, 200) = 35.0f;
  const cv::Mat p = ReprojectToPoints(d, Q);
  ASSERT_EQ(p.type(), CV_32FC3);
  constexpr double kTolM = 1e-6;
  const cv::Vec3f a = p.at<cv::Vec3f>(50, 30);
  EXPECT_NEAR(a[2], kF * kB / 14.0, kTolM);
  EXPECT_NEAR(a[0], (30 - kCx) * kB / 14.0, kTolM);
  EXPECT_NEAR(a[1], (50 - kCy) * kB / 14.0, kTolM);
  EXPECT_NEAR(p.at<cv::Vec3f>(100, 200)[2], kF * kB / 35.0, kTolM);
  EXPECT_TRUE(std::isnan(p.at<cv::Vec3f>(5, 7)[2]));
  EXPECT_TRUE(std::isnan(p.at<cv::Vec3f>(6, 7)[2]));
}

TEST(StereoRectifier, IdealPairReprojectsAKnownPoint) {
  StereoCalibration cal;
  cal.K_L << 600, 0, 320, 0, 600, 240, 0, 0, 1;
  cal.K_R = cal.K_L;
  cal.width_px = 640;
  cal.height_px = 480;
  constexpr double kBaselineM = 0.06;
  cal.X_LR.translation() = Eigen::Vector3d(kBaselineM, 0, 0);  // right camera at +x of left
  const StereoRectifier rectifier(cal);
  EXPECT_NEAR(rectifier.baseline_m(), kBaselineM, 1e-12);
  EXPECT_NEAR(rectifier.focal_px(), 600.0, 1e-6);

  // Project a point into both (already rectified) cameras, reproject from its disparity.
  const Eigen::Vector3d p_L(0.02, -0.01, 0.4);
  const Eigen::Vector3d p_R = cal.X_LR.inverse() * p_L;
  const double u_L = 600 * p_L.x() / p_L.z() + 320, v_L = 600 * p_L.y() / p_L.z() + 240;
  const double u_R = 600 * p_R.x() / p_R.z() + 320;
  cv::Mat d(480, 640, CV_32F, cv::Scalar(kNaN));
  const int x = static_cast<int>(std::lround(u_L)), y = static_cast<int>(std::lround(v_L));
  ASSERT_NEAR(u_L, x, 1e-9);  // the point was chosen to land on a pixel centre
  ASSERT_NEAR(v_L, y, 1e-9);
  d.at<float>(y, x) = static_cast<float>(u_L - u_R);
  const cv::Vec3f q = ReprojectToPoints(d, rectifier.Q()).at<cv::Vec3f>(y, x);
  constexpr double kTolM = 1e-5;
  EXPECT_NEAR(q[0], p_L.x(), kTolM);
  EXPECT_NEAR(q[1], p_L.y(), kTolM);
  EXPECT_NEAR(q[2], p_L.z(), kTolM);

  const cv::Mat img(480, 640, CV_8UC1, cv::Scalar(77));
  const RectifiedPair r = rectifier.Rectify(img, img);
  EXPECT_EQ(r.left.size(), img.size());
  EXPECT_EQ(r.left.at<std::uint8_t>(240, 320), 77);
  EXPECT_THROW(rectifier.Rectify(cv::Mat(10, 10, CV_8UC1), img), core::InputError);
  cal.X_LR = Eigen::Isometry3d::Identity();
  EXPECT_THROW(StereoRectifier{cal}, core::InputError);
}

TEST(EvaluateDisparity, CountsUnmatchedAsBadAndExcludesUnknownAndBorder) {
  cv::Mat gt(30, 30, CV_32F, cv::Scalar(5.0f));
  gt.at<float>(15, 15) = 0.0f;  // unknown
  cv::Mat d = gt.clone();
  d.setTo(5.5f);
  d.at<float>(12, 12) = kNaN;  // unmatched: bad
  d.at<float>(13, 13) = 7.0f;  // off by 2: bad
  d.at<float>(0, 0) = 100.0f;  // in the border: ignored
  const cv::Mat all(gt.size(), CV_8U, cv::Scalar(255));
  const DisparityErrors e = EvaluateDisparity(d, gt, all);
  const double n = 10 * 10 - 1;
  EXPECT_EQ(e.pixels_all, 99);
  EXPECT_NEAR(e.bad1_all, 2.0 / n, 1e-12);
  EXPECT_NEAR(e.invalid_all, 1.0 / n, 1e-12);
  EXPECT_NEAR(e.rms_all_px, std::sqrt((97 * 0.25 + 4.0) / 98.0), 1e-9);
  EXPECT_EQ(e.bad1_nonocc, e.bad1_all);
}

TEST(NonOccludedMask, LeftRightCheckFindsTheOccludedStrip) {
  // Background at d = 2, a nearer square at d = 6 over columns [20, 30): in the left view the
  // background just left of the square, columns [20 - 4, 20), is hidden from the right camera.
  cv::Mat gt_l(10, 60, CV_32F, cv::Scalar(2.0f)), gt_r(10, 60, CV_32F, cv::Scalar(2.0f));
  gt_l(cv::Rect(20, 0, 10, 10)).setTo(6.0f);
  gt_r(cv::Rect(14, 0, 10, 10)).setTo(6.0f);
  for (const cv::Mat& m : {NonOccludedFromLeftRight(gt_l, gt_r), NonOccludedFromLeft(gt_l)}) {
    for (int x = 0; x < 60; ++x) {
      const bool occluded = x < 2 || (x >= 16 && x < 20);
      EXPECT_EQ(m.at<std::uint8_t>(5, x) == 0, occluded) << "x = " << x;
    }
  }
}

}  // namespace
}  // namespace vsfix::perception
