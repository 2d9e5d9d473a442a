// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Helpers shared by the datasets tests: synthetic images, a small synthetic recording, line-level
// edits of the dataset files, and a matcher for validator problems.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "vsfix/core/random.h"
#include "vsfix/datasets/dataset.h"
#include "vsfix/datasets/validate.h"

namespace vsfix::test {

/// A deterministic image with smooth gradients, some texture and mild noise.
inline cv::Mat SyntheticImage(int width_px, int height_px, int channels, unsigned seed) {
  cv::Mat image(height_px, width_px, CV_8UC(channels));
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 3.0);
  const double phase = static_cast<double>(seed % 97) * 0.1;
  for (int v = 0; v < height_px; ++v) {
    for (int u = 0; u < width_px; ++u) {
      for (int c = 0; c < channels; ++c) {
        const double gradient = 80.0 * u / width_px + 60.0 * v / height_px + 30.0 * c;
        const double texture = 25.0 * std::sin(0.31 * u + phase) * std::cos(0.23 * v - phase);
        const double value = 40.0 + gradient + texture + noise(rng);
        image.ptr<uchar>(v)[u * channels + c] = cv::saturate_cast<uchar>(value);
      }
    }
  }
  return image;
}

/// A random pose built directly with Eigen (not through core/transform).
inline Eigen::Isometry3d RandomPose(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q = core::DrawQuaternion(n, rng);
  q.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.toRotationMatrix();
  X.translation() = core::DrawVector<3>(n, rng);
  return X;
}

/// All lines of a text file (without terminators).
inline std::vector<std::string> ReadLines(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

inline void WriteLines(const std::filesystem::path& file, const std::vector<std::string>& lines) {
  std::ofstream out(file, std::ios::trunc);
  for (const std::string& line : lines) out << line << '\n';
}

inline std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  for (std::string f; std::getline(in, f, ',');) fields.push_back(f);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

inline std::string JoinCsv(const std::vector<std::string>& fields) {
  std::string out;
  for (std::size_t i = 0; i < fields.size(); ++i) out += (i ? "," : "") + fields[i];
  return out;
}

/// Field `col` (0-based) of line `line` (1-based) of a CSV file.
inline std::string GetField(const std::filesystem::path& file, int line, int col) {
  return SplitCsv(ReadLines(file).at(static_cast<std::size_t>(line - 1)))
      .at(static_cast<std::size_t>(col));
}

inline void SetField(const std::filesystem::path& file, int line, int col,
                     const std::string& value) {
  std::vector<std::string> lines = ReadLines(file);
  std::vector<std::string> fields = SplitCsv(lines.at(static_cast<std::size_t>(line - 1)));
  fields.at(static_cast<std::size_t>(col)) = value;
  lines[static_cast<std::size_t>(line - 1)] = JoinCsv(fields);
  WriteLines(file, lines);
}

/// The problems, one per line, for failure messages.
inline std::string Describe(const std::vector<datasets::Problem>& problems) {
  std::string out;
  for (const datasets::Problem& p : problems) out += "\n  " + datasets::FormatProblem(p);
  return out.empty() ? " (none)" : out;
}

/// True when some problem is in a file named `file_name`, at `line`, with a message containing
/// every one of `parts`.
inline ::testing::AssertionResult HasProblem(const std::vector<datasets::Problem>& problems,
                                             const std::string& file_name, int line,
                                             const std::vector<std::string>& parts) {
  for (const datasets::Problem& p : problems) {
    if (std::filesystem::path(p.file).filename() != file_name || p.line != line) continue;
    bool all = true;
    for (const std::string& part : parts) all = all && p.message.find(part) != std::string::npos;
    if (all) return ::testing::AssertionSuccess();
  }
  std::string wanted;
  for (const std::string& part : parts) wanted += " '" + part + "'";
  return ::testing::AssertionFailure()
         << "no problem at " << file_name << ":" << line << " containing" << wanted
         << "; problems:" << Describe(problems);
}

}  // namespace vsfix::test
