// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <vector>

#include "vsfix/core/error.h"

namespace vsfix::core {

namespace fs = std::filesystem;

namespace {

struct ProtectedInputs {
  std::mutex mutex;
  std::vector<fs::path> paths;  // canonical
};

ProtectedInputs& Inputs() {
  static ProtectedInputs inputs;
  return inputs;
}

// The path with symlinks resolved as far as it exists (the rest appended lexically), so that two
// spellings of one place compare equal. Empty when it cannot be resolved (a symlink loop).
fs::path Resolved(const fs::path& path, std::error_code& ec) {
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  if (ec) return {};
  return p.lexically_normal();
}

// True when `inner` is `outer` or lies below it (both resolved).
bool IsWithin(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (o->empty()) continue;  // a trailing separator
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

}  // namespace

void ProtectInput(const fs::path& path) {
  std::error_code ec;
  if (path.empty() || !fs::exists(path, ec)) return;
  fs::path p = Resolved(path, ec);
  if (p.empty()) return;
  ProtectedInputs& inputs = Inputs();
  const std::lock_guard<std::mutex> lock(inputs.mutex);
  for (const fs::path& q : inputs.paths) {
    if (q == p) return;
  }
  inputs.paths.push_back(std::move(p));
}

namespace {

// The process's standard output or error named as a path (/dev/stdout, /dev/fd/1,
// /proc/self/fd/2, ...): its descriptor, else -1. Written there directly, after what the process
// printed: reopening it would start a redirected file again from its beginning, and replacing
// the file would lose what was printed.
int StandardStream(const std::filesystem::path& path) {
  const std::string p = path.lexically_normal().string();
  for (int fd : {1, 2}) {
    const std::string n = std::to_string(fd);
    if (p == "/dev/fd/" + n || p == "/proc/self/fd/" + n ||
        p == (fd == 1 ? "/dev/stdout" : "/dev/stderr")) {
      return fd;
    }
  }
  return -1;
}

}  // namespace

void CheckOutputPath(const fs::path& out, const std::string& what, OutputKind kind) {
  if (StandardStream(out) >= 0) return;  // no input is read from there
  std::error_code ec;
  const fs::path p = Resolved(out, ec);
  if (p.empty()) {
    throw InputError(out.string() + ": cannot use this output path (" + ec.message() + ")");
  }
  ProtectedInputs& inputs = Inputs();
  const std::lock_guard<std::mutex> lock(inputs.mutex);
  for (const fs::path& in : inputs.paths) {
    if (IsWithin(p, in) || (kind == OutputKind::kReplaceFolder && IsWithin(in, p))) {
      throw InputError(out.string() + ": refusing to write " + what + " into the input " +
                       in.string() + " (choose an output outside it)");
    }
  }
}

void CreateOutputFolder(const fs::path& dir) {
  CheckOutputPath(dir, "a folder");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw InputError(dir.string() + ": cannot create the output folder (" +
                     (ec ? ec.message() : std::string("a file is in the way")) + ")");
  }
}

namespace {
const char* ModeKind(mode_t mode) {
  return S_ISREG(mode)    ? ""
         : S_ISDIR(mode)  ? "a folder"
         : S_ISCHR(mode)  ? "a character device"
         : S_ISBLK(mode)  ? "a block device"
         : S_ISFIFO(mode) ? "a FIFO"
                          : "a socket";
}

// Writes all of `content` to `fd`; false (errno set) when a write fails.
bool WriteAll(int fd, const std::string& content) {
  std::size_t written = 0;
  while (written < content.size()) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    written += static_cast<std::size_t>(n);
  }
  return true;
}

// Writes `content` into what is at `path` without replacing it: /dev/null, a terminal or a FIFO
// with a reader (a rename over it would replace the device or the pipe by a regular file). Any
// other device is refused: writing into one is no output (a watchdog, a serial port, memory).
// A FIFO nobody reads is refused, not waited on.
void WriteInPlace(const std::filesystem::path& path, const std::string& content, bool fifo) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) {
    throw InputError(path.string() + ": cannot write (" + std::strerror(errno) +
                     (errno == ENXIO && fifo ? ": a FIFO nobody reads" : "") + ")");
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  // What was opened, not what was looked at before (it may have been replaced since).
  const bool ok = ::fstat(fd, &st) == 0 &&
                  (S_ISFIFO(st.st_mode) ||
                   (S_ISCHR(st.st_mode) && (st.st_rdev == makedev(1, 3) || ::isatty(fd))));
  if (!ok) {
    throw InputError(path.string() + ": is " +
                     (S_ISREG(st.st_mode) ? std::string("a file now") : ModeKind(st.st_mode)) +
                     "; vsfix writes into /dev/null, a terminal or a pipe only (give a file's "
                     "path)");
  }
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  if (!WriteAll(fd, content)) {
    throw InputError(path.string() + ": write failed (" + std::strerror(errno) + ")");
  }
}

// A temporary file beside `path` that nobody else made: created exclusively, never through a
// symlink (a name taken, by another process or planted, is skipped). Returns its descriptor.
int CreateTemporary(const std::filesystem::path& path, std::string& tmp) {
  static std::atomic<unsigned> counter{0};
  for (int attempt = 0; attempt < 100; ++attempt) {
    tmp = path.string() + ".tmp-" + std::to_string(::getpid()) + "-" +
          std::to_string(counter.fetch_add(1));
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd >= 0 || errno != EEXIST) return fd;
  }
  errno = EEXIST;
  return -1;
}

}  // namespace

void WriteFileAtomic(const std::filesystem::path& path, const std::string& content) {
  CheckOutputPath(path);
  if (const int fd = StandardStream(path); fd >= 0) {
    std::cout.flush();
    std::cerr.flush();
    std::fflush(nullptr);
    if (!WriteAll(fd, content)) {
      throw InputError(path.string() + ": write failed (" + std::strerror(errno) + ")");
    }
    return;
  }
  // A symlink names what is written: the file it points to is replaced (the link stays), a
  // device or a pipe it points to is written into.
  std::filesystem::path target = path;
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (!S_ISREG(st.st_mode)) {
      if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
        WriteInPlace(path, content, S_ISFIFO(st.st_mode));
        return;
      }
      throw InputError(path.string() + ": cannot write over " + ModeKind(st.st_mode) +
                       " (give a file's path)");
    }
    std::error_code ec;
    if (std::filesystem::is_symlink(std::filesystem::symlink_status(path, ec))) {
      target = std::filesystem::canonical(path, ec);
      if (ec) throw InputError(path.string() + ": cannot follow the link (" + ec.message() + ")");
    }
  }
  const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : ".";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw InputError(path.string() + ": cannot write, folder " + dir.string() + " does not exist");
  }
  std::string tmp;
  const int fd = CreateTemporary(target, tmp);
  if (fd < 0) {
    throw InputError(path.string() + ": cannot write (" + std::strerror(errno) + ")");
  }
  if (!WriteAll(fd, content)) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    throw InputError(path.string() + ": write failed (" + std::strerror(err) + ")");
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw InputError(path.string() + ": write failed (" + std::strerror(err) + ")");
  }
  if (::rename(tmp.c_str(), target.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw InputError(path.string() + ": rename failed (" + std::strerror(err) + ")");
  }
}

std::string NonRegularFileKind(const std::filesystem::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) return ModeKind(st.st_mode);
  if (errno == ELOOP) return "a symlink loop";
  if (errno == ENOENT || errno == ENOTDIR) {
    struct stat link {};
    return ::lstat(path.c_str(), &link) == 0 ? "a dangling symlink" : "missing";
  }
  return std::string("unreadable (") + std::strerror(errno) + ")";
}

std::optional<std::string> TryReadFile(const std::filesystem::path& path, std::int64_t max_bytes,
                                       std::string* why) {
  const auto fail = [&](std::string what) -> std::optional<std::string> {
    if (why) *why = std::move(what);
    return std::nullopt;
  };
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0 && errno == ELOOP) return fail("is not a regular file (a symlink loop)");
  if (fd < 0) return fail("cannot be opened (" + std::string(std::strerror(errno)) + ")");
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0)
    return fail("cannot be read (" + std::string(std::strerror(errno)) + ")");
  if (!S_ISREG(st.st_mode)) {
    return fail(std::string("is not a regular file (") + ModeKind(st.st_mode) + ")");
  }
  if (max_bytes >= 0 && st.st_size > max_bytes) {
    return fail("is " + std::to_string(st.st_size) + " bytes, more than the limit of " +
                std::to_string(max_bytes));
  }
  std::string content(static_cast<std::size_t>(st.st_size), '\0');
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::read(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return fail("cannot be read (" + std::string(std::strerror(errno)) + ")");
    if (n == 0) break;  // shrank while read: keep what is there
    done += static_cast<std::size_t>(n);
  }
  content.resize(done);
  return content;
}

std::string ReadFile(const std::filesystem::path& path, std::int64_t max_bytes) {
  std::string why;
  std::optional<std::string> text = TryReadFile(path, max_bytes, &why);
  if (!text) {
    const std::string kind = NonRegularFileKind(path);
    throw InputError(path.string() + ": " + (kind == "missing" ? "no such file" : why));
  }
  return std::move(*text);
}

}  // namespace vsfix::core
