// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/perception/stereo.h"

#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/disparity_filter.hpp>
#include <sstream>

#include "vsfix/core/clock.h"
#include "vsfix/core/error.h"

namespace vsfix::perception {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

template <class T>
[[noreturn]] void Fail(const std::string& field, const std::string& expected, const T& got) {
  std::ostringstream msg;
  msg << "stereo." << field << " must be " << expected << ", got " << got;
  throw core::InputError(msg.str());
}

cv::Mat DistortionToCv(const Eigen::VectorXd& d, const char* name) {
  const auto n = d.size();
  if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
    throw core::InputError(std::string("stereo calibration: ") + name +
                           " must have 0, 4, 5, 8, 12 or 14 coefficients, got " +
                           std::to_string(n));
  }
  cv::Mat out(1, static_cast<int>(n), CV_64F);
  for (Eigen::Index i = 0; i < n; ++i) out.at<double>(0, static_cast<int>(i)) = d(i);
  return out;
}

bool IsInvalid(float d, const std::uint8_t* mask_row, int x) {
  return std::isnan(d) || (mask_row != nullptr && mask_row[x] == 0);
}

}  // namespace

int OpenCvSgbmMode(StereoMode mode) {
  switch (mode) {
    case StereoMode::kSgbm:
      return cv::StereoSGBM::MODE_SGBM;
    case StereoMode::kHh:
      return cv::StereoSGBM::MODE_HH;
    case StereoMode::kSgbm3Way:
      return cv::StereoSGBM::MODE_SGBM_3WAY;
    case StereoMode::kHh4:
      return cv::StereoSGBM::MODE_HH4;
  }
  return cv::StereoSGBM::MODE_SGBM;
}

// ---------------------------------------------------------------------------------------------
// Rectification

struct StereoRectifier::Maps {
  cv::Mat map_L1, map_L2, map_R1, map_R2;
  Eigen::Matrix4d Q = Eigen::Matrix4d::Identity();
  cv::Size size;
  double focal_px = 0.0;
  double baseline_m = 0.0;
};

StereoRectifier::StereoRectifier(const StereoCalibration& calibration)
    : maps_(std::make_unique<Maps>()) {
  if (calibration.width_px <= 0 || calibration.height_px <= 0) {
    throw core::InputError("stereo calibration: image size must be positive, got " +
                           std::to_string(calibration.width_px) + "x" +
                           std::to_string(calibration.height_px));
  }
  // OpenCV wants (R, T) mapping left-camera points into the right camera: X_RL = X_LR^-1.
  const Eigen::Isometry3d X_RL = calibration.X_LR.inverse();
  if (X_RL.translation().norm() <= 0.0) {
    throw core::InputError("stereo calibration: X_LR has a zero baseline");
  }
  cv::Mat K_L, K_R, R, T;
  cv::eigen2cv(calibration.K_L, K_L);
  cv::eigen2cv(calibration.K_R, K_R);
  const Eigen::Matrix3d R_RL = X_RL.rotation();
  const Eigen::Vector3d t_RL = X_RL.translation();
  cv::eigen2cv(R_RL, R);
  cv::eigen2cv(t_RL, T);
  const cv::Mat dist_L = DistortionToCv(calibration.distortion_L, "distortion_L");
  const cv::Mat dist_R = DistortionToCv(calibration.distortion_R, "distortion_R");
  maps_->size = cv::Size(calibration.width_px, calibration.height_px);

  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(K_L, dist_L, K_R, dist_R, maps_->size, R, T, R1, R2, P1, P2, Q,
                    cv::CALIB_ZERO_DISPARITY, 0.0);
  cv::initUndistortRectifyMap(K_L, dist_L, R1, P1, maps_->size, CV_16SC2, maps_->map_L1,
                              maps_->map_L2);
  cv::initUndistortRectifyMap(K_R, dist_R, R2, P2, maps_->size, CV_16SC2, maps_->map_R1,
                              maps_->map_R2);
  cv::cv2eigen(Q, maps_->Q);
  maps_->focal_px = P1.at<double>(0, 0);
  maps_->baseline_m = X_RL.translation().norm();
}

StereoRectifier::~StereoRectifier() = default;
StereoRectifier::StereoRectifier(StereoRectifier&&) noexcept = default;
StereoRectifier& StereoRectifier::operator=(StereoRectifier&&) noexcept = default;

RectifiedPair StereoRectifier::Rectify(const cv::Mat& left_raw, const cv::Mat& right_raw) const {
  if (left_raw.size() != maps_->size || right_raw.size() != maps_->size) {
    std::ostringstream msg;
    msg << "stereo rectification: images must be " << maps_->size.width << "x" << maps_->size.height
        << " (the calibration's size), got " << left_raw.cols << "x" << left_raw.rows << " and "
        << right_raw.cols << "x" << right_raw.rows;
    throw core::InputError(msg.str());
  }
  RectifiedPair out;
  cv::remap(left_raw, out.left, maps_->map_L1, maps_->map_L2, cv::INTER_LINEAR);
  cv::remap(right_raw, out.right, maps_->map_R1, maps_->map_R2, cv::INTER_LINEAR);
  return out;
}

const Eigen::Matrix4d& StereoRectifier::Q() const { return maps_->Q; }
double StereoRectifier::focal_px() const { return maps_->focal_px; }
double StereoRectifier::baseline_m() const { return maps_->baseline_m; }

// ---------------------------------------------------------------------------------------------
// Configuration

void StereoMatcherConfig::Validate() const {
  if (num_disparities <= 0 || num_disparities % 16 != 0) {
    Fail("num_disparities", "a positive multiple of 16", num_disparities);
  }
  if (block_size < 1 || block_size % 2 == 0) Fail("block_size", "odd and >= 1", block_size);
  if (block_size > 255) Fail("block_size", "<= 255", block_size);
  if (p1 < 0) Fail("p1", ">= 0 (0 = 8 * channels * block_size^2)", p1);
  if (p2 < 0) Fail("p2", ">= 0 (0 = 32 * channels * block_size^2)", p2);
  if (p1 > 0 && p2 > 0 && p2 <= p1) {
    Fail("p2", "> p1 = " + std::to_string(p1), p2);
  }
  if (uniqueness_ratio < 0 || uniqueness_ratio > 100) {
    Fail("uniqueness_ratio", "in [0, 100]", uniqueness_ratio);
  }
  if (speckle_window_size < 0) Fail("speckle_window_size", ">= 0", speckle_window_size);
  if (speckle_range < 0) Fail("speckle_range", ">= 0", speckle_range);
  if (pre_filter_cap < 1 || pre_filter_cap > 63) {
    Fail("pre_filter_cap", "in [1, 63]", pre_filter_cap);
  }
  if (!(wls_lambda > 0.0) || !std::isfinite(wls_lambda)) Fail("wls_lambda", "> 0", wls_lambda);
  if (!(wls_sigma > 0.0) || !std::isfinite(wls_sigma)) Fail("wls_sigma", "> 0", wls_sigma);
}

int StereoMatcherConfig::EffectiveP1(int channels) const {
  return p1 > 0 ? p1 : 8 * channels * block_size * block_size;
}

int StereoMatcherConfig::EffectiveP2(int channels) const {
  if (p2 > 0) return p2;
  // Keep OpenCV's P2 > P1 requirement when only P1 was set large.
  const int p2_default = 32 * channels * block_size * block_size;
  return std::max(p2_default, EffectiveP1(channels) + 1);
}

std::string ToString(StereoMode mode) {
  switch (mode) {
    case StereoMode::kSgbm:
      return "sgbm";
    case StereoMode::kHh:
      return "hh";
    case StereoMode::kSgbm3Way:
      return "3way";
    case StereoMode::kHh4:
      return "hh4";
  }
  return "sgbm";
}

std::string ToString(StereoPostFilter filter) {
  return filter == StereoPostFilter::kWls ? "wls" : "none";
}

StereoMode ParseStereoMode(const std::string& text, const std::string& field) {
  if (text == "sgbm") return StereoMode::kSgbm;
  if (text == "hh") return StereoMode::kHh;
  if (text == "3way") return StereoMode::kSgbm3Way;
  if (text == "hh4") return StereoMode::kHh4;
  throw core::InputError(field + " must be one of sgbm, hh, 3way, hh4, got '" + text + "'");
}

StereoPostFilter ParseStereoPostFilter(const std::string& text, const std::string& field) {
  if (text == "none") return StereoPostFilter::kNone;
  if (text == "wls") return StereoPostFilter::kWls;
  throw core::InputError(field + " must be one of none, wls, got '" + text + "'");
}

StereoMatcherConfig ReadStereoMatcherConfig(const core::Config& section,
                                            const StereoMatcherConfig& defaults) {
  StereoMatcherConfig c = defaults;
  core::SchemaReader reader(section);
  c.Serialize(reader);
  c.Validate();
  return c;
}

std::string Describe(StereoStatus status) {
  switch (status) {
    case StereoStatus::kOk:
      return "ok";
    case StereoStatus::kEmptyImage:
      return "an image of the pair is empty";
    case StereoStatus::kSizeMismatch:
      return "left and right images differ in size";
    case StereoStatus::kTypeMismatch:
      return "left and right images differ in type (depth or channels)";
    case StereoStatus::kUnsupportedType:
      return "images must be 8-bit with 1 or 3 channels";
    case StereoStatus::kTooNarrow:
      return "images are not wider than min_disparity + num_disparities";
  }
  return "unknown status";
}

// ---------------------------------------------------------------------------------------------
// Matching

struct StereoMatcher::Impl {
  cv::Ptr<cv::StereoSGBM> left_matcher;
  cv::Ptr<cv::StereoMatcher> right_matcher;  // WLS only
  cv::Ptr<cv::ximgproc::DisparityWLSFilter> wls;
  int channels = 0;                       // P1/P2 are set for this channel count
  cv::Mat raw_left, raw_right, filtered;  // CV_16S scratch, reused across frames
  cv::Mat padded_left, padded_right;      // extend_left_border scratch
};

StereoMatcher::StereoMatcher(const StereoMatcherConfig& config)
    : config_(config), impl_(std::make_unique<Impl>()) {
  config_.Validate();
  impl_->left_matcher = cv::StereoSGBM::create(
      config_.min_disparity, config_.num_disparities, config_.block_size, 0, 0,
      config_.disp12_max_diff, config_.pre_filter_cap, config_.uniqueness_ratio,
      config_.speckle_window_size, config_.speckle_range, OpenCvSgbmMode(config_.mode));
}

StereoMatcher::~StereoMatcher() = default;
StereoMatcher::StereoMatcher(StereoMatcher&&) noexcept = default;
StereoMatcher& StereoMatcher::operator=(StereoMatcher&&) noexcept = default;

DisparityResult StereoMatcher::Compute(const cv::Mat& left, const cv::Mat& right) {
  const core::SteadyClock clock;
  const core::Stamp start = clock.Now();
  DisparityResult result;
  if (left.empty() || right.empty()) {
    result.status = StereoStatus::kEmptyImage;
  } else if (left.type() != right.type()) {
    result.status = StereoStatus::kTypeMismatch;
  } else if (left.size() != right.size()) {
    result.status = StereoStatus::kSizeMismatch;
  } else if (left.depth() != CV_8U || (left.channels() != 1 && left.channels() != 3)) {
    result.status = StereoStatus::kUnsupportedType;
  } else if (left.cols <= config_.min_disparity + config_.num_disparities) {
    result.status = StereoStatus::kTooNarrow;
  }
  if (!result.ok()) return result;

  Impl& s = *impl_;
  if (s.channels != left.channels()) {
    s.channels = left.channels();
    s.left_matcher->setP1(config_.EffectiveP1(s.channels));
    s.left_matcher->setP2(config_.EffectiveP2(s.channels));
    if (config_.post_filter == StereoPostFilter::kWls) {
      // The right matcher copies the left one's parameters, so (re)create it after P1/P2.
      s.wls = cv::ximgproc::createDisparityWLSFilter(s.left_matcher);
      s.wls->setLambda(config_.wls_lambda);
      s.wls->setSigmaColor(config_.wls_sigma);
      s.right_matcher = cv::ximgproc::createRightMatcher(s.left_matcher);
    }
  }

  const cv::Mat* in_left = &left;
  const cv::Mat* in_right = &right;
  const int pad =
      config_.extend_left_border ? std::max(0, config_.min_disparity + config_.num_disparities) : 0;
  if (pad > 0) {
    cv::copyMakeBorder(left, s.padded_left, 0, 0, pad, 0, cv::BORDER_REPLICATE);
    cv::copyMakeBorder(right, s.padded_right, 0, 0, pad, 0, cv::BORDER_REPLICATE);
    in_left = &s.padded_left;
    in_right = &s.padded_right;
  }
  s.left_matcher->compute(*in_left, *in_right, s.raw_left);
  cv::Mat fixed = s.raw_left;  // CV_16S, disparity * 16
  if (config_.post_filter == StereoPostFilter::kWls) {
    s.right_matcher->compute(*in_right, *in_left, s.raw_right);
    s.wls->filter(s.raw_left, *in_left, s.filtered, s.raw_right);
    fixed = s.filtered;
  }
  if (pad > 0) fixed = fixed.colRange(pad, fixed.cols);

  // StereoSGBM marks unmatched pixels with (min_disparity - 1) * 16.
  const int invalid_below = config_.min_disparity * 16;
  result.disparity_px.create(left.size(), CV_32F);
  result.valid_mask.create(left.size(), CV_8U);
  for (int y = 0; y < left.rows; ++y) {
    const auto* in = fixed.ptr<std::int16_t>(y);
    auto* out = result.disparity_px.ptr<float>(y);
    auto* valid = result.valid_mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < left.cols; ++x) {
      const bool ok = in[x] >= invalid_below;
      out[x] = ok ? static_cast<float>(in[x]) * (1.0f / 16.0f) : kNaN;
      valid[x] = ok ? 255 : 0;
    }
  }
  if (config_.fill_invalid) FillInvalidDisparity(result.disparity_px, result.valid_mask);
  result.seconds = core::ToSeconds(clock.Now() - start);
  return result;
}

// ---------------------------------------------------------------------------------------------
// Occlusion filling and reprojection

// Hand-written: OpenCV has no row-wise linear interpolation of invalid disparities (cv::inpaint
// diffuses in 2D and works on 8-bit images; the WLS filter smooths valid values too), and 003
// section IV-B asks for exactly this linear interpolation over occluded patches.
int FillInvalidDisparity(cv::Mat& disparity_px, const cv::Mat& valid_mask) {
  if (disparity_px.type() != CV_32F) {
    throw core::InputError("FillInvalidDisparity: disparity must be CV_32F");
  }
  if (!valid_mask.empty() &&
      (valid_mask.type() != CV_8U || valid_mask.size() != disparity_px.size())) {
    throw core::InputError(
        "FillInvalidDisparity: valid_mask must be CV_8U of the disparity's size (or empty)");
  }
  int filled = 0;
  for (int y = 0; y < disparity_px.rows; ++y) {
    float* d = disparity_px.ptr<float>(y);
    const std::uint8_t* m = valid_mask.empty() ? nullptr : valid_mask.ptr<std::uint8_t>(y);
    const int w = disparity_px.cols;
    int last_valid = -1;  // column of the nearest valid pixel on the left
    int x = 0;
    while (x < w) {
      if (!IsInvalid(d[x], m, x)) {
        last_valid = x;
        ++x;
        continue;
      }
      int end = x;  // first valid column after the run, or w
      while (end < w && IsInvalid(d[end], m, end)) ++end;
      if (last_valid < 0 && end == w) break;  // no valid pixel in this row
      const float a = last_valid >= 0 ? d[last_valid] : d[end];
      const float b = end < w ? d[end] : a;
      const float span = static_cast<float>(end - last_valid);
      for (int i = x; i < end; ++i) {
        const float t = last_valid >= 0 && end < w ? static_cast<float>(i - last_valid) / span : 0;
        d[i] = a + t * (b - a);
        ++filled;
      }
      x = end;
    }
  }
  return filled;
}

cv::Mat ReprojectToPoints(const cv::Mat& disparity_px, const Eigen::Matrix4d& Q) {
  if (disparity_px.type() != CV_32F) {
    throw core::InputError("ReprojectToPoints: disparity must be CV_32F");
  }
  cv::Mat points(disparity_px.size(), CV_32FC3);
  for (int y = 0; y < disparity_px.rows; ++y) {
    const float* d = disparity_px.ptr<float>(y);
    auto* p = points.ptr<cv::Vec3f>(y);
    for (int x = 0; x < disparity_px.cols; ++x) {
      const Eigen::Vector4d h = Q * Eigen::Vector4d(x, y, d[x], 1.0);
      if (std::isnan(d[x]) || !(h.w() > 0.0)) {
        p[x] = cv::Vec3f(kNaN, kNaN, kNaN);
      } else {
        p[x] = cv::Vec3f(static_cast<float>(h.x() / h.w()), static_cast<float>(h.y() / h.w()),
                         static_cast<float>(h.z() / h.w()));
      }
    }
  }
  return points;
}

}  // namespace vsfix::perception
