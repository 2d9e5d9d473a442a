// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <concepts>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <variant>
#include <vector>

namespace vsfix::core {

/// Figures a command reports, keyed by stable dotted names in SI units (`frames`, `duration_s`,
/// `connector.lateral_rms_m`). Written as one JSON object in which each dot opens a nested object,
/// so `jq .connector.lateral_rms_m` reads a figure. The key list of every command is documented in
/// docs/json-keys.md.
class Figures {
 public:
  using Value = std::variant<double, std::int64_t, bool, std::string, std::vector<double>,
                             std::vector<std::string>>;

  /// Sets a figure. Throws InputError when `dotted_key` is empty, has an empty part, or would turn
  /// an existing figure into a section (or the reverse).
  void Set(const std::string& dotted_key, Value value);
  // One exact overload per kind, so Set(key, 2.5) stores a double, Set(key, true) a bool and any
  // integer type an int64 (the bool overload, not a template, wins for bool).
  void Set(const std::string& dotted_key, double value) {
    Set(dotted_key, Value(std::in_place_type<double>, value));
  }
  void Set(const std::string& dotted_key, bool value) {
    Set(dotted_key, Value(std::in_place_type<bool>, value));
  }
  template <std::integral Integer>
  void Set(const std::string& dotted_key, Integer value) {
    Set(dotted_key, Value(std::in_place_type<std::int64_t>, static_cast<std::int64_t>(value)));
  }
  void Set(const std::string& dotted_key, const char* value) {
    Set(dotted_key, Value(std::in_place_type<std::string>, value));
  }

  bool Has(const std::string& dotted_key) const { return values_.count(dotted_key) > 0; }
  const Value& Get(const std::string& dotted_key) const { return values_.at(dotted_key); }
  const std::map<std::string, Value>& values() const { return values_; }

  /// The JSON text (keys sorted, numbers with round-trip precision, NaN/inf as null).
  std::string ToJson() const;
  /// Writes ToJson() atomically (temp file + rename).
  void WriteJson(const std::filesystem::path& path) const;

 private:
  std::map<std::string, Value> values_;
};

}  // namespace vsfix::core
