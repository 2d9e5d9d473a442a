// SPDX-License-Identifier: GPL-2.0-or-later
#include <algorithm>
#include <string>

#include "vsfix/core/error.h"
#include "vsfix/perception/apriltag.h"

namespace vsfix::perception {

void AprilTagGrid::Validate() const {
  core::RequireField(cols >= 1 && cols <= 100, "apriltag grid cols", "in [1, 100]", cols);
  core::RequireField(rows >= 1 && rows <= 100, "apriltag grid rows", "in [1, 100]", rows);
  core::RequireField(tag_size_m > 0.0 && tag_size_m < 10.0, "apriltag grid tag_size_m",
                     "in (0, 10)", tag_size_m);
  core::RequireField(gap_m >= 0.0 && gap_m < 10.0, "apriltag grid gap_m", "in [0, 10)", gap_m);
  core::RequireField(first_id >= 0 && first_id < 1000000, "apriltag grid first_id",
                     "in [0, 1000000)", first_id);
}

bool AprilTagGrid::Corners(int id, std::array<Eigen::Vector3d, 4>& out) const {
  const int k = id - first_id;
  if (k < 0 || k >= cols * rows) return false;
  const double pitch = tag_size_m + gap_m;
  const Eigen::Vector3d centre((k % cols + 0.5) * pitch, (k / cols + 0.5) * pitch, 0.0);
  const std::array<Eigen::Vector3d, 4> in_tag = TagCornersInTag(tag_size_m);
  for (int i = 0; i < 4; ++i) out[static_cast<std::size_t>(i)] = centre + in_tag[i];
  return true;
}

AprilTagGridView DetectAprilTagGrid(const cv::Mat& gray, const AprilTagGrid& grid,
                                    const AprilTagDetector& detector) {
  grid.Validate();
  AprilTagGridView view;
  std::array<Eigen::Vector3d, 4> corners;
  const std::vector<TagDetection> tags = detector.Detect(gray);
  for (const TagDetection& t : tags) {
    if (!grid.Corners(t.id, corners)) continue;
    // An id seen twice (a reflection, a second board) says neither is the board's: both left out.
    if (std::count_if(tags.begin(), tags.end(),
                      [&](const TagDetection& o) { return o.id == t.id; }) > 1) {
      continue;
    }
    ++view.tags;
    for (int i = 0; i < 4; ++i) {
      view.board_points.push_back(corners[static_cast<std::size_t>(i)]);
      // The library's pixels have the top-left pixel's centre at (0.5, 0.5).
      view.image_points.push_back(t.corners_px[static_cast<std::size_t>(i)] -
                                  Eigen::Vector2d(0.5, 0.5));
    }
  }
  return view;
}

}  // namespace vsfix::perception
