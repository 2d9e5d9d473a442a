// SPDX-License-Identifier: GPL-2.0-or-later
#include "info_yaml.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <set>
#include <sstream>

#include "pose_io.h"
#include "text.h"

namespace vsfix::datasets::internal {
namespace {

// The keys of format v1, in the order the writer emits them.
constexpr std::array kTopKeys = {"format_version", "name",    "scenario", "condition", "tool_frame",
                                 "seed",           "cameras", "rates_hz", "objects",   "streams"};
constexpr std::array kTopRequired = {"format_version", "name", "cameras"};
constexpr std::array kCameraKeys = {"name",       "width_px", "height_px", "K",
                                    "distortion", "stereo",   "X_LR",      "X_TC"};
constexpr std::array kCameraRequired = {"name", "width_px", "height_px", "K"};
constexpr std::array kObjectKeys = {"name", "X_WO_nominal", "params"};
constexpr std::array kObjectRequired = {"name"};
// Distortion vector lengths OpenCV accepts.
constexpr std::array kDistortionSizes = {0, 4, 5, 8, 12, 14};

template <std::size_t N>
std::string JoinKeys(const std::array<const char*, N>& keys) {
  std::string out;
  for (const char* k : keys) {
    if (!out.empty()) out += ", ";
    out += k;
  }
  return out;
}

template <std::size_t N>
bool Contains(const std::array<const char*, N>& keys, const std::string& key) {
  return std::any_of(keys.begin(), keys.end(), [&](const char* k) { return key == k; });
}

std::string Quoted(const std::string& s) { return "'" + s + "'"; }

// A stream's name (also its file name, streams/NAME.csv) or column: [a-z0-9_]{1,64}.
bool IsStreamWord(const std::string& s) {
  return !s.empty() && s.size() <= 64 && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  });
}

// Reads typed values out of a YAML tree, reporting each problem with its line.
class YamlReader {
 public:
  explicit YamlReader(FileProblems& problems) : problems_(problems) {}

  static int Line(const YAML::Node& node) {
    const YAML::Mark mark = node.Mark();
    return mark.is_null() ? 0 : mark.line + 1;
  }

  void Add(int line, std::string message) { problems_.Add(line, std::move(message)); }

  // Reports unknown, duplicate and missing keys of the map `node` (named `where`, "" at the top).
  // Missing keys are reported at `missing_line` (0 = the whole file, for top-level keys).
  template <std::size_t NA, std::size_t NR>
  void CheckKeys(const YAML::Node& node, const std::string& where,
                 const std::array<const char*, NA>& allowed,
                 const std::array<const char*, NR>& required, int missing_line) {
    const std::string prefix = where.empty() ? "" : where + ": ";
    std::set<std::string> seen;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = it->first.IsScalar() ? it->first.Scalar() : std::string("?");
      if (!Contains(allowed, key)) {
        Add(Line(it->first), prefix + "unknown key " + Quoted(key) +
                                 " (expected one of: " + JoinKeys(allowed) + ")");
      } else if (!seen.insert(key).second) {
        Add(Line(it->first), prefix + "duplicate key " + Quoted(key));
      }
    }
    for (const char* key : required) {
      if (seen.count(key) == 0) Add(missing_line, prefix + "missing required key " + Quoted(key));
    }
  }

  // A finite double. `what` names the field, e.g. "cameras[0].K[2]".
  std::optional<double> Finite(const YAML::Node& node, const std::string& what) {
    if (!node.IsScalar()) {
      Add(Line(node), what + " must be a number");
      return std::nullopt;
    }
    const std::optional<double> v = ParseDouble(node.Scalar());
    if (!v) {
      Add(Line(node), what + " must be a number, got " + Quoted(node.Scalar()));
      return std::nullopt;
    }
    if (!std::isfinite(*v)) {
      Add(Line(node), what + " is " + node.Scalar() + ", expected a finite number");
      return std::nullopt;
    }
    return v;
  }

  std::optional<std::int64_t> Integer(const YAML::Node& node, const std::string& what) {
    if (!node.IsScalar() || !ParseInt64(node.Scalar())) {
      Add(Line(node), what + " must be an integer" +
                          (node.IsScalar() ? ", got " + Quoted(node.Scalar()) : std::string()));
      return std::nullopt;
    }
    return ParseInt64(node.Scalar());
  }

  std::optional<std::string> String(const YAML::Node& node, const std::string& what) {
    if (node.IsNull()) return std::string();
    if (!node.IsScalar()) {
      Add(Line(node), what + " must be a string");
      return std::nullopt;
    }
    return node.Scalar();
  }

  // A name used in CSV fields (camera, object).
  std::optional<std::string> Name(const YAML::Node& node, const std::string& what) {
    std::optional<std::string> name = String(node, what);
    if (name && !IsCsvSafeName(*name)) {
      Add(Line(node), what + " " + Quoted(*name) +
                          " must be a non-empty name without ',', line breaks or surrounding "
                          "spaces (it is used in CSV files)");
      return std::nullopt;
    }
    return name;
  }

  std::optional<bool> Bool(const YAML::Node& node, const std::string& what) {
    if (node.IsScalar()) {
      const std::string& s = node.Scalar();
      if (s == "true" || s == "True" || s == "TRUE") return true;
      if (s == "false" || s == "False" || s == "FALSE") return false;
    }
    Add(Line(node), what + " must be true or false" +
                        (node.IsScalar() ? ", got " + Quoted(node.Scalar()) : std::string()));
    return std::nullopt;
  }

  // A list of finite numbers; `expected_size` < 0 for any length.
  std::optional<std::vector<double>> Numbers(const YAML::Node& node, const std::string& what,
                                             int expected_size, const std::string& meaning) {
    if (!node.IsSequence()) {
      Add(Line(node), what + " must be a list" +
                          (expected_size >= 0 ? " of " + std::to_string(expected_size) + " numbers"
                                              : std::string(" of numbers")) +
                          meaning);
      return std::nullopt;
    }
    if (expected_size >= 0 && node.size() != static_cast<std::size_t>(expected_size)) {
      Add(Line(node), what + " must be a list of " + std::to_string(expected_size) + " numbers" +
                          meaning + ", got " + std::to_string(node.size()));
      return std::nullopt;
    }
    std::vector<double> values;
    bool ok = true;
    for (std::size_t i = 0; i < node.size(); ++i) {
      const std::optional<double> v = Finite(node[i], what + "[" + std::to_string(i) + "]");
      ok = ok && v.has_value();
      values.push_back(v.value_or(0.0));
    }
    if (!ok) return std::nullopt;
    return values;
  }

  // [x, y, z, qx, qy, qz, qw] with a unit quaternion.
  std::optional<core::Isometry3d> Pose(const YAML::Node& node, const std::string& what) {
    const auto v = Numbers(node, what, 7, " [x, y, z, qx, qy, qz, qw]");
    if (!v) return std::nullopt;
    const std::vector<double>& p = *v;
    const double norm = Eigen::Vector4d(p[3], p[4], p[5], p[6]).norm();
    if (!(std::abs(norm - 1.0) <= kUnitQuaternionTol)) {
      std::ostringstream msg;
      msg.precision(17);
      msg << what << " quaternion (qx, qy, qz, qw) has norm " << norm << ", expected 1 within "
          << kUnitQuaternionTol;
      Add(Line(node), msg.str());
      return std::nullopt;
    }
    return PoseFromNormalisedQuat(p[0], p[1], p[2], p[3], p[4], p[5], p[6]);
  }

  // A map name -> finite number.
  std::map<std::string, double> NumberMap(const YAML::Node& node, const std::string& what,
                                          bool positive) {
    std::map<std::string, double> out;
    if (node.IsNull()) return out;
    if (!node.IsMap()) {
      Add(Line(node), what + " must be a map of name: number");
      return out;
    }
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = it->first.IsScalar() ? it->first.Scalar() : std::string("?");
      const std::string field = what + "." + key;
      if (out.count(key) != 0) {
        Add(Line(it->first), what + ": duplicate key " + Quoted(key));
        continue;
      }
      const std::optional<double> v = Finite(it->second, field);
      if (!v) continue;
      if (positive && !(*v > 0.0)) {
        Add(Line(it->second), field + " must be > 0, got " + it->second.Scalar());
        continue;
      }
      out[key] = *v;
    }
    return out;
  }

 private:
  FileProblems& problems_;
};

CameraInfo ParseCamera(YamlReader& r, const YAML::Node& node, const std::string& where) {
  CameraInfo cam;
  cam.name.clear();
  if (!node.IsMap()) {
    r.Add(YamlReader::Line(node), where + " must be a map (name, width_px, height_px, K, ...)");
    return cam;
  }
  r.CheckKeys(node, where, kCameraKeys, kCameraRequired, YamlReader::Line(node));
  if (node["name"]) {
    if (auto name = r.Name(node["name"], where + ".name")) {
      cam.name = *name;
      if (cam.name == "world") {
        r.Add(YamlReader::Line(node["name"]),
              where + ".name must not be 'world' (reserved for the world frame)");
      }
    }
  }
  for (const char* key : {"width_px", "height_px"}) {
    if (!node[key]) continue;
    const std::optional<std::int64_t> v = r.Integer(node[key], where + "." + key);
    if (!v) continue;
    if (*v <= 0 || *v > kMaxImageSidePx) {
      r.Add(YamlReader::Line(node[key]), where + "." + key + " must be an integer in [1, " +
                                             std::to_string(kMaxImageSidePx) + "], got " +
                                             std::to_string(*v));
      continue;
    }
    (std::string(key) == "width_px" ? cam.width_px : cam.height_px) = static_cast<int>(*v);
  }
  if (static_cast<std::int64_t>(cam.width_px) * cam.height_px > kMaxImagePixels) {
    r.Add(YamlReader::Line(node),
          where + " width_px x height_px must be at most " + std::to_string(kMaxImagePixels) +
              " px, got " + std::to_string(cam.width_px) + " x " + std::to_string(cam.height_px));
  }
  if (node["K"]) {
    const std::string what = where + ".K";
    if (auto k = r.Numbers(node["K"], what, 9, " (row-major 3x3)")) {
      Eigen::Matrix3d K;
      for (int i = 0; i < 9; ++i) K(i / 3, i % 3) = (*k)[static_cast<std::size_t>(i)];
      if (K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0 || !(K(0, 0) > 0.0) ||
          !(K(1, 1) > 0.0) || K(1, 0) != 0.0) {
        r.Add(YamlReader::Line(node["K"]),
              what + " must be [fx, s, cx, 0, fy, cy, 0, 0, 1] with fx > 0 and fy > 0");
      } else {
        cam.K = K;
      }
    }
  }
  if (node["distortion"] && !node["distortion"].IsNull()) {
    if (auto d = r.Numbers(node["distortion"], where + ".distortion", -1, "")) {
      const int n = static_cast<int>(d->size());
      if (std::find(kDistortionSizes.begin(), kDistortionSizes.end(), n) ==
          kDistortionSizes.end()) {
        r.Add(YamlReader::Line(node["distortion"]),
              where + ".distortion must have 0, 4, 5, 8, 12 or 14 coefficients (OpenCV), got " +
                  std::to_string(n));
      } else {
        cam.distortion = *d;
      }
    }
  }
  if (node["stereo"]) {
    if (auto s = r.Bool(node["stereo"], where + ".stereo")) cam.stereo = *s;
  }
  if (node["X_LR"] && !node["X_LR"].IsNull()) {
    cam.X_LR = r.Pose(node["X_LR"], where + ".X_LR");
  }
  if (node["X_TC"] && !node["X_TC"].IsNull()) {
    cam.X_TC = r.Pose(node["X_TC"], where + ".X_TC");
  }
  return cam;
}

ObjectInfo ParseObject(YamlReader& r, const YAML::Node& node, const std::string& where) {
  ObjectInfo obj;
  if (!node.IsMap()) {
    r.Add(YamlReader::Line(node), where + " must be a map (name, X_WO_nominal, params)");
    return obj;
  }
  r.CheckKeys(node, where, kObjectKeys, kObjectRequired, YamlReader::Line(node));
  if (node["name"]) {
    if (auto name = r.Name(node["name"], where + ".name")) obj.name = *name;
  }
  if (node["X_WO_nominal"] && !node["X_WO_nominal"].IsNull()) {
    if (auto X = r.Pose(node["X_WO_nominal"], where + ".X_WO_nominal")) obj.X_WO_nominal = *X;
  }
  if (node["params"]) obj.params = r.NumberMap(node["params"], where + ".params", false);
  return obj;
}

void EmitNumbers(YAML::Emitter& out, const double* v, std::size_t n) {
  out << YAML::Flow << YAML::BeginSeq;
  for (std::size_t i = 0; i < n; ++i) out << FormatDouble(v[i]);
  out << YAML::EndSeq;
}

void EmitPose(YAML::Emitter& out, const core::Isometry3d& X) {
  const std::array<double, 7> p = core::XyzQuatFromPose(X, nullptr);
  EmitNumbers(out, p.data(), p.size());
}

void EmitNumberMap(YAML::Emitter& out, const std::map<std::string, double>& m) {
  out << YAML::Flow << YAML::BeginMap;
  for (const auto& [key, value] : m) out << YAML::Key << key << YAML::Value << FormatDouble(value);
  out << YAML::EndMap;
}

}  // namespace

bool IsCsvSafeName(const std::string& name) {
  if (name.empty() || name.find_first_of(",\n\r") != std::string::npos) return false;
  return Trim(name).size() == name.size();
}

ParsedInfo ParseInfoYaml(const std::string& text, FileProblems& problems) {
  ParsedInfo parsed;
  YamlReader r(problems);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    r.Add(e.mark.is_null() ? 0 : e.mark.line + 1, "not valid YAML: " + e.msg);
    return parsed;
  }
  if (!root.IsMap()) {
    r.Add(0, "must be a YAML map with format_version, name, cameras, ...");
    return parsed;
  }
  parsed.parsed = true;
  DatasetInfo& info = parsed.info;

  // The version first: a reader cannot judge the rest of a format it does not know.
  if (root["format_version"]) {
    if (auto v = r.Integer(root["format_version"], "format_version")) {
      if (*v != kFormatVersion) {
        parsed.other_version = true;
        r.Add(YamlReader::Line(root["format_version"]), "format_version " + std::to_string(*v) +
                                                            " is not known (this reader knows " +
                                                            std::to_string(kFormatVersion) + ")");
        return parsed;
      }
      info.format_version = static_cast<int>(*v);
    } else {
      parsed.other_version = true;
      return parsed;
    }
  }
  r.CheckKeys(root, "", kTopKeys, kTopRequired, 0);

  if (root["name"]) {
    if (auto name = r.String(root["name"], "name")) info.name = *name;
  }
  if (root["scenario"]) {
    if (auto s = r.String(root["scenario"], "scenario")) info.scenario = *s;
  }
  if (root["condition"]) {
    if (auto s = r.String(root["condition"], "condition")) info.condition = *s;
  }
  if (root["tool_frame"]) {
    if (auto s = r.String(root["tool_frame"], "tool_frame")) info.tool_frame = *s;
  }
  if (root["seed"] && !root["seed"].IsNull()) {
    const YAML::Node& seed = root["seed"];
    if (seed.IsScalar() && ParseUint64(seed.Scalar())) {
      info.seed = *ParseUint64(seed.Scalar());
    } else {
      r.Add(YamlReader::Line(seed),
            "seed must be a non-negative integer" +
                (seed.IsScalar() ? ", got " + Quoted(seed.Scalar()) : std::string()));
    }
  }
  if (root["cameras"]) {
    const YAML::Node& cameras = root["cameras"];
    if (!cameras.IsSequence()) {
      r.Add(YamlReader::Line(cameras),
            "cameras must be a list of cameras ([] for a recording without images)");
    } else {
      std::set<std::string> names;
      for (std::size_t i = 0; i < cameras.size(); ++i) {
        const std::string where = "cameras[" + std::to_string(i) + "]";
        CameraInfo cam = ParseCamera(r, cameras[i], where);
        if (cameras[i].IsMap() && cameras[i]["name"] && !names.insert(cam.name).second) {
          r.Add(YamlReader::Line(cameras[i]["name"]),
                where + ".name " + Quoted(cam.name) + " is used by an earlier camera");
        }
        info.cameras.push_back(std::move(cam));
      }
    }
  }
  if (root["rates_hz"]) info.rates_hz = r.NumberMap(root["rates_hz"], "rates_hz", true);
  if (root["objects"] && !root["objects"].IsNull()) {
    const YAML::Node& objects = root["objects"];
    if (!objects.IsSequence()) {
      r.Add(YamlReader::Line(objects), "objects must be a list of objects");
    } else {
      std::set<std::string> names;
      for (std::size_t i = 0; i < objects.size(); ++i) {
        const std::string where = "objects[" + std::to_string(i) + "]";
        ObjectInfo obj = ParseObject(r, objects[i], where);
        if (!obj.name.empty() && !names.insert(obj.name).second) {
          r.Add(YamlReader::Line(objects[i]["name"]),
                where + ".name " + Quoted(obj.name) + " is used by an earlier object");
        }
        info.objects.push_back(std::move(obj));
      }
    }
  }
  if (root["streams"] && !root["streams"].IsNull()) {
    const YAML::Node& streams = root["streams"];
    if (!streams.IsMap()) {
      r.Add(YamlReader::Line(streams), "streams must be a map: name -> list of column names");
    } else {
      for (auto it = streams.begin(); it != streams.end(); ++it) {
        const std::string name = it->first.IsScalar() ? it->first.Scalar() : std::string("?");
        const std::string where = "streams." + name;
        if (!IsStreamWord(name)) {
          r.Add(YamlReader::Line(it->first),
                "streams: name " + Quoted(name) +
                    " must be 1-64 lower-case letters, digits or '_' (it names streams/" + name +
                    ".csv)");
          continue;
        }
        if (info.streams.count(name) != 0) {
          r.Add(YamlReader::Line(it->first), "streams: duplicate name " + Quoted(name));
          continue;
        }
        const YAML::Node columns = it->second;  // a copy: `it->second` lives in a proxy
        if (!columns.IsSequence() || columns.size() == 0 || columns.size() > 256) {
          r.Add(YamlReader::Line(columns), where + " must be a list of 1-256 column names");
          continue;
        }
        std::vector<std::string> names;
        std::set<std::string> seen;
        for (std::size_t i = 0; i < columns.size(); ++i) {
          const std::string what = where + "[" + std::to_string(i) + "]";
          const std::optional<std::string> c = r.String(columns[i], what);
          if (!c) continue;
          if (!IsStreamWord(*c) || *c == "stamp_ns") {
            r.Add(YamlReader::Line(columns[i]),
                  what + " " + Quoted(*c) +
                      " must be 1-64 lower-case letters, digits or '_', and not stamp_ns");
          } else if (!seen.insert(*c).second) {
            r.Add(YamlReader::Line(columns[i]), what + " repeats column " + Quoted(*c));
          } else {
            names.push_back(*c);
          }
        }
        info.streams[name] = std::move(names);
      }
    }
  }
  return parsed;
}

std::string EmitInfoYaml(const DatasetInfo& info) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "format_version" << YAML::Value << info.format_version;
  out << YAML::Key << "name" << YAML::Value << info.name;
  out << YAML::Key << "scenario" << YAML::Value << info.scenario;
  if (!info.condition.empty()) out << YAML::Key << "condition" << YAML::Value << info.condition;
  if (!info.tool_frame.empty()) {
    out << YAML::Key << "tool_frame" << YAML::Value << info.tool_frame;
  }
  out << YAML::Key << "seed" << YAML::Value << std::to_string(info.seed);
  out << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
  for (const CameraInfo& cam : info.cameras) {
    out << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << cam.name;
    out << YAML::Key << "width_px" << YAML::Value << cam.width_px;
    out << YAML::Key << "height_px" << YAML::Value << cam.height_px;
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> K = cam.K;
    out << YAML::Key << "K" << YAML::Value;
    EmitNumbers(out, K.data(), 9);
    out << YAML::Key << "distortion" << YAML::Value;
    EmitNumbers(out, cam.distortion.data(), cam.distortion.size());
    out << YAML::Key << "stereo" << YAML::Value << (cam.stereo ? "true" : "false");
    if (cam.X_LR) {
      out << YAML::Key << "X_LR" << YAML::Value;
      EmitPose(out, *cam.X_LR);
    }
    if (cam.X_TC) {
      out << YAML::Key << "X_TC" << YAML::Value;
      EmitPose(out, *cam.X_TC);
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "rates_hz" << YAML::Value;
  EmitNumberMap(out, info.rates_hz);
  out << YAML::Key << "objects" << YAML::Value << YAML::BeginSeq;
  for (const ObjectInfo& obj : info.objects) {
    out << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << obj.name;
    out << YAML::Key << "X_WO_nominal" << YAML::Value;
    EmitPose(out, obj.X_WO_nominal);
    out << YAML::Key << "params" << YAML::Value;
    EmitNumberMap(out, obj.params);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  if (!info.streams.empty()) {
    out << YAML::Key << "streams" << YAML::Value << YAML::BeginMap;
    for (const auto& [name, columns] : info.streams) {
      out << YAML::Key << name << YAML::Value << YAML::Flow << YAML::BeginSeq;
      for (const std::string& c : columns) out << c;
      out << YAML::EndSeq;
    }
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace vsfix::datasets::internal
