// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/perception/connector.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "vsfix/core/error.h"

namespace vsfix::perception {

namespace {

bool Positive(double v) { return v > 0.0 && std::isfinite(v); }

void CheckGrayImage(const cv::Mat& gray, const char* who) {
  if (gray.type() != CV_8UC1) {
    throw core::InputError(std::string(who) + ": image must be 8-bit grey (CV_8UC1), got type " +
                           std::to_string(gray.type()));
  }
}

double WrapPi(double a) {
  a = std::fmod(a + std::numbers::pi, 2.0 * std::numbers::pi);
  if (a < 0.0) a += 2.0 * std::numbers::pi;
  return a - std::numbers::pi;
}

double YawOf(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

Eigen::Vector2d Project(const Eigen::Matrix3d& K, const Eigen::Vector3d& p_C) {
  return {K(0, 0) * p_C.x() / p_C.z() + K(0, 2), K(1, 1) * p_C.y() / p_C.z() + K(1, 2)};
}

// Median grey of a subsampled image (every 4th pixel of every 4th row): the light level that the
// dark/light threshold scales with.
double MedianGray(const cv::Mat& gray) {
  std::array<int, 256> hist{};
  int n = 0;
  for (int v = 0; v < gray.rows; v += 4) {
    const std::uint8_t* row = gray.ptr<std::uint8_t>(v);
    for (int u = 0; u < gray.cols; u += 4, ++n) ++hist[row[u]];
  }
  int acc = 0;
  for (int g = 0; g < 256; ++g) {
    acc += hist[g];
    if (2 * acc >= n) return g;
  }
  return 255.0;
}

// Bilinear grey value; false outside the image.
inline bool Sample(const cv::Mat& gray, double u, double v, double& value) {
  if (u < 0.0 || v < 0.0 || u > gray.cols - 1.001 || v > gray.rows - 1.001) return false;
  const int u0 = static_cast<int>(u), v0 = static_cast<int>(v);
  const double fu = u - u0, fv = v - v0;
  const std::uint8_t* r0 = gray.ptr<std::uint8_t>(v0);
  const std::uint8_t* r1 = gray.ptr<std::uint8_t>(v0 + 1);
  value =
      (1 - fv) * ((1 - fu) * r0[u0] + fu * r0[u0 + 1]) + fv * ((1 - fu) * r1[u0] + fu * r1[u0 + 1]);
  return true;
}

inline bool Masked(const cv::Mat& mask, double u, double v) {
  if (mask.empty()) return false;
  const int iu = static_cast<int>(std::lround(u)), iv = static_cast<int>(std::lround(v));
  if (iu < 0 || iv < 0 || iu >= mask.cols || iv >= mask.rows) return true;
  return mask.at<std::uint8_t>(iv, iu) != 0;
}

// A straight side of the rectangle fitted to sub-pixel edge points.
struct Side {
  bool valid = false;
  Eigen::Vector2d point = Eigen::Vector2d::Zero();  // on the line
  Eigen::Vector2d dir = Eigen::Vector2d::UnitX();   // unit
  double sum_sq = 0.0;                              // sum of squared point-line distances
  int points = 0;
};

// Sub-pixel edge points along one side: from `from` to `to` (the side as the minimum-area rectangle
// has it), probing along the outward normal `out` (4 px in, 8 px out) for the dark-to-light
// mid-level crossing. A probe that runs into the mask or the image border, or sees no contrast, is
// dropped: that part of the side is hidden.
Side FitSide(const cv::Mat& gray, const cv::Mat& mask, const Eigen::Vector2d& from,
             const Eigen::Vector2d& to, const Eigen::Vector2d& out) {
  constexpr double kProbe = 4.0;       // px inside the coarse edge
  constexpr double kOuter = 8.0;       // px outside it
  constexpr double kStep = 0.5;        // px between profile samples
  constexpr double kMinContrast = 30;  // grey levels between inside and outside
  constexpr int kProfile = static_cast<int>((kProbe + kOuter) / kStep) + 1;
  // The outside level is the median of the samples from 3.5 px out (past the flank of an edge
  // blurred by up to 1.5 px) to the probe's end at 8 px: the bare board. The mean of the two
  // outermost samples (4 px out, as before) took in the blurred flank of a bright silkscreen
  // outline 2-3 px outside and moved every side out (measured on the textured board of
  // tests/perception/connector_test.cpp: lateral RMS 0.062 mm against 0.017 mm on a bare board;
  // with this median 0.020 mm).
  constexpr int kOutsideFrom = static_cast<int>((kProbe + 3.5) / kStep);
  constexpr int kOutside = kProfile - kOutsideFrom;
  const double length = (to - from).norm();
  Side side;
  if (length < 4.0) return side;
  const int n = std::clamp(static_cast<int>(length * 0.7), 2, 200);
  struct Probe {
    Eigen::Vector2d q;
    std::array<double, kProfile> g;
    double dark, light;
  };
  std::vector<Probe> probes;
  probes.reserve(n);
  int unseen = 0;  // probes into the mask, the border or without contrast: that part is hidden
  for (int i = 0; i < n; ++i) {
    const double s = 0.15 + 0.7 * (n == 1 ? 0.5 : static_cast<double>(i) / (n - 1));
    Probe p;
    p.q = from + s * (to - from);
    bool ok = true;
    for (int k = 0; k < kProfile && ok; ++k) {
      const double t = -kProbe + k * kStep;
      const Eigen::Vector2d x = p.q + t * out;
      ok = Sample(gray, x.x(), x.y(), p.g[k]) && !(t >= -1.0 && Masked(mask, x.x(), x.y()));
    }
    if (!ok) {
      ++unseen;
      continue;
    }
    p.dark = 0.5 * (p.g[0] + p.g[1]);
    std::array<double, kOutside> outside;
    std::copy(p.g.begin() + kOutsideFrom, p.g.end(), outside.begin());
    std::nth_element(outside.begin(), outside.begin() + kOutside / 2, outside.end());
    p.light = outside[kOutside / 2];
    if (p.light - p.dark < kMinContrast) {
      ++unseen;
      continue;
    }
    probes.push_back(p);
  }
  // A probe whose outside is all brighter than the side's bare board (it ends on a solder pad or
  // print) sees a staircase, whose mid-level crossing lies out on its first step: dropped, as
  // seen-but-unusable.
  std::vector<double> lights;
  lights.reserve(probes.size());
  for (const Probe& p : probes) lights.push_back(p.light);
  double board = 0.0;
  if (!lights.empty()) {
    const std::size_t quarter = lights.size() / 4;
    std::nth_element(lights.begin(), lights.begin() + quarter, lights.end());
    board = lights[quarter];
  }
  std::vector<Eigen::Vector2d> pts;
  pts.reserve(probes.size());
  for (const Probe& p : probes) {
    if (p.light > board + std::max(15.0, 0.15 * (board - p.dark))) continue;
    const double level = 0.5 * (p.dark + p.light);
    // Last crossing of the mid level going outwards (the edge nearest the light side).
    int k_cross = -1;
    for (int k = kOutsideFrom; k >= 0; --k) {
      if (p.g[k] < level && p.g[k + 1] >= level) {
        k_cross = k;
        break;
      }
    }
    if (k_cross < 0) continue;
    const double frac = (level - p.g[k_cross]) / (p.g[k_cross + 1] - p.g[k_cross]);
    pts.push_back(p.q + (-kProbe + (k_cross + frac) * kStep) * out);
  }
  // Enough of the side must be seen: probes lost to pads count as seen.
  const int seen_needed = std::max(4, static_cast<int>(0.6 * n));
  if (n - unseen < seen_needed || static_cast<int>(pts.size()) < std::max(4, (n - unseen) / 3)) {
    return side;
  }
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  side.valid = true;
  side.point = mean;
  side.dir = es.eigenvectors().col(1);
  side.sum_sq = es.eigenvalues()(0);
  side.points = static_cast<int>(pts.size());
  return side;
}

// Intersection of two lines given by point and direction.
Eigen::Vector2d Intersect(const Eigen::Vector2d& p0, const Eigen::Vector2d& d0,
                          const Eigen::Vector2d& p1, const Eigen::Vector2d& d1) {
  Eigen::Matrix2d A;
  A << d0, -d1;
  const Eigen::Vector2d st = A.colPivHouseholderQr().solve(p1 - p0);
  return p0 + st(0) * d0;
}

// Extent (px) of the visible part, from the fitted side through `from` to the coarse (thresholded)
// edge `to` where the part disappears, along `dir`. Where it disappears under the subsystem mask,
// the mask's growth (margin_px) hid that much more of it.
double VisibleExtent(const cv::Mat& mask, const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                     const Eigen::Vector2d& dir, int margin_px) {
  double extent = (to - from).dot(dir);
  const Eigen::Vector2d beyond = to + (margin_px + 1.0) * dir;
  if (!mask.empty() && beyond.x() >= 0 && beyond.y() >= 0 && beyond.x() < mask.cols - 1 &&
      beyond.y() < mask.rows - 1 && Masked(mask, beyond.x(), beyond.y())) {
    extent += margin_px;
  }
  return extent;
}

// Area fraction of the convex quadrilateral `corners` (px) that lies inside the image and outside
// the occluders (convex polygons in front of it): the visible share of a connector whose full
// outline is known, by exact polygon intersection (OpenCV's intersectConvexConvex).
double VisibleAreaFraction(const std::array<Eigen::Vector2d, 4>& corners, cv::Size image,
                           const std::vector<std::vector<cv::Point2f>>& occluders) {
  std::vector<cv::Point2f> quad;
  for (const Eigen::Vector2d& p : corners) quad.emplace_back(p.x(), p.y());
  const double full = std::abs(cv::contourArea(quad));
  if (!(full > 0.0)) return 0.0;
  // Pixel centres are integers, so the image covers [-0.5, size - 0.5].
  const float w = static_cast<float>(image.width) - 0.5f,
              h = static_cast<float>(image.height) - 0.5f;
  const std::vector<cv::Point2f> frame = {{-0.5f, -0.5f}, {w, -0.5f}, {w, h}, {-0.5f, h}};
  std::vector<cv::Point2f> seen;
  const double in_image = cv::intersectConvexConvex(quad, frame, seen);
  if (!(in_image > 0.0)) return 0.0;
  // Inclusion-exclusion over every subset of the occluders (the subsystem has two: PCB and in-hand
  // connector): area(seen and (A or B or ...)) = sum over non-empty subsets S of
  // (-1)^(|S| + 1) area(seen and every member of S). Intersections of convex polygons are convex,
  // so each term is one more intersectConvexConvex; a subset whose intersection is empty ends
  // its branch.
  double hidden = 0.0;
  const auto add_subsets = [&](const auto& self, const std::vector<cv::Point2f>& common,
                               std::size_t from, double sign) -> void {
    for (std::size_t i = from; i < occluders.size(); ++i) {
      std::vector<cv::Point2f> part;
      if (occluders[i].size() < 3 || cv::intersectConvexConvex(common, occluders[i], part) <= 0.0)
        continue;
      hidden += sign * std::abs(cv::contourArea(part));
      self(self, part, i + 1, -sign);
    }
  };
  add_subsets(add_subsets, seen, 0, 1.0);
  return std::clamp((in_image - hidden) / full, 0.0, 1.0);
}

struct Candidate {
  bool usable = false;
  core::Isometry3d X_CB = core::Isometry3d::Identity();
  double visible_fraction = 0.0;
  double residual_px = 0.0;
  std::array<Eigen::Vector2d, 4> corners{};
  double area_px = 0.0;
};

// From one rectangle candidate to a pose: sub-pixel sides, the hidden side rebuilt from the
// known aspect ratio, depth from the width (000 eq. (4)) and yaw from the rectangle angle.
Candidate PoseFromRectangle(const cv::Mat& gray, const cv::Mat& mask,
                            const std::vector<std::vector<cv::Point2f>>& occluders,
                            const cv::RotatedRect& rr, const Eigen::Matrix3d& K,
                            const ConnectorModel& model, const std::optional<double>& yaw_expected,
                            int mask_margin_px) {
  Candidate c;
  const double aspect = model.height_m / model.width_m;
  // Long axis e and short axis n of the coarse rectangle.
  const double ang = rr.angle * std::numbers::pi / 180.0;
  Eigen::Vector2d e(std::cos(ang), std::sin(ang));
  double half_long = 0.5 * rr.size.width, half_short = 0.5 * rr.size.height;
  if (rr.size.height > rr.size.width) {
    e = Eigen::Vector2d(-e.y(), e.x());
    std::swap(half_long, half_short);
  }
  const Eigen::Vector2d n(-e.y(), e.x());
  const Eigen::Vector2d c0(rr.center.x, rr.center.y);
  // Sides: 0 long at -n, 1 long at +n, 2 short at -e, 3 short at +e.
  const Eigen::Vector2d a = c0 - half_long * e, b = c0 + half_long * e;
  std::array<Side, 4> sides = {FitSide(gray, mask, a - half_short * n, b - half_short * n, -n),
                               FitSide(gray, mask, a + half_short * n, b + half_short * n, n),
                               FitSide(gray, mask, c0 - half_long * e - half_short * n,
                                       c0 - half_long * e + half_short * n, -e),
                               FitSide(gray, mask, c0 + half_long * e - half_short * n,
                                       c0 + half_long * e + half_short * n, e)};
  // Orient the fitted directions: long sides along e, short sides along n.
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d& ref = i < 2 ? e : n;
    if (sides[i].dir.dot(ref) < 0.0) sides[i].dir = -sides[i].dir;
  }
  const bool long_ok = sides[0].valid && sides[1].valid;
  const bool short_ok = sides[2].valid && sides[3].valid;
  Eigen::Vector2d e_fit = e;
  if (sides[0].valid || sides[1].valid) {
    e_fit = ((sides[0].valid ? sides[0].dir : Eigen::Vector2d::Zero()) +
             (sides[1].valid ? sides[1].dir : Eigen::Vector2d::Zero()))
                .normalized();
  } else {
    return c;
  }
  const Eigen::Vector2d n_fit(-e_fit.y(), e_fit.x());
  double width_px = 0.0, height_px = 0.0, visible = 1.0;
  if (short_ok) {
    width_px = std::abs((sides[3].point - sides[2].point).dot(e_fit));
    if (long_ok) {
      height_px = std::abs((sides[1].point - sides[0].point).dot(n_fit));
      if (std::abs(height_px / width_px - aspect) > 0.25 * aspect) return c;  // not our part
      visible = std::min(1.0, height_px / (aspect * width_px));
    } else {
      // A long side is hidden (000: the connector disappears along its short axis as they mate):
      // rebuild it from the visible one and the known aspect ratio.
      height_px = aspect * width_px;
      const int k = sides[0].valid ? 0 : 1;
      const int hidden = 1 - k;
      const double sign = hidden == 1 ? 1.0 : -1.0;
      sides[hidden].point = sides[k].point + sign * height_px * n_fit;
      sides[hidden].dir = sides[k].dir;
      const Eigen::Vector2d edge = c0 + sign * half_short * n;  // coarse end of the visible part
      visible = std::min(
          1.0, VisibleExtent(mask, sides[k].point, edge, sign * n_fit, mask_margin_px) / height_px);
    }
  } else if (long_ok) {
    height_px = std::abs((sides[1].point - sides[0].point).dot(n_fit));
    width_px = height_px / aspect;
    if (!(sides[2].valid || sides[3].valid)) return c;
    const int k = sides[2].valid ? 2 : 3;
    const int hidden = 5 - k;
    const double sign = hidden == 3 ? 1.0 : -1.0;
    sides[hidden].point = sides[k].point + sign * width_px * e_fit;
    sides[hidden].dir = sides[k].dir;
    const Eigen::Vector2d edge = c0 + sign * half_long * e;
    visible = std::min(
        1.0, VisibleExtent(mask, sides[k].point, edge, sign * e_fit, mask_margin_px) / width_px);
  } else {
    return c;
  }
  c.corners = {Intersect(sides[0].point, sides[0].dir, sides[2].point, sides[2].dir),
               Intersect(sides[0].point, sides[0].dir, sides[3].point, sides[3].dir),
               Intersect(sides[1].point, sides[1].dir, sides[3].point, sides[3].dir),
               Intersect(sides[1].point, sides[1].dir, sides[2].point, sides[2].dir)};
  // The centre of a projected rectangle is where its diagonals cross.
  const Eigen::Vector2d centre = Intersect(c.corners[0], c.corners[2] - c.corners[0], c.corners[1],
                                           c.corners[3] - c.corners[1]);
  double sum_sq = 0.0;
  int points = 0;
  for (const Side& s : sides) {
    sum_sq += s.sum_sq;
    points += s.points;
  }
  c.residual_px = points > 0 ? std::sqrt(sum_sq / points) : 0.0;
  // The visible fraction from geometry: the full outline (visible sides, the rest rebuilt from the
  // aspect ratio) against the image and the grasped subsystem's outline where it was found. The
  // coarse estimate above (fitted side to the thresholded contour's end) reads ~1.6 px short (the
  // contour runs through pixel centres and the grown mask is rasterised), 0.05-0.07 of the short
  // side near mating, so it decides only when it is lower by more than kUnmodelledHiding: then
  // something the model does not know (a tool, a cable) hides the part.
  constexpr double kUnmodelledHiding = 0.1;
  const double geometric = VisibleAreaFraction(c.corners, gray.size(), occluders);
  if (!(visible < geometric - kUnmodelledHiding)) visible = geometric;
  // 000 eq. (4): Z = f D / d, X = (x - cx) Z / f, Y = (y - cy) Z / f.
  const double f = 0.5 * (K(0, 0) + K(1, 1));
  const double z = f * model.width_m / width_px;
  const Eigen::Vector3d t_C((centre.x() - K(0, 2)) * z / K(0, 0),
                            (centre.y() - K(1, 2)) * z / K(1, 1), z);
  double yaw = std::atan2(e_fit.y(), e_fit.x());
  if (yaw_expected) {
    if (std::abs(WrapPi(yaw + std::numbers::pi - *yaw_expected)) <
        std::abs(WrapPi(yaw - *yaw_expected))) {
      yaw = WrapPi(yaw + std::numbers::pi);
    }
  } else if (yaw > 0.5 * std::numbers::pi) {
    yaw -= std::numbers::pi;
  } else if (yaw <= -0.5 * std::numbers::pi) {
    yaw += std::numbers::pi;
  }
  c.X_CB = core::Isometry3d::Identity();
  c.X_CB.translation() = t_C;
  c.X_CB.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  c.visible_fraction = visible;
  c.area_px = width_px * height_px;
  c.usable = std::isfinite(z) && z > 0.0;
  return c;
}

core::Isometry3d SubsystemPose(const core::Isometry3d& X_CS_nominal, double dz, double ry) {
  core::Isometry3d X_CS = X_CS_nominal;
  X_CS.rotate(Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY()));
  X_CS.pretranslate(Eigen::Vector3d(0.0, 0.0, dz));
  return X_CS;
}

// The grasped subsystem's outline in the image (in-hand connector, PCB): two convex quadrilaterals,
// none when a corner is behind the camera.
std::vector<std::vector<cv::Point2f>> SubsystemOutline(const Eigen::Matrix3d& K,
                                                       const SubsystemModel& model,
                                                       const ConnectorModel& connector,
                                                       const core::Isometry3d& X_CS) {
  const double hw = 0.5 * connector.width_m, hh = 0.5 * connector.height_m;
  const double pw = 0.5 * model.pcb_width_m;
  const std::array<std::array<Eigen::Vector2d, 4>, 2> polygons = {
      {{Eigen::Vector2d(-hw, -hh), Eigen::Vector2d(hw, -hh), Eigen::Vector2d(hw, hh),
        Eigen::Vector2d(-hw, hh)},
       {Eigen::Vector2d(-pw, -model.pcb_height_m), Eigen::Vector2d(pw, -model.pcb_height_m),
        Eigen::Vector2d(pw, 0.0), Eigen::Vector2d(-pw, 0.0)}}};
  std::vector<std::vector<cv::Point2f>> out;
  for (const auto& poly : polygons) {
    std::vector<cv::Point2f> pts;
    for (const auto& p_S : poly) {
      const Eigen::Vector3d p_C = X_CS * Eigen::Vector3d(p_S.x(), p_S.y(), 0.0);
      if (p_C.z() <= 1e-6) return {};
      const Eigen::Vector2d uv = Project(K, p_C);
      pts.emplace_back(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
    }
    out.push_back(std::move(pts));
  }
  return out;
}

void FillSubsystemMask(const std::vector<std::vector<cv::Point2f>>& outline, int margin_px,
                       cv::Mat& mask) {
  mask.setTo(0);
  for (const auto& poly : outline) {
    std::vector<cv::Point> pts;
    for (const cv::Point2f& p : poly) {
      pts.emplace_back(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
    }
    cv::fillConvexPoly(mask, pts, cv::Scalar(255));
    if (margin_px > 0) {
      cv::polylines(mask, std::vector<std::vector<cv::Point>>{pts}, true, cv::Scalar(255),
                    2 * margin_px + 1);
    }
  }
}

}  // namespace

void ConnectorModel::Validate() const {
  if (!Positive(width_m)) core::FailField("perception.connector.width_m", "> 0", width_m);
  if (!Positive(height_m)) core::FailField("perception.connector.height_m", "> 0", height_m);
}

void SubsystemModel::Validate() const {
  connector.Validate();
  if (!Positive(pcb_width_m))
    core::FailField("perception.subsystem.pcb_width_m", "> 0", pcb_width_m);
  if (!Positive(pcb_height_m))
    core::FailField("perception.subsystem.pcb_height_m", "> 0", pcb_height_m);
  if (!Positive(hole_diameter_m)) {
    core::FailField("perception.subsystem.hole_diameter_m", "> 0", hole_diameter_m);
  }
  if (holes_S.size() < 2) {
    core::FailField("perception.subsystem.holes_S size", ">= 2",
                    static_cast<double>(holes_S.size()));
  }
  if (!core::IsRotation(X_CS_nominal.linear())) {
    core::FailField("perception.subsystem.X_CS_nominal rotation", "orthonormal", 0.0);
  }
  if (!(X_CS_nominal.translation().z() > 0.0)) {
    core::FailField("perception.subsystem.X_CS_nominal z", "> 0 (in front of the camera)",
                    X_CS_nominal.translation().z());
  }
}

void ConnectorDetectorConfig::Validate() const {
  if (!(threshold_fraction_of_median > 0.0 && threshold_fraction_of_median < 1.0)) {
    core::FailField("perception.connector_detector.threshold_fraction_of_median", "in (0, 1)",
                    threshold_fraction_of_median);
  }
  if (!Positive(gate_translation_m)) {
    core::FailField("perception.connector_detector.gate_translation_m", "> 0", gate_translation_m);
  }
  if (!Positive(gate_rotation_rad)) {
    core::FailField("perception.connector_detector.gate_rotation_rad", "> 0", gate_rotation_rad);
  }
  if (!(min_visible_fraction >= 0.0 && min_visible_fraction <= 1.0)) {
    core::FailField("perception.connector_detector.min_visible_fraction", "in [0, 1]",
                    min_visible_fraction);
  }
  if (mask_margin_px < 0)
    core::FailField("perception.connector_detector.mask_margin_px", ">= 0", mask_margin_px);
  if (!(min_rectangularity > 0.0 && min_rectangularity <= 1.0)) {
    core::FailField("perception.connector_detector.min_rectangularity", "in (0, 1]",
                    min_rectangularity);
  }
  if (!Positive(min_width_px))
    core::FailField("perception.connector_detector.min_width_px", "> 0", min_width_px);
}

core::Detection ConnectorDetection::ToDetection(int object_id) const {
  core::Detection d;
  d.stamp = stamp;
  d.frame_index = frame_index;
  d.object_id = object_id;
  d.status = status;
  d.X_CO = X_CB;
  d.visible_fraction = visible_fraction;
  d.residual_px = residual_px;
  d.quality = quality;
  return d;
}

ConnectorDetector::ConnectorDetector(ConnectorDetectorConfig config)
    : config_((config.Validate(), config)) {}

GraspedSubsystem ConnectorDetector::DetectGraspedSubsystem(const cv::Mat& gray,
                                                           const Eigen::Matrix3d& K,
                                                           const SubsystemModel& model) {
  CheckGrayImage(gray, "perception.connector_detector.DetectGraspedSubsystem");
  model.Validate();
  GraspedSubsystem out;
  out.X_CS = model.X_CS_nominal;
  const double threshold = config_.threshold_fraction_of_median * MedianGray(gray);

  // The holes' nominal image positions and the ROI around them.
  const double z0 = model.X_CS_nominal.translation().z();
  const double hole_radius_px = 0.5 * K(0, 0) * model.hole_diameter_m / z0;
  std::vector<Eigen::Vector2d> nominal_px;
  double u0 = 1e18, u1 = -1e18, v0 = 1e18, v1 = -1e18;
  for (const Eigen::Vector2d& h : model.holes_S) {
    const Eigen::Vector2d uv = Project(K, model.X_CS_nominal * Eigen::Vector3d(h.x(), h.y(), 0.0));
    nominal_px.push_back(uv);
    u0 = std::min(u0, uv.x());
    u1 = std::max(u1, uv.x());
    v0 = std::min(v0, uv.y());
    v1 = std::max(v1, uv.y());
  }
  const double search_px = 6.0 * hole_radius_px + 10.0;
  const cv::Rect roi =
      cv::Rect(
          cv::Point(static_cast<int>(u0 - search_px), static_cast<int>(v0 - search_px)),
          cv::Point(static_cast<int>(u1 + search_px) + 1, static_cast<int>(v1 + search_px) + 1)) &
      cv::Rect(0, 0, gray.cols, gray.rows);
  std::vector<Eigen::Vector2d> measured(model.holes_S.size());
  std::vector<bool> found(model.holes_S.size(), false);
  if (roi.area() > 0) {
    cv::Mat binary;
    cv::threshold(gray(roi), binary, threshold, 255, cv::THRESH_BINARY_INV);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(binary, contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
    const double expected_area = std::numbers::pi * hole_radius_px * hole_radius_px;
    for (const auto& contour : contours) {
      const cv::Moments m = cv::moments(contour);
      if (m.m00 < 0.3 * expected_area || m.m00 > 3.0 * expected_area) continue;
      const Eigen::Vector2d centre(m.m10 / m.m00 + roi.x, m.m01 / m.m00 + roi.y);
      for (std::size_t i = 0; i < nominal_px.size(); ++i) {
        if ((centre - nominal_px[i]).norm() < search_px - hole_radius_px &&
            (!found[i] || (centre - nominal_px[i]).norm() < (measured[i] - nominal_px[i]).norm())) {
          measured[i] = centre;
          found[i] = true;
        }
      }
    }
  }
  out.holes_found = static_cast<int>(std::count(found.begin(), found.end(), true));
  cv::Mat& mask = subsystem_mask_;
  mask.create(gray.rows, gray.cols, CV_8UC1);
  if (out.holes_found >= 2) {
    // Gauss-Newton on (dz, ry): the hole reprojection error, numeric Jacobian (2 unknowns).
    Eigen::Vector2d x = Eigen::Vector2d::Zero();
    auto residuals = [&](const Eigen::Vector2d& p) {
      Eigen::VectorXd r(2 * out.holes_found);
      const core::Isometry3d X_CS = SubsystemPose(model.X_CS_nominal, p(0), p(1));
      int k = 0;
      for (std::size_t i = 0; i < model.holes_S.size(); ++i) {
        if (!found[i]) continue;
        const Eigen::Vector2d uv =
            Project(K, X_CS * Eigen::Vector3d(model.holes_S[i].x(), model.holes_S[i].y(), 0.0));
        r.segment<2>(2 * k++) = uv - measured[i];
      }
      return r;
    };
    for (int it = 0; it < 10; ++it) {
      const Eigen::VectorXd r = residuals(x);
      Eigen::MatrixXd J(r.size(), 2);
      const std::array<double, 2> h = {1e-6, 1e-5};
      for (int j = 0; j < 2; ++j) {
        Eigen::Vector2d xp = x;
        xp(j) += h[j];
        J.col(j) = (residuals(xp) - r) / h[j];
      }
      const Eigen::Vector2d step = (J.transpose() * J).ldlt().solve(-J.transpose() * r);
      x += step;
      if (step.norm() < 1e-10) break;
    }
    const Eigen::VectorXd r = residuals(x);
    out.residual_px = std::sqrt(r.squaredNorm() / out.holes_found);
    out.dz_m = x(0);
    out.ry_rad = x(1);
    out.X_CS = SubsystemPose(model.X_CS_nominal, x(0), x(1));
    out.status = core::DetectionStatus::kOk;
  }
  // Not found: the mask of the nominal pose, so that Detect still ignores the subsystem.
  subsystem_outline_ = SubsystemOutline(K, model, model.connector, out.X_CS);
  FillSubsystemMask(subsystem_outline_, config_.mask_margin_px, mask);
  out.mask = mask.clone();
  return out;
}

ConnectorDetection ConnectorDetector::Detect(const cv::Mat& gray, const DetectorContext& context) {
  ConnectorDetection out;
  out.stamp = context.stamp;
  out.frame_index = context.frame_index;
  if (gray.empty()) return out;
  CheckGrayImage(gray, "perception.connector_detector.Detect");
  context.connector.Validate();
  const Eigen::Matrix3d& K = context.K;
  const double threshold = config_.threshold_fraction_of_median * MedianGray(gray);
  const bool subsystem = subsystem_mask_.size() == gray.size();
  const cv::Mat mask = subsystem ? subsystem_mask_ : cv::Mat();
  static const std::vector<std::vector<cv::Point2f>> kNoOutline;
  const std::vector<std::vector<cv::Point2f>>& outline =
      subsystem ? subsystem_outline_ : kNoOutline;

  // Search region: around the expected pose, grown by the gate; else the whole image.
  cv::Rect roi(0, 0, gray.cols, gray.rows);
  std::optional<double> yaw_expected;
  if (context.X_CB_expected) {
    const core::Isometry3d& X = *context.X_CB_expected;
    yaw_expected = YawOf(X.linear());
    const double z = X.translation().z() - config_.gate_translation_m;
    if (z > 1e-3) {
      const Eigen::Vector2d c = Project(K, X.translation());
      const double radius_m =
          0.5 * std::hypot(context.connector.width_m, context.connector.height_m) +
          1.5 * config_.gate_translation_m;
      const double r = K(0, 0) * radius_m / z + 8.0;
      roi = cv::Rect(cv::Point(static_cast<int>(c.x() - r), static_cast<int>(c.y() - r)),
                     cv::Point(static_cast<int>(c.x() + r) + 1, static_cast<int>(c.y() + r) + 1)) &
            roi;
      if (roi.area() <= 0) return out;
    }
  }
  cv::threshold(gray(roi), binary_, threshold, 255, cv::THRESH_BINARY_INV);
  if (!mask.empty()) binary_.setTo(0, mask(roi));
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(binary_, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);

  const double aspect = context.connector.height_m / context.connector.width_m;
  const double min_area = config_.min_width_px * config_.min_width_px * aspect * 0.3;
  std::optional<Candidate> best;
  double best_score = 1e18;
  for (auto& contour : contours) {
    const double area = cv::contourArea(contour);
    if (area < min_area) continue;
    for (auto& p : contour) p += roi.tl();
    const cv::RotatedRect rr = cv::minAreaRect(contour);
    if (std::max(rr.size.width, rr.size.height) < config_.min_width_px) continue;
    if (area < config_.min_rectangularity * rr.size.area()) continue;
    const Candidate c = PoseFromRectangle(gray, mask, outline, rr, K, context.connector,
                                          yaw_expected, config_.mask_margin_px);
    if (!c.usable) continue;
    ++out.candidates;
    double score = -c.area_px;
    if (context.X_CB_expected) {
      const double dt = core::TranslationDistance(*context.X_CB_expected, c.X_CB);
      const double dr = core::RotationDistance(*context.X_CB_expected, c.X_CB);
      if (dt > config_.gate_translation_m || dr > config_.gate_rotation_rad) continue;
      score = dt / config_.gate_translation_m + dr / config_.gate_rotation_rad;
    }
    if (score < best_score) {
      best_score = score;
      best = c;
    }
  }
  if (!best) {
    out.status =
        out.candidates > 0 ? core::DetectionStatus::kRejected : core::DetectionStatus::kNotFound;
    return out;
  }
  out.X_CB = best->X_CB;
  out.visible_fraction = best->visible_fraction;
  out.residual_px = best->residual_px;
  out.corners_px = best->corners;
  if (best->visible_fraction < config_.min_visible_fraction) {
    out.status = core::DetectionStatus::kPartlyHidden;
  } else {
    out.status = core::DetectionStatus::kOk;
    out.quality = best->visible_fraction / (1.0 + best->residual_px);
  }
  return out;
}

}  // namespace vsfix::perception
