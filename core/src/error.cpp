// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/error.h"

#include <sstream>

namespace vsfix::core {

std::string Located(const std::string& where, const std::string& what) {
  return where.empty() ? what : where + ": " + what;
}

void FailField(const std::string& field, const std::string& expected, double got) {
  std::ostringstream msg;
  msg << field << " must be " << expected << ", got " << got;
  throw InputError(msg.str());
}

}  // namespace vsfix::core
