// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/apriltag/eval.h"

#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <vector>

#include "vsfix/core/error.h"
#include "vsfix/core/transform.h"
#include "vsfix/perception/apriltag.h"
#include "vsfix/perception/undistort.h"

namespace vsfix::studies {
namespace {

using perception::TagDetection;

// One ground-truth tag of one frame.
struct TagTruth {
  std::string object;
  TagKey key;
  double size_m = 0.0;
  core::Isometry3d X_CT;
  std::optional<std::array<Eigen::Vector2d, 4>> corners_px;
};

void Add(TagErrors& e, const std::optional<double>& corner_px, double projection_px,
         double translation_m, double rotation_rad) {
  ++e.found;
  if (corner_px) e.corner_px.Add(*corner_px);
  e.projection_px.Add(projection_px);
  e.translation_m.Add(translation_m);
  e.rotation_rad.Add(rotation_rad);
}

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

}  // namespace

AprilTagEvaluation EvaluateAprilTags(const datasets::Dataset& dataset, const std::string& yaml,
                                     const std::string& where) {
  const datasets::DatasetInfo& info = dataset.info();
  if (info.cameras.empty()) {
    throw core::InputError(yaml +
                           ": cameras: [] (a recording without images); the AprilTag "
                           "evaluation needs a camera and its frames");
  }
  const datasets::CameraInfo& camera = info.cameras.front();
  const Eigen::Matrix3d K = camera.K;
  // A declared lens: each image is undistorted once onto the pinhole camera with the same K, on
  // which both detectors and the pose run; the true corners are moved the same way.
  perception::ImageUndistorter undistort(K, camera.distortion, camera.width_px, camera.height_px,
                                         yaml + ": cameras[0].distortion");

  std::map<std::string, const datasets::ObjectInfo*> objects;
  for (const auto& o : info.objects) objects[o.name] = &o;

  // Ground truth in the camera's frame, grouped by stamp.
  std::map<std::int64_t, std::vector<TagTruth>> truth_at;
  for (const auto& g : dataset.ground_truth()) {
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
  for (const auto& k : dataset.keypoints()) {
    if (k.camera != camera.name || k.index < 0 || k.index > 3) continue;
    auto it = truth_at.find(k.stamp.ns);
    if (it == truth_at.end()) continue;
    for (auto& t : it->second) {
      if (t.object != k.object) continue;
      if (!t.corners_px) t.corners_px.emplace();
      (*t.corners_px)[static_cast<std::size_t>(k.index)] =
          undistort.UndistortPoint(Eigen::Vector2d(k.u_px, k.v_px));
    }
  }

  std::map<std::string, std::unique_ptr<perception::AprilTagDetector>> detectors;
  AprilTagEvaluation out;
  std::map<TagKey, TagResults>& results = out.tags;
  for (std::size_t i = 0; i < dataset.frames().size(); ++i) {
    const auto truth_it = truth_at.find(dataset.frames()[i].stamp.ns);
    if (truth_it == truth_at.end()) continue;
    const core::ImageFrame frame = dataset.LoadFrame(i);
    const cv::Mat& image = undistort.Apply(frame.left);
    std::set<std::string> families;
    for (const auto& t : truth_it->second) families.insert(t.key.family);
    for (const auto& family : families) {
      auto& detector = detectors[family];
      if (!detector) {
        perception::AprilTagDetectorConfig config;
        config.family = family;
        config.refine_corners = true;  // both corners are kept: the library's and ours
        detector = std::make_unique<perception::AprilTagDetector>(config);
      }
      const std::vector<TagDetection> ours = detector->Detect(image);
      const bool visp_available = perception::VispDetectsFamily(family);
      // ViSP's pose scales with the tag size (pinhole): run it once for a unit size and scale the
      // translation by each tag's size, since the tags of one image may differ in size.
      std::vector<perception::VispTagDetection> visp;
      if (visp_available) visp = perception::DetectTagsWithVisp(image, family, 1.0, K);
      std::vector<TagDetection> visp_detections;
      for (const auto& v : visp) visp_detections.push_back(v.detection);

      for (const auto& t : truth_it->second) {
        if (t.key.family != family) continue;
        TagResults& r = results[t.key];
        r.visp_available = visp_available;
        ++r.ours.expected;
        const auto projected = perception::ProjectTagCorners(t.X_CT, K, t.size_m);
        auto add = [&](TagErrors& e, const std::array<Eigen::Vector2d, 4>& corners_px) {
          const perception::TagPose pose = perception::EstimateTagPose(corners_px, K, t.size_m);
          if (pose.status == perception::TagPoseStatus::kDegenerate) return;
          Add(e,
              t.corners_px
                  ? std::optional<double>(perception::NearestCornerRmsPx(corners_px, *t.corners_px))
                  : std::nullopt,
              perception::NearestCornerRmsPx(corners_px, projected),
              core::TranslationDistance(pose.X_CT, t.X_CT),
              core::RotationDistance(pose.X_CT, t.X_CT));
        };
        ++r.refined.expected;
        if (const TagDetection* d = FindById(ours, t.key.id, t)) {
          add(r.ours, d->library_corners_px);
          add(r.refined, d->corners_px);
          if (!d->corners_refined) ++r.refine_refused;
        }
        if (!visp_available) continue;
        ++r.visp.expected;
        if (const TagDetection* d = FindById(visp_detections, t.key.id, t)) {
          core::Isometry3d X_CT = visp[static_cast<std::size_t>(d - visp_detections.data())].X_CT;
          X_CT.translation() *= t.size_m;
          Add(r.visp,
              t.corners_px ? std::optional<double>(
                                 perception::NearestCornerRmsPx(d->corners_px, *t.corners_px))
                           : std::nullopt,
              perception::NearestCornerRmsPx(d->corners_px, projected),
              core::TranslationDistance(X_CT, t.X_CT), core::RotationDistance(X_CT, t.X_CT));
        }
      }
    }
  }

  return out;
}

}  // namespace vsfix::studies
