// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <string>
#include <string_view>

// The POSIX file operations the crash-safe writer relies on: create-by-rename and whole-line
// appends with one write(2) on an O_APPEND descriptor. Failures throw std::system_error naming the
// file.

namespace vsfix::datasets::internal {

/// Writes `bytes` to a temporary file beside `path` ("<path>.tmp-<pid>") and renames it to
/// `path`, so that `path` never exists half-written.
void WriteFileAtomically(const std::string& path, std::string_view bytes);

/// fsync(2) on a folder, so that renames and creations inside it are durable.
void SyncDirectory(const std::string& dir);

/// A file opened for appending whole lines.
class AppendFile {
 public:
  AppendFile() = default;
  ~AppendFile() { Close(); }
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;

  /// Creates `path` with content `initial` (e.g. the CSV header) by WriteFileAtomically, then
  /// opens it with O_APPEND.
  void Create(const std::string& path, std::string_view initial);
  bool is_open() const { return fd_ >= 0; }
  const std::string& path() const { return path_; }
  /// Appends `lines` (whole lines) with a single write(2) call. A short write, which on a regular
  /// file means the disk is full, is completed by further writes and then reported.
  void Append(std::string_view lines);
  void Sync();
  void Close() noexcept;

 private:
  int fd_ = -1;
  std::string path_;
};

}  // namespace vsfix::datasets::internal
