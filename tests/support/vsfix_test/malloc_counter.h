// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Counts heap allocations at the malloc level. ViSP's vpArray2D (vpMatrix, vpColVector) grows its
// storage with realloc, which an operator new counter (allocation_counter.h) misses. glibc lets a
// program interpose malloc / calloc / realloc; these forward to glibc's own implementations, so
// free stays consistent; operator new goes through malloc and is counted too.
// Under AddressSanitizer malloc belongs to its allocator (interposing it here would hand ASan
// glibc's blocks), and its allocation hooks were seen not to fire for these calls (clang 14): the
// counter is off there and says so (kCountsHeapAllocations), and its tests skip with a message;
// the normal build runs them.
// Include this header in exactly ONE source file of an executable (a test or a benchmark).

#include <atomic>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__)
#define VSFIX_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define VSFIX_TEST_ASAN 1
#endif
#endif

namespace vsfix::test {
inline std::atomic<long> g_heap_allocations{0};

#ifdef VSFIX_TEST_ASAN
inline constexpr bool kCountsHeapAllocations = false;
#else
/// Whether HeapAllocations() counts (false under AddressSanitizer).
inline constexpr bool kCountsHeapAllocations = true;
#endif

/// malloc / calloc / realloc calls so far in this process (0 when !kCountsHeapAllocations).
inline long HeapAllocations() { return g_heap_allocations.load(std::memory_order_relaxed); }
}  // namespace vsfix::test

#ifndef VSFIX_TEST_ASAN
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
#endif
