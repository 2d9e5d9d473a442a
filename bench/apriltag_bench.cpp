// SPDX-License-Identifier: GPL-2.0-or-later
// AprilTag detection + pose per 640x480 image of ViSP's benchmark (5 tags per image), ours vs
// ViSP's vpDetectorAprilTag, per family:
//   Ours/Detect/<family>          AprilTagDetector::Detect (detector created once)
//   Ours/DetectAndPose/<family>   Detect + EstimateTagPose for each tag found
//   Ours/CreateDetectAndPose/...  the same including the detector's creation, as ViSP's call does
//   ViSP/DetectAndPose/<family>   DetectTagsWithVisp (creates ViSP's detector on each call)
//   Ours/PoseOnly                 EstimateTagPose of one tag from its corners
// The image is converted to gray once, outside the timed loop.

#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "vsfix/datasets/visp_apriltag.h"
#include "vsfix/perception/apriltag.h"

namespace {

using namespace vsfix;

struct BenchImage {
  std::string family;
  cv::Mat gray;
  std::map<int, double> size_m;  // per tag id
};

Eigen::Matrix3d kK = (Eigen::Matrix3d() << 700, 0, 320, 0, 700, 240, 0, 0, 1).finished();

std::vector<BenchImage> LoadImages() {
  std::vector<BenchImage> out;
  const auto dataset =
      datasets::OpenVispAprilTagBenchmark(datasets::DefaultVispAprilTagBenchmarkRoot());
  kK = dataset->info().cameras[0].K;
  for (std::size_t i = 0; i < dataset->frames().size(); ++i) {
    BenchImage image;
    const core::ImageFrame frame = dataset->LoadFrame(i);
    cv::Mat gray(frame.left.rows, frame.left.cols, CV_8UC1);
    // Plain channel mean (no imgproc dependency here); the detector sees the same pixels both ways.
    for (int r = 0; r < gray.rows; ++r) {
      const auto* bgr = frame.left.ptr<cv::Vec3b>(r);
      for (int c = 0; c < gray.cols; ++c) {
        gray.at<uchar>(r, c) = static_cast<uchar>((bgr[c][0] + bgr[c][1] + bgr[c][2]) / 3);
      }
    }
    image.gray = gray;
    for (const auto& g : dataset->ground_truth()) {
      if (g.stamp != dataset->frames()[i].stamp) continue;
      image.family = g.object.substr(0, g.object.find('/'));
      for (const auto& o : dataset->info().objects) {
        if (o.name == g.object) {
          image.size_m[static_cast<int>(o.params.at("id"))] = o.params.at("size_m");
        }
      }
    }
    out.push_back(image);
  }
  return out;
}

void DetectAndPose(const perception::AprilTagDetector& detector, const BenchImage& image,
                   benchmark::State& state) {
  const auto found = detector.Detect(image.gray);
  for (const auto& d : found) {
    const auto size = image.size_m.find(d.id);
    if (size == image.size_m.end()) continue;
    benchmark::DoNotOptimize(perception::EstimateTagPose(d.corners_px, kK, size->second));
  }
  if (found.size() != image.size_m.size()) state.SkipWithError("not every tag was found");
}

void RegisterAll() {
  std::vector<BenchImage> images;
  try {
    images = LoadImages();
  } catch (const std::exception& e) {
    const std::string why = e.what();
    benchmark::RegisterBenchmark("AprilTag/skipped", [why](benchmark::State& state) {
      for (auto _ : state) {
      }
      state.SkipWithError(("ViSP benchmark unavailable: " + why).c_str());
    });
    return;
  }
  for (const auto& image : images) {
    benchmark::RegisterBenchmark(("Ours/Detect/" + image.family).c_str(),
                                 [image](benchmark::State& state) {
                                   perception::AprilTagDetectorConfig config;
                                   config.family = image.family;
                                   const perception::AprilTagDetector detector(config);
                                   for (auto _ : state) {
                                     benchmark::DoNotOptimize(detector.Detect(image.gray));
                                   }
                                 })
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("Ours/DetectAndPose/" + image.family).c_str(),
                                 [image](benchmark::State& state) {
                                   perception::AprilTagDetectorConfig config;
                                   config.family = image.family;
                                   const perception::AprilTagDetector detector(config);
                                   for (auto _ : state) DetectAndPose(detector, image, state);
                                 })
        ->Unit(benchmark::kMillisecond);
    if (!perception::VispDetectsFamily(image.family)) continue;
    benchmark::RegisterBenchmark(("Ours/CreateDetectAndPose/" + image.family).c_str(),
                                 [image](benchmark::State& state) {
                                   perception::AprilTagDetectorConfig config;
                                   config.family = image.family;
                                   for (auto _ : state) {
                                     const perception::AprilTagDetector detector(config);
                                     DetectAndPose(detector, image, state);
                                   }
                                 })
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("ViSP/DetectAndPose/" + image.family).c_str(),
                                 [image](benchmark::State& state) {
                                   for (auto _ : state) {
                                     benchmark::DoNotOptimize(perception::DetectTagsWithVisp(
                                         image.gray, image.family, image.size_m.at(0), kK));
                                   }
                                 })
        ->Unit(benchmark::kMillisecond);
  }
  // One tag's pose from its corners (tag36h11 id 0 as detected).
  for (const auto& image : images) {
    if (image.family != "tag36h11") continue;
    perception::AprilTagDetectorConfig config;
    const auto found = perception::AprilTagDetector(config).Detect(image.gray);
    if (found.empty()) break;
    const auto corners = found.front().corners_px;
    const double size_m = image.size_m.at(found.front().id);
    benchmark::RegisterBenchmark("Ours/PoseOnly", [corners, size_m](benchmark::State& state) {
      for (auto _ : state)
        benchmark::DoNotOptimize(perception::EstimateTagPose(corners, kK, size_m));
    })->Unit(benchmark::kMicrosecond);
    // The edge fit of one tag's corners (refine_corners), from the library's corners moved to
    // OpenCV's pixel convention as the detector does; tag36h11's border is 8 cells across.
    auto centred = corners;
    for (auto& c : centred) c -= Eigen::Vector2d(0.5, 0.5);
    const cv::Mat gray = image.gray;
    benchmark::RegisterBenchmark("Ours/RefineCornersPerTag", [gray,
                                                              centred](benchmark::State& state) {
      for (auto _ : state) {
        const auto r = perception::RefineTagCorners(gray, centred, 8);
        if (r.status != perception::CornerRefinementStatus::kRefined) {
          state.SkipWithError("refinement refused");
        }
        benchmark::DoNotOptimize(r);
      }
    })->Unit(benchmark::kMicrosecond);
  }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  RegisterAll();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
