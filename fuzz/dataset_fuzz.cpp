// SPDX-License-Identifier: GPL-2.0-or-later
// libFuzzer harness: the dataset reader and validator (dataset.yaml and the CSV tables of format
// v1, docs/dataset-format.md). Input: one byte choosing the file, then its new content, written
// into a copy of a small valid recording. The validator must never throw for content; the reader
// must open exactly what validates, and a dataset it opens is summarised and its frames decoded.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string_view>

#include "base_dataset.h"
#include "harness.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/summary.h"
#include "vsfix/datasets/validate.h"

namespace {

namespace fs = std::filesystem;
constexpr std::array<const char*, 7> kFiles = {
    "dataset.yaml",  "frames.csv",         "robot.csv",        "ground_truth.csv",
    "keypoints.csv", "recording.complete", "streams/probe.csv"};

const fs::path& Pristine() {
  static const fs::path dir = vsfix::fuzz::ScratchDir() / "pristine";
  return dir;
}
const fs::path& Work() {
  static const fs::path dir = vsfix::fuzz::ScratchDir() / "work";
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  vsfix::fuzz::WriteBaseDataset(Pristine(), vsfix::datasets::ImageFormat::kPng);
  fs::copy(Pristine(), Work(), fs::copy_options::recursive);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const char* file = kFiles[data[0] % kFiles.size()];
  vsfix::fuzz::WriteBytes(Work() / file,
                          std::string_view(reinterpret_cast<const char*>(data + 1), size - 1));
  bool valid = false;
  vsfix::fuzz::ExpectOnlyInputErrors("validate", [&] {
    valid = vsfix::datasets::ValidateDataset(Work(), {.decode_images = false}).empty();
  });
  vsfix::fuzz::ExpectOnlyInputErrors("open", [&] {
    const auto dataset = vsfix::datasets::OpenDataset(Work());
    vsfix::fuzz::Check(valid, "OpenDataset opened a folder the validator refused");
    (void)vsfix::datasets::Summarize(*dataset);
    for (std::size_t i = 0; i < dataset->frames().size() && i < 4; ++i) (void)dataset->LoadFrame(i);
  });
  vsfix::fuzz::CopyFile(Pristine() / file, Work() / file);
  return 0;
}
