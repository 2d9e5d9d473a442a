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

namespace vsfix::apps {
namespace {

namespace fs = std::filesystem;
using perception::TagDetection;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / M_PI;

// Squared errors of one tag (or of a group of tags) accumulated over the frames it appears in.
struct ErrorSums {
  int expected = 0;  // ground-truth appearances
  int found = 0;     // appearances detected (with a pose)
  int corner_count = 0;
  double corner_sq = 0.0;
  double translation_sq = 0.0;
  double rotation_sq = 0.0;

  void Add(double corner_px, double translation_m, double rotation_rad) {
    ++found;
    if (std::isfinite(corner_px)) {
      corner_sq += corner_px * corner_px;
      ++corner_count;
    }
    translation_sq += translation_m * translation_m;
    rotation_sq += rotation_rad * rotation_rad;
  }
  void Merge(const ErrorSums& o) {
    expected += o.expected;
    found += o.found;
    corner_count += o.corner_count;
    corner_sq += o.corner_sq;
    translation_sq += o.translation_sq;
    rotation_sq += o.rotation_sq;
  }
  double CornerRmsPx() const { return corner_count ? std::sqrt(corner_sq / corner_count) : kNaN; }
  double TranslationRmsM() const { return found ? std::sqrt(translation_sq / found) : kNaN; }
  double RotationRmsRad() const { return found ? std::sqrt(rotation_sq / found) : kNaN; }
};

struct TagKey {
  std::string family;
  int id = 0;
  bool operator<(const TagKey& o) const {
    return family != o.family ? family < o.family : id < o.id;
  }
};

struct TagResults {
  ErrorSums ours;
  ErrorSums visp;
  bool visp_available = true;  // the installed ViSP detects this family
};

// One ground-truth tag of one frame.
struct TagTruth {
  std::string object;
  TagKey key;
  double size_m = 0.0;
  core::Isometry3d X_CT;
  std::optional<std::array<Eigen::Vector2d, 4>> corners_px;
};

const TagDetection* FindById(const std::vector<TagDetection>& found, int id,
                             const TagTruth& truth) {
  // Several detections of one id (a repeated tag): take the one nearest to the true corners, or
  // to the projection of the true pose.
  const TagDetection* best = nullptr;
  double best_d = std::numeric_limits<double>::infinity();
  for (const auto& d : found) {
    if (d.id != id) continue;
    const double dist =
        truth.corners_px ? perception::NearestCornerRmsPx(d.corners_px, *truth.corners_px) : 0.0;
    if (dist < best_d) {
      best_d = dist;
      best = &d;
    }
  }
  return best;
}

std::string Cell(double v, int precision) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream s;
  s << std::fixed << std::setprecision(precision) << v;
  return s.str();
}

void SetSums(core::Figures& f, const std::string& prefix, const ErrorSums& s) {
  f.Set(prefix + "corner_rms_px", s.CornerRmsPx());
  f.Set(prefix + "translation_error_m", s.TranslationRmsM());
  f.Set(prefix + "rotation_error_rad", s.RotationRmsRad());
  f.Set(prefix + "found", s.found);
  f.Set(prefix + "expected", s.expected);
}

void SetSummary(core::Figures& f, const std::string& prefix, const ErrorSums& s) {
  f.Set(prefix + "corner_rms_px", s.CornerRmsPx());
  f.Set(prefix + "translation_rms_m", s.TranslationRmsM());
  f.Set(prefix + "rotation_rms_rad", s.RotationRmsRad());
  f.Set(prefix + "tags_found", s.found);
  f.Set(prefix + "tags_expected", s.expected);
}

void PrintSummary(const std::string& who, const ErrorSums& s) {
  std::cout << who << ": " << s.found << "/" << s.expected << " tags found; corner RMS "
            << Cell(s.CornerRmsPx(), 4) << " px, translation RMS "
            << Cell(1e3 * s.TranslationRmsM(), 3) << " mm, rotation RMS "
            << Cell(s.RotationRmsRad() * kRadToDeg, 4) << " deg\n";
}

// TagKey of a ground-truth object: `<family>/<id>`, the id from params `id` when present.
TagKey ParseObject(const datasets::ObjectInfo& object, const std::string& where) {
  const auto slash = object.name.find('/');
  if (slash == std::string::npos || slash == 0) {
    throw core::InputError(where + ": object '" + object.name +
                           "' is not named <family>/<id> (e.g. tag36h11/0)");
  }
  TagKey key;
  key.family = object.name.substr(0, slash);
  try {
    perception::AprilTagDetectorConfig config;
    config.family = key.family;
    config.Validate();
  } catch (const core::InputError& e) {
    throw core::InputError(where + ": object '" + object.name + "': " + e.what());
  }
  const auto id = object.params.find("id");
  if (id != object.params.end()) {
    key.id = static_cast<int>(std::lround(id->second));
  } else {
    try {
      std::size_t used = 0;
      key.id = std::stoi(object.name.substr(slash + 1), &used);
      if (used != object.name.size() - slash - 1) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
      throw core::InputError(where + ": object '" + object.name +
                             "' has no params.id and its name does not end in an integer id");
    }
  }
  return key;
}

int EvaluateDataset(const EvalAprilTagOptions& options) {
  const OpenedDataset opened = OpenDatasetOrVispBenchmark(options.dataset);
  const std::unique_ptr<datasets::Dataset>& dataset = opened.dataset;
  const std::string& where = opened.where;
  const std::string yaml =
      (options.dataset.empty() ? std::string("benchmark") : options.dataset) + "/dataset.yaml";
  const datasets::DatasetInfo& info = dataset->info();
  const datasets::CameraInfo& camera = info.cameras.at(0);
  for (double k : camera.distortion) {
    if (k != 0.0) {
      throw core::InputError(yaml + ": camera '" + camera.name +
                             "' has lens distortion; eval apriltag needs undistorted images");
    }
  }
  const Eigen::Matrix3d K = camera.K;

  std::map<std::string, const datasets::ObjectInfo*> objects;
  for (const auto& o : info.objects) objects[o.name] = &o;

  // Ground truth in the camera's frame, grouped by stamp.
  std::map<std::int64_t, std::vector<TagTruth>> truth_at;
  for (const auto& g : dataset->ground_truth()) {
    if (g.frame != camera.name) continue;
    const datasets::ObjectInfo& object = *objects.at(g.object);
    TagTruth t;
    t.object = g.object;
    t.key = ParseObject(object, yaml);
    const auto size = object.params.find("size_m");
    if (size == object.params.end() || !(size->second > 0.0)) {
      throw core::InputError(yaml + ": object '" + object.name +
                             "' needs params.size_m > 0 (the tag's border edge, m)");
    }
    t.size_m = size->second;
    t.X_CT = g.X_FO;
    truth_at[g.stamp.ns].push_back(t);
  }
  if (truth_at.empty()) {
    throw core::InputError(where +
                           ": no ground truth to evaluate against (ground_truth.csv with "
                           "tag poses in frame '" +
                           camera.name + "')");
  }
  for (const auto& k : dataset->keypoints()) {
    if (k.camera != camera.name || k.index < 0 || k.index > 3) continue;
    auto it = truth_at.find(k.stamp.ns);
    if (it == truth_at.end()) continue;
    for (auto& t : it->second) {
      if (t.object != k.object) continue;
      if (!t.corners_px) t.corners_px.emplace();
      (*t.corners_px)[static_cast<std::size_t>(k.index)] = Eigen::Vector2d(k.u_px, k.v_px);
    }
  }

  std::map<std::string, std::unique_ptr<perception::AprilTagDetector>> detectors;
  std::map<TagKey, TagResults> results;
  for (std::size_t i = 0; i < dataset->frames().size(); ++i) {
    const auto truth_it = truth_at.find(dataset->frames()[i].stamp.ns);
    if (truth_it == truth_at.end()) continue;
    const core::ImageFrame frame = dataset->LoadFrame(i);
    std::set<std::string> families;
    for (const auto& t : truth_it->second) families.insert(t.key.family);
    for (const auto& family : families) {
      auto& detector = detectors[family];
      if (!detector) {
        perception::AprilTagDetectorConfig config;
        config.family = family;
        detector = std::make_unique<perception::AprilTagDetector>(config);
      }
      const std::vector<TagDetection> ours = detector->Detect(frame.left);
      const bool visp_available = perception::VispDetectsFamily(family);
      // ViSP's pose scales with the tag size (pinhole): run it once for a unit size and scale the
      // translation by each tag's size, since the tags of one image may differ in size.
      std::vector<perception::VispTagDetection> visp;
      if (visp_available) visp = perception::DetectTagsWithVisp(frame.left, family, 1.0, K);
      std::vector<TagDetection> visp_detections;
      for (const auto& v : visp) visp_detections.push_back(v.detection);

      for (const auto& t : truth_it->second) {
        if (t.key.family != family) continue;
        TagResults& r = results[t.key];
        r.visp_available = visp_available;
        ++r.ours.expected;
        if (const TagDetection* d = FindById(ours, t.key.id, t)) {
          const perception::TagPose pose = perception::EstimateTagPose(d->corners_px, K, t.size_m);
          if (pose.status != perception::TagPoseStatus::kDegenerate) {
            r.ours.Add(
                t.corners_px ? perception::NearestCornerRmsPx(d->corners_px, *t.corners_px) : kNaN,
                core::TranslationDistance(pose.X_CT, t.X_CT),
                core::RotationDistance(pose.X_CT, t.X_CT));
          }
        }
        if (!visp_available) continue;
        ++r.visp.expected;
        if (const TagDetection* d = FindById(visp_detections, t.key.id, t)) {
          core::Isometry3d X_CT = visp[static_cast<std::size_t>(d - visp_detections.data())].X_CT;
          X_CT.translation() *= t.size_m;
          r.visp.Add(
              t.corners_px ? perception::NearestCornerRmsPx(d->corners_px, *t.corners_px) : kNaN,
              core::TranslationDistance(X_CT, t.X_CT), core::RotationDistance(X_CT, t.X_CT));
        }
      }
    }
  }

  std::cout << "dataset " << where << "\n";
  std::printf("%-17s %3s | %10s %9s %9s | %10s %9s %9s\n", "family", "id", "ours px", "t mm",
              "rot deg", "visp px", "t mm", "rot deg");
  ErrorSums ours_all, visp_all, ours_on_visp_families;
  std::map<std::string, std::pair<ErrorSums, ErrorSums>> per_family;
  std::set<std::string> without_visp;
  core::Figures f;
  for (const auto& [key, r] : results) {
    std::printf(
        "%-17s %3d | %10s %9s %9s | %10s %9s %9s\n", key.family.c_str(), key.id,
        Cell(r.ours.CornerRmsPx(), 4).c_str(), Cell(1e3 * r.ours.TranslationRmsM(), 3).c_str(),
        Cell(r.ours.RotationRmsRad() * kRadToDeg, 4).c_str(), Cell(r.visp.CornerRmsPx(), 4).c_str(),
        Cell(1e3 * r.visp.TranslationRmsM(), 3).c_str(),
        Cell(r.visp.RotationRmsRad() * kRadToDeg, 4).c_str());
    const std::string tag = key.family + "." + std::to_string(key.id) + ".";
    SetSums(f, "tags." + tag, r.ours);
    ours_all.Merge(r.ours);
    per_family[key.family].first.Merge(r.ours);
    if (r.visp_available) {
      SetSums(f, "visp.tags." + tag, r.visp);
      visp_all.Merge(r.visp);
      ours_on_visp_families.Merge(r.ours);
      per_family[key.family].second.Merge(r.visp);
    } else {
      without_visp.insert(key.family);
    }
  }
  for (const auto& [family, sums] : per_family) {
    SetSummary(f, "families." + family + ".", sums.first);
    if (!without_visp.count(family)) SetSummary(f, "visp.families." + family + ".", sums.second);
  }
  PrintSummary("ours (all families)", ours_all);
  PrintSummary("ours (families ViSP detects)", ours_on_visp_families);
  PrintSummary("visp", visp_all);
  if (!without_visp.empty()) {
    std::cout << "ViSP reference not available for:";
    for (const auto& family : without_visp) std::cout << " " << family;
    std::cout << " (the installed ViSP is built without its big AprilTag families)\n";
  }
  SetSummary(f, "summary.", ours_all);
  SetSummary(f, "summary.visp_families.", ours_on_visp_families);
  SetSummary(f, "visp.summary.", visp_all);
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
