// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix eval apriltag`: our AprilTag detection + pose against ground truth, with ViSP's detector
// run on the same images as the reference.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "dataset_source.h"
#include "vsfix/core/error.h"
#include "vsfix/core/report.h"
#include "vsfix/core/transform.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/visp_apriltag.h"
#include "vsfix/perception/apriltag.h"
#include "vsfix/studies/apriltag/eval.h"

namespace vsfix::apps {

using namespace vsfix::studies;

namespace {

namespace fs = std::filesystem;
using perception::TagDetection;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / M_PI;

std::string Cell(double v, int precision) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream s;
  s << std::fixed << std::setprecision(precision) << v;
  return s.str();
}

// RMS of a figure, NaN (printed "-", JSON null) where nothing was measured.
double Rms(const ErrorStats& s) { return s.count ? s.Rms() : kNaN; }

void SetSums(core::Figures& f, const std::string& prefix, const TagErrors& s) {
  f.Set(prefix + "corner_rms_px", Rms(s.corner_px));
  f.Set(prefix + "translation_error_m", Rms(s.translation_m));
  f.Set(prefix + "rotation_error_rad", Rms(s.rotation_rad));
  f.Set(prefix + "found", s.found);
  f.Set(prefix + "expected", s.expected);
}

void SetSummary(core::Figures& f, const std::string& prefix, const TagErrors& s) {
  f.Set(prefix + "corner_rms_px", Rms(s.corner_px));
  f.Set(prefix + "projection_rms_px", Rms(s.projection_px));
  f.Set(prefix + "translation_rms_m", Rms(s.translation_m));
  f.Set(prefix + "rotation_rms_rad", Rms(s.rotation_rad));
  f.Set(prefix + "tags_found", s.found);
  f.Set(prefix + "tags_expected", s.expected);
}

void PrintSummary(const std::string& who, const TagErrors& s) {
  std::cout << who << ": " << s.found << "/" << s.expected << " tags found; corner RMS "
            << Cell(Rms(s.corner_px), 4) << " px, translation RMS "
            << Cell(1e3 * Rms(s.translation_m), 3) << " mm, rotation RMS "
            << Cell(Rms(s.rotation_rad) * kRadToDeg, 4) << " deg\n";
}

int EvaluateDataset(const EvalAprilTagOptions& options) {
  const OpenedDataset opened = OpenDatasetOrVispBenchmark(options.dataset);
  const std::unique_ptr<datasets::Dataset>& dataset = opened.dataset;
  const std::string& where = opened.where;
  const std::string yaml =
      (options.dataset.empty() ? std::string("benchmark") : options.dataset) + "/dataset.yaml";
  const AprilTagEvaluation evaluation = EvaluateAprilTags(*dataset, yaml, where);
  const auto& results = evaluation.tags;

  std::cout << "dataset " << where << "\n";
  std::printf("%-17s %3s | %10s %9s %9s | %10s %9s %9s\n", "family", "id", "ours px", "t mm",
              "rot deg", "visp px", "t mm", "rot deg");
  TagErrors ours_all, visp_all, ours_on_visp_families, refined_all, refined_on_visp_families;
  std::map<std::string, std::pair<TagErrors, TagErrors>> per_family;
  std::map<std::string, TagErrors> refined_per_family;
  int refused = 0;
  std::set<std::string> without_visp;
  core::Figures f;
  for (const auto& [key, r] : results) {
    std::printf(
        "%-17s %3d | %10s %9s %9s | %10s %9s %9s\n", key.family.c_str(), key.id,
        Cell(Rms(r.ours.corner_px), 4).c_str(), Cell(1e3 * Rms(r.ours.translation_m), 3).c_str(),
        Cell(Rms(r.ours.rotation_rad) * kRadToDeg, 4).c_str(),
        Cell(Rms(r.visp.corner_px), 4).c_str(), Cell(1e3 * Rms(r.visp.translation_m), 3).c_str(),
        Cell(Rms(r.visp.rotation_rad) * kRadToDeg, 4).c_str());
    const std::string tag = key.family + "." + std::to_string(key.id) + ".";
    SetSums(f, "tags." + tag, r.ours);
    ours_all.Merge(r.ours);
    refined_all.Merge(r.refined);
    refused += r.refine_refused;
    per_family[key.family].first.Merge(r.ours);
    refined_per_family[key.family].Merge(r.refined);
    if (r.visp_available) {
      refined_on_visp_families.Merge(r.refined);
      SetSums(f, "visp.tags." + tag, r.visp);
      visp_all.Merge(r.visp);
      ours_on_visp_families.Merge(r.ours);
      per_family[key.family].second.Merge(r.visp);
    } else {
      without_visp.insert(key.family);
    }
  }
  // Corners against the projection of the true pose (the dataset's corners may be a detector's,
  // as ViSP's benchmark's are the library's) and the pose, per family: the library's corners,
  // ours refined by the edge fit (refine_corners), ViSP's.
  std::printf("\n%-17s | %9s %9s %9s | %8s %8s %8s | %8s %8s %8s\n", "vs projection", "lib px",
              "refined", "visp px", "lib mm", "refined", "visp mm", "lib deg", "refined",
              "visp deg");
  for (const auto& [family, sums] : per_family) {
    SetSummary(f, "families." + family + ".", sums.first);
    SetSummary(f, "refined.families." + family + ".", refined_per_family[family]);
    if (!without_visp.count(family)) SetSummary(f, "visp.families." + family + ".", sums.second);
    const TagErrors& lib = sums.first;
    const TagErrors& ref = refined_per_family[family];
    const TagErrors none;
    const TagErrors& visp = without_visp.count(family) ? none : sums.second;
    std::printf("%-17s | %9s %9s %9s | %8s %8s %8s | %8s %8s %8s\n", family.c_str(),
                Cell(Rms(lib.projection_px), 4).c_str(), Cell(Rms(ref.projection_px), 4).c_str(),
                Cell(Rms(visp.projection_px), 4).c_str(),
                Cell(1e3 * Rms(lib.translation_m), 3).c_str(),
                Cell(1e3 * Rms(ref.translation_m), 3).c_str(),
                Cell(1e3 * Rms(visp.translation_m), 3).c_str(),
                Cell(Rms(lib.rotation_rad) * kRadToDeg, 4).c_str(),
                Cell(Rms(ref.rotation_rad) * kRadToDeg, 4).c_str(),
                Cell(Rms(visp.rotation_rad) * kRadToDeg, 4).c_str());
  }
  std::cout << "refined corners: " << refined_all.found - refused << "/" << refined_all.found
            << " detections refined (" << refused << " refused, the library's corners kept)\n";
  PrintSummary("ours (all families)", ours_all);
  PrintSummary("ours (families ViSP detects)", ours_on_visp_families);
  PrintSummary("ours refined (all families)", refined_all);
  PrintSummary("ours refined (families ViSP detects)", refined_on_visp_families);
  PrintSummary("visp", visp_all);
  if (!without_visp.empty()) {
    std::cout << "ViSP reference not available for:";
    for (const auto& family : without_visp) std::cout << " " << family;
    std::cout << " (the installed ViSP is built without its big AprilTag families)\n";
  }
  SetSummary(f, "summary.", ours_all);
  SetSummary(f, "summary.visp_families.", ours_on_visp_families);
  SetSummary(f, "visp.summary.", visp_all);
  SetSummary(f, "refined.summary.", refined_all);
  SetSummary(f, "refined.summary.visp_families.", refined_on_visp_families);
  f.Set("refined.refused", refused);
  f.Set("visp.unavailable_families",
        std::vector<std::string>(without_visp.begin(), without_visp.end()));
  if (!options.json.empty()) f.WriteJson(options.json);
  return ours_all.found == ours_all.expected ? kExitOk : kExitFailed;
}

int EvaluateImage(const EvalAprilTagOptions& options) {
  if (!options.dataset.empty()) {
    throw core::InputError("eval apriltag: give either DATASET or --image, not both");
  }
  perception::AprilTagDetectorConfig config;
  config.family = options.family;
  config.Validate();
  auto require_positive = [](const char* flag, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      std::ostringstream msg;
      msg << "eval apriltag: " << flag << " must be > 0, got " << v;
      throw core::InputError(msg.str());
    }
  };
  require_positive("--fx", options.fx);
  require_positive("--fy", options.fy);
  require_positive("--tag-size", options.tag_size_m);
  std::error_code ec;
  if (!fs::is_regular_file(options.image, ec)) {
    throw core::InputError(options.image + ": no such image file");
  }
  const cv::Mat gray = cv::imread(options.image, cv::IMREAD_GRAYSCALE);
  if (gray.empty()) throw core::InputError(options.image + ": not a readable image");
  Eigen::Matrix3d K;
  K << options.fx, 0.0, options.cx, 0.0, options.fy, options.cy, 0.0, 0.0, 1.0;

  const perception::AprilTagDetector detector(config);
  const auto ours = detector.Detect(gray);
  const bool visp_available = perception::VispDetectsFamily(options.family);
  std::vector<perception::VispTagDetection> visp;
  if (visp_available) {
    visp = perception::DetectTagsWithVisp(gray, options.family, options.tag_size_m, K);
  }

  std::cout << options.image << ": " << ours.size() << " " << options.family << " tags (ViSP: "
            << (visp_available ? std::to_string(visp.size()) : std::string("n/a")) << ")\n";
  std::printf("%4s | %8s %8s %8s %9s | %12s %12s %12s\n", "id", "x m", "y m", "z m", "reproj px",
              "visp-ours px", "visp-ours mm", "visp-ours deg");
  core::Figures f;
  f.Set("image", options.image);
  f.Set("family", options.family);
  f.Set("tags_found", ours.size());
  std::map<int, int> seen;
  for (const auto& d : ours) {
    const perception::TagPose pose =
        perception::EstimateTagPose(d.corners_px, K, options.tag_size_m);
    const perception::VispTagDetection* match = nullptr;
    double match_px = std::numeric_limits<double>::infinity();
    for (const auto& v : visp) {
      if (v.detection.id != d.id) continue;
      const double px = perception::NearestCornerRmsPx(v.detection.corners_px, d.corners_px);
      if (px < match_px) {
        match_px = px;
        match = &v;
      }
    }
    const double dt = match ? core::TranslationDistance(match->X_CT, pose.X_CT) : kNaN;
    const double dr = match ? core::RotationDistance(match->X_CT, pose.X_CT) : kNaN;
    const Eigen::Vector3d t = pose.X_CT.translation();
    std::printf("%4d | %8.4f %8.4f %8.4f %9.4f | %12s %12s %12s\n", d.id, t.x(), t.y(), t.z(),
                pose.reprojection_rms_px, Cell(match ? match_px : kNaN, 4).c_str(),
                Cell(1e3 * dt, 3).c_str(), Cell(dr * kRadToDeg, 4).c_str());
    // A repeated id gets a suffix: tags.<id>, tags.<id>_1, ...
    const int n = seen[d.id]++;
    std::string key = "tags." + std::to_string(d.id);
    if (n > 0) key.append("_").append(std::to_string(n));
    key.append(".");
    const auto xyzq = core::XyzQuatFromPose(pose.X_CT);
    f.Set(key + "X_CT", std::vector<double>(xyzq.begin(), xyzq.end()));
    f.Set(key + "reprojection_rms_px", pose.reprojection_rms_px);
    f.Set(key + "decision_margin", d.decision_margin);
    f.Set(key + "visp.corner_difference_px", match ? match_px : kNaN);
    f.Set(key + "visp.translation_difference_m", dt);
    f.Set(key + "visp.rotation_difference_rad", dr);
  }
  if (!options.json.empty()) f.WriteJson(options.json);
  return kExitOk;
}

}  // namespace

int RunEvalAprilTag(const EvalAprilTagOptions& options) {
  if (!options.image.empty()) return EvaluateImage(options);
  return EvaluateDataset(options);
}

}  // namespace vsfix::apps
