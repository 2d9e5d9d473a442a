// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Counts heap allocations, to test that a real-time path (a control tick) does not allocate.
// Include this header in exactly ONE source file of a test executable: it replaces the global
// operator new / delete of that executable.

#include <atomic>
#include <cstdlib>
#include <new>

namespace vsfix::test {
inline std::atomic<long> g_allocations{0};
/// Allocations so far in this process.
inline long Allocations() { return g_allocations.load(std::memory_order_relaxed); }
}  // namespace vsfix::test

void* operator new(std::size_t n) {
  vsfix::test::g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
