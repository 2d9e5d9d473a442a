// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// OpenCascade set-up shared by the reader and the board writer (private header).

#include <signal.h>
#include <sys/mman.h>
#include <unistd.h>

#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <Message_PrinterOStream.hxx>
#include <OSD.hxx>
#include <array>
#include <cstddef>
#include <mutex>

namespace vsfix::cad::internal {

/// OpenCascade's translators print progress to stdout through the default messenger; the command
/// line's output is its own, so the printers are removed once. Errors reach us as statuses.
inline void SilenceOcct() {
  static const bool once = [] {
    Message::DefaultMessenger()->RemovePrinters(STANDARD_TYPE(Message_PrinterOStream));
    return true;
  }();
  (void)once;
}

/// OpenCascade's signal handlers (OSD::SetSignal: SIGSEGV, SIGBUS, SIGFPE, SIGILL become a
/// Standard_Failure at the innermost OCC_CATCH_SIGNALS) for the lifetime of this object; the
/// process's previous handlers (the default, the command line's SIGINT / SIGTERM, a sanitizer's,
/// libFuzzer's) are restored after, so a fault anywhere else ends the process as it would have.
///
/// OpenCascade's handlers run on the thread's own stack, so the one fault they cannot turn into
/// an exception is the stack overflow: a STEP file whose ORIENTED_EDGE is its own edge element
/// recurses in StepShape_OrientedEdge::EdgeStart / EdgeEnd until the stack ends (found by
/// fuzz/step_fuzz.cpp; the process died silently by SIGSEGV). Here the handlers run on an
/// alternate signal stack (SA_ONSTACK added to what OSD::SetSignal installed), from which
/// OpenCascade's longjmp leaves for the OCC_CATCH_SIGNALS point like from any other fault. The
/// alternate stack has a guard page below it (an overflow of the handler itself then faults
/// instead of writing over the heap). The handlers are the process's: one scope at a time, so
/// concurrent reads take turns.
class ScopedOcctSignals {
 public:
  ScopedOcctSignals() : lock_(Mutex()) {
    for (std::size_t i = 0; i < kSignals.size(); ++i) ::sigaction(kSignals[i], nullptr, &saved_[i]);
    OSD::SetSignal(OSD_SignalMode_Set, /*theFloatingSignal=*/false);
    page_ = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
    void* map = ::mmap(nullptr, page_ + kAltStackBytes, PROT_READ | PROT_WRITE,
                       MAP_PRIVATE | MAP_ANONYMOUS | MAP_STACK, -1, 0);
    if (map == MAP_FAILED) return;  // OpenCascade's own handlers only, as before
    map_ = static_cast<char*>(map);
    ::mprotect(map_, page_, PROT_NONE);  // the guard: stacks grow down
    stack_t alt{};
    alt.ss_sp = map_ + page_;
    alt.ss_size = kAltStackBytes;
    alt_installed_ = ::sigaltstack(&alt, &saved_alt_) == 0;
    if (alt_installed_) {
      for (const int sig : {SIGSEGV, SIGBUS}) {
        struct sigaction action {};
        if (::sigaction(sig, nullptr, &action) == 0) {
          action.sa_flags |= SA_ONSTACK;
          ::sigaction(sig, &action, nullptr);
        }
      }
    }
  }
  ~ScopedOcctSignals() {
    for (std::size_t i = 0; i < kSignals.size(); ++i) ::sigaction(kSignals[i], &saved_[i], nullptr);
    if (alt_installed_) ::sigaltstack(&saved_alt_, nullptr);
    if (map_) ::munmap(map_, page_ + kAltStackBytes);
  }
  ScopedOcctSignals(const ScopedOcctSignals&) = delete;
  ScopedOcctSignals& operator=(const ScopedOcctSignals&) = delete;

 private:
  // Every signal OSD::SetSignal may take over (it sets SIGINT, SIGHUP and SIGQUIT too: Ctrl-C must
  // stay the command line's).
  static constexpr std::array<int, 11> kSignals = {
      SIGHUP, SIGINT, SIGQUIT, SIGILL, SIGTRAP, SIGABRT, SIGBUS, SIGFPE, SIGSEGV, SIGSYS, SIGTERM};
  std::array<struct sigaction, 11> saved_{};
  // OpenCascade's handler builds an exception object and its message on it: 256 KiB is ample
  // (glibc's MINSIGSTKSZ is 2 KiB; sanitizers want 64 KiB).
  static constexpr std::size_t kAltStackBytes = 256 * 1024;
  static std::recursive_mutex& Mutex() {
    static std::recursive_mutex m;  // recursive: a scope may open inside another on one thread
    return m;
  }
  std::unique_lock<std::recursive_mutex> lock_;
  std::size_t page_ = 0;
  char* map_ = nullptr;
  stack_t saved_alt_{};
  bool alt_installed_ = false;
};

}  // namespace vsfix::cad::internal
