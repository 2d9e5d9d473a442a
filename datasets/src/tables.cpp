// SPDX-License-Identifier: GPL-2.0-or-later
#include "tables.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <optional>
#include <sstream>

#include "pose_io.h"
#include "text.h"

namespace vsfix::datasets::internal {
namespace {

std::string Quoted(std::string_view s) {
  std::string out(1, '\'');
  out += s;
  out += '\'';
  return out;
}

std::vector<std::string> SplitHeader(std::string_view header) {
  std::vector<std::string> names;
  for (std::string_view f : SplitFields(header)) names.emplace_back(f);
  return names;
}

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ",") + n;
  return out;
}

// One data row: typed access to its fields, each bad field reported with the column name.
class Row {
 public:
  Row(FileProblems& problems, int line, std::vector<std::string_view> fields,
      const std::vector<std::string>& names)
      : problems_(problems), line_(line), fields_(std::move(fields)), names_(names) {}

  int line() const { return line_; }
  bool ok() const { return ok_; }
  void Fail(std::string message) {
    problems_.Add(line_, std::move(message));
    ok_ = false;
  }

  std::string_view Text(std::size_t i) const { return Trim(fields_[i]); }

  std::optional<std::int64_t> Int(std::size_t i) {
    const std::optional<std::int64_t> v = ParseInt64(fields_[i]);
    if (!v) Fail(names_[i] + ": expected an integer, got " + Quoted(fields_[i]));
    return v;
  }

  std::optional<double> Finite(std::size_t i) {
    const std::optional<double> v = ParseDouble(fields_[i]);
    if (!v) {
      Fail(names_[i] + ": expected a number, got " + Quoted(fields_[i]));
      return std::nullopt;
    }
    if (!std::isfinite(*v)) {
      Fail(names_[i] + " is " + std::string(Trim(fields_[i])) + ", expected a finite number");
      return std::nullopt;
    }
    return v;
  }

  // Columns first..first+6 as x y z qx qy qz qw.
  core::Isometry3d Pose(std::size_t first) {
    double v[7];
    bool finite = true;
    for (std::size_t k = 0; k < 7; ++k) {
      const std::optional<double> x = Finite(first + k);
      finite = finite && x.has_value();
      v[k] = x.value_or(0.0);
    }
    if (!finite) return core::Isometry3d::Identity();
    const double norm = Eigen::Vector4d(v[3], v[4], v[5], v[6]).norm();
    if (!(std::abs(norm - 1.0) <= kUnitQuaternionTol)) {
      std::ostringstream msg;
      msg.precision(17);
      msg << "quaternion (qx, qy, qz, qw) = (" << v[3] << ", " << v[4] << ", " << v[5] << ", "
          << v[6] << ") has norm " << norm << ", expected 1 within " << kUnitQuaternionTol;
      Fail(msg.str());
      return core::Isometry3d::Identity();
    }
    return PoseFromNormalisedQuat(v[0], v[1], v[2], v[3], v[4], v[5], v[6]);
  }

 private:
  FileProblems& problems_;
  int line_;
  std::vector<std::string_view> fields_;
  const std::vector<std::string>& names_;
  bool ok_ = true;
};

// Checks the header line and yields each data row with the right column count.
template <class OnRow>
void ForEachRow(std::string_view text, const std::vector<std::string>& names,
                FileProblems& problems, OnRow on_row) {
  const std::vector<Line> lines = SplitLines(text);
  const std::string expected = Join(names);
  if (lines.empty()) {
    problems.Add(0, "empty file: expected the header `" + expected + "`");
    return;
  }
  if (lines[0].text != expected) {
    problems.Add(1, "header is `" + std::string(lines[0].text) + "`, expected `" + expected + "`");
    return;
  }
  for (std::size_t i = 1; i < lines.size(); ++i) {
    std::vector<std::string_view> fields = SplitFields(lines[i].text);
    if (fields.size() != names.size()) {
      problems.Add(lines[i].number, "expected " + std::to_string(names.size()) + " columns (" +
                                        expected + "), got " +
                                        std::to_string(lines[i].text.empty() ? 0 : fields.size()));
      continue;
    }
    Row row(problems, lines[i].number, std::move(fields), names);
    on_row(row);
  }
}

// Stamp ordering: strictly increasing (frames, robot) or non-decreasing (ground truth, keypoints).
class StampOrder {
 public:
  explicit StampOrder(bool strict) : strict_(strict) {}
  void Check(Row& row, std::int64_t stamp) {
    if (previous_ && (strict_ ? stamp <= *previous_ : stamp < *previous_)) {
      row.Fail("stamp_ns " + std::to_string(stamp) +
               (strict_ ? " does not increase" : " decreases") + " (previous " +
               std::to_string(*previous_) + ")");
    }
    previous_ = stamp;
  }

 private:
  bool strict_;
  std::optional<std::int64_t> previous_;
};

// An image path of frames.csv: relative, inside the folder.
void CheckImagePath(Row& row, std::size_t col, const char* which) {
  const std::filesystem::path p{std::string(row.Text(col))};
  if (p.is_absolute()) {
    row.Fail(std::string(which) + " path " + Quoted(row.Text(col)) +
             " must be relative to the dataset folder");
    return;
  }
  for (const auto& part : p) {
    if (part == "..") {
      row.Fail(std::string(which) + " path " + Quoted(row.Text(col)) +
               " must stay inside the dataset folder (no '..')");
      return;
    }
  }
}

void CheckObject(Row& row, const NameSets& names, std::string_view object) {
  if (names.known && names.objects.count(std::string(object)) == 0) {
    row.Fail("object " + Quoted(object) + " is not listed in dataset.yaml objects");
  }
}

std::string CameraList(const NameSets& names) {
  std::string out;
  for (const std::string& c : names.cameras) out += (out.empty() ? "" : ", ") + c;
  return out;
}

void AppendPose(std::string& out, const core::Isometry3d& X) {
  for (double v : core::XyzQuatFromPose(X, nullptr)) {
    out += ',';
    out += FormatDouble(v);
  }
}

}  // namespace

std::string RobotHeader(int joints, bool wrench) {
  std::string h = "stamp_ns,x,y,z,qx,qy,qz,qw";
  for (int j = 0; j < joints; ++j) h += ",q" + std::to_string(j);
  if (wrench) h += ",tau_x,tau_y,tau_z,f_x,f_y,f_z";
  return h;
}

std::vector<FrameRow> ParseFrames(std::string_view text, const CameraInfo* camera,
                                  FileProblems& problems) {
  std::vector<FrameRow> frames;
  const std::vector<std::string> names = SplitHeader(kFramesHeader);
  StampOrder order(/*strict=*/true);
  std::optional<std::int64_t> previous_index;
  ForEachRow(text, names, problems, [&](Row& row) {
    FrameRow f;
    f.line = row.line();
    if (const auto index = row.Int(0)) {
      f.record.index = *index;
      if (f.record.index < 0) {
        row.Fail("index " + std::to_string(f.record.index) + " must be >= 0");
      } else if (previous_index && f.record.index <= *previous_index) {
        row.Fail("index " + std::to_string(f.record.index) + " does not increase (previous " +
                 std::to_string(*previous_index) + ")");
      }
      previous_index = f.record.index;
    }
    if (const auto stamp = row.Int(1)) {
      f.record.stamp.ns = *stamp;
      order.Check(row, *stamp);
    }
    f.record.left_path = std::string(row.Text(2));
    f.record.right_path = std::string(row.Text(3));
    if (f.record.left_path.empty()) {
      row.Fail("left image path is empty");
    } else {
      CheckImagePath(row, 2, "left image");
    }
    if (camera != nullptr) {
      if (camera->stereo && f.record.right_path.empty()) {
        row.Fail("right image path is empty but camera " + Quoted(camera->name) +
                 " is stereo (stereo: true)");
      } else if (!camera->stereo && !f.record.right_path.empty()) {
        row.Fail("right image path " + Quoted(f.record.right_path) + " given but camera " +
                 Quoted(camera->name) + " is mono (stereo: false)");
      }
    }
    if (!f.record.right_path.empty()) CheckImagePath(row, 3, "right image");
    frames.push_back(std::move(f));
  });
  return frames;
}

std::vector<RobotSample> ParseRobot(std::string_view text, FileProblems& problems) {
  std::vector<RobotSample> samples;
  const std::vector<Line> lines = SplitLines(text);
  // The header decides the optional columns: q0..qN then the wrench.
  int joints = 0;
  bool wrench = false;
  if (!lines.empty()) {
    const std::vector<std::string> got = SplitHeader(lines[0].text);
    const std::size_t base = 8;
    std::size_t i = base;
    while (i < got.size() && got[i] == std::string("q").append(std::to_string(joints)) &&
           joints < kMaxJoints) {
      ++joints;
      ++i;
    }
    wrench = got.size() > i;
    // Anything else is a header problem, reported by ForEachRow against the closest header.
  }
  const std::vector<std::string> names = SplitHeader(RobotHeader(joints, wrench));
  StampOrder order(/*strict=*/true);
  ForEachRow(text, names, problems, [&](Row& row) {
    RobotSample s;
    if (const auto stamp = row.Int(0)) {
      s.stamp.ns = *stamp;
      order.Check(row, *stamp);
    }
    s.X_WT = row.Pose(1);
    s.q.resize(joints);
    for (int j = 0; j < joints; ++j) {
      s.q[j] = row.Finite(8 + static_cast<std::size_t>(j)).value_or(0.0);
    }
    if (wrench) {
      core::Vector6d w;
      for (int k = 0; k < 6; ++k) {
        w[k] = row.Finite(8 + static_cast<std::size_t>(joints + k)).value_or(0.0);
      }
      s.w_T = w;
    }
    samples.push_back(std::move(s));
  });
  return samples;
}

std::vector<GroundTruthSample> ParseGroundTruth(std::string_view text, const NameSets& names,
                                                FileProblems& problems) {
  std::vector<GroundTruthSample> samples;
  const std::vector<std::string> columns = SplitHeader(kGroundTruthHeader);
  StampOrder order(/*strict=*/false);
  ForEachRow(text, columns, problems, [&](Row& row) {
    GroundTruthSample s;
    if (const auto stamp = row.Int(0)) {
      s.stamp.ns = *stamp;
      order.Check(row, *stamp);
    }
    s.object = std::string(row.Text(1));
    s.frame = std::string(row.Text(2));
    CheckObject(row, names, s.object);
    if (names.known && s.frame != "world" && names.cameras.count(s.frame) == 0) {
      row.Fail("frame " + Quoted(s.frame) +
               " is neither 'world' nor a camera name (cameras: " + CameraList(names) + ")");
    }
    s.X_FO = row.Pose(3);
    samples.push_back(std::move(s));
  });
  return samples;
}

// The leading stamp_ns, object, camera columns of keypoints.csv and visibility.csv.
template <class Sample>
void ParseStampObjectCamera(Row& row, const NameSets& names, StampOrder& order, Sample& s) {
  if (const auto stamp = row.Int(0)) {
    s.stamp.ns = *stamp;
    order.Check(row, *stamp);
  }
  s.object = std::string(row.Text(1));
  s.camera = std::string(row.Text(2));
  CheckObject(row, names, s.object);
  if (names.known && names.cameras.count(s.camera) == 0) {
    row.Fail("camera " + Quoted(s.camera) + " is not a camera name (cameras: " + CameraList(names) +
             ")");
  }
}

std::vector<KeypointSample> ParseKeypoints(std::string_view text, const NameSets& names,
                                           FileProblems& problems) {
  std::vector<KeypointSample> samples;
  const std::vector<std::string> columns = SplitHeader(kKeypointsHeader);
  StampOrder order(/*strict=*/false);
  ForEachRow(text, columns, problems, [&](Row& row) {
    KeypointSample s;
    ParseStampObjectCamera(row, names, order, s);
    if (const auto index = row.Int(3)) {
      if (*index < 0 || *index > 1'000'000'000) {
        row.Fail("index " + std::to_string(*index) + " must be in [0, 1e9]");
      } else {
        s.index = static_cast<int>(*index);
      }
    }
    s.u_px = row.Finite(4).value_or(0.0);
    s.v_px = row.Finite(5).value_or(0.0);
    samples.push_back(std::move(s));
  });
  return samples;
}

std::vector<VisibilitySample> ParseVisibility(std::string_view text, const NameSets& names,
                                              FileProblems& problems) {
  std::vector<VisibilitySample> samples;
  const std::vector<std::string> columns = SplitHeader(kVisibilityHeader);
  StampOrder order(/*strict=*/false);
  ForEachRow(text, columns, problems, [&](Row& row) {
    VisibilitySample s;
    ParseStampObjectCamera(row, names, order, s);
    if (const auto fraction = row.Finite(3)) {
      if (*fraction < 0.0 || *fraction > 1.0) {
        row.Fail("visible_fraction " + FormatDouble(*fraction) + " must be in [0, 1]");
      } else {
        s.visible_fraction = *fraction;
      }
    }
    samples.push_back(std::move(s));
  });
  return samples;
}

std::string FormatFrameRow(const FrameRecord& frame) {
  return std::to_string(frame.index) + ',' + std::to_string(frame.stamp.ns) + ',' +
         frame.left_path + ',' + frame.right_path + '\n';
}

std::string StreamHeader(const std::vector<std::string>& columns) {
  std::vector<std::string> names = {"stamp_ns"};
  names.insert(names.end(), columns.begin(), columns.end());
  return Join(names);
}

StreamTable ParseStream(std::string_view text, const std::vector<std::string>& columns,
                        FileProblems& problems) {
  StreamTable table;
  table.columns = columns;
  const std::vector<std::string> names = SplitHeader(StreamHeader(columns));
  StampOrder order(/*strict=*/true);
  ForEachRow(text, names, problems, [&](Row& row) {
    const std::optional<std::int64_t> stamp = row.Int(0);
    if (stamp) order.Check(row, *stamp);
    std::vector<double> values(columns.size());
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (const std::optional<double> v = row.Finite(c + 1)) values[c] = *v;
    }
    if (!row.ok()) return;
    table.stamps.push_back(core::Stamp::FromNanoseconds(*stamp));
    table.values.insert(table.values.end(), values.begin(), values.end());
  });
  return table;
}

void AppendStreamRow(std::string& out, core::Stamp stamp, const double* values, std::size_t n) {
  char buf[32];
  const auto end = std::to_chars(buf, buf + sizeof(buf), stamp.ns).ptr;
  out.append(buf, end);
  for (std::size_t i = 0; i < n; ++i) {
    out.push_back(',');
    const auto e = std::to_chars(buf, buf + sizeof(buf), values[i]).ptr;  // as FormatDouble
    out.append(buf, e);
  }
  out.push_back('\n');
}

std::string FormatRobotRow(const RobotSample& sample) {
  std::string out = std::to_string(sample.stamp.ns);
  AppendPose(out, sample.X_WT);
  for (Eigen::Index j = 0; j < sample.q.size(); ++j) out += ',' + FormatDouble(sample.q[j]);
  if (sample.w_T) {
    for (int k = 0; k < 6; ++k) out += ',' + FormatDouble((*sample.w_T)[k]);
  }
  out += '\n';
  return out;
}

std::string FormatGroundTruthRow(const GroundTruthSample& sample) {
  std::string out = std::to_string(sample.stamp.ns) + ',' + sample.object + ',' + sample.frame;
  AppendPose(out, sample.X_FO);
  out += '\n';
  return out;
}

std::string FormatVisibilityRow(const VisibilitySample& sample) {
  return std::to_string(sample.stamp.ns) + ',' + sample.object + ',' + sample.camera + ',' +
         FormatDouble(sample.visible_fraction) + '\n';
}

std::string FormatKeypointRow(const KeypointSample& sample) {
  return std::to_string(sample.stamp.ns) + ',' + sample.object + ',' + sample.camera + ',' +
         std::to_string(sample.index) + ',' + FormatDouble(sample.u_px) + ',' +
         FormatDouble(sample.v_px) + '\n';
}

}  // namespace vsfix::datasets::internal
