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
