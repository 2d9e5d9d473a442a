// SPDX-License-Identifier: GPL-2.0-or-later
// The vsfix command-line tool: parses flags and dispatches to apps/commands.h. Nothing else here.
#include <CLI/CLI.hpp>
#include <csignal>
#include <exception>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

#include "cli_options.h"
#include "commands.h"
#include "stop_signal.h"
#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"
#include "vsfix/studies/parallel_trials.h"

namespace {

// Registers a command's input paths and refuses, before any work is done, an output that would
// overwrite one of them (`replay DIR --out DIR`, `--json DIR/frames.csv`, `import SRC --out SRC`).
// The writers check again at every write (core::CheckOutputPath), so this is only the early line.
void GuardPaths(std::initializer_list<std::string> inputs,
                std::initializer_list<std::string> outputs,
                std::initializer_list<std::string> replaced_folders = {}) {
  for (const std::string& in : inputs) vsfix::core::ProtectInput(in);
  for (const std::string& out : outputs) {
    if (!out.empty()) vsfix::core::CheckOutputPath(out);
  }
  for (const std::string& out : replaced_folders) {
    if (!out.empty()) {
      vsfix::core::CheckOutputPath(out, "a dataset", vsfix::core::OutputKind::kReplaceFolder);
    }
  }
}

// The options every simulated study takes (`experiment micron`, `experiment cubesat`).
void AddStudyOptions(CLI::App& cmd, vsfix::apps::ExperimentOptions& options) {
  cmd.add_option("--scenario", options.scenario,
                 "scenario YAML (default: scenarios/" + options.name + ".yaml)");
  cmd.add_option("--set", options.set, "override a scenario value: key.path=value (repeatable)");
  cmd.add_option("--trials", options.trials, "trials per cell (overrides the YAML)")
      ->check(CLI::Range(1, 1000));
  cmd.add_option("--out", options.out,
                 "folder for traces and plots (default out/" + options.name + ")");
  cmd.add_option("--json", options.json, "also write the figures to this JSON file");
}

void AddShardOption(CLI::App& cmd, vsfix::apps::ExperimentOptions& options) {
  cmd.add_option("--shard", options.shard,
                 "i/n: run every n-th trial from the i-th and write it to --out for `vsfix merge`");
}

}  // namespace

int main(int argc, char** argv) {
  using namespace vsfix::apps;
  // A closed pipe (`vsfix ... --json /dev/stdout | head -c1`) is a write error with one line,
  // not a silent death by SIGPIPE.
  std::signal(SIGPIPE, SIG_IGN);
  CLI::App app{"vsfix: vision-guided virtual fixtures (perception, registration, fixtures, servo)",
               "vsfix"};
  app.set_version_flag("--version", std::string("vsfix ") + VSFIX_VERSION);
  app.require_subcommand(0, 1);

  InfoOptions info;
  auto* info_cmd = app.add_subcommand(
      "info", "Summarise a dataset (default: the ViSP AprilTag benchmark, read in place)");
  info_cmd->add_option("DIR", info.dataset, "dataset folder (format v1)");
  info_cmd->add_option("--json", info.json, "also write the figures to this JSON file");

  ValidateOptions validate;
  auto* validate_cmd =
      app.add_subcommand("validate", "Check a dataset and list every problem with file and line");
  validate_cmd
      ->add_option("PATH", validate.dataset,
                   "dataset folder (format v1), or a calibration file (vsfix calibrate --out)")
      ->required();
  validate_cmd->add_flag("--shallow", validate.shallow,
                         "check PNG signatures and sizes only instead of decoding every image");
  validate_cmd->add_option("--json", validate.json, "also write the result to this JSON file");

  ImportOptions import;
  auto* import_cmd =
      app.add_subcommand("import", "Convert a public dataset into a v1 dataset (atomically)");
  import_cmd->add_option("KIND", import.source_kind, "source kind")
      ->required()
      ->check(CLI::IsMember({"visp-apriltag"}));
  import_cmd->add_option("SRC", import.source,
                         "source folder (default: the visp-images-data package's benchmark)");
  import_cmd->add_option("--out", import.out, "output dataset folder")->required();
  import_cmd->add_flag("--overwrite", import.overwrite, "replace --out if it exists");
  import_cmd->add_option("--json", import.json, "also write the figures to this JSON file");

  auto* experiment_cmd =
      app.add_subcommand("experiment", "Run a simulated study and report it beside the paper");
  experiment_cmd->require_subcommand(1);
  ExperimentOptions experiment;
  experiment.name = "micron";
  auto* experiment_micron_cmd = experiment_cmd->add_subcommand(
      "micron",
      "Paper 003 Table I: 4 tasks x 4 conditions on a simulated handheld micromanipulator");
  AddStudyOptions(*experiment_micron_cmd, experiment);
  experiment_micron_cmd->add_option(
      "--record", experiment.record,
      "also record one vein-tracing trial (vision fixture, hard) as a v1 dataset in this folder");
  AddShardOption(*experiment_micron_cmd, experiment);
  ExperimentOptions experiment_cubesat;
  experiment_cubesat.name = "cubesat";
  auto* experiment_cubesat_cmd = experiment_cmd->add_subcommand(
      "cubesat", "Paper 000: 3 conditions x 5 perturbations of a teleoperated CubeSat assembly");
  AddStudyOptions(*experiment_cubesat_cmd, experiment_cubesat);
  experiment_cubesat_cmd->add_flag(
      "--compare-arbitration", experiment_cubesat.compare_arbitration,
      "instead: the binary vs the vision-quality arbitration rule under vision faults");
  AddShardOption(*experiment_cubesat_cmd, experiment_cubesat);
  ExperimentOptions experiment_hydraulic;
  experiment_hydraulic.name = "hydraulic";
  auto* experiment_hydraulic_cmd = experiment_cmd->add_subcommand(
      "hydraulic",
      "Paper 004: 4 maintenance paths x vf / avf / conventional on a simulated hydraulic arm");
  AddStudyOptions(*experiment_hydraulic_cmd, experiment_hydraulic);
  AddShardOption(*experiment_hydraulic_cmd, experiment_hydraulic);
  ExperimentOptions experiment_taskboard;
  experiment_taskboard.name = "taskboard";
  auto* experiment_taskboard_cmd = experiment_cmd->add_subcommand(
      "taskboard",
      "Paper 001: the task board's 5-step sequence with / without CAD fixtures at 0 / 100 / 250 "
      "ms round trip");
  AddStudyOptions(*experiment_taskboard_cmd, experiment_taskboard);
  AddShardOption(*experiment_taskboard_cmd, experiment_taskboard);
  ExperimentOptions experiment_passivity;
  experiment_passivity.name = "passivity";
  auto* experiment_passivity_cmd = experiment_cmd->add_subcommand(
      "passivity",
      "Paper 001: a delayed leader-follower pushing into a wall, without passivity control, with "
      "TDPA and with TDPA-ER, at 0 / 100 / 250 ms round trip");
  experiment_passivity_cmd->add_option("--scenario", experiment_passivity.scenario,
                                       "scenario YAML (default: scenarios/passivity.yaml)");
  experiment_passivity_cmd->add_option("--set", experiment_passivity.set,
                                       "override a scenario value: key.path=value (repeatable)");
  experiment_passivity_cmd->add_option("--json", experiment_passivity.json,
                                       "also write the figures to this JSON file");
  experiment_passivity_cmd->add_option("--out", experiment_passivity.out,
                                       "folder for traces and plots (default out/passivity)");
  ExperimentRegistrationOptions experiment_registration;
  auto* experiment_registration_cmd = experiment_cmd->add_subcommand(
      "registration",
      "Static DLT vs LMS vs the Ceres windows (3x4, intrinsics) registering a stereo pair under "
      "focus drift");
  experiment_registration_cmd->add_option("--scenario", experiment_registration.scenario,
                                          "scenario YAML (default: scenarios/registration.yaml)");
  experiment_registration_cmd->add_option("--set", experiment_registration.overrides,
                                          "override a scenario value: key.path=value (repeatable)");
  experiment_registration_cmd->add_option("--json", experiment_registration.json,
                                          "also write the figures to this JSON file");
  CalibrateOptions calibrate;
  CLI::App* calibrate_cmd = AddCalibrateCommand(app, calibrate);
  MergeOptions merge;
  CLI::App* merge_cmd = AddMergeCommand(app, merge);
  DesignOptions design;
  CLI::App* design_cmd = AddDesignCommand(app, design);
  KeysOptions keys;
  auto* keys_cmd = app.add_subcommand(
      "keys", "List a study's scenario keys: type, range, value and meaning (from its schema)");
  keys_cmd
      ->add_option("STUDY", keys.study,
                   "cubesat, hydraulic, micron, passivity, registration, stereo (eval stereo's "
                   "matcher) or taskboard")
      ->check(CLI::IsMember(
          {"cubesat", "hydraulic", "micron", "passivity", "registration", "stereo", "taskboard"}));
  keys_cmd->add_option("--scenario", keys.scenario, "scenario YAML (default: the study's)");
  keys_cmd->add_option("--set", keys.set, "override a scenario value: key.path=value (repeatable)");
  keys_cmd->add_flag("--markdown", keys.markdown, "print a Markdown table (as in docs/)");
  CubesatRunOptions run;
  auto* run_cmd = app.add_subcommand(
      "run",
      "One closed-loop trial in simulated time, optionally recorded: the CubeSat (paper 000) or "
      "`run hydraulic` (paper 004; scenarios/hydraulic.yaml run.path / run.mode / "
      "run.participant) or `run taskboard` (paper 001; scenarios/taskboard.yaml run.*) or "
      "`run micron` (paper 003: a vein trial with the fixture from vision)");
  run_cmd->add_option("scenario", run.scenario,
                      "hydraulic, taskboard, micron, or a CubeSat scenario YAML (default: "
                      "scenarios/cubesat.yaml)");
  run_cmd->add_option("--scenario", run.study_scenario,
                      "run hydraulic / taskboard / micron: their scenario YAML (default: "
                      "scenarios/<study>.yaml)");
  run_cmd->add_flag("--display", run.display,
                    "run micron: show the microscope with the tip, the vein and 003's goal / null "
                    "circles (X display; vsfix live --display for the CubeSat)");
  run_cmd->add_option("--screenshot", run.screenshot, "run micron --display: PNG of the window");
  run_cmd->add_option("--set", run.set, "override a scenario value: key.path=value (repeatable)");
  run_cmd->add_option("--record", run.record, "write a v1 dataset into this (new or empty) folder");
  run_cmd
      ->add_option("--record-images", run.record_images,
                   "png (default, compact) or pgm (uncompressed netpbm: fast replay)")
      ->check(CLI::IsMember({"png", "pgm"}));
  run_cmd->add_option("--json", run.json, "also write the figures to this JSON file");
  run_cmd->add_option("--role", run.role, "run taskboard: this half over DDS, on the wall clock")
      ->check(CLI::IsMember({"leader", "follower"}));
  run_cmd->add_option("--domain", run.domain, "with --role: the DDS domain, 0-232 (default 0)");
  run_cmd->add_option("--duration", run.duration_s, "with --role: stop after this many seconds")
      ->check(CLI::NonNegativeNumber);
  CubesatLiveCommandOptions live;
  CLI::App* live_cmd = AddLiveCommand(app, live);
  EvalAprilTagOptions eval_apriltag;
  auto* eval_cmd = app.add_subcommand("eval", "Accuracy of a perception step against ground truth");
  eval_cmd->require_subcommand(1);
  auto* eval_apriltag_cmd = eval_cmd->add_subcommand(
      "apriltag", "AprilTag detection + pose vs ground truth, ours and ViSP's detector");
  eval_apriltag_cmd->add_option("DATASET", eval_apriltag.dataset,
                                "dataset folder (format v1; default: the ViSP AprilTag benchmark, "
                                "read in place)");
  eval_apriltag_cmd->add_option("--image", eval_apriltag.image,
                                "single-image mode: detect and locate the tags of this image");
  eval_apriltag_cmd->add_option("--fx", eval_apriltag.fx, "image mode: focal length x, px");
  eval_apriltag_cmd->add_option("--fy", eval_apriltag.fy, "image mode: focal length y, px");
  eval_apriltag_cmd->add_option("--cx", eval_apriltag.cx, "image mode: principal point x, px");
  eval_apriltag_cmd->add_option("--cy", eval_apriltag.cy, "image mode: principal point y, px");
  eval_apriltag_cmd->add_option("--tag-size", eval_apriltag.tag_size_m,
                                "image mode: tag size (black border edge), m");
  eval_apriltag_cmd->add_option("--family", eval_apriltag.family,
                                "image mode: AprilTag family (default tag36h11)");
  eval_apriltag_cmd->add_option("--json", eval_apriltag.json,
                                "also write the figures to this JSON file");
  EvalStereoOptions eval_stereo;
  auto* eval_stereo_cmd = eval_cmd->add_subcommand(
      "stereo", "SGBM disparity vs a ground-truth map (OpenCV's regression-test measures)");
  eval_stereo_cmd->add_option("LEFT", eval_stereo.left, "left rectified image")->required();
  eval_stereo_cmd->add_option("RIGHT", eval_stereo.right, "right rectified image")->required();
  eval_stereo_cmd->add_option("GT_DISP", eval_stereo.gt, "left ground-truth disparity image")
      ->required();
  eval_stereo_cmd
      ->add_option("--gt-scale", eval_stereo.gt_scale,
                   "ground-truth value per pixel of disparity (Middlebury 2003: 4)")
      ->check(CLI::PositiveNumber);
  eval_stereo_cmd->add_option("--gt-right", eval_stereo.gt_right,
                              "right ground truth for the occlusion mask (default: dispN.png next "
                              "to GT_DISP for RIGHT = imN.png, if present)");
  eval_stereo_cmd->add_option("--repeat", eval_stereo.repeat, "timed runs (median reported)")
      ->check(CLI::Range(1, 1000));
  eval_stereo_cmd->add_option("--set", eval_stereo.set,
                              "matcher override stereo.KEY=VALUE (e.g. stereo.post_filter=wls)");
  eval_stereo_cmd->add_option("--json", eval_stereo.json,
                              "also write the figures to this JSON file");

  ReplayOptions replay;
  auto* replay_cmd = app.add_subcommand(
      "replay", "Run a recorded dataset's perception and report it against its ground truth");
  replay_cmd
      ->add_option("DIR", replay.dataset,
                   "dataset folder (format v1) recorded by `vsfix run` or `vsfix experiment micron "
                   "--record`")
      ->required();
  replay_cmd->add_option(
      "--scenario", replay.scenario,
      "CubeSat: tuning of detector, tracker and fixtures (default: scenarios/cubesat.yaml); "
      "hydraulic: the fixture config (default: scenarios/hydraulic.yaml); taskboard: the fixture "
      "file and operator (default: scenarios/taskboard.yaml)");
  replay_cmd->add_option(
      "--set", replay.set,
      "CubeSat / hydraulic / taskboard: override a scenario value: key.path=value");
  replay_cmd->add_option("--out", replay.out,
                         "CubeSat: folder for frames.csv and wrench.csv (default out/replay)");
  replay_cmd->add_option("--json", replay.json, "also write the figures to this JSON file");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "vsfix: " << e.what() << " (see vsfix --help)\n";
    return kExitBadInput;
  }

  try {
    for (const std::string& d : merge.dirs) vsfix::core::ProtectInput(d);
    GuardPaths({info.dataset,
                validate.dataset,
                import.source,
                calibrate.dir,
                experiment.scenario,
                experiment_cubesat.scenario,
                experiment_hydraulic.scenario,
                experiment_passivity.scenario,
                experiment_taskboard.scenario,
                run.scenario,
                run.study_scenario,
                live.scenario,
                experiment_registration.scenario,
                LiveSourcePath(live.source),
                eval_apriltag.dataset,
                eval_apriltag.image,
                eval_stereo.left,
                eval_stereo.right,
                eval_stereo.gt,
                eval_stereo.gt_right,
                replay.dataset,
                replay.scenario,
                design.write_board ? std::string() : design.model},
               {info.json,
                validate.json,
                import.json,
                calibrate.json,
                experiment.json,
                experiment.out,
                experiment_cubesat.json,
                experiment_cubesat.out,
                experiment_hydraulic.json,
                experiment_hydraulic.out,
                experiment_passivity.json,
                experiment_passivity.out,
                experiment_taskboard.json,
                experiment_taskboard.out,
                run.json,
                live.json,
                live.screenshot,
                run.screenshot,
                calibrate.out,
                merge.json,
                merge.out,
                experiment_registration.json,
                eval_apriltag.json,
                eval_stereo.json,
                replay.json,
                replay.out,
                design.out,
                design.write_board ? design.model : std::string()},
               {import.out, experiment.record, run.record, live.record});
    if (*info_cmd) return RunInfo(info);
    if (*validate_cmd) return RunValidate(validate);
    if (*import_cmd) return RunImport(import);
    // The long simulated commands stop cleanly on Ctrl-C / SIGTERM: no new trials start, nothing
    // half-done is written, exit 130 (live installs its own handler: Ctrl-C is how it ends).
    std::optional<StopSignalScope> stop;
    if (*experiment_cmd || *run_cmd) {
      stop.emplace(std::initializer_list<int>{SIGINT, SIGTERM});
      vsfix::studies::SetTrialStopRequest([] { return StopRequested(); });
    }
    if (*experiment_micron_cmd) return RunExperimentMicron(experiment);
    if (*experiment_cubesat_cmd) return RunExperimentCubesat(experiment_cubesat);
    if (*experiment_hydraulic_cmd) return RunExperimentHydraulic(experiment_hydraulic);
    if (*experiment_passivity_cmd) return RunExperimentPassivity(experiment_passivity);
    if (*experiment_taskboard_cmd) return RunExperimentTaskboard(experiment_taskboard);
    if (*run_cmd) return RunRun(run);
    if (*keys_cmd) return RunKeys(keys);
    if (*calibrate_cmd) return RunCalibrate(calibrate);
    if (*merge_cmd) return RunMerge(merge);
    if (*design_cmd) return RunDesign(design);
    if (*live_cmd) return RunCubesatLiveCommand(live);
    if (*experiment_registration_cmd) return RunExperimentRegistration(experiment_registration);
    if (*eval_apriltag_cmd) return RunEvalAprilTag(eval_apriltag);
    if (*eval_stereo_cmd) return RunEvalStereo(eval_stereo);
    if (*replay_cmd) return RunReplay(replay);
  } catch (const vsfix::core::Interrupted& e) {
    std::cerr << "vsfix: " << e.what() << "\n";
    return kExitInterrupted;
  } catch (const vsfix::core::InputError& e) {
    std::cerr << "vsfix: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::filesystem::filesystem_error& e) {
    // The file system refused a path the user gave (no space, no permission, a name too long,
    // a loop of links): bad input with the path named, not a bug.
    std::cerr << "vsfix: " << (e.path1().empty() ? std::string() : e.path1().string() + ": ")
              << e.code().message() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "vsfix: internal error: " << e.what() << "\n";
    return kExitFailed;
  }
  std::cerr << "vsfix: a subcommand is required: info, validate, import, run, live, replay, eval "
               "or experiment (see vsfix --help)\n";
  return kExitBadInput;
}
