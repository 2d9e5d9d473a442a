// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix calibrate hand-eye DIR`: eye-in-hand from a chessboard, eye-to-hand from an AprilTag on
// the flange, with ViSP's vpHandEyeCalibration and a Ceres refinement (registration/), printed
// beside ViSP's published results on its data (../shared/datasets/visp-handeye).
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <regex>
#include <string>
#include <vector>

#include "calibrate_common.h"
#include "commands.h"
#include "vsfix/core/error.h"
#include "vsfix/core/report.h"
#include "vsfix/perception/apriltag.h"
#include "vsfix/perception/chessboard.h"
#include "vsfix/registration/calibration.h"
#include "vsfix/registration/calibration_file.h"

namespace vsfix::apps::calibrate_internal {
namespace {

namespace fs = std::filesystem;

// The target of a ViSP hand-eye folder: a chessboard (chessboard-data.txt, eye-in-hand) or an
// AprilTag held by the arm (apriltag-data.txt: "36h11", "size: 0.048 m"; eye-to-hand).
struct HandEyeTarget {
  bool eye_to_hand = false;
  registration::BoardGeometry board;
  double tag_size_m = 0.0;
  std::vector<Eigen::Vector3d> points;
};

HandEyeTarget TargetOf(const fs::path& dir, const CalibrateOptions& o) {
  HandEyeTarget t;
  std::ifstream tag(dir / "apriltag-data.txt");
  if (!tag) {
    t.board = BoardOf(dir, o);
    t.points = t.board.Points();
    return t;
  }
  t.eye_to_hand = true;
  std::string line;
  const std::regex size(R"(size:\s*([0-9.eE+-]+))");
  std::smatch m;
  while (std::getline(tag, line)) {
    if (std::regex_search(line, m, size)) {
      try {
        t.tag_size_m = std::stod(m[1]);
      } catch (const std::logic_error&) {
        t.tag_size_m = 0.0;  // refused below
      }
    }
  }
  if (!(t.tag_size_m > 0.0) || !std::isfinite(t.tag_size_m)) {
    throw core::InputError((dir / "apriltag-data.txt").string() + ": needs 'size: S m' with S > 0");
  }
  const auto c = perception::TagCornersInTag(t.tag_size_m);
  t.points.assign(c.begin(), c.end());
  return t;
}

}  // namespace

int RunHandEye(const CalibrateOptions& o) {
  const fs::path dir(o.dir);
  if (!fs::is_directory(dir)) throw core::InputError(o.dir + ": not a folder");
  const HandEyeTarget target = TargetOf(dir, o);
  const fs::path camera = dir / "franka_camera.xml";
  const Eigen::Matrix3d K = registration::LoadVispCameraK(camera.string());
  // Views: franka_image-N.png with franka_pose_rPe_N.yaml (ViSP's calibration data layout).
  std::vector<Eigen::Isometry3d> X_RE, X_CO;
  std::vector<std::vector<Eigen::Vector2d>> corners;
  int images = 0;
  cv::Size size;
  perception::AprilTagDetectorConfig tag_config;  // tag36h11, the library's defaults
  const perception::AprilTagDetector detector(tag_config);
  for (const fs::path& f : Images(dir, std::regex(R"(.*image-(\d+)\.png)"))) {
    ++images;
    std::smatch m;
    const std::string name = f.filename().string();
    std::regex_match(name, m, std::regex(R"((.*)image-(\d+)\.png)"));
    const fs::path pose = dir / (m[1].str() + "pose_rPe_" + m[2].str() + ".yaml");
    if (!fs::exists(pose)) {
      throw core::InputError(f.string() + ": no robot pose " + pose.filename().string() +
                             " beside it");
    }
    const cv::Mat image = ReadImage(f);
    if (size.area() == 0) size = image.size();
    std::vector<Eigen::Vector2d> view;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    if (target.eye_to_hand) {
      const std::vector<perception::TagDetection> tags = detector.Detect(image);
      if (tags.size() != 1) {
        std::cerr << "calibrate: " << tags.size() << " tags in " << name << " (one expected)\n";
        continue;
      }
      view.assign(tags[0].corners_px.begin(), tags[0].corners_px.end());
      const perception::TagPose tp =
          perception::EstimateTagPose(tags[0].corners_px, K, target.tag_size_m);
      if (tp.status == perception::TagPoseStatus::kDegenerate) {
        std::cerr << "calibrate: no pose for the tag in " << name << "\n";
        continue;
      }
      X = tp.X_CT;
    } else {
      const auto c = perception::DetectChessboard(image, target.board.cols, target.board.rows);
      if (!c) {
        std::cerr << "calibrate: no " << target.board.cols << " x " << target.board.rows
                  << " board in " << name << "\n";
        continue;
      }
      view = *c;
      X = registration::BoardPose(*c, target.board, K);
    }
    const Eigen::Isometry3d flange =
        registration::FromPoseVector(registration::LoadVispPoseVector(pose.string()));
    corners.push_back(view);
    X_CO.push_back(X);
    // Eye-to-hand is eye-in-hand with the flange poses inverted (registration/calibration.h).
    X_RE.push_back(target.eye_to_hand ? flange.inverse() : flange);
  }
  if (corners.size() < 3) {
    throw core::InputError(o.dir + ": the target and a robot pose were found for " +
                           std::to_string(corners.size()) + " views; hand-eye needs >= 3");
  }
  const registration::HandEyeResult visp = registration::HandEyeVisp(X_RE, X_CO);
  if (!visp.ok) throw core::InputError(o.dir + ": " + visp.message);
  const double visp_rms_px =
      registration::HandEyeReprojectionRms(visp.X_EC, visp.X_RO, X_RE, corners, target.points, K);
  registration::HandEyeResult refined =
      registration::RefineHandEye(visp, X_RE, corners, target.points, K);
  if (!refined.ok) throw core::InputError(o.dir + ": refinement: " + refined.message);
  refined.residuals = registration::EvaluateHandEye(X_RE, X_CO, refined.X_EC);

  // ViSP's published results on its two data sets (datasets README).
  core::Vector6d published_x, published_o;
  const bool in_hand_data = FolderName(dir) == "data-eye-in-hand";
  const bool to_hand_data = FolderName(dir) == "data-eye-to-hand";
  published_x << 0.0577152, -0.0339249, -0.0422769, 0.00178353, 0.00917375, 1.58178;  // eMc
  if (target.eye_to_hand) {
    published_x << 0.954036, -0.0512357, 0.47622, -1.10411, -1.11275, 1.28954;    // rMc
    published_o << 0.0220351, -0.0051383, -0.0556314, 1.22682, 1.22168, 1.19265;  // eMo
  }
  const bool published = target.eye_to_hand ? to_hand_data : in_hand_data;
  const char* x_name = target.eye_to_hand ? "rMc" : "eMc";
  const char* o_name = target.eye_to_hand ? "eMo" : "rMo";

  std::cout << "hand-eye (" << (target.eye_to_hand ? "eye-to-hand" : "eye-in-hand") << ") from "
            << corners.size() << " of " << images << " views, ";
  if (target.eye_to_hand) {
    std::cout << "AprilTag 36h11 of " << target.tag_size_m * 1e3 << " mm";
  } else {
    std::cout << "board " << target.board.cols << " x " << target.board.rows << ", "
              << target.board.square_m * 1e3 << " mm squares";
  }
  std::cout << ", camera " << camera.filename().string() << "\n"
            << std::left << std::setw(28) << (std::string(x_name) + " [t (m), theta-u (rad)]")
            << std::right << std::setw(10) << "tx" << std::setw(10) << "ty" << std::setw(10) << "tz"
            << std::setw(10) << "tux" << std::setw(10) << "tuy" << std::setw(10) << "tuz"
            << "\n";
  PrintPose("ViSP calibrate (ours)", registration::ToPoseVector(visp.X_EC));
  PrintPose("Ceres refinement (ours)", registration::ToPoseVector(refined.X_EC));
  if (published) PrintPose("ViSP, published", published_x);
  std::cout << o_name << ":\n";
  PrintPose("ViSP calibrate (ours)", registration::ToPoseVector(visp.X_RO));
  PrintPose("Ceres refinement (ours)", registration::ToPoseVector(refined.X_RO));
  if (published && target.eye_to_hand) PrintPose("ViSP, published", published_o);
  std::cout << "\nresiduals of the target's constant pose over the views (mean / RMS), "
               "reprojection RMS\n";
  auto res = [](const char* name, const registration::HandEyeResiduals& r, double rms_px) {
    std::cout << std::left << std::setw(28) << name << std::right << std::setprecision(3)
              << std::setw(8) << r.rotation_mean_rad * kDeg << " / " << std::setw(6)
              << r.rotation_rms_rad * kDeg << " deg" << std::setw(8) << r.translation_mean_m * 1e3
              << " / " << std::setw(6) << r.translation_rms_m * 1e3 << " mm";
    if (rms_px >= 0.0) std::cout << std::setw(9) << rms_px << " px";
    std::cout << "\n";
  };
  res("ViSP calibrate (ours)", visp.residuals, visp_rms_px);
  res("Ceres refinement (ours)", refined.residuals, refined.reprojection_rms_px);
  if (published) {
    res("ViSP's published result",
        registration::EvaluateHandEye(X_RE, X_CO, registration::FromPoseVector(published_x)), -1.0);
    if (!target.eye_to_hand)
      std::cout << "ViSP's published residuals: 0.456 deg, 5.41 mm (its own measure)\n";
  }

  core::Figures fig;
  const std::string x_key = x_name;
  SetPose(fig, x_key, registration::ToPoseVector(refined.X_EC));
  SetPose(fig, std::string(o_name), registration::ToPoseVector(refined.X_RO));
  SetPose(fig, "visp." + x_key, registration::ToPoseVector(visp.X_EC));
  fig.Set("eye_to_hand", target.eye_to_hand);
  fig.Set("residual.rotation_mean_rad", refined.residuals.rotation_mean_rad);
  fig.Set("residual.translation_mean_m", refined.residuals.translation_mean_m);
  fig.Set("residual.rotation_rms_rad", refined.residuals.rotation_rms_rad);
  fig.Set("residual.translation_rms_m", refined.residuals.translation_rms_m);
  fig.Set("residual.reprojection_rms_px", refined.reprojection_rms_px);
  fig.Set("visp.residual.rotation_mean_rad", visp.residuals.rotation_mean_rad);
  fig.Set("visp.residual.translation_mean_m", visp.residuals.translation_mean_m);
  fig.Set("visp.residual.rotation_rms_rad", visp.residuals.rotation_rms_rad);
  fig.Set("visp.residual.translation_rms_m", visp.residuals.translation_rms_m);
  fig.Set("visp.residual.reprojection_rms_px", visp_rms_px);
  fig.Set("views", static_cast<std::int64_t>(corners.size()));
  if (!o.out.empty()) {
    registration::CalibrationFile c;
    c.from = o.dir;
    c.SetCamera(size.width, size.height, K, Eigen::Matrix<double, 5, 1>::Zero());
    c.reprojection_rms_px = refined.reprojection_rms_px;
    c.views = static_cast<int>(corners.size());
    c.hand_eye = target.eye_to_hand ? "eye_to_hand" : "eye_in_hand";
    c.SetX(refined.X_EC);
    c.residual_rotation_mean_rad = refined.residuals.rotation_mean_rad;
    c.residual_translation_mean_m = refined.residuals.translation_mean_m;
    registration::WriteCalibrationFile(o.out, c);
    std::cout << "wrote            " << o.out << " (" << x_name << ", Ceres refinement; "
              << "the camera of " << camera.filename().string() << ")\n";
  }
  if (!o.json.empty()) fig.WriteJson(o.json);
  return kExitOk;
}

}  // namespace vsfix::apps::calibrate_internal
