// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix calibrate intrinsics DIR` and `vsfix calibrate hand-eye DIR`: rig calibration from
// chessboard images (registration/calibration.h), printed beside ViSP's published results on its
// calibration data (../shared/datasets/visp-intrinsic, visp-handeye).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <string>
#include <vector>

#include "commands.h"
#include "vsfix/core/error.h"
#include "vsfix/core/report.h"
#include "vsfix/perception/apriltag.h"
#include "vsfix/perception/chessboard.h"
#include "vsfix/registration/calibration.h"
#include "vsfix/registration/calibration_file.h"

namespace vsfix::apps {

namespace fs = std::filesystem;

namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

cv::Mat ReadImage(const fs::path& path) {
  cv::Mat image = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
  if (image.empty()) throw core::InputError(path.string() + ": not a readable image");
  return image;
}

// The board of a ViSP calibration folder's chessboard-data.txt ("9 x 6", "square size: 0.0236 m")
// when there is one, else the options'.
registration::BoardGeometry BoardOf(const fs::path& dir, const CalibrateOptions& o) {
  registration::BoardGeometry board{o.cols, o.rows, o.square_m};
  std::ifstream in(dir / "chessboard-data.txt");
  std::string line;
  const std::regex size(R"((\d+)\s*x\s*(\d+))"), square(R"(square size:\s*([0-9.eE+-]+))");
  std::smatch m;
  try {
    while (std::getline(in, line)) {
      if (std::regex_search(line, m, size)) {
        board.cols = std::stoi(m[1]);
        board.rows = std::stoi(m[2]);
      } else if (std::regex_search(line, m, square)) {
        board.square_m = std::stod(m[1]);
      }
    }
  } catch (const std::logic_error&) {  // stoi / stod: out of range or not a number
    throw core::InputError((dir / "chessboard-data.txt").string() + ": '" + line +
                           "' is not a board size (C x R) or 'square size: S m'");
  }
  if (board.cols < 2 || board.rows < 2 || board.cols > 100 || board.rows > 100 ||
      !(board.square_m > 0.0) || !std::isfinite(board.square_m)) {
    throw core::InputError(dir.string() +
                           ": the chessboard must have >= 2 x 2 corners and a square > 0");
  }
  return board;
}

std::vector<fs::path> Images(const fs::path& dir, const std::regex& name) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && std::regex_match(e.path().filename().string(), name)) {
      out.push_back(e.path());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The folder's own name, also for "DIR/" (whose filename() is empty).
std::string FolderName(const fs::path& dir) {
  const fs::path p = dir.lexically_normal();
  return p.has_filename() ? p.filename().string() : p.parent_path().filename().string();
}

void PrintPose(const char* label, const core::Vector6d& p) {
  std::cout << std::left << std::setw(28) << label << std::right << std::fixed
            << std::setprecision(5);
  for (int i = 0; i < 6; ++i) std::cout << std::setw(10) << p[i];
  std::cout << "\n";
}

void SetPose(core::Figures& fig, const std::string& key, const core::Vector6d& p) {
  static const char* kNames[] = {"tx_m", "ty_m", "tz_m", "tux_rad", "tuy_rad", "tuz_rad"};
  for (int i = 0; i < 6; ++i) fig.Set(key + "." + kNames[i], p[i]);
}

int RunIntrinsics(const CalibrateOptions& o) {
  const fs::path dir(o.dir);
  if (!fs::is_directory(dir)) throw core::InputError(o.dir + ": not a folder");
  const bool tags = o.target == "apriltag";
  const registration::BoardGeometry board =
      tags ? registration::BoardGeometry{o.cols, o.rows, o.square_m} : BoardOf(dir, o);
  perception::AprilTagGrid grid;
  grid.cols = o.cols;
  grid.rows = o.rows;
  grid.tag_size_m = o.square_m;
  grid.gap_m = o.gap_m;
  grid.first_id = o.first_id;
  if (tags) grid.Validate();
  const perception::AprilTagDetector detector(perception::AprilTagDetectorConfig{});
  const std::vector<fs::path> files =
      Images(dir, std::regex(R"(.*\.(png|jpg|jpeg|pgm|bmp))", std::regex::icase));
  // Per view: the target's points and where they were seen (a chessboard: all its corners; an
  // AprilTag grid: the corners of the tags found, so a view may show part of the board).
  std::vector<std::vector<Eigen::Vector3d>> object;
  std::vector<std::vector<Eigen::Vector2d>> corners;
  cv::Size size;
  int missed = 0;
  for (const fs::path& f : files) {
    const cv::Mat image = ReadImage(f);
    if (size.area() == 0) size = image.size();
    if (image.size() != size)
      throw core::InputError(f.string() + ": not the size of the first image");
    if (tags) {
      const perception::AprilTagGridView view =
          perception::DetectAprilTagGrid(image, grid, detector);
      if (view.tags >= perception::kAprilTagGridMinTagsPerView) {
        object.push_back(view.board_points);
        corners.push_back(view.image_points);
        continue;
      }
    } else if (const auto c = perception::DetectChessboard(image, board.cols, board.rows)) {
      object.push_back(board.Points());
      corners.push_back(*c);
      continue;
    }
    ++missed;
    std::cerr << "calibrate: " << (tags ? "fewer than 4 tags of the " : "no ") << board.cols
              << " x " << board.rows << (tags ? " AprilTag grid" : " board") << " in "
              << f.filename().string() << "\n";
  }
  if (corners.size() < 3) {
    throw core::InputError(o.dir + ": the board was found in " + std::to_string(corners.size()) +
                           " images; calibration needs >= 3");
  }
  using registration::DistortionModel;
  const auto calibrate = [&](DistortionModel model) {
    return registration::CalibrateIntrinsicsFromPoints(object, corners, size.width, size.height,
                                                       model);
  };
  const auto pinhole = calibrate(DistortionModel::kNone);
  const auto radial = calibrate(DistortionModel::kRadialK1);
  const auto full = calibrate(DistortionModel::kFull);
  const bool visp_data = !tags && FolderName(dir) == "data-chessboard";
  std::cout << "intrinsics from " << corners.size() << " of " << files.size() << " images ("
            << size.width << " x " << size.height << "), ";
  if (tags) {
    std::size_t points = 0;
    for (const auto& v : corners) points += v.size();
    std::cout << "AprilTag 36h11 grid " << grid.cols << " x " << grid.rows << " of "
              << grid.tag_size_m * 1e3 << " mm, " << grid.gap_m * 1e3 << " mm apart, ids from "
              << grid.first_id << ", " << points / 4 << " tags seen\n";
  } else {
    std::cout << "board " << board.cols << " x " << board.rows << " corners, "
              << board.square_m * 1e3 << " mm squares\n";
  }
  std::cout << std::left << std::setw(30) << "model" << std::right << std::setw(10) << "px"
            << std::setw(10) << "py" << std::setw(10) << "u0" << std::setw(10) << "v0"
            << std::setw(10) << "k1" << std::setw(10) << "RMS px"
            << "\n";
  auto row = [](const std::string& name, double px, double py, double u0, double v0, double k1,
                double rms) {
    std::cout << std::left << std::setw(30) << name << std::right << std::fixed
              << std::setprecision(3) << std::setw(10) << px << std::setw(10) << py << std::setw(10)
              << u0 << std::setw(10) << v0 << std::setprecision(4) << std::setw(10) << k1
              << std::setprecision(3) << std::setw(10) << rms << "\n";
  };
  row("pinhole (ours)", pinhole.K(0, 0), pinhole.K(1, 1), pinhole.K(0, 2), pinhole.K(1, 2), 0.0,
      pinhole.reprojection_rms_px);
  if (visp_data)
    row("pinhole (ViSP, published)", 557.2549, 561.1798, 360.0794, 235.5204, 0.0, 1.553);
  row("radial k1 (ours)", radial.K(0, 0), radial.K(1, 1), radial.K(0, 2), radial.K(1, 2),
      radial.distortion[0], radial.reprojection_rms_px);
  if (visp_data)
    row("radial kud (ViSP, published)", 536.9843, 537.4210, 344.1107, 235.1740, -0.26728,
        std::nan(""));
  row("OpenCV 5 terms (ours)", full.K(0, 0), full.K(1, 1), full.K(0, 2), full.K(1, 2),
      full.distortion[0], full.reprojection_rms_px);
  std::cout << "OpenCV 5 terms: k1 k2 p1 p2 k3 =";
  for (int i = 0; i < 5; ++i) std::cout << " " << std::setprecision(5) << full.distortion[i];
  std::cout << "\n";
  if (missed > 0) std::cout << missed << " images without the whole board were left out\n";

  core::Figures fig;
  auto put = [&](const std::string& key, const registration::IntrinsicsResult& r) {
    fig.Set(key + ".px", r.K(0, 0));
    fig.Set(key + ".py", r.K(1, 1));
    fig.Set(key + ".u0", r.K(0, 2));
    fig.Set(key + ".v0", r.K(1, 2));
    fig.Set(key + ".k1", r.distortion[0]);
    fig.Set(key + ".reprojection_rms_px", r.reprojection_rms_px);
  };
  put("pinhole", pinhole);
  put("radial_k1", radial);
  put("full", full);
  fig.Set("full.k2", full.distortion[1]);
  fig.Set("full.p1", full.distortion[2]);
  fig.Set("full.p2", full.distortion[3]);
  fig.Set("full.k3", full.distortion[4]);
  fig.Set("views", static_cast<std::int64_t>(corners.size()));
  if (!o.out.empty()) {
    registration::CalibrationFile c;
    c.from = o.dir;
    c.width_px = size.width;
    c.height_px = size.height;
    c.fx_px = full.K(0, 0);
    c.fy_px = full.K(1, 1);
    c.cx_px = full.K(0, 2);
    c.cy_px = full.K(1, 2);
    for (int i = 0; i < 5; ++i) c.distortion[i] = full.distortion[i];
    c.reprojection_rms_px = full.reprojection_rms_px;
    c.views = static_cast<int>(corners.size());
    registration::WriteCalibrationFile(o.out, c);
    std::cout << "wrote            " << o.out << " (OpenCV 5 terms; camera.calibration of a "
              << "scenario reads it)\n";
  }
  if (!o.json.empty()) fig.WriteJson(o.json);
  return kExitOk;
}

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
    c.width_px = size.width;
    c.height_px = size.height;
    c.fx_px = K(0, 0);
    c.fy_px = K(1, 1);
    c.cx_px = K(0, 2);
    c.cy_px = K(1, 2);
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

}  // namespace

int RunCalibrate(const CalibrateOptions& options) {
  if (options.kind == "intrinsics") return RunIntrinsics(options);
  if (options.kind == "hand-eye") {
    if (options.target != "chessboard") {
      throw core::InputError("--target " + options.target +
                             ": intrinsics only (hand-eye reads the folder's own target: "
                             "chessboard-data.txt or apriltag-data.txt)");
    }
    return RunHandEye(options);
  }
  throw core::InputError("calibrate: unknown kind '" + options.kind + "' (intrinsics, hand-eye)");
}

}  // namespace vsfix::apps
