// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// What `vsfix live` prints in each of its forms (the simulator, a recording, a camera, a role of
// the DDS split): the per-node table, the status line, the camera's counts.

#include <string>
#include <vector>

#include "vsfix/core/live.h"
#include "vsfix/core/report.h"
#include "vsfix/perception/camera_source_node.h"
#include "vsfix/transport/dds.h"

namespace vsfix::apps {

/// The node called `name` in a live report, or nullptr.
const core::LiveNodeStats* FindNode(const core::LiveReport& r, const std::string& name);
/// The per-node table of a live run, printed and set in `fig` (nodes.*, dropped).
void PrintLiveNodes(const core::LiveReport& report, core::Figures& fig);
/// The achieved rate of `node` (0 when it is not in the report).
double LiveRate(const core::LiveReport& report, const char* node);
/// Prints a status line on stderr: refreshed on a terminal, one line in four otherwise (a log).
void PrintStatusLine(bool tty, int& calls, const std::string& line);
/// The DDS edges a split process took: printed ("dds <topic> ...") and set in `fig`
/// (dds.<edge>.*, docs/json-keys.md).
void PrintDdsEdges(const std::vector<transport::EdgeStats>& edges, core::Figures& fig);
/// What a camera outside the simulator did: printed and set in `fig` (camera.*).
void PrintCamera(const perception::CameraSourceReport& c, core::Figures& fig);

}  // namespace vsfix::apps
