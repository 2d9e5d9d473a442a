// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <filesystem>
#include <string>

namespace vsfix::studies {

/// Runs scripts/<script> (matplotlib, Debian's python3-matplotlib) on the CSV files of `dir`,
/// which writes its PNG figures there atomically. Returns a one-line status for the report: the
/// figures written, or why there are none (missing python3 / matplotlib, script failure). The
/// scripts folder is VSFIX_SCRIPTS_DIR from the environment, else the source tree's scripts/.
std::string RunPlotScript(const std::string& script, const std::filesystem::path& dir);

}  // namespace vsfix::studies
