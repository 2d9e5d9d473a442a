// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/datasets/summary.h"

#include <algorithm>
#include <optional>

namespace vsfix::datasets {
namespace {

// (n - 1) / (last - first) over stamps in order; 0 with fewer than 2 or a zero span.
template <class Rows>
double MeasuredRateHz(const Rows& rows) {
  if (rows.size() < 2) return 0.0;
  const double span_s = (rows.back().stamp - rows.front().stamp).count() * 1e-9;
  return span_s > 0.0 ? static_cast<double>(rows.size() - 1) / span_s : 0.0;
}

}  // namespace

DatasetSummary Summarize(const Dataset& dataset) {
  const DatasetInfo& info = dataset.info();
  DatasetSummary s;
  s.format_version = info.format_version;
  s.name = info.name;
  s.scenario = info.scenario;
  s.frames = dataset.frames().size();
  s.robot_samples = dataset.robot().size();
  s.ground_truth_samples = dataset.ground_truth().size();
  s.keypoints = dataset.keypoints().size();
  s.visibility_samples = dataset.visibility().size();

  std::optional<core::Stamp> first;
  std::optional<core::Stamp> last;
  const auto extend = [&](const auto& rows) {
    for (const auto& row : rows) {
      if (!first || row.stamp < *first) first = row.stamp;
      if (!last || row.stamp > *last) last = row.stamp;
    }
  };
  extend(dataset.frames());
  extend(dataset.robot());
  extend(dataset.ground_truth());
  extend(dataset.keypoints());
  extend(dataset.visibility());
  for (const auto& [name, table] : dataset.streams()) {
    if (table.rows() == 0) continue;
    if (!first || table.stamps.front() < *first) first = table.stamps.front();
    if (!last || table.stamps.back() > *last) last = table.stamps.back();
  }
  if (first) s.duration_s = (*last - *first).count() * 1e-9;

  s.camera_rate_hz = MeasuredRateHz(dataset.frames());
  s.robot_rate_hz = MeasuredRateHz(dataset.robot());
  for (const CameraInfo& c : info.cameras) {
    s.cameras.push_back(c.name + " " + std::to_string(c.width_px) + "x" +
                        std::to_string(c.height_px) + (c.stereo ? " stereo" : " mono"));
  }
  for (const ObjectInfo& o : info.objects) s.objects.push_back(o.name);
  for (const auto& [name, table] : dataset.streams()) {
    s.streams.push_back(name + ": " + std::to_string(table.rows()) + " rows x " +
                        std::to_string(table.columns.size()) + " columns");
  }
  return s;
}

}  // namespace vsfix::datasets
