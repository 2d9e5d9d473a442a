// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/file_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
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

void CheckOutputPath(const fs::path& out, const std::string& what, OutputKind kind) {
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

void WriteFileAtomic(const std::filesystem::path& path, const std::string& content) {
  CheckOutputPath(path);
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw InputError(path.string() + ": cannot write, folder " + dir.string() + " does not exist");
  }
  const std::string tmp = path.string() + ".tmp-" + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw InputError(path.string() + ": cannot write (" + std::strerror(errno) + ")");
  }
  std::size_t written = 0;
  while (written < content.size()) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw InputError(path.string() + ": write failed (" + std::strerror(err) + ")");
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw InputError(path.string() + ": write failed (" + std::strerror(err) + ")");
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw InputError(path.string() + ": rename failed (" + std::strerror(err) + ")");
  }
}

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot read (missing or not readable)");
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

}  // namespace vsfix::core
