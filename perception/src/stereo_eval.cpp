// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/perception/stereo_eval.h"

#include <cmath>
#include <limits>
#include <string>

#include "vsfix/core/error.h"

namespace vsfix::perception {
namespace {

void RequireFloat(const cv::Mat& m, const char* what) {
  if (m.type() != CV_32F) {
    throw core::InputError(std::string("stereo evaluation: ") + what + " must be CV_32F");
  }
}

void RequireSameSize(const cv::Mat& a, const cv::Mat& b, const char* what) {
  if (a.size() != b.size()) {
    throw core::InputError(std::string("stereo evaluation: ") + what + " differ in size (" +
                           std::to_string(a.cols) + "x" + std::to_string(a.rows) + " vs " +
                           std::to_string(b.cols) + "x" + std::to_string(b.rows) + ")");
  }
}

}  // namespace

cv::Mat NonOccludedFromLeftRight(const cv::Mat& gt_left_px, const cv::Mat& gt_right_px,
                                 double tolerance_px) {
  RequireFloat(gt_left_px, "left ground truth");
  RequireFloat(gt_right_px, "right ground truth");
  RequireSameSize(gt_left_px, gt_right_px, "left and right ground truths");
  cv::Mat mask(gt_left_px.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < gt_left_px.rows; ++y) {
    const float* l = gt_left_px.ptr<float>(y);
    const float* r = gt_right_px.ptr<float>(y);
    auto* m = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < gt_left_px.cols; ++x) {
      const float d = l[x];
      if (!(d > 0.0f)) continue;
      const double xr = x - d;
      if (xr < 0.0 || xr > gt_right_px.cols - 1) continue;  // outside the right view
      const int x0 = static_cast<int>(std::floor(xr));
      for (int c : {x0, x0 + 1}) {
        if (c < 0 || c >= gt_right_px.cols || !(r[c] > 0.0f)) continue;
        if (std::abs(r[c] - d) <= tolerance_px) m[x] = 255;
      }
    }
  }
  return mask;
}

cv::Mat NonOccludedFromLeft(const cv::Mat& gt_left_px) {
  RequireFloat(gt_left_px, "left ground truth");
  cv::Mat mask(gt_left_px.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < gt_left_px.rows; ++y) {
    const float* l = gt_left_px.ptr<float>(y);
    auto* m = mask.ptr<std::uint8_t>(y);
    // Scanning right to left, the smallest right-image column reached so far by a known pixel:
    // a pixel whose own column lies beyond it is hidden by a nearer surface on its right.
    double min_xr = std::numeric_limits<double>::infinity();
    for (int x = gt_left_px.cols - 1; x >= 0; --x) {
      const float d = l[x];
      if (!(d > 0.0f)) continue;
      const double xr = x - d;
      if (xr >= 0.0 && xr < min_xr) m[x] = 255;
      min_xr = std::min(min_xr, xr);
    }
  }
  return mask;
}

DisparityErrors EvaluateDisparity(const cv::Mat& disparity_px, const cv::Mat& gt_px,
                                  const cv::Mat& nonocc_mask, const DisparityEvalOptions& options) {
  RequireFloat(disparity_px, "disparity");
  RequireFloat(gt_px, "ground truth");
  RequireSameSize(disparity_px, gt_px, "disparity and ground truth");
  if (nonocc_mask.type() != CV_8U) {
    throw core::InputError("stereo evaluation: non-occluded mask must be CV_8U");
  }
  RequireSameSize(nonocc_mask, gt_px, "non-occluded mask and ground truth");
  const int b = options.border_px;
  if (b < 0 || 2 * b >= gt_px.cols || 2 * b >= gt_px.rows) {
    throw core::InputError("stereo evaluation: border of " + std::to_string(b) +
                           " px leaves no pixel of a " + std::to_string(gt_px.cols) + "x" +
                           std::to_string(gt_px.rows) + " image");
  }

  struct Acc {
    std::int64_t n = 0, bad = 0, invalid = 0, matched = 0;
    double sq = 0.0;
    void Add(float d, float gt, double thr) {
      ++n;
      if (std::isnan(d)) {
        ++bad;
        ++invalid;
        return;
      }
      const double e = static_cast<double>(d) - gt;
      if (std::abs(e) > thr) ++bad;
      sq += e * e;
      ++matched;
    }
  } all, nonocc;

  for (int y = b; y < gt_px.rows - b; ++y) {
    const float* d = disparity_px.ptr<float>(y);
    const float* g = gt_px.ptr<float>(y);
    const auto* m = nonocc_mask.ptr<std::uint8_t>(y);
    for (int x = b; x < gt_px.cols - b; ++x) {
      if (!(g[x] > 0.0f)) continue;  // unknown ground truth
      all.Add(d[x], g[x], options.bad_threshold_px);
      if (m[x] != 0) nonocc.Add(d[x], g[x], options.bad_threshold_px);
    }
  }
  const auto frac = [](std::int64_t k, std::int64_t n) {
    return n > 0 ? static_cast<double>(k) / static_cast<double>(n)
                 : std::numeric_limits<double>::quiet_NaN();
  };
  DisparityErrors e;
  e.pixels_all = all.n;
  e.pixels_nonocc = nonocc.n;
  e.bad1_all = frac(all.bad, all.n);
  e.bad1_nonocc = frac(nonocc.bad, nonocc.n);
  e.invalid_all = frac(all.invalid, all.n);
  e.invalid_nonocc = frac(nonocc.invalid, nonocc.n);
  e.rms_all_px = all.matched > 0 ? std::sqrt(all.sq / static_cast<double>(all.matched))
                                 : std::numeric_limits<double>::quiet_NaN();
  e.rms_nonocc_px = nonocc.matched > 0 ? std::sqrt(nonocc.sq / static_cast<double>(nonocc.matched))
                                       : std::numeric_limits<double>::quiet_NaN();
  return e;
}

}  // namespace vsfix::perception
