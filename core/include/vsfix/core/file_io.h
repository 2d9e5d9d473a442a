// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <filesystem>
#include <string>

namespace vsfix::core {

/// Writes `content` to `path` atomically: into a temporary file in the same folder, flushed, then
/// renamed over `path`, so readers see the old file or the whole new one, never a part.
/// Throws InputError naming the path when the folder is missing or not writable.
void WriteFileAtomic(const std::filesystem::path& path, const std::string& content);

/// Reads a whole file. Throws InputError naming the path when it cannot be read.
std::string ReadFile(const std::filesystem::path& path);

}  // namespace vsfix::core
