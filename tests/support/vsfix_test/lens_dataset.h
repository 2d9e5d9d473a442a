// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once
// A dataset seen through a radial lens that a test puts on it (issue 14 item 1): each pixel of a
// distorted image samples the original image where OpenCV's radial model (k1, k2, on normalised
// coordinates) sends its ray, and the true image points move with it; the ground truth in 3D is
// unchanged. With `declare`, every camera's calibration carries the lens ({k1, k2, 0, 0, 0}).
// Images: the left (or only) one through cameras[0], the right one through the camera named
// "right" when there is one.

#include <Eigen/Core>
#include <Eigen/LU>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "vsfix/datasets/dataset.h"

namespace vsfix::test {

// OpenCV's radial model on normalised coordinates: x_d = x (1 + k1 r^2 + k2 r^4).
inline Eigen::Vector2d RadialDistort(const Eigen::Vector2d& x, double k1, double k2) {
  const double r2 = x.squaredNorm();
  return x * (1.0 + k1 * r2 + k2 * r2 * r2);
}

// Its inverse by fixed-point iteration (contracts for the moderate lenses of the tests:
// |k1| r^2 well below 1/3 over the image).
inline Eigen::Vector2d RadialUndistort(const Eigen::Vector2d& x_d, double k1, double k2) {
  Eigen::Vector2d x = x_d;
  for (int i = 0; i < 50; ++i) {
    const double r2 = x.squaredNorm();
    x = x_d / (1.0 + k1 * r2 + k2 * r2 * r2);
  }
  return x;
}

class LensDataset final : public datasets::Dataset {
 public:
  LensDataset(const datasets::Dataset& inner, double k1, double k2, bool declare)
      : inner_(inner), info_(inner.info()), keypoints_(inner.keypoints()) {
    left_ = Lens(info_.cameras.at(0), k1, k2);
    for (const datasets::CameraInfo& c : info_.cameras) {
      if (c.name == "right") right_ = Lens(c, k1, k2);
    }
    if (right_.map_x.empty()) right_ = left_;
    for (datasets::KeypointSample& k : keypoints_) {
      for (const datasets::CameraInfo& c : info_.cameras) {
        if (c.name != k.camera) continue;
        const Eigen::Vector2d x =
            (c.K.inverse() * Eigen::Vector3d(k.u_px, k.v_px, 1.0)).hnormalized();
        const Eigen::Vector2d p = (c.K * RadialDistort(x, k1, k2).homogeneous()).hnormalized();
        k.u_px = p.x();
        k.v_px = p.y();
      }
    }
    if (declare) {
      for (datasets::CameraInfo& c : info_.cameras) c.distortion = {k1, k2, 0.0, 0.0, 0.0};
    }
  }
  const datasets::DatasetInfo& info() const override { return info_; }
  const std::vector<datasets::FrameRecord>& frames() const override { return inner_.frames(); }
  const std::vector<datasets::RobotSample>& robot() const override { return inner_.robot(); }
  const std::vector<datasets::GroundTruthSample>& ground_truth() const override {
    return inner_.ground_truth();
  }
  const std::vector<datasets::KeypointSample>& keypoints() const override { return keypoints_; }
  const std::vector<datasets::VisibilitySample>& visibility() const override {
    return inner_.visibility();
  }
  core::ImageFrame LoadFrame(std::size_t i) const override {
    core::ImageFrame frame = inner_.LoadFrame(i);
    frame.left = Apply(left_, frame.left);
    if (!frame.right.empty()) frame.right = Apply(right_, frame.right);
    return frame;
  }

 private:
  struct Maps {
    cv::Mat map_x, map_y;
  };
  static Maps Lens(const datasets::CameraInfo& c, double k1, double k2) {
    Maps m;
    m.map_x.create(c.height_px, c.width_px, CV_32FC1);
    m.map_y.create(c.height_px, c.width_px, CV_32FC1);
    const Eigen::Matrix3d K_inv = c.K.inverse();
    for (int v = 0; v < c.height_px; ++v) {
      for (int u = 0; u < c.width_px; ++u) {
        const Eigen::Vector2d x_d = (K_inv * Eigen::Vector3d(u, v, 1.0)).hnormalized();
        const Eigen::Vector2d src =
            (c.K * RadialUndistort(x_d, k1, k2).homogeneous()).hnormalized();
        m.map_x.at<float>(v, u) = static_cast<float>(src.x());
        m.map_y.at<float>(v, u) = static_cast<float>(src.y());
      }
    }
    return m;
  }
  static cv::Mat Apply(const Maps& m, const cv::Mat& image) {
    cv::Mat out;
    // Lanczos: the stand-in for the optics should add as little resampling blur as it can (a
    // real lens does not resample); the product's undistortion is then the one resampling.
    cv::remap(image, out, m.map_x, m.map_y, cv::INTER_LANCZOS4, cv::BORDER_REPLICATE);
    return out;
  }

  const datasets::Dataset& inner_;
  datasets::DatasetInfo info_;
  std::vector<datasets::KeypointSample> keypoints_;
  Maps left_, right_;
};

}  // namespace vsfix::test
