// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "vsfix/core/error.h"

namespace vsfix::core {

namespace internal {
struct ConfigState;
}  // namespace internal

/// A YAML configuration (scenario file) read with precise errors. Every read names the key by its
/// dotted path; a wrong type, a missing required key or an out-of-range value throws InputError
/// with `FILE:LINE: KEY ...`. Reads mark keys as used, and RejectUnknownKeys() throws for any key
/// that no one read, so a typo in a scenario file is an error rather than a silently ignored
/// setting.
///
/// Values can be overridden from the command line with `--set key.path=value` (ApplyOverride); the
/// value is parsed as YAML, so `--set seeds=[1,2,3]` works.
class Config {
 public:
  /// Reads a YAML file. Throws InputError naming the file (and line) when missing or malformed.
  static Config LoadFile(const std::filesystem::path& path);
  /// Parses YAML text; `source_name` stands in for the file name in messages.
  static Config FromString(const std::string& yaml, const std::string& source_name);

  /// Replaces (or adds, when `allow_new` is true) the value at a dotted key path.
  /// Throws InputError when the path does not exist and allow_new is false.
  void ApplyOverride(const std::string& dotted_key, const std::string& yaml_value,
                     bool allow_new = false);
  /// Applies `key=value` strings from the command line (--set), each with ApplyOverride; a key
  /// the file lacks is added when `may_add(key)` says so (a schema's key), refused otherwise.
  void ApplyOverrides(const std::vector<std::string>& assignments,
                      const std::function<bool(const std::string&)>& may_add = {});

  /// A sub-section; throws InputError when it is missing or not a map.
  Config Section(const std::string& key) const;
  /// Whether a key exists at this level.
  bool Has(const std::string& key) const;
  /// Keys present at this level, in file order.
  std::vector<std::string> Keys() const;

  /// Required values. Throw InputError when missing or of the wrong type.
  double GetDouble(const std::string& key) const;
  std::int64_t GetInt(const std::string& key) const;
  bool GetBool(const std::string& key) const;
  std::string GetString(const std::string& key) const;
  std::vector<double> GetDoubles(const std::string& key) const;

  /// Optional values: the default when the key is absent, InputError when present but malformed.
  double GetDouble(const std::string& key, double fallback) const;
  std::int64_t GetInt(const std::string& key, std::int64_t fallback) const;
  bool GetBool(const std::string& key, bool fallback) const;
  std::string GetString(const std::string& key, const std::string& fallback) const;

  /// Range-checked reads (inclusive bounds): `key must be in [lo, hi], got v`.
  double GetDoubleIn(const std::string& key, double lo, double hi, double fallback) const;

  /// Throws InputError for every key at this level and below that was never read, naming the
  /// first and counting the others (call after all reads).
  void RejectUnknownKeys() const;

  /// `FILE:LINE: KEY` for a key at this level (LINE of the key's value when known; `FILE (--set):
  /// KEY` for a value set by ApplyOverride), for messages.
  std::string Where(const std::string& key) const;
  /// Throws InputError `FILE:LINE: KEY what`.
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const;

  /// The dotted path of this section ("" at the root).
  const std::string& path() const { return path_; }
  /// The file (or source name) the configuration was read from.
  const std::string& source() const;

 private:
  Config(std::shared_ptr<internal::ConfigState> state, std::string path);
  std::shared_ptr<internal::ConfigState> state_;  // shared: sections view one document
  std::string path_;
};

/// Runs read(config) and returns its result. An InputError thrown inside it by a struct's
/// Validate(), which names only the field (`micron.tool.latency_s must be ...`), is re-thrown with
/// the configuration's file in front; errors that already name the file pass unchanged.
template <class Read>
auto ReadConfig(Config& config, Read&& read) -> decltype(read(config)) {
  try {
    return read(config);
  } catch (const InputError& e) {
    const std::string what = e.what();
    if (what.rfind(config.source(), 0) == 0) throw;
    throw InputError(config.source() + ": " + what);
  }
}

}  // namespace vsfix::core
