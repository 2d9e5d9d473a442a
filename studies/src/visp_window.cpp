// SPDX-License-Identifier: GPL-2.0-or-later
// Compiled as C++17 (studies/CMakeLists.txt): ViSP 3.5's headers do not build as C++20.
#include "visp_window.h"

#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpColor.h>
#include <visp3/core/vpDisplay.h>
#include <visp3/core/vpException.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpImagePoint.h>
#include <visp3/core/vpRGBa.h>
#include <visp3/gui/vpDisplayX.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"

namespace vsfix::studies::internal {
namespace {

vpColor ToVp(Rgb c) { return vpColor(c.r, c.g, c.b); }

// ViSP's image points are (i, j) = (row, column) = (v, u).
vpImagePoint ToIp(const Eigen::Vector2d& uv) { return vpImagePoint(uv.y(), uv.x()); }

}  // namespace

struct VispWindow::Impl {
  vpImage<unsigned char> image;
  vpDisplayX display;
};

VispWindow::VispWindow(int width, int height, const std::string& title) {
  const char* name = std::getenv("DISPLAY");
  if (name == nullptr || *name == '\0') {
    throw core::InputError(
        "--display: no X display (DISPLAY is not set); run it on a desktop, over ssh -X, or "
        "under Xvfb (xvfb-run vsfix live --display ...)");
  }
  impl_ = std::make_unique<Impl>();
  impl_->image.resize(static_cast<unsigned int>(height), static_cast<unsigned int>(width), 0);
  try {
    impl_->display.init(impl_->image, 0, 0, title);
  } catch (const vpException& e) {
    throw core::InputError(std::string("--display: cannot open the X display '") + name + "' (" +
                           e.getStringMessage() + ")");
  }
}

VispWindow::~VispWindow() = default;

void VispWindow::Begin(const cv::Mat& grey) {
  vpImage<unsigned char>& I = impl_->image;
  for (int r = 0; r < grey.rows && r < static_cast<int>(I.getHeight()); ++r) {
    std::memcpy(I[static_cast<unsigned int>(r)], grey.ptr<unsigned char>(r),
                static_cast<std::size_t>(std::min<int>(grey.cols, static_cast<int>(I.getWidth()))));
  }
  vpDisplay::display(I);
}

void VispWindow::Polyline(const std::vector<Eigen::Vector2d>& uv, bool closed, Rgb colour,
                          int thickness) {
  std::vector<vpImagePoint> ips;
  ips.reserve(uv.size());
  for (const Eigen::Vector2d& p : uv) ips.push_back(ToIp(p));
  vpDisplay::displayLine(impl_->image, ips, closed, ToVp(colour),
                         static_cast<unsigned int>(thickness));
}

void VispWindow::Arrow(const Eigen::Vector2d& from, const Eigen::Vector2d& to, Rgb colour,
                       int thickness) {
  vpDisplay::displayArrow(impl_->image, ToIp(from), ToIp(to), ToVp(colour), 8, 4,
                          static_cast<unsigned int>(thickness));
}

void VispWindow::Circle(const Eigen::Vector2d& centre, double radius_px, Rgb colour,
                        int thickness) {
  vpDisplay::displayCircle(impl_->image, ToIp(centre),
                           static_cast<unsigned int>(std::lround(std::max(1.0, radius_px))),
                           ToVp(colour), false, static_cast<unsigned int>(thickness));
}

void VispWindow::Cross(const Eigen::Vector2d& centre, int size_px, Rgb colour, int thickness) {
  vpDisplay::displayCross(impl_->image, ToIp(centre), static_cast<unsigned int>(size_px),
                          ToVp(colour), static_cast<unsigned int>(thickness));
}

void VispWindow::Text(const Eigen::Vector2d& uv, const std::string& text, Rgb colour) {
  vpDisplay::displayText(impl_->image, ToIp(uv), text, ToVp(colour));
}

void VispWindow::Frame(const Eigen::Matrix4d& X_CO, const Eigen::Vector4d& k, double size_m,
                       int thickness) {
  vpHomogeneousMatrix cMo;
  for (unsigned int r = 0; r < 4; ++r) {
    for (unsigned int c = 0; c < 4; ++c) cMo[r][c] = X_CO(r, c);
  }
  const vpCameraParameters cam(k[0], k[1], k[2], k[3]);
  vpDisplay::displayFrame(impl_->image, cMo, cam, size_m, vpColor::none,
                          static_cast<unsigned int>(thickness));
}

void VispWindow::Flush() { vpDisplay::flush(impl_->image); }

cv::Mat VispWindow::Grab() const {
  vpImage<vpRGBa> shot;
  vpDisplay::getImage(impl_->image, shot);
  cv::Mat out(static_cast<int>(shot.getHeight()), static_cast<int>(shot.getWidth()), CV_8UC3);
  for (int r = 0; r < out.rows; ++r) {
    const vpRGBa* in = shot[static_cast<unsigned int>(r)];
    auto* o = out.ptr<cv::Vec3b>(r);
    for (int c = 0; c < out.cols; ++c) o[c] = cv::Vec3b(in[c].B, in[c].G, in[c].R);
  }
  return out;
}

void VispWindow::Screenshot(const std::string& path) const {
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", Grab(), png, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
    throw core::InputError(path + ": could not encode the screenshot as PNG");
  }
  core::WriteFileAtomic(path, std::string(png.begin(), png.end()));
}

}  // namespace vsfix::studies::internal
