// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix eval stereo`: our SGBM matcher against a Middlebury-style ground-truth disparity map,
// measured as OpenCV's own SGBM regression test does (perception/stereo_eval.h).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "commands.h"
#include "vsfix/core/config.h"
#include "vsfix/core/error.h"
#include "vsfix/core/report.h"
#include "vsfix/perception/stereo.h"
#include "vsfix/perception/stereo_eval.h"

namespace vsfix::apps {
namespace {

namespace fs = std::filesystem;

std::string SizeText(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

cv::Mat ReadImage(const std::string& path) {
  if (!fs::is_regular_file(path)) throw core::InputError(path + ": no such image file");
  cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (image.empty()) throw core::InputError(path + ": not a readable image");
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  return image;
}

// Ground truth as CV_32F disparity in px (0 = unknown).
cv::Mat ReadGroundTruth(const std::string& path, double scale) {
  const cv::Mat raw = ReadImage(path);
  if (raw.channels() != 1 || (raw.depth() != CV_8U && raw.depth() != CV_16U)) {
    throw core::InputError(path +
                           ": ground-truth disparity must be a one-channel 8- or 16-bit image");
  }
  cv::Mat gt;
  raw.convertTo(gt, CV_32F, 1.0 / scale);
  return gt;
}

// Middlebury names the views im<N>.png and their truths disp<N>.png: the right truth is
// disp<M>.png next to the left one when the right image is im<M>.png.
std::string FindRightGroundTruth(const EvalStereoOptions& o) {
  if (!o.gt_right.empty()) return o.gt_right;
  const std::string stem = fs::path(o.right).stem().string();
  if (stem.rfind("im", 0) != 0) return "";
  const fs::path candidate = fs::path(o.gt).parent_path() /
                             ("disp" + stem.substr(2) + fs::path(o.gt).extension().string());
  return fs::is_regular_file(candidate) && fs::path(candidate) != fs::path(o.gt)
             ? candidate.string()
             : "";
}

// The matcher's defaults as a config document, overridden by --set (keys may omit `stereo.`).
perception::StereoMatcherConfig ConfigFromOverrides(const std::vector<std::string>& set) {
  core::Config doc = core::Config::FromString("stereo: {}\n", "eval stereo");
  for (const std::string& a : set) {
    const auto eq = a.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw core::InputError("--set '" + a + "': expected stereo.key=value");
    }
    std::string key = a.substr(0, eq);
    if (key.rfind("stereo.", 0) != 0) key = "stereo." + key;
    doc.ApplyOverride(key, a.substr(eq + 1), /*allow_new=*/true);
  }
  const perception::StereoMatcherConfig config =
      perception::ReadStereoMatcherConfig(doc.Section("stereo"));
  doc.RejectUnknownKeys();
  return config;
}

void PutConfig(core::Figures& f, const perception::StereoMatcherConfig& c, int channels) {
  f.Set("config.min_disparity", c.min_disparity);
  f.Set("config.num_disparities", c.num_disparities);
  f.Set("config.block_size", c.block_size);
  f.Set("config.p1", c.EffectiveP1(channels));
  f.Set("config.p2", c.EffectiveP2(channels));
  f.Set("config.uniqueness_ratio", c.uniqueness_ratio);
  f.Set("config.speckle_window_size", c.speckle_window_size);
  f.Set("config.speckle_range", c.speckle_range);
  f.Set("config.disp12_max_diff", c.disp12_max_diff);
  f.Set("config.pre_filter_cap", c.pre_filter_cap);
  f.Set("config.mode", perception::ToString(c.mode));
  f.Set("config.post_filter", perception::ToString(c.post_filter));
  f.Set("config.wls_lambda", c.wls_lambda);
  f.Set("config.wls_sigma", c.wls_sigma);
  f.Set("config.fill_invalid", c.fill_invalid);
  f.Set("config.extend_left_border", c.extend_left_border);
}

}  // namespace

int RunEvalStereo(const EvalStereoOptions& options) {
  const perception::StereoMatcherConfig config = ConfigFromOverrides(options.set);
  const cv::Mat left = ReadImage(options.left);
  const cv::Mat right = ReadImage(options.right);
  const cv::Mat gt = ReadGroundTruth(options.gt, options.gt_scale);
  if (gt.size() != left.size()) {
    throw core::InputError(options.gt + ": ground truth is " + SizeText(gt) +
                           " but the left image is " + SizeText(left));
  }

  // Non-occluded mask: left-right check of the two truths when the right one exists, else the
  // visibility test on the left truth alone.
  const std::string gt_right_path = FindRightGroundTruth(options);
  cv::Mat nonocc;
  std::string mask_text;
  if (!gt_right_path.empty()) {
    const cv::Mat gt_right = ReadGroundTruth(gt_right_path, options.gt_scale);
    if (gt_right.size() != gt.size()) {
      throw core::InputError(gt_right_path + ": right ground truth is " + SizeText(gt_right) +
                             " but the left one is " + SizeText(gt));
    }
    nonocc = perception::NonOccludedFromLeftRight(gt, gt_right);
    mask_text = "left-right check of " + fs::path(options.gt).filename().string() + " and " +
                fs::path(gt_right_path).filename().string() + " (1 px)";
  } else {
    nonocc = perception::NonOccludedFromLeft(gt);
    mask_text = "visibility from " + fs::path(options.gt).filename().string() +
                " alone (no right ground truth)";
  }

  perception::StereoMatcher matcher(config);
  std::vector<double> seconds;
  perception::DisparityResult result;
  for (int i = 0; i < options.repeat; ++i) {
    result = matcher.Compute(left, right);
    if (!result.ok()) {
      throw core::InputError("eval stereo: " + options.left + " (" + SizeText(left) + ", " +
                             std::to_string(left.channels()) + " ch) and " + options.right + " (" +
                             SizeText(right) + ", " + std::to_string(right.channels()) +
                             " ch): " + perception::Describe(result.status));
    }
    seconds.push_back(result.seconds);
  }
  std::sort(seconds.begin(), seconds.end());
  const double seconds_per_frame = seconds[seconds.size() / 2];

  const perception::DisparityErrors e =
      perception::EvaluateDisparity(result.disparity_px, gt, nonocc);
  // The truth beyond the searched range cannot be matched: say so, with the range that covers it.
  const double lo = config.min_disparity, hi = config.min_disparity + config.num_disparities - 1;
  double gt_max = 0.0, gt_min = std::numeric_limits<double>::infinity();
  std::int64_t known = 0, beyond = 0;
  for (int v = 0; v < gt.rows; ++v) {
    for (int u = 0; u < gt.cols; ++u) {
      const float d = gt.at<float>(v, u);
      if (!(d > 0.0f) || !std::isfinite(d)) continue;  // 0: unknown truth (Middlebury)
      ++known;
      gt_max = std::max(gt_max, static_cast<double>(d));
      gt_min = std::min(gt_min, static_cast<double>(d));
      if (d < lo || d > hi) ++beyond;
    }
  }
  const double beyond_fraction = known ? static_cast<double>(beyond) / known : 0.0;
  if (beyond > 0) {
    // The range that covers it from the configured minimum (truth below the minimum needs a
    // smaller min_disparity; said too).
    const int needed = static_cast<int>(std::ceil((gt_max - lo + 1.0) / 16.0)) * 16;
    std::ostringstream w;
    w << std::fixed << std::setprecision(1) << "vsfix: warning: " << options.gt << ": "
      << beyond_fraction * 100 << " % of the known truth lies outside the searched disparities "
      << static_cast<int>(lo) << ".." << static_cast<int>(hi) << " (truth up to " << gt_max
      << " px): those pixels cannot be matched; --set stereo.num_disparities=" << needed
      << " covers them" << (gt_min < lo ? " above; lower stereo.min_disparity for those below" : "")
      << "\n";
    std::cerr << w.str();
  }

  const int cn = left.channels();
  std::cout << std::fixed << std::setprecision(4);
  std::cout << "pair    " << options.left << " / " << options.right << " (" << SizeText(left)
            << ", " << cn << " ch)\n"
            << "config  mode " << perception::ToString(config.mode) << ", disparities "
            << config.min_disparity << ".." << config.min_disparity + config.num_disparities - 1
            << ", block " << config.block_size << ", P1 " << config.EffectiveP1(cn) << " P2 "
            << config.EffectiveP2(cn) << ", uniqueness " << config.uniqueness_ratio << ", speckle "
            << config.speckle_window_size << "/" << config.speckle_range << ", disp12 "
            << config.disp12_max_diff << ", post " << perception::ToString(config.post_filter)
            << ", fill " << (config.fill_invalid ? "yes" : "no") << ", extend left "
            << (config.extend_left_border ? "yes" : "no") << "\n"
            << "mask    non-occluded: " << mask_text << "; border 10 px, unknown truth "
            << "excluded, unmatched pixels count as bad\n"
            << "        pixels   bad1 (>1 px)   rms (px)   unmatched\n";
  const auto row = [](const char* name, std::int64_t n, double bad, double rms, double inv) {
    std::cout << std::left << std::setw(8) << name << std::right << std::setw(6) << n
              << std::setw(15) << bad << std::setw(11) << rms << std::setw(12) << inv << "\n";
  };
  row("nonocc", e.pixels_nonocc, e.bad1_nonocc, e.rms_nonocc_px, e.invalid_nonocc);
  row("all", e.pixels_all, e.bad1_all, e.rms_all_px, e.invalid_all);
  std::cout << "time    " << seconds_per_frame << " s/frame (median of " << options.repeat << ")\n";

  if (!options.json.empty()) {
    core::Figures f;
    f.Set("bad1_nonocc", e.bad1_nonocc);
    f.Set("rms_nonocc_px", e.rms_nonocc_px);
    f.Set("bad1_all", e.bad1_all);
    f.Set("rms_all_px", e.rms_all_px);
    f.Set("invalid_nonocc", e.invalid_nonocc);
    f.Set("invalid_all", e.invalid_all);
    f.Set("pixels_nonocc", e.pixels_nonocc);
    f.Set("pixels_all", e.pixels_all);
    f.Set("seconds_per_frame", seconds_per_frame);
    f.Set("width_px", left.cols);
    f.Set("height_px", left.rows);
    f.Set("nonocc_mask", mask_text);
    f.Set("ground_truth_max_disparity_px", gt_max);
    f.Set("ground_truth_beyond_range", beyond_fraction);
    PutConfig(f, config, cn);
    f.WriteJson(options.json);
  }
  return kExitOk;
}

}  // namespace vsfix::apps
