// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/error.h"

namespace vsfix::core {

std::string Located(const std::string& where, const std::string& what) {
  return where.empty() ? what : where + ": " + what;
}

}  // namespace vsfix::core
