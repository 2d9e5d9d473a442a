// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <stdexcept>
#include <string>

namespace vsfix::core {

/// Bad input at a boundary (file, config, CLI flag, dataset, wiring of a graph). The message is one
/// line that names where (file and line or field) and what was expected, e.g.
/// `scenarios/a.yaml:12: fixtures.stiffness_n_per_m must be > 0, got -3`.
/// Caught only in `main` (which prints it and exits non-zero) and in tests.
/// The user asked a long command to stop (SIGINT, SIGTERM) and it did, writing nothing
/// half-done: the command line reports it in one line and exits 130.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Formats "<where>: <what>" with where omitted when empty.
std::string Located(const std::string& where, const std::string& what);

/// Throws InputError "<field> must be <expected>, got <got>", the message of a configuration value
/// out of range (e.g. `fixtures.trajectory.stiffness_n_per_m must be > 0, got -3`).
[[noreturn]] void FailField(const std::string& field, const std::string& expected, double got);

/// FailField(field, expected, got) unless ok.
inline void RequireField(bool ok, const std::string& field, const std::string& expected,
                         double got) {
  if (!ok) FailField(field, expected, got);
}

}  // namespace vsfix::core
