// SPDX-License-Identifier: GPL-2.0-or-later
// The stereo microscope drawn through a lens (issue 14 item 1). The renderer casts each pixel's
// ray through the inverse lens; this test undoes the lens with the forward model only (each
// pinhole pixel samples the lens image where OpenCV's k1 k2 p1 p2 k3 put it), so it checks the
// renderer's inversion against an independent formula: the undone image must match the pinhole
// rendering of the same scene, and the lens image itself must not.
#include "vsfix/sim/stereo_microscope.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "vsfix/core/error.h"
#include "vsfix/sim/micron_experiment.h"

namespace vsfix::sim {
namespace {

Eigen::Vector2d Distort(const Eigen::Matrix<double, 5, 1>& k, const Eigen::Vector2d& n) {
  const double x = n.x(), y = n.y(), r2 = x * x + y * y;
  const double radial = 1.0 + k[0] * r2 + k[1] * r2 * r2 + k[4] * r2 * r2 * r2;
  return {x * radial + 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x),
          y * radial + k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y};
}

// The lens image resampled onto the pinhole camera K (bicubic) with the forward model.
cv::Mat UndoLens(const cv::Mat& image, const Eigen::Matrix3d& K,
                 const Eigen::Matrix<double, 5, 1>& k) {
  cv::Mat map_x(image.size(), CV_32FC1), map_y(image.size(), CV_32FC1);
  for (int v = 0; v < image.rows; ++v) {
    for (int u = 0; u < image.cols; ++u) {
      const Eigen::Vector2d n((u - K(0, 2)) / K(0, 0), (v - K(1, 2)) / K(1, 1));
      const Eigen::Vector2d d = Distort(k, n);
      map_x.at<float>(v, u) = static_cast<float>(K(0, 0) * d.x() + K(0, 2));
      map_y.at<float>(v, u) = static_cast<float>(K(1, 1) * d.y() + K(1, 2));
    }
  }
  cv::Mat out;
  cv::remap(image, out, map_x, map_y, cv::INTER_CUBIC, cv::BORDER_REPLICATE);
  return out;
}

// Mean absolute difference (grey levels per channel) inside a 40-pixel border.
double MeanAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  const cv::Rect inner(40, 40, a.cols - 80, a.rows - 80);
  cv::Mat diff;
  cv::absdiff(a(inner), b(inner), diff);
  const cv::Scalar m = cv::mean(diff);
  return (m[0] + m[1] + m[2]) / 3.0;
}

TEST(StereoMicroscopeLens, UndoingTheLensGivesThePinholeImage) {
  const std::vector<Eigen::Vector3d> vein = MakeVeinPolyline(MicronTaskConfig{}, 2000);
  StereoMicroscopeConfig pinhole_config;
  pinhole_config.noise_sigma = 0.0;
  const StereoMicroscope pinhole(pinhole_config, vein);
  // The tool over the vein, inside the field (its shaft crosses the image toward a corner).
  const Eigen::Vector3d tip(1.5e-3, -1.0e-3, 0.8e-3);
  const StereoFrame reference = pinhole.Render(tip, 1);
  for (const double k1 : {-0.1, -0.2, 0.15}) {
    StereoMicroscopeConfig config = pinhole_config;
    config.distortion << k1, 0.0, 2e-4, -1e-4, 0.0;
    const StereoMicroscope lens(config, vein);
    const StereoFrame frame = lens.Render(tip, 1);
    for (int i = 0; i < 2; ++i) {
      const cv::Mat& image = i == 0 ? frame.left : frame.right;
      const cv::Mat& ref = i == 0 ? reference.left : reference.right;
      const Eigen::Matrix3d K = i == 0 ? lens.KLeft() : lens.KRight();
      const double raw = MeanAbsDiff(image, ref);
      const double undone = MeanAbsDiff(UndoLens(image, K, config.distortion), ref);
      std::printf("k1 %+.2f %s: lens image vs pinhole %.2f grey levels, lens undone %.2f\n", k1,
                  i == 0 ? "left" : "right", raw, undone);
      // Undone, only the test's bicubic resampling of the ~2 px paper fibres is left (0.4 grey
      // levels measured; bounded by 1, a quarter of what the lens itself leaves); the lens moves
      // the image by 1-9 px here, which the fibres turn into 4-6 grey levels.
      EXPECT_LT(undone, 1.0) << "k1 " << k1 << " camera " << i;
      EXPECT_GT(raw, 3.0 * undone) << "k1 " << k1 << " camera " << i;
    }
    // The tip's pixel through the lens is where the forward model puts its pinhole pixel.
    const Eigen::Vector3d x = pinhole.CameraMatrixLeft() * tip.homogeneous();
    const Eigen::Matrix3d K = lens.KLeft();
    const Eigen::Vector2d n((x.x() / x.z() - K(0, 2)) / K(0, 0),
                            (x.y() / x.z() - K(1, 2)) / K(1, 1));
    const Eigen::Vector2d d = Distort(config.distortion, n);
    const Eigen::Vector2d expected(K(0, 0) * d.x() + K(0, 2), K(1, 1) * d.y() + K(1, 2));
    EXPECT_LT((lens.ProjectLeft(tip) - expected).norm(), 1e-9);
  }
}

TEST(StereoMicroscopeLens, ALensThatFoldsOverInsideTheImageIsRefused) {
  // r (1 + k1 r^2) peaks at r^2 = -1 / (3 k1); the left camera sees r up to ~0.2 (its principal
  // point is 600 px beside the image), so k1 = -9.5 folds inside the image.
  StereoMicroscopeConfig config;
  config.distortion[0] = -9.5;
  try {
    const StereoMicroscope scope(config, MakeVeinPolyline(MicronTaskConfig{}, 200));
    FAIL() << "a folding lens was accepted";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("stereo_microscope.distortion"), std::string::npos)
        << e.what();
  }
  config.distortion[0] = std::nan("");
  EXPECT_THROW(StereoMicroscope(config, MakeVeinPolyline(MicronTaskConfig{}, 200)),
               core::InputError);
}

}  // namespace
}  // namespace vsfix::sim
