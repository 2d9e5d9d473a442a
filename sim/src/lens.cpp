// SPDX-License-Identifier: GPL-2.0-or-later
#include "lens.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "vsfix/core/error.h"

namespace vsfix::sim::internal {

Eigen::Vector2d Distort(const Eigen::Matrix<double, 5, 1>& k, const Eigen::Vector2d& p,
                        Eigen::Matrix2d* J) {
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
  const double p1 = k[2], p2 = k[3];
  const Eigen::Vector2d d(x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y);
  if (J) {
    // d radial / d r2
    const double dradial = k[0] + r2 * (2.0 * k[1] + 3.0 * r2 * k[4]);
    (*J)(0, 0) = radial + 2.0 * x * x * dradial + 2.0 * p1 * y + 6.0 * p2 * x;
    (*J)(0, 1) = 2.0 * x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y;
    (*J)(1, 0) = 2.0 * x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y;
    (*J)(1, 1) = radial + 2.0 * y * y * dradial + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  return d;
}

namespace {

// Newton's method on D(x) = x_d from x = x_d; false when it does not converge or ends where D
// folds (Jacobian determinant <= 0).
bool Undistort(const Eigen::Matrix<double, 5, 1>& k, const Eigen::Vector2d& xd,
               Eigen::Vector2d& x) {
  x = xd;
  for (int it = 0; it < 50; ++it) {
    Eigen::Matrix2d J;
    const Eigen::Vector2d r = Distort(k, x, &J) - xd;
    if (r.norm() < 1e-12 * std::max(1.0, xd.norm())) return J.determinant() > 0.0;
    if (!(J.determinant() > 0.0)) return false;
    Eigen::Vector2d step = J.inverse() * r;
    // Damped: a full step from the far side of a strong lens can overshoot the fold.
    const double n = step.norm();
    if (n > 0.25) step *= 0.25 / n;
    x -= step;
  }
  return false;
}

}  // namespace

Lens MakeLens(const PinholeCamera& image, int margin_px, const char* key) {
  const Eigen::Matrix<double, 5, 1>& k = image.distortion;
  const int W = image.width_px, H = image.height_px;
  auto normalised = [&](double u, double v) {
    return Eigen::Vector2d((u - image.cx_px) / image.fx_px, (v - image.cy_px) / image.fy_px);
  };
  auto fail = [&](double u, double v, const std::string& what) {
    std::ostringstream m;
    m << key << ": the lens " << what << " at image pixel (" << u << ", " << v
      << "): D(x) must be invertible over the image (a negative k1 strong for this field of view "
         "needs a positive k2, e.g. k2 = k1^2 / 2)";
    throw core::InputError(m.str());
  };
  Lens lens;
  lens.map_x.create(H, W, CV_32FC1);
  lens.map_y.create(H, W, CV_32FC1);
  // The pinhole points every image pixel sees, and their bounding box (with the pixel's own
  // extent: the border rows and columns at their outer edges).
  std::vector<Eigen::Vector2d> seen(static_cast<std::size_t>(W) * H);
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300, r_max = 0.0;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      Eigen::Vector2d x;
      if (!Undistort(k, normalised(u, v), x)) fail(u, v, "folds over or does not invert");
      seen[static_cast<std::size_t>(v) * W + u] = x;
    }
  }
  auto extend = [&](double u, double v) {
    Eigen::Vector2d x;
    if (!Undistort(k, normalised(u, v), x)) fail(u, v, "folds over or does not invert");
    x0 = std::min(x0, x.x()), x1 = std::max(x1, x.x());
    y0 = std::min(y0, x.y()), y1 = std::max(y1, x.y());
    r_max = std::max(r_max, x.norm());
  };
  for (int u = 0; u <= W; ++u) extend(u - 0.5, -0.5), extend(u - 0.5, H - 0.5);
  for (int v = 0; v <= H; ++v) extend(-0.5, v - 0.5), extend(W - 0.5, v - 0.5);
  for (const Eigen::Vector2d& x : seen) {
    x0 = std::min(x0, x.x()), x1 = std::max(x1, x.x());
    y0 = std::min(y0, x.y()), y1 = std::max(y1, x.y());
  }
  const double cw = (x1 - x0) * image.fx_px + 2.0 * margin_px;
  const double ch = (y1 - y0) * image.fy_px + 2.0 * margin_px;
  if (!(cw <= 4.0 * W + 2.0 * margin_px && ch <= 4.0 * H + 2.0 * margin_px)) {
    std::ostringstream m;
    m << key << ": the lens sees " << cw / W << " x " << ch / H
      << " times the pinhole field of the image; at most 4 x 4 is rendered";
    throw core::InputError(m.str());
  }
  // The canvas is the image's pinhole camera shifted by whole pixels (dx, dy): where the lens
  // barely bends the rays, an image pixel then samples one canvas pixel, not an average of four.
  const double dx = std::ceil(margin_px - x0 * image.fx_px - image.cx_px);
  const double dy = std::ceil(margin_px - y0 * image.fy_px - image.cy_px);
  lens.canvas = image;
  lens.canvas.distortion.setZero();
  lens.canvas.cx_px = image.cx_px + dx;
  lens.canvas.cy_px = image.cy_px + dy;
  lens.canvas.width_px =
      static_cast<int>(std::ceil(x1 * image.fx_px + lens.canvas.cx_px)) + margin_px + 1;
  lens.canvas.height_px =
      static_cast<int>(std::ceil(y1 * image.fy_px + lens.canvas.cy_px)) + margin_px + 1;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector2d& x = seen[static_cast<std::size_t>(v) * W + u];
      lens.map_x.at<float>(v, u) = static_cast<float>(x.x() * image.fx_px + lens.canvas.cx_px);
      lens.map_y.at<float>(v, u) = static_cast<float>(x.y() * image.fy_px + lens.canvas.cy_px);
    }
  }
  // A lens that folds over between the points Newton's method checked (a fold narrower than its
  // steps) shows as a map that stops increasing along a row or down a column.
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      if ((u > 0 && !(lens.map_x.at<float>(v, u) > lens.map_x.at<float>(v, u - 1))) ||
          (v > 0 && !(lens.map_y.at<float>(v, u) > lens.map_y.at<float>(v - 1, u)))) {
        fail(u, v, "folds over (its map stops increasing)");
      }
    }
  }
  // A canvas pixel is seen when the lens puts it inside the image; beyond the farthest ray the
  // image sees, a folding lens could put it back inside, so those never count.
  const int cw_px = lens.canvas.width_px, ch_px = lens.canvas.height_px;
  lens.inside_prefix.assign(static_cast<std::size_t>(ch_px) * (cw_px + 1), 0);
  for (int v = 0; v < ch_px; ++v) {
    int* row = lens.inside_prefix.data() + static_cast<std::size_t>(v) * (cw_px + 1);
    for (int u = 0; u < cw_px; ++u) {
      const Eigen::Vector2d x((u - lens.canvas.cx_px) / image.fx_px,
                              (v - lens.canvas.cy_px) / image.fy_px);
      bool in = x.norm() <= r_max;
      if (in) {
        const Eigen::Vector2d d = Distort(k, x);
        const double ud = d.x() * image.fx_px + image.cx_px, vd = d.y() * image.fy_px + image.cy_px;
        in = ud >= -0.5 && ud < W - 0.5 && vd >= -0.5 && vd < H - 0.5;
      }
      row[u + 1] = row[u] + (in ? 1 : 0);
    }
  }
  return lens;
}

}  // namespace vsfix::sim::internal
