// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace vsfix::core {

/// Writes `content` to `path` atomically: into a temporary file in the same folder, flushed, then
/// renamed over `path`, so readers see the old file or the whole new one, never a part. The
/// temporary file is created exclusively and never through a symlink. What is at `path` and is
/// not a regular file is not replaced: the process's standard output or error (/dev/stdout,
/// /dev/fd/2, ...) gets the content after what was printed; /dev/null, a terminal or a FIFO with
/// a reader is written in place; a symlink to a file has that file replaced (the link stays);
/// any other device, a folder, a socket or a FIFO nobody reads is refused. Throws InputError
/// naming the path when the folder is missing or not writable, or for what is refused.
void WriteFileAtomic(const std::filesystem::path& path, const std::string& content);

/// "" for a regular file (symlinks followed); otherwise what is there instead: "missing",
/// "a dangling symlink", "a symlink loop", "a folder", "a character device", "a block device",
/// "a FIFO", "a socket". Looks without opening, so a FIFO does not block.
std::string NonRegularFileKind(const std::filesystem::path& path);

/// The whole content of a regular file of at most `max_bytes` (< 0: no limit), or nullopt with
/// `why` (when given) saying why not: "cannot be opened (...)", "is not a regular file (...)" (a
/// device such as /dev/zero, a FIFO or a folder, whose reading would never end or would block),
/// "is N bytes, more than the limit of M". Opened without blocking: a FIFO is refused, not waited
/// on.
std::optional<std::string> TryReadFile(const std::filesystem::path& path, std::int64_t max_bytes,
                                       std::string* why = nullptr);

/// The largest file ReadFile reads by default (a scenario, a fixture file, a calibration): 256 MiB.
inline constexpr std::int64_t kMaxReadFileBytes = std::int64_t{1} << 28;

/// Reads a whole regular file of at most `max_bytes`. Throws InputError "PATH: WHY" (no such file,
/// not a regular file, too large, unreadable).
std::string ReadFile(const std::filesystem::path& path, std::int64_t max_bytes = kMaxReadFileBytes);

/// Registers `path` (a file or folder this process reads: a dataset, a scenario, an image) as an
/// input for the rest of the process, so that no output may be written at it, inside it, or into a
/// folder that holds it when that folder is replaced as a whole). The readers of inputs call it
/// (dataset validation and OpenDataset, Config::LoadFile, the ViSP benchmark adapter); the command
/// line calls it for every path argument it reads.
/// Thread-safe. A path that does not exist is ignored.
void ProtectInput(const std::filesystem::path& path);

/// How an output uses its path: written at or inside it, or replacing the whole folder.
enum class OutputKind { kWrite, kReplaceFolder };

/// Throws InputError "<out>: refusing to write <what> into the input <in>" when writing `out`
/// would overwrite a path registered with ProtectInput (the same file, or inside an input folder),
/// or, for kReplaceFolder, when the folder replaced holds an input. WriteFileAtomic and the dataset
/// writer call it before writing; CreateOutputFolder before creating a folder. Also throws when
/// the path cannot be resolved (a symlink loop).
void CheckOutputPath(const std::filesystem::path& out, const std::string& what = "output",
                     OutputKind kind = OutputKind::kWrite);

/// CheckOutputPath, then creates the folder `dir` (and its parents). Throws InputError naming the
/// folder when it cannot be created (a file in the way, no permission, a name too long).
void CreateOutputFolder(const std::filesystem::path& dir);

}  // namespace vsfix::core
