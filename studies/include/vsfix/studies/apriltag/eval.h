// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// AprilTag accuracy against ground truth (`vsfix eval apriltag`): our detector and pose (IPPE +
// Ceres, perception/apriltag.h) and ViSP's detector on the same frames of a dataset whose ground
// truth has tag poses in the first camera's frame (objects `<family>/<id>` with params size_m),
// e.g. ViSP's AprilTag benchmark. The command line prints the result.

#include <map>
#include <string>

#include "vsfix/datasets/dataset.h"
#include "vsfix/studies/statistics.h"

namespace vsfix::studies {

/// Errors of one tag (or a group of tags) over the frames it appears in.
struct TagErrors {
  int expected = 0;          ///< ground-truth appearances
  int found = 0;             ///< appearances detected with a pose
  ErrorStats corner_px;      ///< nearest-corner RMS against the true corners (where known)
  ErrorStats projection_px;  ///< nearest-corner RMS against the projection of the true pose
  ErrorStats translation_m;  ///< |t - t_true|
  ErrorStats rotation_rad;   ///< angle of R_true^T R
  void Merge(const TagErrors& o) {
    expected += o.expected;
    found += o.found;
    corner_px.Merge(o.corner_px);
    projection_px.Merge(o.projection_px);
    translation_m.Merge(o.translation_m);
    rotation_rad.Merge(o.rotation_rad);
  }
};

struct TagKey {
  std::string family;
  int id = 0;
  bool operator<(const TagKey& o) const {
    return family != o.family ? family < o.family : id < o.id;
  }
};

struct TagResults {
  TagErrors ours;          ///< the library's corners (the detector's default)
  TagErrors refined;       ///< our edge-fit corners (refine_corners), the library's where refused
  int refine_refused = 0;  ///< detections whose refinement was refused (library corners kept)
  TagErrors visp;
  bool visp_available = true;  ///< the installed ViSP detects this family
};

struct AprilTagEvaluation {
  std::map<TagKey, TagResults> tags;
};

/// Evaluates every frame of `dataset` with ground truth. `yaml` names its dataset.yaml and
/// `where` the dataset in errors. Throws core::InputError for a distorted camera, objects not
/// named <family>/<id> or without params.size_m > 0, or no ground truth in the camera's frame.
AprilTagEvaluation EvaluateAprilTags(const datasets::Dataset& dataset, const std::string& yaml,
                                     const std::string& where);

}  // namespace vsfix::studies
