// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Subcommands whose flags live outside main.cpp (it stays a dispatcher of readable length).

#include "commands.h"

namespace CLI {
class App;
}

namespace vsfix::apps {

/// Adds `vsfix live` and its flags, bound to `live`.
CLI::App* AddLiveCommand(CLI::App& app, CubesatLiveCommandOptions& live);
/// Adds `vsfix calibrate` and its flags, bound to `calibrate`.
CLI::App* AddCalibrateCommand(CLI::App& app, CalibrateOptions& calibrate);
/// Adds `vsfix merge`, bound to `merge`.
CLI::App* AddMergeCommand(CLI::App& app, MergeOptions& merge);
/// `vsfix design`'s options.
CLI::App* AddDesignCommand(CLI::App& app, DesignOptions& design);

}  // namespace vsfix::apps
