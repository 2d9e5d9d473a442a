// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Counts heap allocations at the malloc level. ViSP's vpArray2D (vpMatrix, vpColVector) grows its
// storage with realloc, which an operator new counter (allocation_counter.h) misses. glibc lets a
// program interpose malloc / calloc / realloc; these forward to glibc's own implementations, so
// free stays consistent; operator new goes through malloc and is counted too.
// Include this header in exactly ONE source file of an executable (a test or a benchmark).

#include <atomic>
#include <cstddef>

namespace vsfix::test {
inline std::atomic<long> g_heap_allocations{0};
/// malloc / calloc / realloc calls so far in this process.
inline long HeapAllocations() { return g_heap_allocations.load(std::memory_order_relaxed); }
}  // namespace vsfix::test

extern "C" {
void* __libc_malloc(std::size_t n);
void* __libc_calloc(std::size_t count, std::size_t n);
void* __libc_realloc(void* p, std::size_t n);
void* malloc(std::size_t n) noexcept {
  vsfix::test::g_heap_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t count, std::size_t n) noexcept {
  vsfix::test::g_heap_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, n);
}
void* realloc(void* p, std::size_t n) noexcept {
  vsfix::test::g_heap_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
}
