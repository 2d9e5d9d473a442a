// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix calibrate intrinsics DIR` (chessboard or AprilTag grid) and the dispatch to `vsfix
// calibrate hand-eye DIR` (calibrate_hand_eye.cpp): rig calibration (registration/calibration.h),
// printed beside ViSP's published results on its calibration data (../shared/datasets/
// visp-intrinsic, visp-handeye).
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

#include "calibrate_common.h"
#include "commands.h"
#include "vsfix/core/error.h"
#include "vsfix/core/report.h"
#include "vsfix/perception/apriltag.h"
#include "vsfix/perception/chessboard.h"
#include "vsfix/registration/calibration.h"
#include "vsfix/registration/calibration_file.h"

namespace vsfix::apps {

namespace fs = std::filesystem;

namespace calibrate_internal {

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

}  // namespace calibrate_internal

namespace {

using namespace calibrate_internal;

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
    c.SetCamera(size.width, size.height, full.K, full.distortion);
    c.reprojection_rms_px = full.reprojection_rms_px;
    c.views = static_cast<int>(corners.size());
    registration::WriteCalibrationFile(o.out, c);
    std::cout << "wrote            " << o.out << " (OpenCV 5 terms; camera.calibration of a "
              << "scenario reads it)\n";
  }
  if (!o.json.empty()) fig.WriteJson(o.json);
  return kExitOk;
}

}  // namespace

int RunCalibrate(const CalibrateOptions& options) {
  if (options.kind == "micron") {
    if (!options.dir.empty()) {
      throw core::InputError("calibrate micron: takes no DIR (" + options.dir +
                             "); it films the calibration motion of the scenario's microscope");
    }
    return RunCalibrateMicron(options);
  }
  if (!options.scenario.empty() || !options.set.empty()) {
    throw core::InputError(std::string(options.scenario.empty() ? "--set" : "--scenario") +
                           ": for calibrate micron only");
  }
  if (options.dir.empty()) {
    throw core::InputError("calibrate " + options.kind + ": DIR (the images) is required");
  }
  if (options.kind == "intrinsics") return RunIntrinsics(options);
  if (options.kind == "hand-eye") {
    if (options.target != "chessboard") {
      throw core::InputError("--target " + options.target +
                             ": intrinsics only (hand-eye reads the folder's own target: "
                             "chessboard-data.txt or apriltag-data.txt)");
    }
    return calibrate_internal::RunHandEye(options);
  }
  throw core::InputError("calibrate: unknown kind '" + options.kind +
                         "' (intrinsics, hand-eye, micron)");
}

}  // namespace vsfix::apps
