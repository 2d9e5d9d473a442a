// SPDX-License-Identifier: GPL-2.0-or-later
// libFuzzer harness: the image path of a recording (the PNG / netpbm header check, then OpenCV's
// decoder, then the size, depth and channel checks), through the validator with decoding and the
// reader's LoadFrame. Input: one byte choosing PNG or netpbm, then the bytes of frame 0's image.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string_view>

#include "base_dataset.h"
#include "harness.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/validate.h"

namespace {

namespace fs = std::filesystem;

fs::path Folder(bool netpbm) { return vsfix::fuzz::ScratchDir() / (netpbm ? "pgm" : "png"); }
fs::path Image(bool netpbm) {
  return Folder(netpbm) / "images" / "left" / (netpbm ? "000000.pgm" : "000000.png");
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  vsfix::fuzz::WriteBaseDataset(Folder(false), vsfix::datasets::ImageFormat::kPng);
  vsfix::fuzz::WriteBaseDataset(Folder(true), vsfix::datasets::ImageFormat::kNetpbm);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool netpbm = (data[0] & 1) != 0;
  vsfix::fuzz::WriteBytes(Image(netpbm),
                          std::string_view(reinterpret_cast<const char*>(data + 1), size - 1));
  bool decodes = false;
  vsfix::fuzz::ExpectOnlyInputErrors(
      "validate", [&] { decodes = vsfix::datasets::ValidateDataset(Folder(netpbm)).empty(); });
  vsfix::fuzz::ExpectOnlyInputErrors("load", [&] {
    const auto dataset = vsfix::datasets::OpenDataset(Folder(netpbm));
    const vsfix::core::ImageFrame frame = dataset->LoadFrame(0);
    vsfix::fuzz::Check(decodes, "LoadFrame decoded an image the validator refused");
    vsfix::fuzz::Check(frame.left.cols == 16 && frame.left.rows == 12,
                       "a loaded image has the camera's size");
  });
  return 0;
}
