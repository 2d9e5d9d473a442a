// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/report.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"

namespace vsfix::core {

void Figures::Set(const std::string& dotted_key, Value value) {
  if (dotted_key.empty() || dotted_key.front() == '.' || dotted_key.back() == '.' ||
      dotted_key.find("..") != std::string::npos) {
    throw InputError("figures: key '" + dotted_key + "' must be dotted names without empty parts");
  }
  for (const auto& [key, v] : values_) {
    const bool key_is_prefix = dotted_key.rfind(key + ".", 0) == 0;
    const bool new_is_prefix = key.rfind(dotted_key + ".", 0) == 0;
    if (key_is_prefix || new_is_prefix) {
      throw InputError("figures: key '" + dotted_key + "' conflicts with '" + key +
                       "' (a figure cannot also be a section)");
    }
  }
  values_[dotted_key] = std::move(value);
}

std::string Figures::ToJson() const {
  nlohmann::ordered_json root = nlohmann::ordered_json::object();
  for (const auto& [key, value] : values_) {
    nlohmann::ordered_json* node = &root;
    std::size_t start = 0;
    while (true) {
      const std::size_t dot = key.find('.', start);
      const std::string part = key.substr(start, dot - start);
      if (dot == std::string::npos) {
        std::visit(
            [&](const auto& v) {
              using V = std::decay_t<decltype(v)>;
              if constexpr (std::is_same_v<V, double>) {
                (*node)[part] = std::isfinite(v) ? nlohmann::ordered_json(v) : nullptr;
              } else if constexpr (std::is_same_v<V, std::vector<double>>) {
                nlohmann::ordered_json arr = nlohmann::ordered_json::array();
                for (double d : v)
                  arr.push_back(std::isfinite(d) ? nlohmann::ordered_json(d) : nullptr);
                (*node)[part] = arr;
              } else {
                (*node)[part] = v;
              }
            },
            value);
        break;
      }
      node = &(*node)[part];
      start = dot + 1;
    }
  }
  return root.dump(2) + "\n";
}

void Figures::WriteJson(const std::filesystem::path& path) const {
  WriteFileAtomic(path, ToJson());
}

}  // namespace vsfix::core
