// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The DDS domain and topics of one test process: ctest runs each test in its own process, two at
// a time, so each gets a domain and topic names of its own.

#include <unistd.h>

#include <string>

#include "vsfix/transport/dds.h"

namespace vsfix::transport::testing {

inline DdsOptions TestDomain() {
  DdsOptions o;
  o.domain_id = 100 + static_cast<int>(::getpid() % 100);
  return o;
}

inline std::string TestTopic(const char* name) {
  return std::string("rt/vsfix/test/") + std::to_string(::getpid()) + "/" + name;
}

}  // namespace vsfix::transport::testing
