// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/datasets/visp_apriltag.h"

#include <array>
#include <cmath>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "png_header.h"
#include "pose_io.h"
#include "text.h"
#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"

namespace vsfix::datasets {
namespace {

namespace fs = std::filesystem;

constexpr int kWidthPx = 640;
constexpr int kHeightPx = 480;
constexpr double kFocalPx = 700.0;
constexpr double kU0Px = 320.0;
constexpr double kV0Px = 240.0;
constexpr int kTagsPerImage = 5;
constexpr double kBaseTagSizeM = 0.25;
constexpr double kMatrixRowTol = 1e-9;

// File prefix of ViSP's benchmark, AprilTag library family name, and the share of the rendered
// tag image taken by the black border (whose edge is the tag size of the AprilTag convention).
struct Family {
  const char* prefix;
  const char* name;
  double scale;
};
constexpr std::array<Family, 8> kFamilies = {{
    {"tag16_05", "tag16h5", 6.0 / 8.0},
    {"tag21_07", "tagCircle21h7", 5.0 / 9.0},
    {"tag25_09", "tag25h9", 7.0 / 9.0},
    {"tag36_11", "tag36h11", 8.0 / 10.0},
    {"tag41_12", "tagStandard41h12", 5.0 / 9.0},
    {"tag48_12", "tagCustom48h12", 6.0 / 10.0},
    {"tag49_12", "tagCircle49h12", 5.0 / 11.0},
    {"tag52_13", "tagStandard52h13", 6.0 / 10.0},
}};

std::string InstallHint() {
  return "install the Debian package visp-images-data (apt install visp-images-data) or set "
         "VSFIX_VISP_IMAGES to its ViSP-images folder";
}

[[noreturn]] void Fail(const std::string& path, int line, const std::string& what) {
  std::string where = path;
  if (line > 0) where.append(":").append(std::to_string(line));
  throw core::InputError(core::Located(where, what));
}

// The non-blank lines of a file split on whitespace, with their line numbers.
struct Tokens {
  int line = 0;
  std::vector<std::string> words;
};

std::vector<Tokens> ReadTokens(const fs::path& file) {
  if (!fs::is_regular_file(file)) {
    Fail(file.string(), 0, "not found; " + InstallHint());
  }
  std::string why;
  const std::optional<std::string> text = internal::ReadWholeFile(file.string(), &why);
  if (!text) Fail(file.string(), 0, why);
  std::vector<Tokens> out;
  for (const internal::Line& line : internal::SplitLines(*text)) {
    std::istringstream in{std::string(line.text)};
    Tokens t;
    t.line = line.number;
    for (std::string w; in >> w;) t.words.push_back(w);
    if (!t.words.empty()) out.push_back(std::move(t));
  }
  return out;
}

double Number(const fs::path& file, const Tokens& t, std::size_t i, const std::string& what) {
  const std::optional<double> v = internal::ParseDouble(t.words[i]);
  if (!v || !std::isfinite(*v)) {
    Fail(file.string(), t.line, what + ": expected a finite number, got '" + t.words[i] + "'");
  }
  return *v;
}

// cMo_<id>.txt: a 4x4 homogeneous matrix, one row per line; ViSP's cMo is X_CO.
core::Isometry3d ReadCmo(const fs::path& file) {
  const std::vector<Tokens> rows = ReadTokens(file);
  if (rows.size() != 4) {
    Fail(file.string(), rows.empty() ? 0 : rows.back().line,
         "expected 4 rows of a 4x4 homogeneous matrix, got " + std::to_string(rows.size()));
  }
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    const Tokens& t = rows[static_cast<std::size_t>(r)];
    if (t.words.size() != 4) {
      Fail(file.string(), t.line,
           "matrix row " + std::to_string(r) + ": expected 4 numbers, got " +
               std::to_string(t.words.size()));
    }
    for (int c = 0; c < 4; ++c) {
      M(r, c) = Number(file, t, static_cast<std::size_t>(c),
                       "entry (" + std::to_string(r) + "," + std::to_string(c) + ")");
    }
  }
  const Eigen::RowVector4d last_row(0.0, 0.0, 0.0, 1.0);
  if ((M.row(3) - last_row).cwiseAbs().maxCoeff() > kMatrixRowTol) {
    Fail(file.string(), rows[3].line, "last row must be 0 0 0 1");
  }
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if (!core::IsRotation(R, internal::kRotationTol)) {
    std::ostringstream msg;
    msg << "rows 1-3: the rotation is not orthonormal with det +1 within " << internal::kRotationTol
        << " (max |R^T R - I| = " << core::OrthonormalityError(R) << ", det = " << R.determinant()
        << ")";
    Fail(file.string(), rows[0].line, msg.str());
  }
  core::Isometry3d X_CO;
  X_CO.matrix() = M;  // keep the file's numbers exactly
  return X_CO;
}

// corners_<prefix>.txt: for each tag, a line with its id, then 4 lines "u v".
std::array<std::array<Eigen::Vector2d, 4>, kTagsPerImage> ReadCorners(const fs::path& file) {
  const std::vector<Tokens> lines = ReadTokens(file);
  std::array<std::array<Eigen::Vector2d, 4>, kTagsPerImage> corners{};
  std::array<bool, kTagsPerImage> seen{};
  std::size_t i = 0;
  while (i < lines.size()) {
    const Tokens& head = lines[i];
    const std::optional<std::int64_t> id =
        head.words.size() == 1 ? internal::ParseInt64(head.words[0]) : std::nullopt;
    if (!id || *id < 0 || *id >= kTagsPerImage) {
      Fail(file.string(), head.line,
           "expected a tag id (0-" + std::to_string(kTagsPerImage - 1) + ") alone on the line");
    }
    if (seen[static_cast<std::size_t>(*id)]) {
      Fail(file.string(), head.line, "tag id " + std::to_string(*id) + " appears twice");
    }
    seen[static_cast<std::size_t>(*id)] = true;
    for (int k = 0; k < 4; ++k) {
      ++i;
      if (i >= lines.size()) {
        Fail(file.string(), head.line,
             "tag id " + std::to_string(*id) + ": expected 4 corner lines 'u v' after it");
      }
      const Tokens& t = lines[i];
      if (t.words.size() != 2) {
        Fail(file.string(), t.line,
             "tag " + std::to_string(*id) + " corner " + std::to_string(k) +
                 ": expected 2 numbers 'u v', got " + std::to_string(t.words.size()));
      }
      corners[static_cast<std::size_t>(*id)][static_cast<std::size_t>(k)] =
          Eigen::Vector2d(Number(file, t, 0, "u"), Number(file, t, 1, "v"));
    }
    ++i;
  }
  for (int id = 0; id < kTagsPerImage; ++id) {
    if (!seen[static_cast<std::size_t>(id)]) {
      Fail(file.string(), 0, "tag id " + std::to_string(id) + " is missing");
    }
  }
  return corners;
}

class VispAprilTagDataset final : public Dataset {
 public:
  explicit VispAprilTagDataset(fs::path folder) : folder_(std::move(folder)) {}

  const DatasetInfo& info() const override { return info_; }
  const std::vector<FrameRecord>& frames() const override { return frames_; }
  const std::vector<RobotSample>& robot() const override { return robot_; }
  const std::vector<GroundTruthSample>& ground_truth() const override { return ground_truth_; }
  const std::vector<KeypointSample>& keypoints() const override { return keypoints_; }

  core::ImageFrame LoadFrame(std::size_t i) const override {
    if (i >= frames_.size()) {
      throw core::InputError(core::Located(folder_.string(), "frame " + std::to_string(i) +
                                                                 " requested, the benchmark has " +
                                                                 std::to_string(frames_.size())));
    }
    const std::string path = (folder_ / frames_[i].left_path).string();
    core::ImageFrame frame;
    frame.stamp = frames_[i].stamp;
    frame.index = frames_[i].index;
    frame.camera = 0;
    frame.left = cv::imread(path, cv::IMREAD_COLOR);  // RGBA file -> BGR
    if (frame.left.empty()) {
      throw core::InputError(core::Located(path, "cannot read image (missing or corrupt PNG)"));
    }
    return frame;
  }

  void Load() {
    info_.name = "visp-apriltag-benchmark-640x480";
    info_.scenario = "visp_apriltag_benchmark";
    CameraInfo camera;
    camera.name = "left";
    camera.width_px = kWidthPx;
    camera.height_px = kHeightPx;
    camera.K << kFocalPx, 0.0, kU0Px, 0.0, kFocalPx, kV0Px, 0.0, 0.0, 1.0;
    info_.cameras.push_back(camera);
    info_.rates_hz["camera"] = 1.0;

    std::array<core::Isometry3d, kTagsPerImage> X_CO;
    for (int id = 0; id < kTagsPerImage; ++id) {
      X_CO[static_cast<std::size_t>(id)] =
          ReadCmo(folder_ / ("cMo_" + std::to_string(id) + ".txt"));
    }
    for (std::size_t f = 0; f < kFamilies.size(); ++f) {
      const Family& family = kFamilies[f];
      const std::string image = std::string(family.prefix) + "_640x480.png";
      CheckImage(folder_ / image);
      const auto corners =
          ReadCorners(folder_ / ("corners_" + std::string(family.prefix) + ".txt"));
      const core::Stamp stamp = core::Stamp::FromSeconds(static_cast<double>(f));
      frames_.push_back({static_cast<std::int64_t>(f), stamp, image, ""});
      for (int id = 0; id < kTagsPerImage; ++id) {
        const std::string object = std::string(family.name) + "/" + std::to_string(id);
        // Tags 3 and 4 of the scene are half the size of tags 0-2.
        const double size_m = kBaseTagSizeM * family.scale * (id >= 3 ? 0.5 : 1.0);
        ObjectInfo obj;
        obj.name = object;
        obj.X_WO_nominal = X_CO[static_cast<std::size_t>(id)];  // world == camera here
        obj.params = {{"size_m", size_m}, {"id", static_cast<double>(id)}};
        info_.objects.push_back(obj);
        ground_truth_.push_back({stamp, object, camera.name, X_CO[static_cast<std::size_t>(id)]});
        for (int k = 0; k < 4; ++k) {
          const Eigen::Vector2d& uv =
              corners[static_cast<std::size_t>(id)][static_cast<std::size_t>(k)];
          keypoints_.push_back({stamp, object, camera.name, k, uv.x(), uv.y()});
        }
      }
    }
  }

 private:
  static void CheckImage(const fs::path& file) {
    bool exists = false;
    const internal::PngHeader h = internal::ReadPngHeader(file.string(), &exists);
    if (!exists) Fail(file.string(), 0, "not found; " + InstallHint());
    if (!h.ok) Fail(file.string(), 0, "not a valid PNG: " + h.error);
    if (h.width_px != kWidthPx || h.height_px != kHeightPx) {
      Fail(file.string(), 0,
           "image is " + std::to_string(h.width_px) + "x" + std::to_string(h.height_px) +
               " px, expected 640x480");
    }
  }

  fs::path folder_;
  DatasetInfo info_;
  std::vector<FrameRecord> frames_;
  std::vector<RobotSample> robot_;
  std::vector<GroundTruthSample> ground_truth_;
  std::vector<KeypointSample> keypoints_;
};

}  // namespace

std::filesystem::path DefaultVispAprilTagBenchmarkRoot() {
  const char* env = std::getenv("VSFIX_VISP_IMAGES");
  if (env != nullptr && env[0] != '\0') return env;
  return "/usr/share/visp-images-data/ViSP-images";
}

std::unique_ptr<Dataset> OpenVispAprilTagBenchmark(const std::filesystem::path& root) {
  const fs::path folder = root / "AprilTag" / "benchmark" / "640x480";
  if (!fs::is_directory(folder)) {
    Fail(folder.string(), 0, "ViSP AprilTag benchmark folder not found; " + InstallHint());
  }
  core::ProtectInput(root);
  auto dataset = std::make_unique<VispAprilTagDataset>(folder);
  dataset->Load();
  return dataset;
}

}  // namespace vsfix::datasets
