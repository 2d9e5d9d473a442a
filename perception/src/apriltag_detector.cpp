// SPDX-License-Identifier: GPL-2.0-or-later
// AprilTagDetector over the AprilTag 3 library, and the family table shared with the ViSP wrapper.
#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagCircle21h7.h>
#include <apriltag/tagCircle49h12.h>
#include <apriltag/tagCustom48h12.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "apriltag_internal.h"
#include "vsfix/core/error.h"
#include "vsfix/perception/apriltag.h"

namespace vsfix::perception {
namespace internal {

namespace {

struct FamilyEntry {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

constexpr std::array<FamilyEntry, 8> kFamilyTable = {{
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
    {"tagCircle49h12", tagCircle49h12_create, tagCircle49h12_destroy},
    {"tagCustom48h12", tagCustom48h12_create, tagCustom48h12_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
    {"tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy},
}};

const FamilyEntry* FindFamily(const std::string& name) {
  for (const auto& f : kFamilyTable) {
    if (name == f.name) return &f;
  }
  return nullptr;
}

}  // namespace

void RequireSupportedFamily(const std::string& family) {
  if (FindFamily(family) != nullptr) return;
  std::ostringstream msg;
  msg << "apriltag.family '" << family << "' is not supported; expected one of ";
  const auto& names = SupportedAprilTagFamilies();
  for (std::size_t i = 0; i < names.size(); ++i) msg << (i ? ", " : "") << names[i];
  throw core::InputError(msg.str());
}

cv::Mat RequireGray(const cv::Mat& image) {
  if (image.empty()) throw std::invalid_argument("AprilTag detection: empty image");
  if (image.type() == CV_8UC1) return image;
  if (image.type() == CV_8UC3) {
    cv::Mat gray;
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
    return gray;
  }
  throw std::invalid_argument("AprilTag detection: expected an 8-bit gray or BGR image, got type " +
                              std::to_string(image.type()));
}

}  // namespace internal

const std::vector<std::string>& SupportedAprilTagFamilies() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& f : internal::kFamilyTable) out.emplace_back(f.name);
    return out;
  }();
  return names;
}

int DefaultMaxHamming(const std::string& family) {
  internal::RequireSupportedFamily(family);
  // The library's quick-decode table holds 3 * ncodes * (1 + nbits + nbits (nbits - 1)) entries of
  // 16 bytes for 2 corrected bits: 6 GB for tagStandard52h13 (48714 codes), so correct 1 bit there.
  return (family == "tagCustom48h12" || family == "tagCircle49h12" || family == "tagStandard52h13")
             ? 1
             : 2;
}

void AprilTagDetectorConfig::Validate() const {
  internal::RequireSupportedFamily(family);
  auto fail = [](const std::string& field, const std::string& expected, double got) {
    std::ostringstream msg;
    msg << "apriltag." << field << " must be " << expected << ", got " << got;
    throw core::InputError(msg.str());
  };
  if (!(quad_decimate >= 1.0) || !std::isfinite(quad_decimate)) {
    fail("quad_decimate", ">= 1", quad_decimate);
  }
  if (!std::isfinite(quad_sigma)) fail("quad_sigma", "finite", quad_sigma);
  if (!(decode_sharpening >= 0.0) || !std::isfinite(decode_sharpening)) {
    fail("decode_sharpening", ">= 0", decode_sharpening);
  }
  if (nthreads < 1) fail("nthreads", ">= 1", nthreads);
  if (max_hamming < -1 || max_hamming > 3) {
    fail("max_hamming", "-1 (family default) or 0-3", max_hamming);
  }
  if (!(refine_max_shift_px > 0.0) || !std::isfinite(refine_max_shift_px)) {
    fail("refine_max_shift_px", "> 0", refine_max_shift_px);
  }
}

struct AprilTagDetector::Impl {
  const internal::FamilyEntry* entry = nullptr;
  apriltag_family_t* family = nullptr;
  apriltag_detector_t* detector = nullptr;

  ~Impl() {
    if (detector != nullptr) apriltag_detector_destroy(detector);
    if (family != nullptr) entry->destroy(family);
  }
};

AprilTagDetector::AprilTagDetector(const AprilTagDetectorConfig& config)
    : config_(config), impl_(std::make_unique<Impl>()) {
  config_.Validate();
  if (config_.max_hamming < 0) config_.max_hamming = DefaultMaxHamming(config_.family);
  impl_->entry = internal::FindFamily(config_.family);
  impl_->family = impl_->entry->create();
  impl_->detector = apriltag_detector_create();
  apriltag_detector_add_family_bits(impl_->detector, impl_->family, config_.max_hamming);
  impl_->detector->quad_decimate = static_cast<float>(config_.quad_decimate);
  impl_->detector->quad_sigma = static_cast<float>(config_.quad_sigma);
  impl_->detector->refine_edges = config_.refine_edges;
  impl_->detector->decode_sharpening = config_.decode_sharpening;
  impl_->detector->nthreads = config_.nthreads;
}

AprilTagDetector::~AprilTagDetector() = default;

std::vector<TagDetection> AprilTagDetector::Detect(const cv::Mat& image) const {
  if (internal::TooSmallForTags(image)) {
    if (!image.empty()) internal::RequireGray(image);  // a wrong type is still an error
    return {};
  }
  const cv::Mat gray = internal::RequireGray(image);
  // The library reads rows through `stride` and never writes the input.
  image_u8_t im{gray.cols, gray.rows, static_cast<int32_t>(gray.step[0]),
                const_cast<uint8_t*>(gray.ptr<uint8_t>())};
  zarray_t* found = apriltag_detector_detect(impl_->detector, &im);
  std::vector<TagDetection> out;
  out.reserve(static_cast<std::size_t>(zarray_size(found)));
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* det = nullptr;
    zarray_get(found, i, &det);
    TagDetection d;
    d.id = det->id;
    d.hamming = det->hamming;
    d.decision_margin = det->decision_margin;
    for (int k = 0; k < 4; ++k) d.corners_px[k] = Eigen::Vector2d(det->p[k][0], det->p[k][1]);
    d.library_corners_px = d.corners_px;
    if (config_.refine_corners) {
      std::array<Eigen::Vector2d, 4> centred = d.corners_px;
      for (auto& c : centred) c -= Eigen::Vector2d(0.5, 0.5);
      const CornerRefinement r = RefineTagCorners(gray, centred, impl_->family->width_at_border,
                                                  config_.refine_max_shift_px);
      d.corners_refined = r.status == CornerRefinementStatus::kRefined;
      if (d.corners_refined) {
        for (int k = 0; k < 4; ++k) d.corners_px[k] = r.corners_px[k] + Eigen::Vector2d(0.5, 0.5);
      }
    }
    out.push_back(d);
  }
  apriltag_detections_destroy(found);
  return out;
}

}  // namespace vsfix::perception
