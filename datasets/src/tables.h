// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "problems.h"
#include "vsfix/datasets/dataset.h"

// The CSV tables of format v1: headers, parsing with a problem per bad field, and row formatting
// for the writer. Rows are whole lines ending in '\n'.

namespace vsfix::datasets::internal {

inline constexpr std::string_view kFramesHeader = "index,stamp_ns,left,right";
inline constexpr std::string_view kGroundTruthHeader = "stamp_ns,object,frame,x,y,z,qx,qy,qz,qw";
inline constexpr std::string_view kKeypointsHeader = "stamp_ns,object,camera,index,u_px,v_px";
inline constexpr std::string_view kVisibilityHeader = "stamp_ns,object,camera,visible_fraction";
inline constexpr int kMaxJoints = 7;

/// "stamp_ns,x,y,z,qx,qy,qz,qw[,q0..q<joints-1>][,tau_x,tau_y,tau_z,f_x,f_y,f_z]".
std::string RobotHeader(int joints, bool wrench);

/// The names that CSV rows may refer to. When `known` is false (dataset.yaml could not be read),
/// references are not checked.
struct NameSets {
  bool known = false;
  std::set<std::string> objects;
  std::set<std::string> cameras;
};

struct FrameRow {
  FrameRecord record;
  int line = 0;  ///< line in frames.csv
};

/// frames.csv. `camera` is the camera the frames belong to (the first camera of dataset.yaml),
/// null when unknown; it decides whether the right path must be present.
std::vector<FrameRow> ParseFrames(std::string_view text, const CameraInfo* camera,
                                  FileProblems& problems);
std::vector<RobotSample> ParseRobot(std::string_view text, FileProblems& problems);
std::vector<GroundTruthSample> ParseGroundTruth(std::string_view text, const NameSets& names,
                                                FileProblems& problems);
std::vector<KeypointSample> ParseKeypoints(std::string_view text, const NameSets& names,
                                           FileProblems& problems);
std::vector<VisibilitySample> ParseVisibility(std::string_view text, const NameSets& names,
                                              FileProblems& problems);

/// streams/NAME.csv of a stream with `columns` (header `stamp_ns,` + columns; stamps strictly
/// increasing; every value finite).
StreamTable ParseStream(std::string_view text, const std::vector<std::string>& columns,
                        FileProblems& problems);
/// "stamp_ns,c0,c1,..." of a stream.
std::string StreamHeader(const std::vector<std::string>& columns);

std::string FormatFrameRow(const FrameRecord& frame);
/// Appends the row to `out` with std::to_chars (no temporary strings: the writer's buffer is
/// reserved, so a row at the control rate does not allocate).
void AppendStreamRow(std::string& out, core::Stamp stamp, const double* values, std::size_t n);
std::string FormatRobotRow(const RobotSample& sample);
std::string FormatGroundTruthRow(const GroundTruthSample& sample);
std::string FormatKeypointRow(const KeypointSample& sample);
std::string FormatVisibilityRow(const VisibilitySample& sample);

}  // namespace vsfix::datasets::internal
