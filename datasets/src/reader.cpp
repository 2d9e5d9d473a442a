// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/datasets/reader.h"

#include <opencv2/imgcodecs.hpp>

#include "folder_parse.h"
#include "png_header.h"
#include "vsfix/core/error.h"
#include "vsfix/datasets/validate.h"

namespace vsfix::datasets {
namespace {

namespace fs = std::filesystem;

// A validated dataset folder: tables in memory, images read on demand.
class FolderDataset final : public Dataset {
 public:
  FolderDataset(fs::path dir, internal::ParsedFolder parsed)
      : dir_(std::move(dir)), data_(std::move(parsed)) {}

  const DatasetInfo& info() const override { return data_.info; }
  const std::vector<FrameRecord>& frames() const override { return data_.frames; }
  const std::vector<RobotSample>& robot() const override { return data_.robot; }
  const std::vector<GroundTruthSample>& ground_truth() const override { return data_.ground_truth; }
  const std::vector<KeypointSample>& keypoints() const override { return data_.keypoints; }
  const std::vector<VisibilitySample>& visibility() const override { return data_.visibility; }
  const std::map<std::string, StreamTable>& streams() const override { return data_.streams; }

  core::ImageFrame LoadFrame(std::size_t i) const override {
    if (i >= data_.frames.size()) {
      throw core::InputError(core::Located(
          dir_.string(), "frame " + std::to_string(i) + " requested, the dataset has " +
                             std::to_string(data_.frames.size()) + " frames"));
    }
    const FrameRecord& record = data_.frames[i];
    core::ImageFrame frame;
    frame.stamp = record.stamp;
    frame.index = record.index;
    frame.camera = 0;
    frame.left = Load(record.left_path);
    if (!record.right_path.empty()) frame.right = Load(record.right_path);
    return frame;
  }

 private:
  cv::Mat Load(const std::string& rel) const {
    const std::string path = (dir_ / rel).string();
    // The folder may have changed since it was validated: check what we decoded.
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
      throw core::InputError(core::Located(path, "image file is missing"));
    }
    // The header first: decoding allocates what it declares, which must be the camera's size.
    const CameraInfo& camera = data_.info.cameras.front();
    const bool netpbm = rel.ends_with(".pgm") || rel.ends_with(".ppm");
    bool exists = false;
    const internal::PngHeader h =
        netpbm ? internal::ReadNetpbmHeader(path, &exists) : internal::ReadPngHeader(path, &exists);
    if (!h.ok) {
      throw core::InputError(core::Located(
          path, std::string("not a valid ") + (netpbm ? "netpbm" : "PNG") + " image: " + h.error));
    }
    // The validator's rule, so that LoadFrame decodes only what `validate` accepts (OpenCV would
    // turn a palette or a 1-, 2- or 4-bit PNG into 8 bits).
    if (h.bit_depth != 8 || (h.color_type != 0 && h.color_type != 2)) {
      throw core::InputError(core::Located(
          path, "is " + internal::DescribePngFormat(h.bit_depth, h.color_type) +
                    ", expected an 8-bit gray or RGB " + (netpbm ? "netpbm" : "PNG")));
    }
    if (h.width_px != camera.width_px || h.height_px != camera.height_px) {
      throw core::InputError(core::Located(
          path, "image declares " + std::to_string(h.width_px) + "x" + std::to_string(h.height_px) +
                    " px, camera '" + camera.name + "' is " + std::to_string(camera.width_px) +
                    "x" + std::to_string(camera.height_px) + " (not decoded)"));
    }
    cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (image.empty()) {
      throw core::InputError(
          core::Located(path, "cannot read image (missing, or not a valid PNG)"));
    }
    if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
      throw core::InputError(core::Located(path, "expected an 8-bit gray or BGR image"));
    }
    if (image.cols != camera.width_px || image.rows != camera.height_px) {
      throw core::InputError(core::Located(
          path, "image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                    " px, camera '" + camera.name + "' is " + std::to_string(camera.width_px) +
                    "x" + std::to_string(camera.height_px)));
    }
    return image;
  }

  fs::path dir_;
  internal::ParsedFolder data_;
};

}  // namespace

std::unique_ptr<Dataset> OpenDataset(const std::filesystem::path& dir) {
  internal::ParsedFolder parsed =
      internal::ParseFolder(dir, ValidateOptions{.decode_images = false});
  if (!parsed.problems.empty()) {
    const std::size_t n = parsed.problems.size();
    throw core::InputError(FormatProblem(parsed.problems.front()) + " (" + std::to_string(n) +
                           (n == 1 ? " problem" : " problems") + "; run `vsfix validate " +
                           dir.string() + "`)");
  }
  return std::make_unique<FolderDataset>(dir, std::move(parsed));
}

std::size_t StreamTable::Column(const std::string& column, const std::string& where) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == column) return i;
  }
  throw core::InputError(where + ": stream has no column '" + column + "'");
}

double FindParam(const ObjectInfo& object, const std::string& key, const std::string& where) {
  const auto it = object.params.find(key);
  if (it == object.params.end()) {
    throw core::InputError(where + "/dataset.yaml: objects." + object.name + ".params has no '" +
                           key + "' (the replay needs it)");
  }
  return it->second;
}

const ObjectInfo& FindObject(const DatasetInfo& info, const std::string& name,
                             const std::string& where) {
  for (const ObjectInfo& o : info.objects) {
    if (o.name == name) return o;
  }
  throw core::InputError(where + "/dataset.yaml: objects has no '" + name + "' (" +
                         (info.scenario.empty() ? std::string("the replay") : info.scenario) +
                         " needs it)");
}

}  // namespace vsfix::datasets
