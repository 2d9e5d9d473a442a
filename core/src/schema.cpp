// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/schema.h"

#include <cmath>
#include <sstream>

namespace vsfix::core {

namespace internal {

std::string ShortestNumber(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

}  // namespace internal

using internal::ShortestNumber;

namespace internal {

std::string RangeSuffix(const Bounds& b) {
  return std::isfinite(b.lo) || std::isfinite(b.hi) ? " " + b.Text() : "";
}

std::string ListText(const std::vector<double>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + ShortestNumber(v[i]);
  return out + "]";
}

}  // namespace internal

bool Bounds::Contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Bounds::Text() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    return std::string("in ") + (lo_open ? "(" : "[") + ShortestNumber(lo) + ", " +
           ShortestNumber(hi) + (hi_open ? ")" : "]");
  }
  if (has_lo) return (lo_open ? "> " : ">= ") + ShortestNumber(lo);
  if (has_hi) return (hi_open ? "< " : "<= ") + ShortestNumber(hi);
  return "finite";
}

void SchemaReader::Field(const char* key, double& v, const Bounds& b, const char*) {
  if (!config_.Has(key)) return;
  const double got = config_.GetDouble(key);
  if (!b.Contains(got)) config_.Fail(key, "must be " + b.Text() + ", got " + ShortestNumber(got));
  v = got;
}

void SchemaReader::Field(const char* key, bool& v, const char*) {
  if (config_.Has(key)) v = config_.GetBool(key);
}

void SchemaReader::Field(const char* key, std::string& v, const char*) {
  if (config_.Has(key)) v = config_.GetString(key);
}

void SchemaChecker::Field(const char* key, const double& v, const Bounds& b, const char*) {
  if (!b.Contains(v)) FailField(Path(key), b.Text(), v);
}

void SchemaLister::Field(const char* key, const double& v, const Bounds& b, const char* doc) {
  Add(key, "number", b.Text(), ShortestNumber(v), doc);
}

void SchemaLister::Field(const char* key, const bool& v, const char* doc) {
  Add(key, "true/false", "", v ? "true" : "false", doc);
}

void SchemaLister::Field(const char* key, const std::string& v, const char* doc) {
  Add(key, "text", "", v, doc);
}

void SchemaLister::Add(const char* key, std::string type, std::string range, std::string value,
                       const char* doc) {
  keys_.push_back({Path(key), std::move(type), std::move(range), std::move(value), doc});
}

std::string SchemaMarkdown(const std::vector<SchemaKey>& keys) {
  std::ostringstream out;
  out << "| key | type | range | default | meaning |\n|---|---|---|---|---|\n";
  const auto cell = [](const std::string& s) {
    std::string c;
    for (char ch : s) c += ch == '|' ? std::string("\\|") : std::string(1, ch);
    return c;
  };
  for (const SchemaKey& k : keys) {
    out << "| `" << k.key << "` | " << cell(k.type) << " | " << cell(k.range) << " | "
        << cell(k.value) << " | " << cell(k.doc) << " |\n";
  }
  return out.str();
}

}  // namespace vsfix::core
