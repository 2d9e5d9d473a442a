// SPDX-License-Identifier: GPL-2.0-or-later
// The vein in one image: colour segmentation, thinning and the longest centre-line path
// (DetectVeinInImage); the stereo tracker that uses it is vein.cpp.
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <numeric>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>
#include <sstream>

#include "vsfix/core/error.h"
#include "vsfix/perception/vein.h"
#include "vsfix/registration/triangulation.h"

namespace vsfix::perception {
namespace {

std::vector<int> LongestPath(const std::vector<cv::Point>& nodes, const cv::Mat& index, int start,
                             std::vector<int>& dist, std::vector<int>& parent) {
  auto bfs = [&](int from) {
    std::deque<int> queue{from};
    dist[from] = 0;
    parent[from] = -1;
    std::vector<int> visited{from};
    int last = from;
    while (!queue.empty()) {
      const int n = queue.front();
      queue.pop_front();
      last = n;
      const cv::Point p = nodes[n];
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (!dx && !dy) continue;
          const int x = p.x + dx;
          const int y = p.y + dy;
          if (x < 0 || y < 0 || x >= index.cols || y >= index.rows) continue;
          const int m = index.at<int>(y, x);
          if (m < 0 || dist[m] >= 0) continue;
          dist[m] = dist[n] + 1;
          parent[m] = n;
          visited.push_back(m);
          queue.push_back(m);
        }
      }
    }
    return std::make_pair(last, visited);
  };
  auto [a, first] = bfs(start);
  for (int n : first) dist[n] = -1;
  auto [b, second] = bfs(a);
  std::vector<int> path;
  for (int n = b; n >= 0; n = parent[n]) path.push_back(n);
  // Leave the piece's nodes marked as visited (dist >= 0) for the caller.
  (void)second;
  return path;
}

}  // namespace

namespace internal {

cv::Mat ThinInBands(const cv::Mat& blob, int margin_px, int band_px) {
  cv::Mat skeleton = cv::Mat::zeros(blob.size(), CV_8U);
  const cv::Rect all(cv::Point(), blob.size());
  cv::Mat thin;
  for (int y0 = 0; y0 < blob.rows; y0 += band_px) {
    const int y1 = std::min(blob.rows, y0 + band_px);
    const int a = std::max(0, y0 - margin_px);
    const int b = std::min(blob.rows, y1 + margin_px);
    cv::Rect r = cv::boundingRect(blob.rowRange(a, b));
    if (r.area() == 0) continue;
    // Two background columns each side (OpenCV's thinning never touches a crop's border), and
    // the band's full margin rows.
    r = cv::Rect(r.x - 2, a, r.width + 4, b - a) & all;
    cv::ximgproc::thinning(blob(r), thin, cv::ximgproc::THINNING_ZHANGSUEN);
    thin.rowRange(y0 - a, y1 - a).copyTo(skeleton(cv::Rect(r.x, y0, r.width, y1 - y0)));
  }
  return skeleton;
}

}  // namespace internal

VeinImageDetection DetectVeinInImage(const cv::Mat& bgr, const VeinTrackerConfig& config) {
  VeinImageDetection det;
  if (bgr.empty()) {
    det.status = VeinStatus::kEmptyImage;
    return det;
  }
  if (bgr.type() != CV_8UC3) {
    det.status = VeinStatus::kUnsupportedType;
    return det;
  }
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  const cv::Mat red = HsvMask(hsv, config.red);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(red, labels, stats, centroids, 8, CV_32S);
  // Blob filter: area, then elongation from the component's second moments.
  std::vector<std::uint8_t> keep(static_cast<std::size_t>(n), 0);
  bool any_red = false, any_large = false;
  cv::Rect box;
  for (int k = 1; k < n; ++k) {
    any_red = true;
    const int area = stats.at<int>(k, cv::CC_STAT_AREA);
    if (area < config.min_component_area_px) continue;
    any_large = true;
    const cv::Rect r(stats.at<int>(k, cv::CC_STAT_LEFT), stats.at<int>(k, cv::CC_STAT_TOP),
                     stats.at<int>(k, cv::CC_STAT_WIDTH), stats.at<int>(k, cv::CC_STAT_HEIGHT));
    const cv::Moments m = cv::moments(labels(r) == k, true);
    const double a = m.mu20 / m.m00, b = m.mu11 / m.m00, c = m.mu02 / m.m00;
    const double root = std::sqrt(0.25 * (a - c) * (a - c) + b * b);
    const double l1 = 0.5 * (a + c) + root, l2 = 0.5 * (a + c) - root;
    const double elongation = l2 > 1e-9 ? std::sqrt(l1 / l2) : 1e9;
    if (elongation < config.min_elongation) continue;
    keep[static_cast<std::size_t>(k)] = 1;
    det.area_px += area;
    box = box.area() == 0 ? r : (box | r);
  }
  if (det.area_px == 0) {
    det.status = any_red && !any_large ? VeinStatus::kTooSmall : VeinStatus::kNoVein;
    return det;
  }
  if (det.area_px < config.min_vein_area_px) {
    det.status = VeinStatus::kTooSmall;
    return det;
  }
  det.mask = cv::Mat::zeros(bgr.size(), CV_8U);
  for (int y = box.y; y < box.y + box.height; ++y) {
    const int* l = labels.ptr<int>(y);
    uchar* out = det.mask.ptr<uchar>(y);
    for (int x = box.x; x < box.x + box.width; ++x)
      if (keep[static_cast<std::size_t>(l[x])]) out[x] = 255;
  }
  // Skeleton and width inside the blobs' box (plus a border so thinning sees background).
  const cv::Rect crop =
      (box + cv::Size(4, 4) - cv::Point(2, 2)) & cv::Rect(cv::Point(), bgr.size());
  const cv::Mat blob = det.mask(crop);
  cv::Mat dist;
  cv::distanceTransform(blob, dist, cv::DIST_L2, cv::DIST_MASK_5);
  double max_dist = 0;
  cv::minMaxLoc(dist, nullptr, &max_dist);
  const cv::Mat skeleton =
      internal::ThinInBands(blob, 2 * static_cast<int>(std::ceil(max_dist)) + 4, 64);
  std::vector<cv::Point> nodes;
  cv::findNonZero(skeleton, nodes);
  if (static_cast<int>(nodes.size()) < config.min_path_points) {
    det.status = VeinStatus::kTooSmall;
    return det;
  }
  cv::Mat index(crop.size(), CV_32S, cv::Scalar(-1));
  std::vector<float> widths;
  widths.reserve(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    index.at<int>(nodes[i]) = static_cast<int>(i);
    widths.push_back(dist.at<float>(nodes[i]));
  }
  std::nth_element(widths.begin(), widths.begin() + widths.size() / 2, widths.end());
  // The distance to the nearest background pixel centre is half the width plus half a pixel.
  det.width_px = std::max(0.0, 2.0 * widths[widths.size() / 2] - 1.0);
  // Order: the longest path of each skeleton piece, pieces chained along the principal axis.
  // Skeleton points where the blob is narrower than min_width_ratio of its median width lie on
  // a partly covered vein (the tool's edge over it): their centre is off the vein's, drop them.
  // After chaining, pieces are trimmed by half a width at their inner ends (where thinning forks
  // at a cut end); the vein's own two ends are kept.
  const float min_dist = static_cast<float>(config.min_width_ratio) * widths[widths.size() / 2];
  const int trim = static_cast<int>(std::ceil(0.5 * det.width_px));
  std::vector<int> node_dist(nodes.size(), -1), parent(nodes.size(), -1);
  std::vector<std::vector<Eigen::Vector2d>> pieces;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (node_dist[i] >= 0) continue;
    const std::vector<int> path = LongestPath(nodes, index, static_cast<int>(i), node_dist, parent);
    std::size_t k = 0;
    while (k < path.size()) {
      while (k < path.size() && dist.at<float>(nodes[path[k]]) < min_dist) ++k;
      std::size_t end = k;
      while (end < path.size() && dist.at<float>(nodes[path[end]]) >= min_dist) ++end;
      if (end - k >= static_cast<std::size_t>(config.min_piece_points + 2 * trim)) {
        std::vector<Eigen::Vector2d> piece;
        for (std::size_t j = k; j < end; ++j)
          piece.emplace_back(nodes[path[j]].x + crop.x, nodes[path[j]].y + crop.y);
        pieces.push_back(std::move(piece));
      }
      k = end;
    }
  }
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  std::size_t count = 0;
  for (const auto& piece : pieces)
    for (const auto& p : piece) mean += p, ++count;
  if (count < static_cast<std::size_t>(config.min_path_points)) {
    det.status = VeinStatus::kTooSmall;
    return det;
  }
  mean /= static_cast<double>(count);
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& piece : pieces)
    for (const auto& p : piece) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  Eigen::Vector2d axis = eig.eigenvectors().col(1);
  // A sign both images agree on: downward for a mostly vertical vein, else rightward.
  if ((std::abs(axis.y()) >= std::abs(axis.x()) ? axis.y() : axis.x()) < 0) axis = -axis;
  for (auto& piece : pieces) {
    if (axis.dot(piece.back() - piece.front()) < 0) std::reverse(piece.begin(), piece.end());
  }
  std::vector<std::size_t> order(pieces.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return axis.dot(pieces[a][pieces[a].size() / 2]) < axis.dot(pieces[b][pieces[b].size() / 2]);
  });
  for (std::size_t k = 0; k < order.size(); ++k) {
    auto& piece = pieces[order[k]];
    if (k + 1 < order.size()) piece.erase(piece.end() - trim, piece.end());
    if (k > 0) piece.erase(piece.begin(), piece.begin() + trim);
    if (!det.path_px.empty())
      det.max_gap_px = std::max(det.max_gap_px, (piece.front() - det.path_px.back()).norm());
    det.path_px.insert(det.path_px.end(), piece.begin(), piece.end());
    det.pieces_px.push_back(piece);
  }
  det.pieces = static_cast<int>(pieces.size());
  det.status = VeinStatus::kOk;
  return det;
}

}  // namespace vsfix::perception
