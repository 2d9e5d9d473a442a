// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/studies/taskboard/board_vision.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <random>

#include "vsfix/core/error.h"
#include "vsfix/perception/apriltag.h"

namespace vsfix::studies {

Eigen::Isometry3d BoardCameraConfig::PoseRC() const {
  const Eigen::Vector3d z = (look_at_m - eye_m).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);  // image v down
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = eye_m;
  return X;
}

Eigen::Matrix3d BoardCameraConfig::K() const {
  Eigen::Matrix3d K;
  K << fx_px, 0, cx_px, 0, fy_px, cy_px, 0, 0, 1;
  return K;
}

namespace {

struct TagImage {
  apriltag_family_t* family = tag36h11_create();
  image_u8_t* image = nullptr;
  explicit TagImage(int id) { image = apriltag_to_image(family, id); }
  // Debian's libapriltag does not export image_u8_destroy; the image is two calloc'd blocks (the
  // struct and its buffer, image_u8_create_alignment), which is what that function frees.
  ~TagImage() {
    if (image != nullptr) {
      std::free(image->buf);
      std::free(image);
    }
    tag36h11_destroy(family);
  }
  TagImage(const TagImage&) = delete;
  TagImage& operator=(const TagImage&) = delete;
};

}  // namespace

cv::Mat RenderBoardView(const BoardCameraConfig& cam, const Eigen::Isometry3d& X_RB,
                        std::uint64_t seed) {
  const TagImage tag(cam.tag_id);
  const int n_px = tag.image->width;  // the library's image: the border square + a white ring
  const int border_px = static_cast<int>(tag.family->width_at_border);
  const double cell_m = cam.tag_size_m / border_px;
  const double half_image_m = 0.5 * n_px * cell_m;
  const Eigen::Isometry3d X_CB = cam.PoseRC().inverse() * X_RB;
  const Eigen::Isometry3d X_BC = X_CB.inverse();
  const Eigen::Vector3d o_B = X_BC.translation();  // camera centre in B
  constexpr double kPlateGrey = 150.0, kTableGrey = 60.0;
  const double plate_max_x = 0.30, plate_max_y = 0.20;
  cv::Mat image(cam.height_px, cam.width_px, CV_32F);
  const int s = cam.supersampling;
  for (int v = 0; v < cam.height_px; ++v) {
    for (int u = 0; u < cam.width_px; ++u) {
      double sum = 0.0;
      for (int a = 0; a < s; ++a) {
        for (int b = 0; b < s; ++b) {
          const double uu = u - 0.5 + (a + 0.5) / s, vv = v - 0.5 + (b + 0.5) / s;
          const Eigen::Vector3d d_C((uu - cam.cx_px) / cam.fx_px, (vv - cam.cy_px) / cam.fy_px,
                                    1.0);
          const Eigen::Vector3d d_B = X_BC.linear() * d_C;
          double grey = kTableGrey;
          if (d_B.z() < -1e-12) {
            const double t = -o_B.z() / d_B.z();
            const Eigen::Vector3d p = o_B + t * d_B;  // on the plate's plane z = 0
            const bool on_plate =
                p.x() >= 0 && p.x() <= plate_max_x && p.y() >= 0 && p.y() <= plate_max_y;
            if (on_plate) grey = kPlateGrey;
            // The tag, printed face up: tag x = board x, tag y = board y.
            const double tx = p.x() - cam.tag_centre_B_m.x(), ty = p.y() - cam.tag_centre_B_m.y();
            if (std::abs(tx) < half_image_m && std::abs(ty) < half_image_m) {
              const int col =
                  std::clamp(static_cast<int>((tx + half_image_m) / cell_m), 0, n_px - 1);
              const int row =
                  std::clamp(static_cast<int>((half_image_m - ty) / cell_m), 0, n_px - 1);
              grey = tag.image->buf[row * tag.image->stride + col] > 127 ? 235.0 : 25.0;
            }
          }
          sum += grey;
        }
      }
      image.at<float>(v, u) = static_cast<float>(sum / (s * s));
    }
  }
  if (cam.blur_px > 0.0) cv::GaussianBlur(image, image, cv::Size(0, 0), cam.blur_px);
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.0f, static_cast<float>(cam.noise_grey));
  cv::Mat out(image.size(), CV_8U);
  for (int v = 0; v < image.rows; ++v) {
    for (int u = 0; u < image.cols; ++u) {
      out.at<std::uint8_t>(v, u) =
          cv::saturate_cast<std::uint8_t>(image.at<float>(v, u) + noise(rng));
    }
  }
  return out;
}

BoardPoseEstimate EstimateBoardPose(const BoardCameraConfig& cam, const cv::Mat& image) {
  // One detector per thread, built once: building tag36h11's decode table is the largest single
  // cost of a task board trial otherwise (a profile: 15 % of the study). Detecting is
  // deterministic, so which detector a trial gets changes nothing.
  static thread_local const perception::AprilTagDetector detector([] {
    perception::AprilTagDetectorConfig config;
    config.family = "tag36h11";
    return config;
  }());
  BoardPoseEstimate out;
  for (const perception::TagDetection& d : detector.Detect(image)) {
    if (d.id != cam.tag_id) continue;
    const perception::TagPose pose =
        perception::EstimateTagPose(d.corners_px, cam.K(), cam.tag_size_m);
    if (pose.status == perception::TagPoseStatus::kDegenerate) continue;
    Eigen::Isometry3d X_BT = Eigen::Isometry3d::Identity();
    X_BT.translation() = cam.tag_centre_B_m;
    out.X_RB = cam.PoseRC() * pose.X_CT * X_BT.inverse();
    out.reprojection_rms_px = pose.reprojection_rms_px;
    out.found = true;
    break;
  }
  return out;
}

}  // namespace vsfix::studies
