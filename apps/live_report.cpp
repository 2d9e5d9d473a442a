// SPDX-License-Identifier: GPL-2.0-or-later
// The report pieces of the live commands (live_report.h).
#include "live_report.h"

#include <cmath>
#include <iomanip>
#include <iostream>
#include <string>

namespace vsfix::apps {

const core::LiveNodeStats* FindNode(const core::LiveReport& r, const std::string& name) {
  for (const auto& n : r.nodes) {
    if (n.node == name) return &n;
  }
  return nullptr;
}

// The per-node table of a live run, printed and set in `fig` (nodes.*, dropped).
void PrintLiveNodes(const core::LiveReport& report, core::Figures& fig) {
  std::cout << std::left << std::setw(16) << "node" << std::right << std::setw(10) << "rate Hz"
            << std::setw(10) << "target" << std::setw(14) << "period err" << std::setw(10)
            << "p99 us" << std::setw(14) << "process p50" << std::setw(10) << "p99 us"
            << std::setw(10) << "overruns" << std::setw(9) << "dropped" << std::setw(13)
            << "overwritten\n";
  std::uint64_t dropped = 0;
  for (const core::LiveNodeStats& n : report.nodes) {
    std::cout << std::left << std::setw(16) << n.node << std::right << std::setprecision(1)
              << std::setw(10) << n.achieved_rate_hz << std::setw(10)
              << (n.period_s > 0 ? std::to_string(static_cast<int>(std::lround(1.0 / n.period_s)))
                                 : std::string("trig"))
              << std::setw(14) << n.period_error_p50_s * 1e6 << std::setw(10)
              << n.period_error_p99_s * 1e6 << std::setw(14) << n.process_p50_s * 1e6
              << std::setw(10) << n.process_p99_s * 1e6 << std::setw(10) << n.overruns
              << std::setw(9) << n.dropped_queued << std::setw(13) << n.overwritten << "\n";
    const std::string k = "nodes." + n.node + ".";
    fig.Set(k + "runs", static_cast<std::int64_t>(n.runs));
    fig.Set(k + "achieved_rate_hz", n.achieved_rate_hz);
    fig.Set(k + "period_error_p50_s", n.period_error_p50_s);
    fig.Set(k + "period_error_p99_s", n.period_error_p99_s);
    fig.Set(k + "process_p50_s", n.process_p50_s);
    fig.Set(k + "process_p99_s", n.process_p99_s);
    fig.Set(k + "overruns", static_cast<std::int64_t>(n.overruns));
    fig.Set(k + "dropped", static_cast<std::int64_t>(n.dropped_queued));
    fig.Set(k + "overwritten", static_cast<std::int64_t>(n.overwritten));
    dropped += n.dropped_queued;
  }
  fig.Set("dropped", static_cast<std::int64_t>(dropped));
  std::cout << "(period error = |start - scheduled start| of periodic nodes; process = time in "
               "Process(); dropped = pushed out of a full trigger queue; overwritten = a "
               "latest-value mailbox sampled slower than its producer)\n";
}

double LiveRate(const core::LiveReport& report, const char* node) {
  const core::LiveNodeStats* n = FindNode(report, node);
  return n ? n->achieved_rate_hz : 0.0;
}

// Prints a status line on stderr: refreshed on a terminal, one line in four otherwise (a log).
void PrintStatusLine(bool tty, int& calls, const std::string& line) {
  if (!tty && ++calls % 4 != 0) return;
  if (tty) {
    std::cerr << "\r" << line << "\033[K" << std::flush;
  } else {
    std::cerr << line << "\n";
  }
}

// What a camera outside the simulator did: printed and set in `fig` (camera.*).
void PrintCamera(const perception::CameraSourceReport& c, core::Figures& fig) {
  std::cout << "camera           " << c.source << ": " << c.frames_read << " frames read, "
            << c.frames_sent << " sent, " << c.dropped_late << " dropped late, " << c.dropped_bad
            << " unusable, "
            << (c.stalled ? "stalled (the vision path ended; the trajectory fixture guided on)"
                : c.ended ? "ended"
                          : "running")
            << "\n";
  for (const std::string& line : c.lines) std::cout << "camera: " << line << "\n";
  fig.Set("camera.frames_read", c.frames_read);
  fig.Set("camera.frames_sent", c.frames_sent);
  fig.Set("camera.dropped_late", c.dropped_late);
  fig.Set("camera.dropped_bad", c.dropped_bad);
  fig.Set("camera.stalled", c.stalled);
  fig.Set("camera.ended", c.ended);
}

namespace {

// "rt/vsfix/sim/truth" -> "sim_truth": the JSON key of an edge.
std::string EdgeKey(const std::string& topic) {
  std::string k = topic.rfind("rt/vsfix/", 0) == 0 ? topic.substr(9) : topic;
  for (char& c : k) c = c == '/' ? '_' : c;
  return k;
}

}  // namespace

void PrintDdsEdges(const std::vector<transport::EdgeStats>& edges, core::Figures& fig) {
  for (const transport::EdgeStats& e : edges) {
    std::cout << std::fixed << std::setprecision(1) << "dds " << std::left << std::setw(21)
              << e.topic << std::right << " " << e.received << " samples at " << e.rate_hz
              << " Hz, lost " << e.lost << ", publisher restarts " << e.restarts << ", interleaved "
              << e.interleaved << ", refused " << e.bad << "; write -> take p50 "
              << std::setprecision(3) << e.latency_p50_s * 1e3 << " ms, p99 "
              << e.latency_p99_s * 1e3 << " ms, max " << e.latency_max_s * 1e3 << " ms\n";
    const std::string k = "dds." + EdgeKey(e.topic) + ".";
    fig.Set(k + "received", static_cast<std::int64_t>(e.received));
    fig.Set(k + "rate_hz", e.rate_hz);
    fig.Set(k + "lost", static_cast<std::int64_t>(e.lost));
    fig.Set(k + "restarts", static_cast<std::int64_t>(e.restarts));
    fig.Set(k + "interleaved", static_cast<std::int64_t>(e.interleaved));
    fig.Set(k + "refused", static_cast<std::int64_t>(e.bad));
    fig.Set(k + "latency_p50_s", e.latency_p50_s);
    fig.Set(k + "latency_p99_s", e.latency_p99_s);
    fig.Set(k + "latency_max_s", e.latency_max_s);
  }
}

}  // namespace vsfix::apps
