// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix info`, `vsfix validate`, `vsfix import`: dataset inspection and conversion.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "dataset_source.h"
#include "stop_signal.h"
#include "vsfix/core/error.h"
#include "vsfix/core/report.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/summary.h"
#include "vsfix/datasets/validate.h"
#include "vsfix/datasets/visp_apriltag.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/registration/calibration_file.h"

namespace vsfix::apps {
namespace {

namespace fs = std::filesystem;

void RequireFolder(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw core::InputError(dir + ": no such dataset folder (expected a folder with dataset.yaml)");
  }
}

std::string JoinNames(const std::vector<std::string>& names, std::size_t max_shown) {
  std::ostringstream out;
  for (std::size_t i = 0; i < names.size() && i < max_shown; ++i)
    out << (i ? ", " : "") << names[i];
  if (names.size() > max_shown) out << ", ... (" << names.size() - max_shown << " more)";
  return out.str();
}

}  // namespace

OpenedDataset OpenDatasetOrVispBenchmark(const std::string& dir) {
  OpenedDataset opened;
  if (dir.empty()) {
    const fs::path root = datasets::DefaultVispAprilTagBenchmarkRoot();
    opened.dataset = datasets::OpenVispAprilTagBenchmark(root);
    opened.where = root.string() + " (ViSP AprilTag benchmark, read in place)";
  } else {
    RequireFolder(dir);
    opened.dataset = datasets::OpenDataset(dir);
    opened.where = dir;
  }
  return opened;
}

int RunInfo(const InfoOptions& options) {
  const OpenedDataset opened = OpenDatasetOrVispBenchmark(options.dataset);
  const std::string& where = opened.where;
  const datasets::DatasetSummary s = datasets::Summarize(*opened.dataset);

  std::cout << std::fixed << std::setprecision(3);
  std::cout << "dataset       " << where << "\n"
            << "format        v" << s.format_version << "\n"
            << "name          " << s.name << "\n"
            << "scenario      " << (s.scenario.empty() ? "-" : s.scenario) << "\n";
  for (std::size_t i = 0; i < s.cameras.size(); ++i) {
    std::cout << (i == 0 ? "cameras       " : "              ") << s.cameras[i] << "\n";
  }
  std::cout << "frames        " << s.frames << " over " << s.duration_s << " s";
  if (s.camera_rate_hz > 0) std::cout << " (camera " << s.camera_rate_hz << " Hz measured)";
  std::cout << "\n";
  std::cout << "robot         ";
  if (s.robot_samples == 0) {
    std::cout << "none\n";
  } else {
    std::cout << s.robot_samples << " samples (" << s.robot_rate_hz << " Hz measured)\n";
  }
  std::cout << "ground truth  " << s.ground_truth_samples << " poses, " << s.keypoints
            << " keypoints, " << s.visibility_samples << " visible fractions\n"
            << "objects       " << s.objects.size() << ": " << JoinNames(s.objects, 6) << "\n";
  for (std::size_t i = 0; i < s.streams.size(); ++i) {
    std::cout << (i == 0 ? "streams       " : "              ") << s.streams[i] << "\n";
  }

  if (!options.json.empty()) {
    core::Figures f;
    f.Set("format_version", s.format_version);
    f.Set("name", s.name);
    f.Set("scenario", s.scenario);
    f.Set("frames", s.frames);
    f.Set("duration_s", s.duration_s);
    f.Set("rates.camera_hz", s.camera_rate_hz);
    f.Set("rates.robot_hz", s.robot_rate_hz);
    f.Set("robot.samples", s.robot_samples);
    f.Set("ground_truth.samples", s.ground_truth_samples);
    f.Set("ground_truth.keypoints", s.keypoints);
    f.Set("ground_truth.visibility", s.visibility_samples);
    f.Set("cameras", s.cameras);
    f.Set("objects", s.objects);
    f.Set("streams", s.streams);
    f.WriteJson(options.json);
  }
  return kExitOk;
}

// `vsfix validate FILE` of a calibration file: its problem (the first) or what it holds.
int ValidateCalibration(const ValidateOptions& options) {
  std::string problem;
  registration::CalibrationFile c;
  try {
    c = registration::ReadCalibrationFile(options.dataset);
  } catch (const core::InputError& e) {
    problem = e.what();
  }
  if (problem.empty()) {
    std::cout << options.dataset << ": valid calibration file (format v" << c.version << "): ";
    if (c.has_camera()) {
      std::cout << "camera " << c.width_px << "x" << c.height_px << ", fx "
                << core::ShortestNumber(c.fx_px) << " px, reprojection RMS "
                << core::ShortestNumber(c.reprojection_rms_px) << " px over " << c.views
                << " views; hand-eye " << c.hand_eye << (c.has_stereo_dlt() ? "; " : "");
    }
    if (c.has_stereo_dlt()) {
      std::cout << "stereo DLT pair " << c.stereo_width_px << "x" << c.stereo_height_px
                << ", reprojection RMS " << core::ShortestNumber(c.left_rms_px) << " / "
                << core::ShortestNumber(c.right_rms_px) << " px over " << c.correspondences
                << " correspondences";
    }
    std::cout << "\n";
  } else {
    std::cout << problem << "\n" << options.dataset << ": 1 problem\n";
  }
  if (!options.json.empty()) {
    core::Figures f;
    f.Set("valid", problem.empty());
    f.Set("kind", std::string("calibration"));
    f.Set("problem_count", problem.empty() ? 0 : 1);
    f.Set("problems", problem.empty() ? std::vector<std::string>{} : std::vector{problem});
    f.WriteJson(options.json);
  }
  return problem.empty() ? kExitOk : kExitFailed;
}

int RunValidate(const ValidateOptions& options) {
  if (registration::IsCalibrationFile(options.dataset)) return ValidateCalibration(options);
  RequireFolder(options.dataset);
  datasets::ValidateOptions vo;
  vo.decode_images = !options.shallow;
  const std::vector<datasets::Problem> problems = datasets::ValidateDataset(options.dataset, vo);
  std::vector<std::string> lines;
  for (const auto& p : problems) {
    lines.push_back(datasets::FormatProblem(p));
    std::cout << lines.back() << "\n";
  }
  const bool complete = datasets::IsRecordingComplete(options.dataset);
  if (problems.empty()) {
    std::cout << options.dataset << ": valid dataset (format v" << datasets::kFormatVersion
              << (options.shallow ? ", image headers checked" : ", every image decoded") << ")\n";
  } else {
    std::cout << options.dataset << ": " << problems.size() << " problem"
              << (problems.size() == 1 ? "" : "s") << "\n";
  }
  if (!complete) {
    std::cout << options.dataset << ": cut short: no " << datasets::kCompletionMarker
              << " (its writer never closed it: killed or interrupted); the rows written so far "
                 "are readable\n";
  }
  if (!options.json.empty()) {
    core::Figures f;
    f.Set("valid", problems.empty());
    f.Set("complete", complete);
    f.Set("problem_count", problems.size());
    f.Set("problems", lines);
    f.WriteJson(options.json);
  }
  return problems.empty() ? kExitOk : kExitFailed;
}

int RunImport(const ImportOptions& options) {
  if (options.source_kind != "visp-apriltag") {
    throw core::InputError("import: unknown source kind '" + options.source_kind +
                           "' (expected visp-apriltag)");
  }
  const fs::path root = options.source.empty() ? datasets::DefaultVispAprilTagBenchmarkRoot()
                                               : fs::path(options.source);
  const auto source = datasets::OpenVispAprilTagBenchmark(root);
  const bool tty = isatty(fileno(stderr));
  const std::size_t stale = datasets::RemoveStaleStaging(options.out);
  if (stale > 0) {
    std::cerr << "import: removed " << stale << " staging folder" << (stale == 1 ? "" : "s")
              << " of an interrupted import beside " << options.out << "\n";
  }
  // Ctrl-C / SIGTERM: the next frame throws, the staging folder is removed, nothing appears
  // under --out (the handlers only set a flag).
  {
    const StopSignalScope stop({SIGINT, SIGTERM});
    datasets::WriteDataset(
        *source, options.out, options.overwrite, [&](std::size_t done, std::size_t total) {
          if (StopRequested()) {
            throw core::InputError("import interrupted by a signal; nothing written to " +
                                   options.out);
          }
          if (tty) {
            std::cerr << "\rimport " << done << "/" << total << " frames" << std::flush;
          }
        });
  }
  if (tty) std::cerr << "\n";
  const datasets::DatasetSummary s = datasets::Summarize(*source);
  std::cout << "imported " << s.frames << " frames, " << s.ground_truth_samples
            << " ground-truth poses and " << s.keypoints << " keypoints from " << root.string()
            << " into " << options.out << "\n";
  if (!options.json.empty()) {
    core::Figures f;
    f.Set("frames", s.frames);
    f.Set("ground_truth.samples", s.ground_truth_samples);
    f.Set("ground_truth.keypoints", s.keypoints);
    f.Set("out", options.out);
    f.WriteJson(options.json);
  }
  return kExitOk;
}

}  // namespace vsfix::apps
