// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix live`'s flags (main.cpp dispatches).
#include <CLI/CLI.hpp>

#include "cli_options.h"

namespace vsfix::apps {

CLI::App* AddLiveCommand(CLI::App& app, CubesatLiveCommandOptions& live) {
  CLI::App* live_cmd = app.add_subcommand(
      "live", "The CubeSat graph on the wall clock (threads per rate group); Ctrl-C ends it");
  live_cmd->add_option("scenario", live.scenario,
                       "scenario YAML (default: scenarios/cubesat.yaml)");
  live_cmd->add_option("--set", live.set, "override a scenario value: key.path=value (repeatable)");
  live_cmd->add_option("--record", live.record,
                       "write a v1 dataset into this (new or empty) folder");
  live_cmd->add_option(
      "--source", live.source,
      "[dataset:]DIR: play this CubeSat recording as the camera and robot source at its recorded "
      "rate, instead of the simulator; video:FILE, images:PATTERN (one %d for the index, e.g. "
      "frames/cam0_%06d.png) or v4l2:/dev/videoN: this camera in place of the simulator's "
      "renderer (the arm and operator stay simulated; the scenario's camera.* are its intrinsics; "
      "1 s without a frame ends the vision path)");
  live_cmd
      ->add_option("--fps", live.fps,
                   "video / images: deliver at this rate, 10-1000 Hz (default: its own)")
      ->check(CLI::Range(10.0, 1000.0));
  live_cmd->add_flag("--display", live.display,
                     "a window over the camera image: the detected connector and its frame, the "
                     "twin's and the corrected target, the weights, the fixture force (ViSP's "
                     "vpDisplayX; needs an X display, e.g. xvfb-run)");
  live_cmd->add_option("--screenshot", live.screenshot,
                       "with --display: write the window's last frame to this PNG at the end");
  live_cmd
      ->add_option("--record-images", live.record_images,
                   "png (default, compact) or pgm (uncompressed netpbm: fast replay)")
      ->check(CLI::IsMember({"png", "pgm"}));
  live_cmd->add_option("--duration", live.duration_s, "stop after this many wall seconds")
      ->check(CLI::NonNegativeNumber);
  live_cmd->add_option("--json", live.json, "also write the summary figures to this JSON file");
  return live_cmd;
}

}  // namespace vsfix::apps
