// SPDX-License-Identifier: GPL-2.0-or-later
// Intrinsics from an AprilTag board: views of a 6 x 4 tag36h11 grid drawn through a known lens
// (the renderer below casts each pixel's ray through OpenCV's inverse lens model) are detected
// with the project's AprilTag detector and calibrated with cv::calibrateCamera; the result is
// checked against the lens that drew them, which the calibration never sees.
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "commands.h"
#include "vsfix/core/error.h"
#include "vsfix/perception/apriltag.h"
#include "vsfix/registration/calibration.h"
#include "vsfix/registration/calibration_file.h"

namespace vsfix::perception {
namespace {

constexpr int kWidth = 640, kHeight = 480, kSuper = 2;

struct Lens {
  double fx = 604.0, fy = 598.0, cx = 321.3, cy = 242.7;
  double k1 = -0.25, k2 = 0.08;
  cv::Matx33d K() const { return {fx, 0, cx, 0, fy, cy, 0, 0, 1}; }
  cv::Mat D() const { return (cv::Mat_<double>(1, 5) << k1, k2, 0.0, 0.0, 0.0); }
};

// The tag images of the library (with their white ring), by id.
class Tags {
 public:
  Tags() : family_(tag36h11_create()) {}
  ~Tags() {
    for (auto& [id, image] : images_) {
      std::free(image->buf);  // as image_u8_destroy, which Debian's library does not export
      std::free(image);
    }
    tag36h11_destroy(family_);
  }
  Tags(const Tags&) = delete;
  Tags& operator=(const Tags&) = delete;
  const image_u8_t* Image(int id) {
    auto it = images_.find(id);
    if (it == images_.end()) it = images_.emplace(id, apriltag_to_image(family_, id)).first;
    return it->second;
  }
  int border_cells() const { return static_cast<int>(family_->width_at_border); }

 private:
  apriltag_family_t* family_;
  std::map<int, image_u8_t*> images_;
};

// Normalised undistorted ray (x, y, 1) of each sub-pixel sample, through the inverse lens.
std::vector<cv::Point2d> Rays(const Lens& lens) {
  std::vector<cv::Point2d> px;
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      for (int a = 0; a < kSuper; ++a) {
        for (int b = 0; b < kSuper; ++b) {
          px.emplace_back(u - 0.5 + (a + 0.5) / kSuper, v - 0.5 + (b + 0.5) / kSuper);
        }
      }
    }
  }
  std::vector<cv::Point2d> rays;
  cv::undistortPoints(px, rays, lens.K(), lens.D(), cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
  return rays;
}

cv::Mat Render(const std::vector<cv::Point2d>& rays, const AprilTagGrid& grid, Tags& tags,
               const Eigen::Isometry3d& X_CB, std::mt19937_64& rng) {
  const Eigen::Isometry3d X_BC = X_CB.inverse();
  const Eigen::Vector3d o = X_BC.translation();
  const double pitch = grid.tag_size_m + grid.gap_m;
  const int border = tags.border_cells();
  const double cell = grid.tag_size_m / border;
  cv::Mat image(kHeight, kWidth, CV_32F);
  std::size_t i = 0;
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      double sum = 0.0;
      for (int s = 0; s < kSuper * kSuper; ++s, ++i) {
        const Eigen::Vector3d d = X_BC.linear() * Eigen::Vector3d(rays[i].x, rays[i].y, 1.0);
        double grey = 60.0;  // the table
        if (d.z() < -1e-12) {
          const Eigen::Vector3d p = o - (o.z() / d.z()) * d;
          const double w = grid.cols * pitch, h = grid.rows * pitch;
          if (p.x() >= 0 && p.y() >= 0 && p.x() <= w && p.y() <= h) {
            grey = 235.0;  // white paper
            const int col = static_cast<int>(p.x() / pitch), row = static_cast<int>(p.y() / pitch);
            const double tx = p.x() - (col + 0.5) * pitch, ty = p.y() - (row + 0.5) * pitch;
            const image_u8_t* tag = tags.Image(grid.first_id + row * grid.cols + col);
            const double half = 0.5 * tag->width * cell;
            if (std::abs(tx) < half && std::abs(ty) < half) {
              const int c = std::clamp(static_cast<int>((tx + half) / cell), 0, tag->width - 1);
              const int r = std::clamp(static_cast<int>((half - ty) / cell), 0, tag->height - 1);
              grey = tag->buf[r * tag->stride + c] > 127 ? 235.0 : 25.0;
            }
          }
        }
        sum += grey;
      }
      image.at<float>(v, u) = static_cast<float>(sum / (kSuper * kSuper));
    }
  }
  cv::GaussianBlur(image, image, cv::Size(0, 0), 0.6);
  std::normal_distribution<float> noise(0.0f, 2.0f);
  cv::Mat out(image.size(), CV_8U);
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      out.at<std::uint8_t>(v, u) =
          cv::saturate_cast<std::uint8_t>(image.at<float>(v, u) + noise(rng));
    }
  }
  return out;
}

TEST(AprilTagGrid, CornersFollowTheBoardLayout) {
  AprilTagGrid g;
  g.cols = 3;
  g.rows = 2;
  g.tag_size_m = 0.04;
  g.gap_m = 0.01;
  g.first_id = 10;
  std::array<Eigen::Vector3d, 4> c;
  ASSERT_TRUE(g.Corners(14, c));  // col 1, row 1
  EXPECT_NEAR(c[0].x(), 1.5 * 0.05 - 0.02, 1e-15);
  EXPECT_NEAR(c[0].y(), 1.5 * 0.05 - 0.02, 1e-15);
  EXPECT_NEAR(c[2].x(), 1.5 * 0.05 + 0.02, 1e-15);
  EXPECT_NEAR(c[2].y(), 1.5 * 0.05 + 0.02, 1e-15);
  EXPECT_FALSE(g.Corners(9, c));
  EXPECT_FALSE(g.Corners(16, c));
  g.gap_m = -1.0;
  EXPECT_THROW(g.Validate(), core::InputError);
}

TEST(AprilTagGrid, IntrinsicsFromTheBoardRecoverTheLensThatDrewIt) {
  const Lens lens;
  AprilTagGrid grid;  // 6 x 4 tags of 40 mm, 10 mm apart: 0.30 x 0.20 m
  Tags tags;
  const std::vector<cv::Point2d> rays = Rays(lens);
  AprilTagDetectorConfig config;
  config.quad_decimate = 1.0;  // full resolution: the corners' sub-pixel accuracy
  const AprilTagDetector detector(config);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::vector<Eigen::Vector3d>> object;
  std::vector<std::vector<Eigen::Vector2d>> image;
  std::vector<double> truth_error_px;
  std::vector<cv::Mat> frames;
  Eigen::Vector2d mean_error_px = Eigen::Vector2d::Zero();  // signed, summed over corners
  int partial = 0;
  for (int view = 0; view < 24; ++view) {
    // The board 0.30-0.50 m away, turned up to 40 deg about x and y and 20 deg about z, its
    // centre wandering over the image (views near the border cut tags off: they reach the
    // image's corners, where the lens is seen best).
    Eigen::Isometry3d X_CB = Eigen::Isometry3d::Identity();
    X_CB.linear() =
        (Eigen::AngleAxisd(0.7 * u(rng), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(0.7 * u(rng), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(0.35 * u(rng), Eigen::Vector3d::UnitZ()))
            .toRotationMatrix() *
        Eigen::AngleAxisd(3.14159265358979, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Eigen::Vector3d centre_B(0.15, 0.10, 0.0);
    X_CB.translation() = Eigen::Vector3d(0.12 * u(rng), 0.09 * u(rng), 0.40 + 0.10 * u(rng)) -
                         X_CB.linear() * centre_B;
    const cv::Mat frame = Render(rays, grid, tags, X_CB, rng);
    frames.push_back(frame);
    const AprilTagGridView seen = DetectAprilTagGrid(frame, grid, detector);
    if (seen.tags < 24) ++partial;
    if (seen.tags < kAprilTagGridMinTagsPerView) continue;  // as the command
    // The corners against where the lens puts the true ones.
    std::vector<cv::Point3d> p_C;
    for (const Eigen::Vector3d& p : seen.board_points) {
      const Eigen::Vector3d q = X_CB * p;
      p_C.emplace_back(q.x(), q.y(), q.z());
    }
    std::vector<cv::Point2d> uv;
    cv::projectPoints(p_C, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), lens.K(), lens.D(), uv);
    for (std::size_t k = 0; k < uv.size(); ++k) {
      truth_error_px.push_back(
          std::hypot(uv[k].x - seen.image_points[k].x(), uv[k].y - seen.image_points[k].y()));
      mean_error_px +=
          Eigen::Vector2d(seen.image_points[k].x() - uv[k].x, seen.image_points[k].y() - uv[k].y);
    }
    object.push_back(seen.board_points);
    image.push_back(seen.image_points);
  }
  ASSERT_GE(image.size(), 20u);
  double corner_rms = 0.0;
  for (double e : truth_error_px) corner_rms += e * e;
  corner_rms = std::sqrt(corner_rms / static_cast<double>(truth_error_px.size()));
  const registration::IntrinsicsResult r = registration::CalibrateIntrinsicsFromPoints(
      object, image, kWidth, kHeight, registration::DistortionModel::kFull);
  std::printf(
      "AprilTag board: %zu views (%d partial), %zu corners, corner error vs truth RMS "
      "%.3f px; fx %.2f (%.2f) fy %.2f (%.2f) cx %.2f (%.2f) cy %.2f (%.2f) k1 %.4f "
      "(%.4f) k2 %.4f (%.4f), reprojection RMS %.3f px\n",
      image.size(), partial, truth_error_px.size(), corner_rms, r.K(0, 0), lens.fx, r.K(1, 1),
      lens.fy, r.K(0, 2), lens.cx, r.K(1, 2), lens.cy, r.distortion[0], lens.k1, r.distortion[1],
      lens.k2, r.reprojection_rms_px);
  EXPECT_GT(partial, 0);  // views that cut tags off are used too
  // The library's half pixel is taken out: the corners are not shifted on either axis (a wrong
  // convention would shift them all by 0.5 px).
  mean_error_px /= static_cast<double>(truth_error_px.size());
  std::printf("mean signed corner error: %.3f, %.3f px\n", mean_error_px.x(), mean_error_px.y());
  EXPECT_LT(mean_error_px.cwiseAbs().maxCoeff(), 0.1);
  // The detector fits straight lines to edges the lens curves, seen tilted: its corners are off
  // by a few tenths of a pixel (0.40 px RMS here; 0.18 px on 12 less tilted views in the
  // centre). The calibration then lands within that scale of the lens: a pixel at most.
  EXPECT_LT(corner_rms, 0.5);
  EXPECT_NEAR(r.K(0, 0), lens.fx, 1.0);
  EXPECT_NEAR(r.K(1, 1), lens.fy, 1.0);
  EXPECT_NEAR(r.K(0, 2), lens.cx, 1.0);
  EXPECT_NEAR(r.K(1, 2), lens.cy, 1.0);
  EXPECT_NEAR(r.distortion[0], lens.k1, 0.02);
  EXPECT_LT(r.reprojection_rms_px, 0.5);
  // The calibrated lens puts the board's points where the true one does, over the whole image.
  std::vector<cv::Point3d> grid_C;
  for (int v = 0; v < 5; ++v) {
    for (int w = 0; w < 5; ++w) grid_C.emplace_back(-0.35 + 0.175 * w, -0.26 + 0.13 * v, 1.0);
  }
  std::vector<cv::Point2d> a, b;
  cv::Mat K_cal(3, 3, CV_64F), D_cal(1, 5, CV_64F);
  for (int i = 0; i < 9; ++i) K_cal.at<double>(i / 3, i % 3) = r.K(i / 3, i % 3);
  for (int i = 0; i < 5; ++i) D_cal.at<double>(i) = r.distortion[i];
  cv::projectPoints(grid_C, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), lens.K(), lens.D(), a);
  cv::projectPoints(grid_C, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K_cal, D_cal, b);
  double worst = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) worst = std::max(worst, cv::norm(a[k] - b[k]));
  std::printf("calibrated vs true lens over the image: worst %.3f px\n", worst);
  EXPECT_LT(worst, 1.0);

  // The command on the same images, as a user runs it: its calibration file holds this result.
  const std::filesystem::path dir = std::filesystem::path(VSFIX_TEST_TMP) / "apriltag_grid";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "views");
  for (std::size_t k = 0; k < frames.size(); ++k) {
    ASSERT_TRUE(cv::imwrite((dir / "views" / cv::format("view-%02zu.png", k)).string(), frames[k]));
  }
  apps::CalibrateOptions o;
  o.kind = "intrinsics";
  o.target = "apriltag";
  o.dir = (dir / "views").string();
  o.cols = grid.cols;
  o.rows = grid.rows;
  o.square_m = grid.tag_size_m;
  o.gap_m = grid.gap_m;
  o.out = (dir / "calibration.yaml").string();
  EXPECT_EQ(apps::RunCalibrate(o), apps::kExitOk);
  const registration::CalibrationFile file = registration::ReadCalibrationFile(o.out);
  EXPECT_NEAR(file.fx_px, lens.fx, 1.0);
  EXPECT_NEAR(file.cx_px, lens.cx, 1.0);
  EXPECT_NEAR(file.distortion[0], lens.k1, 0.02);
  EXPECT_EQ(file.views, static_cast<int>(image.size()));
}

}  // namespace
}  // namespace vsfix::perception
