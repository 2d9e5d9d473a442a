// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "vsfix/core/transform.h"

// AprilTag fiducials: detection (the AprilTag 3 library), pose from the four corners (homography /
// IPPE, then Ceres refinement of the reprojection error), the tag's corners as 3D-2D
// correspondences for calibration, and ViSP's detector as a reference to compare against.
//
// Tag frame T (the same as ViSP's object frame O, so a TagPose's X_CT is directly comparable with
// ViSP's cMo = X_CO): origin at the centre of the tag, x towards the right of the tag as printed,
// y towards its top, z out of the printed face (towards a camera that sees the tag). Corners are
// numbered as the AprilTag library numbers them (counter-clockwise in the image seen by a camera):
//   corner 0 = (-s/2, -s/2, 0) bottom left, 1 = (s/2, -s/2, 0) bottom right,
//   corner 2 = (s/2, s/2, 0) top right,   3 = (-s/2, s/2, 0) top left,
// with s the tag size: the edge of the black border square (the AprilTag convention; for the
// families whose data bits lie outside the border, such as tagStandard41h12, it is not the
// printed outer edge).
// Pixels: u right, v down. TagDetection corners are the AprilTag library's, whose top-left pixel
// centre is at (0.5, 0.5) (ViSP's benchmark's ground truth agrees); RefineTagCorners works in
// OpenCV's convention (that centre at (0, 0)) and the detector converts.

namespace vsfix::perception {

/// The AprilTag families this build supports, with the AprilTag library's names.
const std::vector<std::string>& SupportedAprilTagFamilies();

/// The number of bit errors corrected by default for `family`: 2, or 1 for the families with more
/// than 10000 codes (tagCustom48h12, tagCircle49h12, tagStandard52h13), whose 2-bit quick-decode
/// table would take several gigabytes. Throws core::InputError for an unsupported family.
int DefaultMaxHamming(const std::string& family);

/// Settings of the AprilTag library's detector (its own names and meanings).
struct AprilTagDetectorConfig {
  std::string family = "tag36h11";  ///< one of SupportedAprilTagFamilies()
  double quad_decimate = 1.0;       ///< >= 1: quads are found on an image decimated by this
  double quad_sigma = 0.0;          ///< Gaussian blur (px) before quad search; < 0 sharpens
  bool refine_edges = true;         ///< snap quad edges to strong gradients (sub-pixel corners)
  double decode_sharpening = 0.25;  ///< >= 0: sharpening of the decoded bits
  int nthreads = 1;                 ///< >= 1
  int max_hamming = -1;             ///< bit errors corrected, 0-3; -1 = DefaultMaxHamming(family)
  /// Ours, after the library: refine the corners against the image by a sub-pixel fit of the
  /// tag's four border lines (RefineTagCorners); a refinement that fails its checks keeps the
  /// library's corners (TagDetection::corners_refined false).
  bool refine_corners = false;
  double refine_max_shift_px = 1.5;  ///< > 0: a refined corner may move at most this far, px

  /// Throws core::InputError naming the field, e.g.
  /// `apriltag.family 'tag99h1' is not supported; expected one of tag16h5, ...`.
  void Validate() const;
};

/// One decoded tag in one image.
struct TagDetection {
  int id = -1;
  std::array<Eigen::Vector2d, 4> corners_px{};  ///< corners 0-3 as in the header comment, px
  double decision_margin = 0.0;  ///< the library's decoding confidence (higher = better)
  int hamming = 0;               ///< bit errors corrected
  /// The AprilTag library's corners, before our refinement (equal to corners_px when not refined).
  std::array<Eigen::Vector2d, 4> library_corners_px{};
  bool corners_refined = false;  ///< corners_px come from RefineTagCorners
};

/// The AprilTag library's detector for one family, created once (family tables included: creating
/// one costs milliseconds to seconds, detecting does not). Detect is not thread-safe: use one
/// detector per thread.
class AprilTagDetector {
 public:
  /// Validates `config` (throws core::InputError) and creates the family and the detector.
  explicit AprilTagDetector(const AprilTagDetectorConfig& config);
  ~AprilTagDetector();
  AprilTagDetector(const AprilTagDetector&) = delete;
  AprilTagDetector& operator=(const AprilTagDetector&) = delete;

  /// Detects the tags in an 8-bit image (1 channel; a 3-channel BGR image is converted to gray).
  /// Returns them in the library's order (none found = empty; an empty image, or one with a side
  /// under 8 px that no tag fits in, has none). Throws std::invalid_argument for another pixel
  /// type.
  std::vector<TagDetection> Detect(const cv::Mat& gray) const;

  const AprilTagDetectorConfig& config() const { return config_; }

 private:
  struct Impl;
  AprilTagDetectorConfig config_;
  std::unique_ptr<Impl> impl_;
};

/// Why RefineTagCorners kept (or refused) a refinement.
enum class CornerRefinementStatus {
  kRefined,      ///< corners_px are the intersections of the four fitted border lines
  kTooSmall,     ///< not convex, a side under 8 px, or cells too small to search in
  kWeakEdge,     ///< a side had too few edge points, or its line fit them badly
  kMovedTooFar,  ///< a corner moved more than max_shift_px
};

/// The outcome of RefineTagCorners. corners_px are the input corners unless status is kRefined.
struct CornerRefinement {
  std::array<Eigen::Vector2d, 4> corners_px{};
  CornerRefinementStatus status = CornerRefinementStatus::kTooSmall;
  double line_rms_px = 0.0;  ///< RMS distance of the kept edge points to their side's line, px
  int edge_points = 0;       ///< edge points kept over the four sides
};

/// Sub-pixel corners of a tag (or any dark-on-light / light-on-dark quadrilateral) from the image:
/// along normals to each side of the quad `corners_px` (any corner order around the quad), the
/// gradient-magnitude peak of the intensity profile is located to sub-pixel precision (the
/// centroid of the profile's derivative around it; a parabola scattered up to 0.2 px on sharp
/// edges); a line is fitted to each side's peaks (total least
/// squares, refitted once without the points beyond 3 robust sigmas), and each corner is the
/// intersection of its two sides' lines. The search reaches at most 2 px, and at most a third of a
/// cell (side / border_cells) so that the edge one cell inside the border is never taken; the
/// side's last 15 % at each end, blurred by the adjacent side, are not sampled. `gray` is 8-bit, 1
/// or 3 channels (else std::invalid_argument); pixel centres at integer coordinates. Never throws
/// otherwise: a refinement that fails a check returns the input corners with its status.
CornerRefinement RefineTagCorners(const cv::Mat& gray,
                                  const std::array<Eigen::Vector2d, 4>& corners_px,
                                  int border_cells, double max_shift_px = 1.5);

/// The four corners of a tag of edge `size_m` (m) in the tag frame T, in corner order 0-3: the
/// object points of 3D-2D correspondences (pose, DLT calibration) matching
/// TagDetection::corners_px.
std::array<Eigen::Vector3d, 4> TagCornersInTag(double size_m);

/// Projects the corners of a tag at pose X_CT through the pinhole intrinsics K (px).
std::array<Eigen::Vector2d, 4> ProjectTagCorners(const core::Isometry3d& X_CT,
                                                 const Eigen::Matrix3d& K, double size_m);

/// RMS over the 4 reference corners of the distance to the nearest of `corners_px` (px): a corner
/// error that does not depend on the two lists' corner numbering.
double NearestCornerRmsPx(const std::array<Eigen::Vector2d, 4>& corners_px,
                          const std::array<Eigen::Vector2d, 4>& reference_px);

enum class TagPoseStatus {
  kOk,            ///< refined; X_CT valid
  kDegenerate,    ///< the corners do not make a convex quad in front of the camera, or bad size/K
  kNotConverged,  ///< the initial estimate was kept (refinement failed); X_CT is approximate
};

/// Pose of a tag T in the camera C from its four image corners.
struct TagPose {
  core::Isometry3d X_CT = core::Isometry3d::Identity();
  double reprojection_rms_px = 0.0;  ///< RMS over the 4 corners of |projected - measured|, px
  TagPoseStatus status = TagPoseStatus::kDegenerate;
};

/// Estimates X_CT from the corners of a tag (undistorted pixels, corner order of the header
/// comment), the pinhole intrinsics K (px) and the tag edge size_m (m). Both IPPE solutions of the
/// planar homography (Collins & Bartoli 2014, OpenCV SOLVEPNP_IPPE) are refined by Levenberg-
/// Marquardt on the reprojection error (Ceres, angle-axis + translation, autodiff); the one with
/// the lower RMS is returned. Never throws: bad input gives status kDegenerate.
TagPose EstimateTagPose(const std::array<Eigen::Vector2d, 4>& corners_px, const Eigen::Matrix3d& K,
                        double size_m);

/// A tag detected and located by ViSP's vpDetectorAprilTag.
struct VispTagDetection {
  TagDetection detection;  ///< decision_margin and hamming are 0 (ViSP does not expose them)
  core::Isometry3d X_CT = core::Isometry3d::Identity();  ///< ViSP's cMo, in our tag frame (same)
};

/// Whether the installed ViSP detects `family`: ViSP built without VISP_HAVE_APRILTAG_BIG_FAMILY
/// (Debian 12's 3.5) lacks tagStandard41h12, tagCustom48h12, tagCircle49h12 and tagStandard52h13.
/// Throws core::InputError for a family that is not supported at all.
bool VispDetectsFamily(const std::string& family);

/// The reference: ViSP's vpDetectorAprilTag with its defaults (quad_decimate 1, refine edges, pose
/// method HOMOGRAPHY_VIRTUAL_VS) on an 8-bit gray (or BGR) image, all tags of edge size_m, camera
/// K (px, no distortion). Creates ViSP's detector on each call. Throws core::InputError for an
/// unsupported family or one that !VispDetectsFamily, std::invalid_argument for an empty image or
/// another pixel type.
std::vector<VispTagDetection> DetectTagsWithVisp(const cv::Mat& gray, const std::string& family,
                                                 double size_m, const Eigen::Matrix3d& K);

}  // namespace vsfix::perception

namespace vsfix::perception {

/// A calibration target of AprilTags in a grid (as Kalibr's and ViSP's AprilTag boards): `cols` x
/// `rows` tags of `tag_size_m` (the black border square's edge) `gap_m` apart, ids `first_id` +
/// row * cols + col, row 0 at the board's y = 0. Board frame: x along a row, y along a column, z
/// out of the printed face; tag (col, row) is centred at ((col + 1/2) pitch, (row + 1/2) pitch)
/// with pitch = tag_size_m + gap_m, each tag's axes the board's (printed upright).
struct AprilTagGrid {
  int cols = 6;
  int rows = 4;
  double tag_size_m = 0.04;
  double gap_m = 0.01;
  int first_id = 0;
  /// Throws core::InputError naming the field when a value is out of range.
  void Validate() const;
  /// Corner k (TagDetection's order) of tag `id` in the board frame; false for an id not on it.
  bool Corners(int id, std::array<Eigen::Vector3d, 4>& out) const;
};

/// The board's corners found in one image: 3D (board frame) and 2D (OpenCV's pixels: the top-left
/// pixel's centre at (0, 0)) in pairs, four per tag of the board detected; tags not of the board,
/// and ids seen twice, are left out.
struct AprilTagGridView {
  std::vector<Eigen::Vector3d> board_points;
  std::vector<Eigen::Vector2d> image_points;
  int tags = 0;
};
AprilTagGridView DetectAprilTagGrid(const cv::Mat& gray, const AprilTagGrid& grid,
                                    const AprilTagDetector& detector);
/// Views with fewer tags than this are not used for calibration (4 tags: 16 points, a plane's
/// homography well over-determined for the intrinsics' share of it).
inline constexpr int kAprilTagGridMinTagsPerView = 4;

}  // namespace vsfix::perception
