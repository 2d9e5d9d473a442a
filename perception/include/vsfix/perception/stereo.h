// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Dense stereo for the vein scenario (003 section IV-B): rectification, semi-global block
// matching (OpenCV's StereoSGBM, Hirschmuller 2008, 003 ref. [34]), an optional WLS post-filter
// (opencv_contrib ximgproc), linear interpolation over invalid (occluded) patches, and
// reprojection of the disparity map to 3D points in the left rectified camera frame.

#include <Eigen/Geometry>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>

#include "vsfix/core/config.h"
#include "vsfix/core/schema.h"

namespace vsfix::perception {

/// Calibration of a stereo pair: intrinsics and distortion of each camera, the pose X_LR of the
/// right camera R in the left camera L (metres), and the image size both cameras share.
struct StereoCalibration {
  Eigen::Matrix3d K_L = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d K_R = Eigen::Matrix3d::Identity();
  /// OpenCV distortion coefficients (k1 k2 p1 p2 [k3 ...]); empty = none.
  Eigen::VectorXd distortion_L;
  Eigen::VectorXd distortion_R;
  Eigen::Isometry3d X_LR = Eigen::Isometry3d::Identity();
  int width_px = 0;
  int height_px = 0;
};

/// A rectified pair: row-aligned images of the calibration's size.
struct RectifiedPair {
  cv::Mat left;
  cv::Mat right;
};

/// Rectifies pairs with maps computed once (cv::stereoRectify + cv::initUndistortRectifyMap,
/// zero alpha: only valid pixels, both principal points equal). Rectified left frame = left camera
/// frame rotated by R1 of stereoRectify; Q maps (x, y, disparity_px, 1) to homogeneous points in
/// that frame (metres).
class StereoRectifier {
 public:
  /// Throws core::InputError for a non-positive size, a zero baseline or distortion vectors of a
  /// length OpenCV does not accept (0, 4, 5, 8, 12 or 14).
  explicit StereoRectifier(const StereoCalibration& calibration);
  ~StereoRectifier();
  StereoRectifier(StereoRectifier&&) noexcept;
  StereoRectifier& operator=(StereoRectifier&&) noexcept;

  /// Remaps a raw pair (bilinear). Throws core::InputError when an image's size differs from the
  /// calibration's (this is a configuration error, not a run-time outcome).
  RectifiedPair Rectify(const cv::Mat& left_raw, const cv::Mat& right_raw) const;

  /// The 4x4 reprojection matrix of the rectified pair (cv::stereoRectify's Q).
  const Eigen::Matrix4d& Q() const;
  /// Focal length (px) and baseline (m) of the rectified pair: Z = focal_px * baseline_m / d.
  double focal_px() const;
  double baseline_m() const;

 private:
  struct Maps;
  std::unique_ptr<Maps> maps_;
};

/// SGBM variants of cv::StereoSGBM: 5 paths (kSgbm), full 8 paths (kHh), 3-way (kSgbm3Way, the
/// fastest), 4 paths with full-image buffers (kHh4).
enum class StereoMode { kSgbm, kHh, kSgbm3Way, kHh4 };
enum class StereoPostFilter { kNone, kWls };

/// The cv::StereoSGBM::MODE_* constant of a mode (for comparisons with a bare OpenCV call).
int OpenCvSgbmMode(StereoMode mode);

/// Parameters of StereoMatcher. The defaults were chosen on the Middlebury 2003 pairs (cones,
/// teddy; quarter size, 64 disparities) with `vsfix eval stereo`; see docs/stereo.md.
struct StereoMatcherConfig {
  int min_disparity = 0;
  int num_disparities = 64;  ///< > 0 and a multiple of 16
  int block_size = 3;        ///< odd, >= 1
  /// SGM smoothness penalties; 0 = OpenCV's recommended 8 * cn * block_size^2 and
  /// 32 * cn * block_size^2 (cn = image channels). Require P2 > P1 when both are set.
  int p1 = 0;
  int p2 = 0;
  int uniqueness_ratio = 5;  ///< percent margin of the best cost over the second best, [0, 100]
  int speckle_window_size = 100;  ///< 0 = no speckle filter
  int speckle_range = 2;          ///< disparity variation within a speckle (px), >= 0
  int disp12_max_diff = 1;        ///< left-right check tolerance (px); < 0 = no check
  int pre_filter_cap = 15;        ///< clip of the x-derivative prefilter, [1, 63]
  StereoMode mode = StereoMode::kSgbm3Way;
  StereoPostFilter post_filter = StereoPostFilter::kNone;
  double wls_lambda = 8000.0;  ///< WLS smoothness weight (> 0)
  double wls_sigma = 1.5;      ///< WLS colour sensitivity (> 0)
  bool fill_invalid = false;   ///< interpolate invalid patches (FillInvalidDisparity)
  /// StereoSGBM leaves the left min_disparity + num_disparities columns unmatched (their full
  /// disparity range would leave the right image). With this, both images are first extended on
  /// the left by that many replicated columns, so those columns are matched over the disparities
  /// that stay inside the right image; costs (width + range) / width of the matching time.
  bool extend_left_border = true;

  /// The keys of `vsfix eval stereo --set stereo.KEY=V` and of a `stereo:` section (core/schema.h).
  template <class Archive>
  void Serialize(Archive& a) {
    a.Field("min_disparity", min_disparity, core::Finite(), "smallest disparity (px)");
    a.Field("num_disparities", num_disparities, core::Positive(),
            "disparity range searched (px, a multiple of 16)");
    a.Field("block_size", block_size, core::In(1, 255), "matched block (px, odd)");
    a.Field("p1", p1, core::NonNegative(), "SGM penalty P1 (0 = 8 cn block_size^2)");
    a.Field("p2", p2, core::NonNegative(), "SGM penalty P2 (0 = 32 cn block_size^2; > p1)");
    a.Field("uniqueness_ratio", uniqueness_ratio, core::In(0, 100),
            "margin of the best cost over the second best (%)");
    a.Field("speckle_window_size", speckle_window_size, core::NonNegative(),
            "speckle filter window (0 = off)");
    a.Field("speckle_range", speckle_range, core::NonNegative(),
            "disparity variation within a speckle (px)");
    a.Field("disp12_max_diff", disp12_max_diff, core::Finite(),
            "left-right check tolerance (px; < 0 = no check)");
    a.Field("pre_filter_cap", pre_filter_cap, core::In(1, 63), "x-derivative prefilter clip");
    a.Field("mode", mode,
            {{"sgbm", StereoMode::kSgbm},
             {"hh", StereoMode::kHh},
             {"3way", StereoMode::kSgbm3Way},
             {"hh4", StereoMode::kHh4}},
            "cv::StereoSGBM variant");
    a.Field("post_filter", post_filter,
            {{"none", StereoPostFilter::kNone}, {"wls", StereoPostFilter::kWls}},
            "WLS filtering of the disparity (ximgproc)");
    a.Field("wls_lambda", wls_lambda, core::Positive(), "WLS smoothness weight");
    a.Field("wls_sigma", wls_sigma, core::Positive(), "WLS colour sensitivity");
    a.Field("fill_invalid", fill_invalid, "interpolate invalid patches");
    a.Field("extend_left_border", extend_left_border,
            "match the left columns StereoSGBM leaves out (replicated border)");
  }

  /// Throws core::InputError naming the field, e.g.
  /// `stereo.num_disparities must be a positive multiple of 16, got 20`.
  void Validate() const;
  /// P1 / P2 actually used for images with `channels` channels.
  int EffectiveP1(int channels) const;
  int EffectiveP2(int channels) const;
};

/// "sgbm" | "hh" | "3way" | "hh4", and "none" | "wls". Parse* throw core::InputError naming
/// `field`.
std::string ToString(StereoMode mode);
std::string ToString(StereoPostFilter filter);
StereoMode ParseStereoMode(const std::string& text, const std::string& field);
StereoPostFilter ParseStereoPostFilter(const std::string& text, const std::string& field);

/// Reads a StereoMatcherConfig from a config section (keys = the field names; absent keys keep
/// `defaults`) and validates it. Throws core::InputError naming the file, line and key.
StereoMatcherConfig ReadStereoMatcherConfig(const core::Config& section,
                                            const StereoMatcherConfig& defaults = {});

enum class StereoStatus {
  kOk,
  kEmptyImage,       ///< left or right is empty
  kSizeMismatch,     ///< left and right differ in size
  kTypeMismatch,     ///< left and right differ in type (depth or channels)
  kUnsupportedType,  ///< not 8-bit with 1 or 3 channels
  kTooNarrow,        ///< width <= min_disparity + num_disparities: no pixel can be matched
};
/// One line saying what went wrong, for logs and the CLI.
std::string Describe(StereoStatus status);

/// Disparity map of the left rectified image. disparity_px is CV_32F, left-image pixels minus
/// right-image pixels; unmatched pixels are NaN and 0 in valid_mask (CV_8U, 255 = matched). With
/// fill_invalid, unmatched pixels inside a row get interpolated values but stay 0 in valid_mask.
/// Empty matrices when status != kOk.
struct DisparityResult {
  StereoStatus status = StereoStatus::kOk;
  cv::Mat disparity_px;
  cv::Mat valid_mask;
  double seconds = 0.0;  ///< wall time of Compute (steady clock)
  bool ok() const { return status == StereoStatus::kOk; }
};

/// Semi-global block matching on rectified pairs (8-bit grey or BGR). Holds the OpenCV matchers
/// and scratch buffers: reuse one instance per stream (not thread-safe).
class StereoMatcher {
 public:
  /// Validates the config (throws core::InputError).
  explicit StereoMatcher(const StereoMatcherConfig& config);
  ~StereoMatcher();
  StereoMatcher(StereoMatcher&&) noexcept;
  StereoMatcher& operator=(StereoMatcher&&) noexcept;

  /// Matches a rectified pair. Bad pairs (empty, different sizes or types, unsupported type,
  /// narrower than the disparity range) give a status, never an exception.
  DisparityResult Compute(const cv::Mat& left, const cv::Mat& right);

  const StereoMatcherConfig& config() const { return config_; }

 private:
  struct Impl;
  StereoMatcherConfig config_;
  std::unique_ptr<Impl> impl_;
};

/// Fills invalid pixels (valid_mask == 0, or NaN) of a CV_32F disparity map in place by linear
/// interpolation along each row between the nearest valid pixels on the left and on the right,
/// which is how 003 section IV-B handles the patches the tool occludes. A run touching the image
/// border takes the value of its one valid neighbour; a row without any valid pixel stays NaN.
/// Returns the number of pixels filled. Throws core::InputError for a wrong type or size.
int FillInvalidDisparity(cv::Mat& disparity_px, const cv::Mat& valid_mask);

/// Reprojects a CV_32F disparity map with Q (StereoRectifier::Q) to a CV_32FC3 image of 3D points
/// (metres) in the left rectified camera frame; NaN where the disparity is NaN or not positive
/// relative to Q's geometry (w <= 0). Throws core::InputError for a wrong type.
cv::Mat ReprojectToPoints(const cv::Mat& disparity_px, const Eigen::Matrix4d& Q);

}  // namespace vsfix::perception
