// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// What the libFuzzer harnesses share: a scratch folder of their own, file writes, and the rule
// that decides what is a finding. Bad input must end as core::InputError (the command line prints
// it in one line and exits 2); anything else thrown out of an input boundary is a bug, the
// `internal error` class of issue 10, and aborts so that libFuzzer saves the reproducer.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>

#include "vsfix/core/error.h"

namespace vsfix::fuzz {

/// A folder of this process under $TMPDIR (or /tmp), created on first use and removed at exit
/// (libFuzzer ends a time-bounded run with exit(); after a crash the folder stays, with the input).
inline const std::filesystem::path& ScratchDir() {
  struct Scratch {
    std::filesystem::path dir;
    Scratch() {
      const char* tmp = std::getenv("TMPDIR");
      dir = std::filesystem::path(tmp && *tmp ? tmp : "/tmp") /
            ("vsfix-fuzz-" + std::to_string(::getpid()));
      std::filesystem::remove_all(dir);
      std::filesystem::create_directories(dir);
    }
    ~Scratch() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  };
  static const Scratch scratch;
  return scratch.dir;
}

inline void WriteBytes(const std::filesystem::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) {
    std::fprintf(stderr, "fuzz harness: cannot write %s\n", path.c_str());
    std::abort();
  }
}

/// std::filesystem::copy_file (overwriting), again while a signal interrupts it: libFuzzer's
/// -timeout runs on a SIGALRM timer, which ends copy_file's system call with EINTR (thrown as a
/// filesystem_error: a harness failure in CI, not a finding).
inline void CopyFile(const std::filesystem::path& from, const std::filesystem::path& to) {
  for (int attempt = 0;; ++attempt) {
    std::error_code ec;
    std::filesystem::copy_file(from, to, std::filesystem::copy_options::overwrite_existing, ec);
    if (!ec) return;
    if (ec != std::errc::interrupted || attempt == 100) {
      std::fprintf(stderr, "fuzz harness: cannot copy %s to %s: %s\n", from.c_str(), to.c_str(),
                   ec.message().c_str());
      std::abort();
    }
  }
}

/// Runs `body`; an InputError is the expected answer to bad input, any other exception a finding.
template <typename Body>
void ExpectOnlyInputErrors(const char* what, Body&& body) {
  try {
    body();
  } catch (const core::InputError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz harness %s: not an input error: %s\n", what, e.what());
    std::abort();
  }
}

/// Aborts with `message` when `ok` is false (a property of the code, checked on every input).
inline void Check(bool ok, const char* message) {
  if (!ok) {
    std::fprintf(stderr, "fuzz harness: property violated: %s\n", message);
    std::abort();
  }
}

}  // namespace vsfix::fuzz
