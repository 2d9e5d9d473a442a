// SPDX-License-Identifier: GPL-2.0-or-later
// AprilTag accuracy against ground truth nobody on this project made: ViSP's rendered benchmark
// (true cMo and corners) and the AprilTag library's own detections on real photos.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "vsfix/core/transform.h"
#include "vsfix/datasets/visp_apriltag.h"
#include "vsfix/perception/apriltag.h"

namespace vsfix::perception {
namespace {

namespace fs = std::filesystem;

// ViSP's own test (testAprilTag.cpp) accepts these RMS translation errors per tag id (m; the RMS
// over the benchmark's families) and corners within 0.5 px.
constexpr std::array<double, 5> kVispTranslationTolM = {0.025, 0.09, 0.05, 0.13, 0.09};
constexpr double kCornerTolPx = 0.5;
// Ours may not be worse than ViSP's detector by more than this, per tag (the two fit the same
// library corners; measured differences are below 0.01 mm and 0.002 degree).
constexpr double kMarginM = 1e-4;
constexpr double kMarginRad = 0.01 * M_PI / 180.0;
// The AprilTag library's own test on its photos wants corners within 0.1 px. Its reference was
// made by a later library version than the installed 3.3: run directly (with the library's own
// JPEG decoder) 3.3 misses 0.1 px on one tag per photo, by up to 0.141 px, as our wrapper does.
// So: the same count, every tag within 0.15 px, and at most one tag per photo beyond 0.1 px.
constexpr double kPhotoCornerTolPx = 0.1;
constexpr double kPhotoCornerTolOutlierPx = 0.15;
constexpr int kPhotoOutliersPerImage = 1;

struct TagTruth {
  double size_m = 0.0;
  core::Isometry3d X_CT;
  std::array<Eigen::Vector2d, 4> corners_px{};
};

// The true poses (and sizes) of the tags of the frame at `stamp`, by id; `family` is set to theirs.
std::map<int, TagTruth> PosesAt(const datasets::Dataset& dataset, core::Stamp stamp,
                                const std::map<std::string, double>& size_of, std::string& family) {
  std::map<int, TagTruth> truth;
  for (const auto& g : dataset.ground_truth()) {
    if (g.stamp != stamp) continue;
    family = g.object.substr(0, g.object.find('/'));
    const int id = std::stoi(g.object.substr(g.object.find('/') + 1));
    truth[id].X_CT = g.X_FO;
    truth[id].size_m = size_of.at(g.object);
  }
  return truth;
}

// ViSP's benchmark read in place (skipped, saying why, when visp-images-data is absent).
class AprilTagBenchmark : public ::testing::Test {
 protected:
  void SetUp() override {
    const fs::path root = datasets::DefaultVispAprilTagBenchmarkRoot();
    if (!fs::exists(root / "AprilTag/benchmark/640x480")) {
      GTEST_SKIP() << root << "/AprilTag/benchmark/640x480 is absent (install visp-images-data)";
    }
    dataset = datasets::OpenVispAprilTagBenchmark(root);
    K = dataset->info().cameras[0].K;
    for (const auto& o : dataset->info().objects) size_of[o.name] = o.params.at("size_m");
  }
  std::unique_ptr<datasets::Dataset> dataset;
  Eigen::Matrix3d K;
  std::map<std::string, double> size_of;
};

TEST_F(AprilTagBenchmark, MatchesGroundTruthAndViSP) {
  std::printf("%-17s %2s | %9s %8s %8s %8s | %9s %8s %8s\n", "family", "id", "ours px", "proj px",
              "t mm", "rot deg", "visp px", "t mm", "rot deg");
  double sum_t_ours = 0.0, sum_t_visp = 0.0;
  int n = 0, n_visp = 0, frames_visp = 0;
  // Per id: ours over all families, ours and ViSP's over the families ViSP detects.
  std::array<double, 5> sum_t_ours_per_id{}, sum_t_ours_visp_families{}, sum_t_visp_per_id{};
  for (std::size_t f = 0; f < dataset->frames().size(); ++f) {
    const core::ImageFrame frame = dataset->LoadFrame(f);
    const core::Stamp stamp = dataset->frames()[f].stamp;
    std::string family;
    std::map<int, TagTruth> truth = PosesAt(*dataset, stamp, size_of, family);
    for (const auto& k : dataset->keypoints()) {
      if (k.stamp != stamp) continue;
      const int id = std::stoi(k.object.substr(k.object.find('/') + 1));
      truth[id].corners_px[k.index] = Eigen::Vector2d(k.u_px, k.v_px);
    }
    ASSERT_EQ(truth.size(), 5u) << family;

    AprilTagDetectorConfig config;
    config.family = family;
    const AprilTagDetector detector(config);
    const auto ours = detector.Detect(frame.left);
    EXPECT_EQ(ours.size(), 5u) << family << ": tags found";
    const bool with_visp = VispDetectsFamily(family);
    frames_visp += with_visp ? 1 : 0;
    std::map<int, VispTagDetection> visp;
    if (with_visp) {
      for (const auto& v : DetectTagsWithVisp(frame.left, family, 1.0, K)) {
        visp[v.detection.id] = v;
      }
    }

    for (const auto& [id, t] : truth) {
      const TagDetection* det = nullptr;
      for (const auto& d : ours) {
        if (d.id == id) det = &d;
      }
      ASSERT_NE(det, nullptr) << family << " id " << id << " not found";
      const double corner_px = NearestCornerRmsPx(det->corners_px, t.corners_px);
      // The pixel offset to the projection of the true pose (the keypoints are a detector's).
      const double projected_px =
          NearestCornerRmsPx(det->corners_px, ProjectTagCorners(t.X_CT, K, t.size_m));
      // Corner numbering must be the one of TagCornersInTag (the truth is in it too).
      for (int k = 0; k < 4; ++k) {
        EXPECT_LT((det->corners_px[k] - t.corners_px[k]).norm(), kCornerTolPx)
            << family << " id " << id << " corner " << k;
      }
      const TagPose pose = EstimateTagPose(det->corners_px, K, t.size_m);
      ASSERT_EQ(pose.status, TagPoseStatus::kOk) << family << " id " << id;
      const double t_ours = core::TranslationDistance(pose.X_CT, t.X_CT);
      const double r_ours = core::RotationDistance(pose.X_CT, t.X_CT);
      EXPECT_LT(corner_px, kCornerTolPx) << family << " id " << id;
      sum_t_ours_per_id[id] += t_ours * t_ours;
      double visp_px = NAN, t_visp = NAN, r_visp = NAN;
      if (with_visp) {
        ASSERT_TRUE(visp.count(id)) << family << " id " << id << " not found by ViSP";
        // ViSP's pose for one size scales linearly with the size (pinhole): rescale the unit one.
        core::Isometry3d X_CT_visp = visp[id].X_CT;
        X_CT_visp.translation() *= t.size_m;
        visp_px = NearestCornerRmsPx(visp[id].detection.corners_px, t.corners_px);
        t_visp = core::TranslationDistance(X_CT_visp, t.X_CT);
        r_visp = core::RotationDistance(X_CT_visp, t.X_CT);
        EXPECT_LE(t_ours, t_visp + kMarginM) << family << " id " << id;
        EXPECT_LE(r_ours, r_visp + kMarginRad) << family << " id " << id;
        // Where ViSP's test runs (the families the installed ViSP detects), each tag alone is
        // within its id's threshold too.
        EXPECT_LT(t_ours, kVispTranslationTolM[id]) << family << " id " << id;
        sum_t_visp += t_visp * t_visp;
        sum_t_visp_per_id[id] += t_visp * t_visp;
        sum_t_ours_visp_families[id] += t_ours * t_ours;
        ++n_visp;
      }
      std::printf("%-17s %2d | %9.4f %8.4f %8.3f %8.4f | %9.4f %8.3f %8.4f\n", family.c_str(), id,
                  corner_px, projected_px, 1e3 * t_ours, r_ours * 180 / M_PI, visp_px, 1e3 * t_visp,
                  r_visp * 180 / M_PI);
      sum_t_ours += t_ours * t_ours;
      ++n;
    }
  }
  const double frames = static_cast<double>(dataset->frames().size());
  for (int id = 0; id < 5; ++id) {
    const double rms_ours = std::sqrt(sum_t_ours_per_id[id] / frames);
    std::printf(
        "id %d translation RMS: ours %.3f mm over the %d families (ViSP's test: < %.0f mm); "
        "over the %d families ViSP detects: ours %.3f mm, ViSP %.3f mm\n",
        id, 1e3 * rms_ours, static_cast<int>(frames), 1e3 * kVispTranslationTolM[id], frames_visp,
        1e3 * std::sqrt(sum_t_ours_visp_families[id] / frames_visp),
        1e3 * std::sqrt(sum_t_visp_per_id[id] / frames_visp));
    EXPECT_LT(rms_ours, kVispTranslationTolM[id]) << "id " << id;
  }
  std::printf("translation RMS: ours %.3f mm over %d tags, ViSP %.3f mm over %d tags\n",
              1e3 * std::sqrt(sum_t_ours / n), n, 1e3 * std::sqrt(sum_t_visp / n_visp), n_visp);
}

// Our edge-fit corners (RefineTagCorners through the detector's refine_corners) beside the
// library's, against the projection of the true pose, and the poses from both beside ViSP's.
// corners_<family>.txt are the library's own corners (identical to ours unrefined to 1e-3 px), so
// the exact reference is the projection of cMo. Measured (README): the fit moves the corners by
// 0.05-0.3 px, a little closer to the projection on 6 of 8 families; most of the error is common
// to both (a per-tag shift of up to 0.4 px that no corner method removes). The translation error
// drops below ViSP's on the 4 families it detects; rotation is mixed, so translation is asserted.
TEST_F(AprilTagBenchmark, RefinedCornersBeatViSPsTranslation) {
  // A refined corner may differ from the library's by the library's own error (ViSP's test
  // accepts 0.5 px) and must stay within ViSP's 0.5 px of the projection, plus the benchmark's
  // per-tag shift (0.4 px); the refined pose within the same relative depth error (1 %) of ViSP's.
  constexpr double kMaxShiftRmsPx = 0.5;
  constexpr double kProjectionTolPx = 0.9;
  constexpr double kPoseMarginM = 0.01;
  std::printf("%-17s | %9s %9s | %9s %9s %9s | %8s %8s %8s\n", "family", "lib px", "ours px",
              "lib mm", "ours mm", "visp mm", "lib deg", "ours deg", "visp deg");
  for (std::size_t f = 0; f < dataset->frames().size(); ++f) {
    const core::ImageFrame frame = dataset->LoadFrame(f);
    const core::Stamp stamp = dataset->frames()[f].stamp;
    std::string family;
    std::map<int, TagTruth> truth = PosesAt(*dataset, stamp, size_of, family);
    AprilTagDetectorConfig config;
    config.family = family;
    config.refine_corners = true;
    const AprilTagDetector detector(config);
    const auto ours = detector.Detect(frame.left);
    const bool with_visp = VispDetectsFamily(family);
    std::map<int, VispTagDetection> visp;
    if (with_visp) {
      for (const auto& v : DetectTagsWithVisp(frame.left, family, 1.0, K)) {
        visp[v.detection.id] = v;
      }
    }
    double lib_px = 0, ours_px = 0, lib_t = 0, ours_t = 0, visp_t = 0, lib_r = 0, ours_r = 0,
           visp_r = 0;
    int n = 0;
    for (const auto& [id, t] : truth) {
      const TagDetection* det = nullptr;
      for (const auto& d : ours) {
        if (d.id == id) det = &d;
      }
      ASSERT_NE(det, nullptr) << family << " id " << id << " not found";
      EXPECT_TRUE(det->corners_refined) << family << " id " << id;
      const auto projected = ProjectTagCorners(t.X_CT, K, t.size_m);
      const double shift = NearestCornerRmsPx(det->corners_px, det->library_corners_px);
      EXPECT_LT(shift, kMaxShiftRmsPx) << family << " id " << id;
      const double px = NearestCornerRmsPx(det->corners_px, projected);
      EXPECT_LT(px, kProjectionTolPx) << family << " id " << id;
      lib_px += std::pow(NearestCornerRmsPx(det->library_corners_px, projected), 2);
      ours_px += px * px;
      const TagPose lib = EstimateTagPose(det->library_corners_px, K, t.size_m);
      const TagPose pose = EstimateTagPose(det->corners_px, K, t.size_m);
      ASSERT_EQ(pose.status, TagPoseStatus::kOk) << family << " id " << id;
      lib_t += std::pow(core::TranslationDistance(lib.X_CT, t.X_CT), 2);
      ours_t += std::pow(core::TranslationDistance(pose.X_CT, t.X_CT), 2);
      lib_r += std::pow(core::RotationDistance(lib.X_CT, t.X_CT), 2);
      ours_r += std::pow(core::RotationDistance(pose.X_CT, t.X_CT), 2);
      if (with_visp) {
        core::Isometry3d X_CT_visp = visp.at(id).X_CT;
        X_CT_visp.translation() *= t.size_m;
        const double t_visp = core::TranslationDistance(X_CT_visp, t.X_CT);
        EXPECT_LT(core::TranslationDistance(pose.X_CT, t.X_CT), t_visp + kPoseMarginM)
            << family << " id " << id;
        visp_t += t_visp * t_visp;
        visp_r += std::pow(core::RotationDistance(X_CT_visp, t.X_CT), 2);
      }
      ++n;
    }
    auto rms = [n](double sum) { return std::sqrt(sum / n); };
    // The claim of the refinement: a better position than ViSP's on every family ViSP detects.
    if (with_visp) {
      EXPECT_LT(rms(ours_t), rms(visp_t)) << family;
    }
    std::printf("%-17s | %9.4f %9.4f | %9.3f %9.3f %9s | %8.4f %8.4f %8s\n", family.c_str(),
                rms(lib_px), rms(ours_px), 1e3 * rms(lib_t), 1e3 * rms(ours_t),
                with_visp ? std::to_string(1e3 * rms(visp_t)).substr(0, 6).c_str() : "-",
                rms(lib_r) * 180 / M_PI, rms(ours_r) * 180 / M_PI,
                with_visp ? std::to_string(rms(visp_r) * 180 / M_PI).substr(0, 6).c_str() : "-");
  }
}

// One line of the AprilTag library's reference: `id, (x1 y1), (x2 y2), (x3 y3), (x4 y4)`.
std::vector<TagDetection> ReadReference(const fs::path& path) {
  std::vector<TagDetection> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    for (char& c : line) {
      if (c == ',' || c == '(' || c == ')') c = ' ';
    }
    std::istringstream fields(line);
    TagDetection d;
    fields >> d.id;
    for (auto& c : d.corners_px) fields >> c.x() >> c.y();
    if (!fields) ADD_FAILURE() << path << ": malformed line '" << line << "'";
    out.push_back(d);
  }
  return out;
}

TEST(AprilTagAccuracy, RealPhotosMatchTheAprilTagLibrarysReference) {
  const fs::path dir = fs::path(VSFIX_SHARED_DATASETS) / "apriltag-photos";
  if (!fs::is_directory(dir)) GTEST_SKIP() << dir << " is absent (shared real-data sets)";
  // The reference was made with quad_decimate = 1 and refine_edges off.
  AprilTagDetectorConfig config;
  config.family = "tag36h11";
  config.quad_decimate = 1.0;
  config.refine_edges = false;
  const AprilTagDetector detector(config);
  int photos = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".jpg") continue;
    ++photos;
    const std::string name = entry.path().filename().string();
    const cv::Mat gray = cv::imread(entry.path().string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(gray.empty()) << name;
    const auto reference = ReadReference(fs::path(entry.path()).replace_extension(".txt"));
    const auto found = detector.Detect(gray);
    EXPECT_EQ(found.size(), reference.size()) << name;
    double worst_px = 0.0;
    int within = 0;
    for (const auto& ref : reference) {
      double best = std::numeric_limits<double>::infinity();
      for (const auto& d : found) {
        if (d.id != ref.id) continue;
        double worst_corner = 0.0;
        for (int k = 0; k < 4; ++k) {
          worst_corner = std::max(worst_corner, (d.corners_px[k] - ref.corners_px[k]).norm());
        }
        best = std::min(best, worst_corner);
      }
      if (best < kPhotoCornerTolPx) {
        ++within;
      } else {
        std::printf("  %s: tag at (%.1f, %.1f) off by %.4f px\n", name.c_str(),
                    ref.corners_px[0].x(), ref.corners_px[0].y(), best);
      }
      EXPECT_LT(best, kPhotoCornerTolOutlierPx) << name;
      worst_px = std::max(worst_px, best);
    }
    std::printf(
        "%s: %zu tags found, %zu in the reference, %d within %.1f px, worst corner %.5f px\n",
        name.c_str(), found.size(), reference.size(), within, kPhotoCornerTolPx, worst_px);
    EXPECT_GE(within + kPhotoOutliersPerImage, static_cast<int>(reference.size())) << name;
  }
  EXPECT_EQ(photos, 3);
}

}  // namespace
}  // namespace vsfix::perception
