// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// One description of a configuration struct's fields, from which everything else is derived: the
// YAML read (and so `--set`, which edits the YAML before it is read), the range checks, the
// unknown-key refusal, the error messages and the key list in docs/. Modelled on Drake's
// name-value visitors (common/name_value.h): a struct says once, in a member template
//
//   template <class Archive>
//   void Serialize(Archive& a) {
//     a.Field("rate_hz", rate_hz, core::Positive(), "control rate (Hz)");
//     a.Field("enabled", enabled, "use the vision path");
//     a.Section("camera", [&](auto& s) { camera.Serialize(s); });
//   }
//
// and every archive below walks it. The key of a field is the path of the names given on the way
// down (`camera.fx_px`), so a message, a --set key and the docs can never name it differently.
// Written here because yaml-cpp binds types, not named fields with ranges, and no Debian-packaged
// library does the latter for plain structs.

#include <Eigen/Core>
#include <algorithm>
#include <charconv>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "vsfix/core/config.h"
#include "vsfix/core/error.h"

namespace vsfix::core {

/// The range a number must lie in; always finite. Open ends exclude the bound.
struct Bounds {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  bool Contains(double v) const;
  /// What the messages and the docs say: "> 0", ">= 0", "in [0, 1]", "in (0, 3600]", "finite".
  std::string Text() const;
};

inline Bounds Finite() { return {}; }
inline Bounds Positive() { return {0.0, Bounds{}.hi, true, false}; }
inline Bounds NonNegative() { return {0.0, Bounds{}.hi, false, false}; }
inline Bounds AtLeast(double lo) { return {lo, Bounds{}.hi, false, false}; }
/// [lo, hi]
inline Bounds In(double lo, double hi) { return {lo, hi, false, false}; }
/// (lo, hi]
inline Bounds AboveUpTo(double lo, double hi) { return {lo, hi, true, false}; }
/// [lo, hi)
inline Bounds FromBelow(double lo, double hi) { return {lo, hi, false, true}; }

/// A named value of an enum field.
template <class E>
struct Choice {
  const char* name;
  E value;
};

/// One key of a schema, as the docs list it.
struct SchemaKey {
  std::string key;    ///< dotted path
  std::string type;   ///< number, integer, true/false, text, one of a|b|c
  std::string range;  ///< Bounds::Text(), "" for none
  std::string value;  ///< the value when listed (the default, or what a file set)
  std::string doc;
};

namespace internal {
template <class T>
inline constexpr bool kIsInteger = std::is_integral_v<T> && !std::is_same_v<T, bool>;
std::string ShortestNumber(double v);
/// " in [a, b]" / " > 0", or "" for Finite().
std::string RangeSuffix(const Bounds& b);
/// "[1, 2, 3]"
std::string ListText(const std::vector<double>& v);
}  // namespace internal

/// A number in the shortest form that parses back to it (as the schema's messages give values).
using internal::ShortestNumber;

/// Reads the fields a configuration section has, checking each against its bounds; absent keys
/// keep the struct's value. Errors: `FILE:LINE: KEY must be > 0, got -1` (InputError).
class SchemaReader {
 public:
  explicit SchemaReader(const Config& config) : config_(config) {}

  void Field(const char* key, double& v, const Bounds& b, const char* doc = "");
  template <class T, std::enable_if_t<internal::kIsInteger<T>, int> = 0>
  void Field(const char* key, T& v, const Bounds& b, const char* doc = "") {
    (void)doc;
    if (!config_.Has(key)) return;
    if constexpr (std::is_unsigned_v<T> && sizeof(T) == sizeof(std::uint64_t)) {
      // The whole unsigned range (GetInt stops at 2^63 - 1).
      const std::string text = config_.GetString(key);
      std::uint64_t got = 0;
      const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), got);
      if (ec != std::errc() || end != text.data() + text.size()) {
        config_.Fail(key, "must be an integer in [0, 18446744073709551615], got '" + text + "'");
      }
      if (!b.Contains(static_cast<double>(got))) {
        config_.Fail(key, "must be an integer" + internal::RangeSuffix(b) + ", got " + text);
      }
      v = static_cast<T>(got);
      return;
    }
    const std::int64_t got = config_.GetInt(key);
    // The declared bounds and the type's range, both before the cast.
    bool in_type = false;
    if constexpr (std::is_signed_v<T>) {
      in_type = got >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
                got <= static_cast<std::int64_t>(std::numeric_limits<T>::max());
    } else {
      in_type = got >= 0 && static_cast<std::uint64_t>(got) <=
                                static_cast<std::uint64_t>(std::numeric_limits<T>::max());
    }
    if (!in_type) {
      config_.Fail(key, "must be an integer in [" + std::to_string(+std::numeric_limits<T>::min()) +
                            ", " + std::to_string(+std::numeric_limits<T>::max()) + "], got " +
                            std::to_string(got));
    }
    if (!b.Contains(static_cast<double>(got))) {
      config_.Fail(
          key, "must be an integer" + internal::RangeSuffix(b) + ", got " + std::to_string(got));
    }
    v = static_cast<T>(got);
  }
  void Field(const char* key, bool& v, const char* doc = "");
  void Field(const char* key, std::string& v, const char* doc = "");
  /// A fixed-size vector: a YAML list of exactly N numbers, each within `b`.
  template <int N>
  void Field(const char* key, Eigen::Matrix<double, N, 1>& v, const Bounds& b,
             const char* doc = "") {
    (void)doc;
    if (!config_.Has(key)) return;
    const std::vector<double> got = config_.GetDoubles(key);
    bool ok = got.size() == static_cast<std::size_t>(N);
    for (double x : got) ok = ok && b.Contains(x);
    if (!ok) {
      config_.Fail(key, "must be a list of " + std::to_string(N) + " numbers" +
                            (internal::RangeSuffix(b).empty() ? "" : ", each") +
                            internal::RangeSuffix(b) + ", got " + internal::ListText(got));
    }
    for (int i = 0; i < N; ++i) v[i] = got[static_cast<std::size_t>(i)];
  }
  template <class E>
  void Field(const char* key, E& v, std::initializer_list<Choice<E>> choices,
             const char* doc = "") {
    (void)doc;
    if (!config_.Has(key)) return;
    const std::string got = config_.GetString(key);
    std::string names;
    for (const Choice<E>& c : choices) {
      if (got == c.name) {
        v = c.value;
        return;
      }
      names += (names.empty() ? "" : ", ") + std::string(c.name);
    }
    config_.Fail(key, "must be one of " + names + ", got '" + got + "'");
  }
  template <class F>
  void Section(const char* key, F&& fields) {
    if (!config_.Has(key)) return;
    SchemaReader sub(config_.Section(key));
    fields(sub);
  }

 private:
  Config config_;  // a view: sections share the document
};

/// Checks a struct's current values against its schema (a struct's Validate(), for values set in
/// code): core::FailField("prefix.key", range, value) for the first one out of range.
class SchemaChecker {
 public:
  explicit SchemaChecker(std::string prefix) : prefix_(std::move(prefix)) {}

  void Field(const char* key, const double& v, const Bounds& b, const char* doc = "");
  template <class T, std::enable_if_t<internal::kIsInteger<T>, int> = 0>
  void Field(const char* key, const T& v, const Bounds& b, const char* doc = "") {
    (void)doc;
    if (!b.Contains(static_cast<double>(v))) FailField(Path(key), b.Text(), static_cast<double>(v));
  }
  void Field(const char*, const bool&, const char* = "") {}
  void Field(const char*, const std::string&, const char* = "") {}
  template <int N>
  void Field(const char* key, const Eigen::Matrix<double, N, 1>& v, const Bounds& b,
             const char* doc = "") {
    (void)doc;
    for (int i = 0; i < N; ++i) {
      if (!b.Contains(v[i])) FailField(Path(key) + "[" + std::to_string(i) + "]", b.Text(), v[i]);
    }
  }
  template <class E>
  void Field(const char*, const E&, std::initializer_list<Choice<E>>, const char* = "") {}
  template <class F>
  void Section(const char* key, F&& fields) {
    SchemaChecker sub(Path(key));
    fields(sub);
  }

 private:
  std::string Path(const char* key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  std::string prefix_;
};

/// Lists the keys of a schema with their types, ranges, current values and descriptions.
class SchemaLister {
 public:
  explicit SchemaLister(std::string prefix = "") : prefix_(std::move(prefix)) {}

  void Field(const char* key, const double& v, const Bounds& b, const char* doc = "");
  template <class T, std::enable_if_t<internal::kIsInteger<T>, int> = 0>
  void Field(const char* key, const T& v, const Bounds& b, const char* doc = "") {
    Add(key, "integer", b.Text(), std::to_string(v), doc);
  }
  void Field(const char* key, const bool& v, const char* doc = "");
  void Field(const char* key, const std::string& v, const char* doc = "");
  template <int N>
  void Field(const char* key, const Eigen::Matrix<double, N, 1>& v, const Bounds& b,
             const char* doc = "") {
    Add(key, std::to_string(N) + " numbers", b.Text(),
        internal::ListText(std::vector<double>(v.data(), v.data() + N)), doc);
  }
  template <class E>
  void Field(const char* key, const E& v, std::initializer_list<Choice<E>> choices,
             const char* doc = "") {
    std::string names, value;
    for (const Choice<E>& c : choices) {
      names += (names.empty() ? "" : " | ") + std::string(c.name);
      if (c.value == v) value = c.name;
    }
    Add(key, "one of " + names, "", value, doc);
  }
  template <class F>
  void Section(const char* key, F&& fields) {
    SchemaLister sub(Path(key));
    fields(sub);
    keys_.insert(keys_.end(), sub.keys_.begin(), sub.keys_.end());
  }

  const std::vector<SchemaKey>& keys() const { return keys_; }

 private:
  void Add(const char* key, std::string type, std::string range, std::string value,
           const char* doc);
  std::string Path(const char* key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  std::string prefix_;
  std::vector<SchemaKey> keys_;
};

/// Reads `obj`'s fields from `config` (absent keys keep their values), then refuses any key of
/// `config` that the schema does not have.
template <class T>
void ReadSchema(const Config& config, T& obj) {
  SchemaReader reader(config);
  obj.Serialize(reader);
  config.RejectUnknownKeys();
}

/// Throws InputError (`prefix.key must be ..., got v`) for the first field out of its bounds.
template <class T>
void CheckSchema(const T& obj, const std::string& prefix) {
  SchemaChecker checker(prefix);
  // Serialize takes its fields by reference for the reader; the checker only reads them.
  const_cast<T&>(obj).Serialize(checker);
}

/// The keys of `obj`'s schema with `obj`'s values.
template <class T>
std::vector<SchemaKey> ListSchema(const T& obj, const std::string& prefix = "") {
  SchemaLister lister(prefix);
  const_cast<T&>(obj).Serialize(lister);  // the lister only reads
  return lister.keys();
}

/// Applies `key=value` assignments (--set) to `config`: a key `obj`'s schema has may be set even
/// when the file leaves it out; any other key must exist in the file (and is then refused as
/// unknown when the schema is read).
template <class T>
void ApplySchemaOverrides(Config& config, const T& obj, const std::vector<std::string>& sets) {
  const std::vector<SchemaKey> keys = ListSchema(obj);
  config.ApplyOverrides(sets, [&keys](const std::string& key) {
    return std::any_of(keys.begin(), keys.end(), [&](const SchemaKey& k) { return k.key == key; });
  });
}

/// A scenario file read into T through its schema: the --set assignments (any schema key), the
/// read with its range checks, unknown keys refused, then T::Finalize(). Errors name the file.
template <class T>
T LoadSchemaFile(const std::string& file, const std::vector<std::string>& overrides) {
  Config config = Config::LoadFile(file);
  ApplySchemaOverrides(config, T{}, overrides);
  return ReadConfig(config, [](Config& c) {
    T obj;
    ReadSchema(c, obj);
    obj.Finalize();
    return obj;
  });
}

/// The keys as a Markdown table (key, type, range, value, meaning).
std::string SchemaMarkdown(const std::vector<SchemaKey>& keys);

}  // namespace vsfix::core
