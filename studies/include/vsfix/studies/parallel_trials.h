// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <cstddef>
#include <functional>
#include <string>

namespace vsfix::studies {

/// Runs job(j) for every j in [0, count) on `threads` worker threads (each job writes only its own
/// result slot, so results do not depend on the thread count), and shows progress on stderr as
/// "LABEL: n/count trials": a refreshed line on a terminal, else a line every `every` trials.
/// Returns the wall time in seconds. `job` must be safe to call from several threads at once. When
/// a job throws, no further jobs start and the first exception is rethrown here once the running
/// ones have finished (never std::terminate from a worker thread).
///
/// While a stop request is set (SetTrialStopRequest) and says stop, no further jobs start; once the
/// running ones have finished, core::Interrupted is thrown naming how many of `count` ran.
double RunTrialsInParallel(std::size_t count, int threads, const std::string& label,
                           const std::function<void(std::size_t)>& job, std::size_t every = 16);

/// The process-wide stop request RunTrialsInParallel polls between jobs (the command line sets it
/// from its SIGINT flag; empty = never). Must be safe to call from any thread.
void SetTrialStopRequest(std::function<bool()> stop);

}  // namespace vsfix::studies
