// SPDX-License-Identifier: GPL-2.0-or-later
#include "posix_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <system_error>

namespace vsfix::datasets::internal {
namespace {

[[noreturn]] void ThrowErrno(int err, const std::string& what, const std::string& path) {
  throw std::system_error(err, std::generic_category(), path + ": " + what);
}

// Writes all of `bytes` with one write(2). On a regular file the kernel writes less only when the
// disk is full or a limit is hit; we then try to complete the block (so the file still ends with
// a whole line) and report the error that follows, if any.
void WriteAll(int fd, std::string_view bytes, const std::string& path) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      ThrowErrno(errno, "write failed", path);
    }
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

void WriteFileAtomically(const std::string& path, std::string_view bytes) {
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) ThrowErrno(errno, "cannot create", tmp);
  try {
    WriteAll(fd, bytes, tmp);
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    ThrowErrno(err, "close failed", tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    ThrowErrno(err, "cannot rename " + tmp + " to it", path);
  }
}

void SyncDirectory(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) ThrowErrno(errno, "cannot open folder", dir);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && err != EINVAL) ThrowErrno(err, "fsync failed", dir);
}

void AppendFile::Create(const std::string& path, std::string_view initial) {
  Close();
  WriteFileAtomically(path, initial);
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) ThrowErrno(errno, "cannot open for appending", path);
  path_ = path;
}

void AppendFile::Append(std::string_view lines) {
  if (lines.empty()) return;
  WriteAll(fd_, lines, path_);
}

void AppendFile::Sync() {
  if (fd_ >= 0 && ::fsync(fd_) != 0) ThrowErrno(errno, "fsync failed", path_);
}

void AppendFile::Close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

}  // namespace vsfix::datasets::internal
