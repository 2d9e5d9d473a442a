// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <charconv>
#include <string>

namespace vsfix::core {

/// The shortest text that reads back to the same double (std::to_chars), for files that must
/// read back to the bit: calibration files, experiment shards. ShortestNumber (schema.h) rounds
/// to 6 digits for people to read.
inline std::string ExactNumber(double v) {
  char text[32];
  const auto r = std::to_chars(text, text + sizeof(text), v);
  return std::string(text, r.ptr);
}

}  // namespace vsfix::core
