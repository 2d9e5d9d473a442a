// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// OpenCascade set-up shared by the reader and the board writer (private header).

#include <signal.h>

#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <Message_PrinterOStream.hxx>
#include <OSD.hxx>
#include <array>
#include <cstddef>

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
class ScopedOcctSignals {
 public:
  ScopedOcctSignals() {
    for (std::size_t i = 0; i < kSignals.size(); ++i) ::sigaction(kSignals[i], nullptr, &saved_[i]);
    OSD::SetSignal(OSD_SignalMode_Set, /*theFloatingSignal=*/false);
  }
  ~ScopedOcctSignals() {
    for (std::size_t i = 0; i < kSignals.size(); ++i) ::sigaction(kSignals[i], &saved_[i], nullptr);
  }
  ScopedOcctSignals(const ScopedOcctSignals&) = delete;
  ScopedOcctSignals& operator=(const ScopedOcctSignals&) = delete;

 private:
  // Every signal OSD::SetSignal may take over (it sets SIGINT, SIGHUP and SIGQUIT too: Ctrl-C must
  // stay the command line's).
  static constexpr std::array<int, 11> kSignals = {
      SIGHUP, SIGINT, SIGQUIT, SIGILL, SIGTRAP, SIGABRT, SIGBUS, SIGFPE, SIGSEGV, SIGSYS, SIGTERM};
  std::array<struct sigaction, 11> saved_{};
};

}  // namespace vsfix::cad::internal
