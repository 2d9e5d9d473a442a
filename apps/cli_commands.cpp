// SPDX-License-Identifier: GPL-2.0-or-later
// The flags of `vsfix live`, `calibrate` and `merge` (main.cpp dispatches).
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
  live_cmd
      ->add_option("--role", live.role,
                   "vision or controller: run this half of the graph and meet the other half, "
                   "in another process or on another machine, over DDS (docs/dds.md): the "
                   "controller runs the world, fixture and coupling at 1 kHz, the vision process "
                   "the camera, detector and localiser")
      ->check(CLI::IsMember({"vision", "controller"}));
  live_cmd
      ->add_option("--domain", live.domain,
                   "with --role: the DDS domain both halves join, 0-232 (default 0)")
      ->check(CLI::Range(0, 232));
  return live_cmd;
}

CLI::App* AddCalibrateCommand(CLI::App& app, CalibrateOptions& calibrate) {
  CLI::App* calibrate_cmd =
      app.add_subcommand("calibrate",
                         "Calibrate a camera (intrinsics) or a camera on a robot (hand-eye) from "
                         "chessboard images, or the Micron's stereo microscope (micron: the DLT "
                         "pair of 003 II-B from its calibration motion)");
  calibrate_cmd->add_option("KIND", calibrate.kind, "intrinsics, hand-eye or micron")
      ->required()
      ->check(CLI::IsMember({"intrinsics", "hand-eye", "micron"}));
  calibrate_cmd->add_option("DIR", calibrate.dir,
                            "images (intrinsics, hand-eye; hand-eye: ViSP's layout, *image-N.png + "
                            "*pose_rPe_N.yaml + franka_camera.xml)");
  calibrate_cmd->add_option("--scenario", calibrate.scenario,
                            "micron: the scenario (default scenarios/micron.yaml)");
  calibrate_cmd->add_option("--set", calibrate.set,
                            "micron: override a scenario value: key.path=value (repeatable)");
  calibrate_cmd->add_option("--cols", calibrate.cols, "inner corners per row (default 9)")
      ->check(CLI::Range(2, 100));
  calibrate_cmd->add_option("--rows", calibrate.rows, "inner corners per column (default 6)")
      ->check(CLI::Range(2, 100));
  calibrate_cmd
      ->add_option("--square", calibrate.square_m,
                   "square size, or an AprilTag's size (m, default 0.025)")
      ->check(CLI::PositiveNumber);
  calibrate_cmd
      ->add_option("--target", calibrate.target,
                   "intrinsics: chessboard (default) or apriltag (a grid of tag36h11: --cols x "
                   "--rows tags of --square, --gap apart, ids from --first-id)")
      ->check(CLI::IsMember({"chessboard", "apriltag"}));
  calibrate_cmd
      ->add_option("--gap", calibrate.gap_m, "apriltag: gap between tags (m, default 0.01)")
      ->check(CLI::NonNegativeNumber);
  calibrate_cmd->add_option("--first-id", calibrate.first_id, "apriltag: the first tag's id")
      ->check(CLI::Range(0, 999999));
  calibrate_cmd->add_option("--json", calibrate.json, "also write the figures to this JSON file");
  calibrate_cmd->add_option("--out", calibrate.out,
                            "write the calibration file a scenario reads (camera.calibration; "
                            "micron: vision.calibration)");
  return calibrate_cmd;
}

CLI::App* AddDesignCommand(CLI::App& app, DesignOptions& design) {
  CLI::App* design_cmd = app.add_subcommand(
      "design",
      "Paper 001: propose attraction fixtures from a STEP assembly (OpenCascade) and write the "
      "picked ones as a fixture file");
  design_cmd->add_option("MODEL", design.model, "STEP file (AP203 / AP214 / AP242)")->required();
  design_cmd->add_flag("--write-board", design.write_board,
                       "first build the project's task board and write it to MODEL");
  design_cmd->add_option("--pick", design.picks,
                         "steps of proposal ids: ids joined by '+', steps separated by ','");
  design_cmd->add_option("--out", design.out, "fixture file (JSON) for the picked steps");
  design_cmd->add_option("--finger", design.finger_thickness_m, "finger thickness b (m, 0.02)")
      ->check(CLI::PositiveNumber);
  design_cmd->add_option("--clearance", design.clearance_m, "clearance s (m, 0.01)")
      ->check(CLI::NonNegativeNumber);
  design_cmd->add_option("--c", design.c_n, "force constant C (N, 4)")
      ->check(CLI::NonNegativeNumber);
  design_cmd
      ->add_option("--door-angle", design.door_open_rad,
                   "the door step ends above this hinge angle (rad, 1.0)")
      ->check(CLI::Range(0.01, 3.2));
  design_cmd
      ->add_option("--wall-stiffness", design.wall_stiffness_n_per_m,
                   "stiffness of the guard over the board (N/m, 5000)")
      ->check(CLI::Range(1.0, 1e6));
  design_cmd->add_flag("--no-walls", design.no_walls,
                       "write the picked steps without the guard over the board");
  return design_cmd;
}

CLI::App* AddMergeCommand(CLI::App& app, MergeOptions& merge) {
  CLI::App* merge_cmd = app.add_subcommand(
      "merge",
      "Report the shards of an experiment (`experiment taskboard|cubesat --shard i/n --out DIR`) "
      "as the unsharded run: the same figures");
  merge_cmd->add_option("DIR", merge.dirs, "the shards' folders (each holds shard-I-of-N.json)")
      ->required();
  merge_cmd->add_option("--out", merge.out,
                        "folder for traces and plots (default out/taskboard or out/cubesat)");
  merge_cmd->add_option("--json", merge.json, "also write the figures to this JSON file");
  return merge_cmd;
}

}  // namespace vsfix::apps
