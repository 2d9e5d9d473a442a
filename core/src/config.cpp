// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <sstream>
#include <unordered_map>

#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"

namespace vsfix::core {
namespace internal {

struct ConfigState {
  YAML::Node root;
  std::string source;
  std::set<std::string> used;        // dotted paths that were read (a section read marks nothing)
  std::set<std::string> overridden;  // dotted paths replaced by ApplyOverride (no file line)
};

}  // namespace internal

namespace {

std::vector<std::string> SplitDotted(const std::string& dotted) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(dotted);
  while (std::getline(in, part, '.')) parts.push_back(part);
  return parts;
}

std::string Join(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

// Walks a dotted path from the root without creating nodes; an invalid node when absent.
YAML::Node Find(const YAML::Node& root, const std::string& dotted) {
  // reset() rebinds; operator= would write into the document.
  YAML::Node node;
  node.reset(root);
  if (dotted.empty()) return node;
  for (const std::string& part : SplitDotted(dotted)) {
    if (!node.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node child = static_cast<const YAML::Node&>(node)[part];
    if (!child.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
    node.reset(child);
  }
  return node;
}

std::string Describe(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a map";
  return "nothing";
}

constexpr int kMaxDepth = 64;
constexpr std::size_t kMaxNodes = 1'000'000;

// The checks every YAML document gets before anything reads it: nesting at most kMaxDepth deep
// (an anchor whose alias sits inside itself is an infinitely deep tree: it would overflow the
// stack of any recursive reader), at most kMaxNodes nodes (aliases can multiply a small file),
// scalar map keys, and no key twice in one map (yaml-cpp keeps the first silently). Throws
// InputError "<source>:<line>: <key> ...".
void CheckTree(const YAML::Node& node, const std::string& source, const std::string& path,
               int depth, std::size_t& nodes) {
  const auto where = [&](const YAML::Node& n) {
    const std::string shown = path.size() > 48 ? path.substr(0, 40) + "..." : path;
    return source + ":" + std::to_string(n.Mark().line + 1) + ": " +
           (shown.empty() ? "" : shown + " ");
  };
  if (depth > kMaxDepth) {
    throw InputError(where(node) + "nested deeper than " + std::to_string(kMaxDepth) +
                     " levels (an anchor that refers to itself?)");
  }
  if (++nodes > kMaxNodes) {
    throw InputError(where(node) + "more than " + std::to_string(kMaxNodes) +
                     " nodes (aliases expanding the document?)");
  }
  if (node.IsMap()) {
    std::unordered_map<std::string, int> seen;  // key -> line
    for (const auto& kv : node) {
      if (!kv.first.IsScalar()) {
        throw InputError(where(kv.first) +
                         "has a key that is not a plain name (expected "
                         "key: value)");
      }
      const std::string& key = kv.first.Scalar();
      const auto [it, fresh] = seen.emplace(key, kv.first.Mark().line + 1);
      if (!fresh) {
        throw InputError(where(kv.first) + "key '" + key + "' appears twice (first at line " +
                         std::to_string(it->second) + ")");
      }
      CheckTree(kv.second, source, path.empty() ? key : path + "." + key, depth + 1, nodes);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      CheckTree(node[i], source, path + "[" + std::to_string(i) + "]", depth + 1, nodes);
    }
  }
}

void CheckTree(const YAML::Node& root, const std::string& source, const std::string& path = "") {
  std::size_t nodes = 0;
  CheckTree(root, source, path, 0, nodes);
}

}  // namespace

Config::Config(std::shared_ptr<internal::ConfigState> state, std::string path)
    : state_(std::move(state)), path_(std::move(path)) {}

Config Config::LoadFile(const std::filesystem::path& path) {
  if (const std::string kind = NonRegularFileKind(path); !kind.empty()) {
    throw InputError(
        path.string() + ": " +
        (kind == "missing" ? std::string("no such config file") : "is " + kind + ", not a file") +
        " (expected a YAML file)");
  }
  ProtectInput(path);
  // A scenario is a few kB; the limit keeps a wrong file (a recording, a disk image) from being
  // parsed into memory.
  constexpr std::int64_t kMaxConfigBytes = std::int64_t{16} << 20;
  const std::string text = ReadFile(path, kMaxConfigBytes);
  auto state = std::make_shared<internal::ConfigState>();
  state->source = path.string();
  try {
    state->root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(path.string() + ":" + std::to_string(e.mark.line + 1) +
                     ": malformed YAML: " + e.msg);
  }
  CheckTree(state->root, path.string());
  if (!state->root.IsMap()) {
    throw InputError(path.string() + ": expected a YAML map of settings at the top level");
  }
  return Config(std::move(state), "");
}

Config Config::FromString(const std::string& yaml, const std::string& source_name) {
  auto state = std::make_shared<internal::ConfigState>();
  state->source = source_name;
  try {
    state->root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw InputError(source_name + ":" + std::to_string(e.mark.line + 1) +
                     ": malformed YAML: " + e.msg);
  }
  CheckTree(state->root, source_name);
  if (state->root.IsNull()) state->root = YAML::Node(YAML::NodeType::Map);
  if (!state->root.IsMap()) {
    throw InputError(source_name + ": expected a YAML map of settings at the top level");
  }
  return Config(std::move(state), "");
}

void Config::ApplyOverride(const std::string& dotted_key, const std::string& yaml_value,
                           bool allow_new) {
  const std::string full = Join(path_, dotted_key);
  YAML::Node value;
  try {
    value = YAML::Load(yaml_value);
  } catch (const YAML::Exception& e) {
    throw InputError("--set " + full + ": value '" + yaml_value + "' is not valid YAML: " + e.msg);
  }
  CheckTree(value, "--set " + full + "=" + yaml_value);
  const std::vector<std::string> parts = SplitDotted(full);
  if (parts.empty()) throw InputError("--set: empty key (expected key.path=value)");
  YAML::Node node;
  node.reset(state_->root);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node child = node[parts[i]];
    if (!child.IsDefined() || child.IsNull()) {
      if (!allow_new) {
        throw InputError("--set " + full + ": " + state_->source + " has no section '" + parts[i] +
                         "'");
      }
      node[parts[i]] = YAML::Node(YAML::NodeType::Map);
      child = node[parts[i]];
    } else if (!child.IsMap()) {
      throw InputError("--set " + full + ": '" + parts[i] + "' in " + state_->source +
                       " is not a section");
    }
    node.reset(child);
  }
  if (!allow_new && !node[parts.back()].IsDefined()) {
    throw InputError("--set " + full + ": unknown key (not in " + state_->source + ")");
  }
  node[parts.back()] = value;
  state_->overridden.insert(full);
}

void Config::ApplyOverrides(const std::vector<std::string>& assignments,
                            const std::function<bool(const std::string&)>& may_add) {
  for (const std::string& a : assignments) {
    const auto eq = a.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw InputError("--set '" + a + "': expected key.path=value");
    }
    const std::string key(a, 0, eq);
    ApplyOverride(key, std::string(a, eq + 1), may_add && may_add(key));
  }
}

Config Config::Section(const std::string& key) const {
  const YAML::Node node = Find(state_->root, Join(path_, key));
  if (!node.IsDefined()) Fail(key, "is missing (expected a section)");
  if (!node.IsMap()) Fail(key, "must be a section (a map), got " + Describe(node));
  return Config(state_, Join(path_, key));
}

const std::string& Config::source() const { return state_->source; }

bool Config::Has(const std::string& key) const {
  return Find(state_->root, Join(path_, key)).IsDefined();
}

std::vector<std::string> Config::Keys() const {
  std::vector<std::string> keys;
  const YAML::Node node = Find(state_->root, path_);
  if (!node.IsMap()) return keys;
  for (const auto& kv : node) keys.push_back(kv.first.as<std::string>());
  return keys;
}

std::string Config::Where(const std::string& key) const {
  const std::string full = Join(path_, key);
  const YAML::Node node = Find(state_->root, full);
  std::string where = state_->source;
  // A value set from the command line (or lying inside one) carries the marks of the --set text,
  // not of the file, so it gets no line.
  bool overridden = false;
  for (std::size_t end = 0; end != std::string::npos && !overridden;) {
    end = full.find('.', end + 1);
    overridden = state_->overridden.count(full.substr(0, end)) > 0;
  }
  if (overridden) {
    where += " (--set)";
  } else if (node.IsDefined() && node.Mark().line >= 0) {
    where += ":" + std::to_string(node.Mark().line + 1);
  }
  return where + ": " + full;
}

void Config::Fail(const std::string& key, const std::string& what) const {
  throw InputError(Where(key) + " " + what);
}

namespace {

// Reads a scalar of type T at `key` or fails with a message naming `expected`.
template <class T>
T ReadScalar(const Config& cfg, const YAML::Node& node, const std::string& key,
             const char* expected) {
  if (!node.IsScalar())
    cfg.Fail(key, std::string("must be ") + expected + ", got " + Describe(node));
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    cfg.Fail(key, std::string("must be ") + expected + ", got " + Describe(node));
  }
}

}  // namespace

#define VSFIX_CONFIG_GETTER(Type, Name, expected)                           \
  Type Config::Name(const std::string& key) const {                         \
    const YAML::Node node = Find(state_->root, Join(path_, key));           \
    if (!node.IsDefined()) Fail(key, "is missing (expected " expected ")"); \
    state_->used.insert(Join(path_, key));                                  \
    return ReadScalar<Type>(*this, node, key, expected);                    \
  }                                                                         \
  Type Config::Name(const std::string& key, Type fallback) const {          \
    if (!Has(key)) return fallback;                                         \
    return Name(key);                                                       \
  }

VSFIX_CONFIG_GETTER(std::int64_t, GetInt, "an integer")
VSFIX_CONFIG_GETTER(bool, GetBool, "true or false")
#undef VSFIX_CONFIG_GETTER

double Config::GetDouble(const std::string& key) const {
  const YAML::Node node = Find(state_->root, Join(path_, key));
  if (!node.IsDefined()) Fail(key, "is missing (expected a number)");
  state_->used.insert(Join(path_, key));
  const double v = ReadScalar<double>(*this, node, key, "a number");
  if (!std::isfinite(v)) Fail(key, "must be a finite number, got " + Describe(node));
  return v;
}

double Config::GetDouble(const std::string& key, double fallback) const {
  return Has(key) ? GetDouble(key) : fallback;
}

std::string Config::GetString(const std::string& key) const {
  const YAML::Node node = Find(state_->root, Join(path_, key));
  if (!node.IsDefined()) Fail(key, "is missing (expected a string)");
  state_->used.insert(Join(path_, key));
  return ReadScalar<std::string>(*this, node, key, "a string");
}

std::string Config::GetString(const std::string& key, const std::string& fallback) const {
  return Has(key) ? GetString(key) : fallback;
}

std::vector<double> Config::GetDoubles(const std::string& key) const {
  const YAML::Node node = Find(state_->root, Join(path_, key));
  if (!node.IsDefined()) Fail(key, "is missing (expected a list of numbers)");
  if (!node.IsSequence()) Fail(key, "must be a list of numbers, got " + Describe(node));
  state_->used.insert(Join(path_, key));
  std::vector<double> values;
  for (std::size_t i = 0; i < node.size(); ++i) {
    const YAML::Node item = node[i];
    double v = 0.0;
    try {
      v = item.as<double>();
    } catch (const YAML::Exception&) {
      Fail(key, "[" + std::to_string(i) + "] must be a number, got " + Describe(item));
    }
    if (!std::isfinite(v)) Fail(key, "[" + std::to_string(i) + "] must be finite");
    values.push_back(v);
  }
  return values;
}

double Config::GetDoubleIn(const std::string& key, double lo, double hi, double fallback) const {
  const double v = GetDouble(key, fallback);
  if (v < lo || v > hi) {
    std::ostringstream msg;
    msg << "must be in [" << lo << ", " << hi << "], got " << v;
    Fail(key, msg.str());
  }
  return v;
}

void Config::RejectUnknownKeys() const {
  std::vector<std::string> unknown;
  // Depth-first over maps: a leaf (or list) is known when its path was read; a map is known when
  // any key below it was read or it is empty.
  auto visit = [&](auto&& self, const YAML::Node& node, const std::string& path) -> void {
    if (node.IsMap()) {
      for (const auto& kv : node) self(self, kv.second, Join(path, kv.first.as<std::string>()));
      return;
    }
    if (!state_->used.count(path)) unknown.push_back(path);
  };
  visit(visit, Find(state_->root, path_), path_);
  if (unknown.empty()) return;
  std::string msg = "unknown key (not a setting of this scenario)";
  if (unknown.size() > 1) msg += "; " + std::to_string(unknown.size() - 1) + " more: ";
  for (std::size_t i = 1; i < unknown.size() && i < 6; ++i) msg += (i > 1 ? ", " : "") + unknown[i];
  const std::string first = unknown.front();
  throw InputError(Config(state_, "").Where(first) + " " + msg);
}

}  // namespace vsfix::core
