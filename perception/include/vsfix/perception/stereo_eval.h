// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Disparity accuracy the way OpenCV's own SGBM regression test measures it
// (opencv/modules/calib3d/test/test_stereomatching.cpp): a border excluded, pixels of unknown
// ground truth (0) excluded, a pixel is bad when |d - d_gt| > 1 px, on the non-occluded mask and on
// all known pixels, with RMS over the same pixels.

#include <cstdint>
#include <opencv2/core/mat.hpp>

namespace vsfix::perception {

struct DisparityEvalOptions {
  int border_px = 10;             ///< excluded on each side
  double bad_threshold_px = 1.0;  ///< bad pixel: |d - d_gt| > this
};

/// Figures of one disparity map against ground truth. Unmatched pixels of ours (NaN) count as bad
/// and are left out of the RMS (they have no error value); `invalid_*` says how many there were.
struct DisparityErrors {
  double bad1_nonocc = 0.0;    ///< fraction of non-occluded known pixels that are bad
  double rms_nonocc_px = 0.0;  ///< RMS of d - d_gt over non-occluded known matched pixels
  double bad1_all = 0.0;       ///< fraction of all known pixels that are bad
  double rms_all_px = 0.0;
  double invalid_nonocc = 0.0;  ///< fraction of non-occluded known pixels we left unmatched
  double invalid_all = 0.0;
  std::int64_t pixels_nonocc = 0;
  std::int64_t pixels_all = 0;
};

/// Non-occluded mask (CV_8U, 255 = visible in both views) from a left-right consistency check of
/// the two ground-truth maps (CV_32F, px, 0 = unknown): a left pixel with disparity d is visible
/// when the right map at x - d (either neighbouring integer column) has a disparity within
/// `tolerance_px` of d. Throws core::InputError for wrong types or sizes.
cv::Mat NonOccludedFromLeftRight(const cv::Mat& gt_left_px, const cv::Mat& gt_right_px,
                                 double tolerance_px = 1.0);

/// Non-occluded mask from the left ground truth alone, for pairs that ship no right map: a pixel
/// with disparity d is occluded when x - d falls outside the right image or when a known pixel on
/// its right lands at or left of x - d in the right image (a nearer surface covers it).
cv::Mat NonOccludedFromLeft(const cv::Mat& gt_left_px);

/// Compares `disparity_px` (CV_32F, NaN = unmatched) with `gt_px` (CV_32F, 0 = unknown) over
/// `nonocc_mask` (CV_8U) and over all known pixels. Throws core::InputError for wrong types or
/// sizes, or a border that leaves no pixel.
DisparityErrors EvaluateDisparity(const cv::Mat& disparity_px, const cv::Mat& gt_px,
                                  const cv::Mat& nonocc_mask,
                                  const DisparityEvalOptions& options = {});

}  // namespace vsfix::perception
