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

/// "" for a regular file (symlinks followed); otherwise what is there instead: "missing",
/// "a symlink loop", "a folder", "a character device", "a block device", "a FIFO", "a socket".
/// Looks without opening, so a FIFO does not block.
std::string NonRegularFileKind(const std::string& path);

/// The largest text file (dataset.yaml, a CSV table) the readers load: 1 GiB, an hour of robot.csv
/// at 1 kHz with room to spare.
inline constexpr std::int64_t kMaxTextFileBytes = std::int64_t{1} << 30;

/// The whole content of a regular file of at most kMaxTextFileBytes, or nullopt with `why` (when
/// given) saying why not: "cannot be opened", "is not a regular file (...)" (a device such as
/// /dev/zero, a FIFO or a folder: reading one would never end or block), "is N bytes, more than
/// ...". Opened without blocking, so a FIFO is refused instead of waited on.
std::optional<std::string> ReadWholeFile(const std::string& path, std::string* why = nullptr);

}  // namespace vsfix::datasets::internal
