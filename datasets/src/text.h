// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

// Text helpers shared by the dataset parsers and the writer: strict number parsing (whole field,
// no locale), exact number formatting, and splitting a file into numbered lines and fields.

namespace vsfix::datasets::internal {

/// Removes leading and trailing spaces, tabs and carriage returns.
std::string_view Trim(std::string_view s);

/// Parses the whole of `s` (after Trim) as a double; accepts "nan" and "inf" (callers check
/// finiteness themselves so that they can say "is nan"), and YAML's ".nan", ".inf", "-.inf".
std::optional<double> ParseDouble(std::string_view s);
/// Parses the whole of `s` (after Trim) as a decimal integer.
std::optional<std::int64_t> ParseInt64(std::string_view s);
std::optional<std::uint64_t> ParseUint64(std::string_view s);

/// The shortest decimal form that parses back to exactly `v` (std::to_chars), at most
/// max_digits10 significant digits.
std::string FormatDouble(double v);

/// One line of a text file, without its terminator, with its 1-based line number.
struct Line {
  int number = 0;
  std::string_view text;
};
/// Splits `text` on '\n' (a trailing "\r" is dropped). A final empty line (the file ends with a
/// newline) is not returned.
std::vector<Line> SplitLines(std::string_view text);
/// Splits a CSV line on ',' (format v1 has no quoting: fields never contain ',' or newlines).
std::vector<std::string_view> SplitFields(std::string_view line);

/// The whole content of a file, or nullopt when it cannot be opened.
std::optional<std::string> ReadWholeFile(const std::string& path);

}  // namespace vsfix::datasets::internal
