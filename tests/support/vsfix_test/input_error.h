// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "vsfix/core/error.h"

namespace vsfix::test {

/// The message of the core::InputError `fn` throws; fails the test (and returns "") when it
/// throws none.
template <class Fn>
std::string InputErrorOf(Fn&& fn) {
  try {
    fn();
  } catch (const core::InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected core::InputError";
  return "";
}

}  // namespace vsfix::test
