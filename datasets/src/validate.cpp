// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/datasets/validate.h"

#include <opencv2/imgcodecs.hpp>
#include <system_error>

#include "folder_parse.h"
#include "info_yaml.h"
#include "png_header.h"
#include "tables.h"
#include "text.h"
#include "vsfix/core/file_io.h"

namespace vsfix::datasets {
namespace internal {
namespace {

namespace fs = std::filesystem;

std::string Quoted(const std::string& s) { return "'" + s + "'"; }

// One image referred to by frames.csv; problems go to the frames.csv line that names it.
void CheckImage(const fs::path& dir, const std::string& rel, const char* which,
                const CameraInfo* camera, int line, bool decode, FileProblems& problems) {
  const std::string path = (dir / rel).string();
  const std::string name = std::string(which) + " image " + Quoted(rel);
  if (const std::string kind = NonRegularFileKind(path); !kind.empty()) {
    problems.Add(
        line, name + (kind == "missing" ? " is missing" : " is not a regular file (" + kind + ")"));
    return;
  }
  bool exists = false;
  const bool netpbm = rel.ends_with(".pgm") || rel.ends_with(".ppm");
  const char* kind = netpbm ? "netpbm" : "PNG";
  const PngHeader h = netpbm ? ReadNetpbmHeader(path, &exists) : ReadPngHeader(path, &exists);
  if (!exists) {
    std::error_code ec;
    problems.Add(line, name + (fs::exists(path, ec) ? " cannot be read" : " is missing"));
    return;
  }
  if (!h.ok) {
    problems.Add(line, name + " is not a valid " + kind + ": " + h.error);
    return;
  }
  if (h.width_px > kMaxImageSidePx || h.height_px > kMaxImageSidePx ||
      static_cast<std::int64_t>(h.width_px) * h.height_px > kMaxImagePixels) {
    problems.Add(line, name + " declares " + std::to_string(h.width_px) + "x" +
                           std::to_string(h.height_px) + " px, more than a frame may have (" +
                           std::to_string(kMaxImagePixels) +
                           " px, sides <= " + std::to_string(kMaxImageSidePx) + "); not decoded");
    return;
  }
  if (h.bit_depth != 8 || (h.color_type != 0 && h.color_type != 2)) {
    problems.Add(line, name + " is " + DescribePngFormat(h.bit_depth, h.color_type) +
                           ", expected an 8-bit gray or RGB " + kind);
    return;
  }
  if (camera != nullptr && camera->width_px > 0 && camera->height_px > 0 &&
      (h.width_px != camera->width_px || h.height_px != camera->height_px)) {
    problems.Add(line, name + " is " + std::to_string(h.width_px) + "x" +
                           std::to_string(h.height_px) + " px, expected " +
                           std::to_string(camera->width_px) + "x" +
                           std::to_string(camera->height_px) + " (camera " + Quoted(camera->name) +
                           " width_px x height_px)");
    return;
  }
  if (decode) {
    const cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (image.empty()) {
      problems.Add(line, name + " cannot be decoded (corrupt or truncated " + kind + " data)");
    } else if (image.cols != h.width_px || image.rows != h.height_px) {
      problems.Add(line, name + " decodes to a size that differs from its " + kind + " header");
    }
  }
}

}  // namespace

ParsedFolder ParseFolder(const fs::path& dir, const ValidateOptions& options) {
  ParsedFolder out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    out.problems.push_back(
        {dir.string(), 0, "is not a dataset folder (missing or not a directory)"});
    return out;
  }
  core::ProtectInput(dir);

  // dataset.yaml
  bool info_ok = false;
  {
    FileProblems problems((dir / "dataset.yaml").string(), out.problems);
    std::string why;
    const std::optional<std::string> text = ReadWholeFile(problems.file(), &why);
    if (!text) {
      problems.Add(0, NonRegularFileKind(problems.file()) == "missing"
                          ? "missing (every dataset has a dataset.yaml)"
                          : why);
    } else {
      ParsedInfo parsed = ParseInfoYaml(*text, problems);
      if (parsed.other_version) return out;
      out.info = std::move(parsed.info);
      info_ok = parsed.parsed;
    }
  }
  NameSets names;
  names.known = info_ok;
  for (const CameraInfo& c : out.info.cameras) names.cameras.insert(c.name);
  for (const ObjectInfo& o : out.info.objects) names.objects.insert(o.name);
  // Format v1 has one image stream, that of the first camera.
  const CameraInfo* camera = out.info.cameras.empty() ? nullptr : &out.info.cameras.front();

  // frames.csv and the images it names
  {
    FileProblems problems((dir / "frames.csv").string(), out.problems);
    std::string why;
    const std::optional<std::string> text = ReadWholeFile(problems.file(), &why);
    if (!text) {
      problems.Add(0, NonRegularFileKind(problems.file()) == "missing"
                          ? "missing (every dataset has frames.csv)"
                          : why);
    } else {
      const std::size_t before = out.problems.size();
      const std::vector<FrameRow> rows = ParseFrames(*text, camera, problems);
      // A recording without cameras (dataset.yaml `cameras: []`, e.g. a hydraulic trial's
      // streams) has no frames; one with a camera has at least one.
      if (info_ok && camera == nullptr && !rows.empty()) {
        problems.Add(rows.front().line,
                     "has frames but dataset.yaml declares no camera (cameras: [])");
      } else if (rows.empty() && out.problems.size() == before && camera != nullptr) {
        problems.Add(0, "no frames: a dataset with a camera has at least one frame");
      }
      for (const FrameRow& row : rows) {
        if (!row.record.left_path.empty()) {
          CheckImage(dir, row.record.left_path, "left", camera, row.line, options.decode_images,
                     problems);
        }
        if (!row.record.right_path.empty()) {
          CheckImage(dir, row.record.right_path, "right", camera, row.line, options.decode_images,
                     problems);
        }
        out.frames.push_back(row.record);
      }
    }
  }

  // The optional tables.
  const auto optional_table = [&](const char* name, auto parse) {
    FileProblems problems((dir / name).string(), out.problems);
    if (NonRegularFileKind(problems.file()) == "missing") return;
    std::string why;
    const std::optional<std::string> text = ReadWholeFile(problems.file(), &why);
    if (!text) {
      problems.Add(0, why);
      return;
    }
    parse(*text, problems);
  };
  optional_table("robot.csv", [&](const std::string& text, FileProblems& problems) {
    out.robot = ParseRobot(text, problems);
  });
  optional_table("ground_truth.csv", [&](const std::string& text, FileProblems& problems) {
    out.ground_truth = ParseGroundTruth(text, names, problems);
  });
  optional_table("keypoints.csv", [&](const std::string& text, FileProblems& problems) {
    out.keypoints = ParseKeypoints(text, names, problems);
  });
  optional_table("visibility.csv", [&](const std::string& text, FileProblems& problems) {
    out.visibility = ParseVisibility(text, names, problems);
  });
  // Every declared stream has its file (the names were checked to be plain file names).
  for (const auto& [name, columns] : out.info.streams) {
    FileProblems problems((dir / "streams" / (name + ".csv")).string(), out.problems);
    std::string why;
    const std::optional<std::string> text = ReadWholeFile(problems.file(), &why);
    if (!text) {
      problems.Add(0, NonRegularFileKind(problems.file()) == "missing"
                          ? "missing (dataset.yaml declares stream '" + name + "')"
                          : why);
      continue;
    }
    out.streams[name] = ParseStream(*text, columns, problems);
  }
  return out;
}

}  // namespace internal

std::vector<Problem> ValidateDataset(const std::filesystem::path& dir,
                                     const ValidateOptions& options) {
  return internal::ParseFolder(dir, options).problems;
}

std::string FormatProblem(const Problem& problem) {
  std::string out = problem.file;
  if (problem.line > 0) out.append(":").append(std::to_string(problem.line));
  return out.append(": ").append(problem.message);
}

}  // namespace vsfix::datasets
