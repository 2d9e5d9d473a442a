// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <string>
#include <vector>

// The subcommands of the vsfix tool. main.cpp parses flags into these option structs and calls
// the matching Run* function; each returns the process exit code and throws core::InputError for
// bad input (main prints it as one line and exits with 2).

namespace vsfix::apps {

/// Exit codes shared by all subcommands.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;    ///< the command ran and found a failure (invalid dataset)
inline constexpr int kExitBadInput = 2;  ///< bad flags, missing paths, malformed files
inline constexpr int kExitInterrupted = 130;  ///< stopped by SIGINT / SIGTERM (128 + SIGINT)

struct InfoOptions {
  std::string
      dataset;  ///< a v1 dataset folder; empty = the ViSP AprilTag benchmark (embedded default)
  std::string json;  ///< write the figures here as JSON when non-empty
};
int RunInfo(const InfoOptions& options);

struct ValidateOptions {
  std::string dataset;
  bool shallow = false;  ///< check PNG headers only instead of decoding every image
  std::string json;
};
int RunValidate(const ValidateOptions& options);

struct ImportOptions {
  std::string source_kind;  ///< "visp-apriltag"
  std::string source;       ///< folder of the source data; empty = its default location
  std::string out;
  bool overwrite = false;
  std::string json;
};
int RunImport(const ImportOptions& options);

/// `vsfix experiment micron`: a study in simulation with its report, figures and plots.
struct ExperimentOptions {
  std::string name;              ///< "micron"
  std::string scenario;          ///< scenario YAML; empty = scenarios/<name>.yaml
  std::vector<std::string> set;  ///< key.path=value overrides
  int trials = 0;                ///< > 0 overrides the scenario's trial count
  std::string out;               ///< folder for CSV traces and PNG plots
  std::string json;
  std::string record;  ///< micron: record one vision vein trial as a v1 dataset here (if set)
  /// cubesat: the binary vs the quality arbitration rule under degraded vision instead of 000's
  /// protocol (studies/cubesat/arbitration.h).
  bool compare_arbitration = false;
  /// taskboard: "i/n" runs only every n-th trial from the i-th and writes them to `out` as a shard
  /// for `vsfix merge` (experiment_shard.h).
  std::string shard;
};
int RunExperimentMicron(const ExperimentOptions& options);

/// `vsfix experiment cubesat`: paper 000's protocol (conditions x perturbations x trials).
int RunExperimentCubesat(const ExperimentOptions& options);
/// `vsfix experiment cubesat --compare-arbitration`: binary vs quality rule x vision faults x
/// +-5 mm (issue 14 item 7).
int RunArbitrationComparison(const ExperimentOptions& options);

/// `vsfix experiment hydraulic`: paper 004's paths x force modes x participants.
int RunExperimentHydraulic(const ExperimentOptions& options);

/// `vsfix experiment taskboard`: paper 001's 5-step sequence with / without fixtures x delays.
int RunExperimentTaskboard(const ExperimentOptions& options);

/// `vsfix experiment passivity`: paper 001's teleoperator in contact under delay, none / TDPA /
/// TDPA-ER.
int RunExperimentPassivity(const ExperimentOptions& options);

/// `vsfix run [SCENARIO]`: one closed-loop CubeSat trial on the dataflow graph.
struct CubesatRunOptions {
  std::string scenario;               ///< scenario YAML; empty = scenarios/cubesat.yaml
  std::string study_scenario;         ///< run hydraulic / taskboard: their YAML (--scenario)
  std::vector<std::string> set;       ///< key.path=value overrides
  std::string record;                 ///< write a v1 dataset here when non-empty
  std::string record_images = "png";  ///< png | pgm (uncompressed netpbm, for fast replay)
  std::string json;
  bool display = false;    ///< run micron: the microscope's display (vsfix live --display: CubeSat)
  std::string screenshot;  ///< run micron --display: the window at the end, as a PNG
  /// run taskboard: "leader" or "follower" runs that half of the trial on the wall clock, the
  /// other half in another process over DDS (studies/taskboard/split.h); empty = simulated time.
  std::string role;
  int domain = 0;           ///< with role: the DDS domain both halves join
  double duration_s = 0.0;  ///< with role: stop after this many wall seconds (0 = the trial)
};
int RunCubesatRun(const CubesatRunOptions& options);
/// `vsfix run taskboard --role leader|follower`.
int RunTaskboardSplitCommand(const CubesatRunOptions& options);

/// `vsfix live [SCENARIO]`: the same graph on the wall clock (core::LiveScheduler), a status line
/// on stderr, a summary of rates and timing at the end (SIGINT ends it cleanly).
struct CubesatLiveCommandOptions {
  std::string scenario;
  std::vector<std::string> set;
  std::string record;                 ///< write a v1 dataset here when non-empty
  std::string record_images = "png";  ///< png | pgm
  /// `[dataset:]DIR`: a recorded CubeSat dataset played as the camera and robot-state source at
  /// its recorded rate (no simulator); `video:FILE`, `images:PATTERN`, `v4l2:DEVICE`: that camera
  /// in place of the simulator's renderer (perception::ParseCameraSourceSpec); empty = the
  /// simulated plant and camera.
  std::string source;
  double fps = 0.0;         ///< a video or image sequence: its delivery rate (0 = its own)
  bool display = false;     ///< the live display (a window on the X display)
  std::string screenshot;   ///< with display: the window's last frame as a PNG at the end
  double duration_s = 0.0;  ///< > 0 bounds the run (wall seconds); 0 = until the trial ends
  std::string json;
  /// vision | controller: this process runs that half of the graph, the other half another
  /// process, over DDS (studies/cubesat/split.h); empty = the whole graph here.
  std::string role;
  int domain = 0;  ///< the DDS domain of the two halves
};
/// `vsfix live --role ...` (RunCubesatLiveCommand dispatches to it).
int RunCubesatSplitCommand(const CubesatLiveCommandOptions& options);
int RunCubesatLiveCommand(const CubesatLiveCommandOptions& options);
/// The file, folder or device a `live --source` names (for the input-path guard).
std::string LiveSourcePath(const std::string& source);

/// The CubeSat replay (dispatched to by `vsfix replay`): perception, time sync and fixture
/// evaluation over a recorded dataset.
struct CubesatReplayOptions {
  std::string dataset;
  std::string scenario;  ///< tuning (detector, tracker, fixtures); empty = default
  std::vector<std::string> set;
  std::string out;  ///< frames.csv and wrench.csv; empty = out/replay
  std::string json;
};
int RunCubesatReplay(const CubesatReplayOptions& options);

struct ExperimentRegistrationOptions {
  std::string scenario;                ///< scenario YAML; empty = scenarios/registration.yaml
  std::vector<std::string> overrides;  ///< `key=value` from --set (Config::ApplyOverrides)
  std::string json;
};
/// `vsfix experiment registration`: static DLT vs LMS vs the Ceres windows under focus drift.
int RunExperimentRegistration(const ExperimentRegistrationOptions& options);

/// `vsfix calibrate intrinsics|hand-eye DIR`: rig calibration from chessboard images;
/// `vsfix calibrate micron`: the microscope's stereo DLT pair from the calibration motion.
struct CalibrateOptions {
  std::string kind;              ///< "intrinsics", "hand-eye" or "micron"
  std::string dir;               ///< intrinsics, hand-eye: the images
  std::string scenario;          ///< micron: scenarios/micron.yaml when empty
  std::vector<std::string> set;  ///< micron: key.path=value overrides
  /// intrinsics: "chessboard" or "apriltag" (a grid of tag36h11 tags: cols x rows tags of
  /// square_m, gap_m apart, ids from first_id; perception::AprilTagGrid)
  std::string target = "chessboard";
  int cols = 9, rows = 6;  ///< inner corners (a folder's chessboard-data.txt overrides) or tags
  double square_m = 0.025;
  double gap_m = 0.01;
  int first_id = 0;
  std::string json;
  std::string out;  ///< the calibration file (registration/calibration_file.h) when non-empty
};
int RunCalibrate(const CalibrateOptions& options);
/// `vsfix calibrate micron` (apps/calibrate_micron.cpp).
int RunCalibrateMicron(const CalibrateOptions& options);

/// `vsfix merge DIR...`: the shards of one experiment (`experiment taskboard --shard i/n --out
/// DIR`) read back and reported as the unsharded run reports.
struct MergeOptions {
  std::vector<std::string> dirs;
  std::string out;  ///< folder for traces and plots (default out/<experiment>)
  std::string json;
};
int RunMerge(const MergeOptions& options);

/// `vsfix design MODEL.step`: fixture proposals from a STEP assembly (cad/), picked into a
/// fixture file.
struct DesignOptions {
  std::string model;         ///< the STEP file
  bool write_board = false;  ///< first write the project's task board to `model`
  std::string picks;         ///< "0,2+3,4": steps of proposal ids
  std::string out;           ///< fixture file (JSON) for the picked steps
  double finger_thickness_m = 0.02, clearance_m = 0.01, c_n = 4.0, door_open_rad = 1.0;
  double wall_stiffness_n_per_m = 5000.0;
  bool no_walls = false;  ///< write the steps without the guard (ProposeWalls)
};
int RunDesign(const DesignOptions& options);

/// `vsfix eval apriltag`: our AprilTag detection and pose (perception/apriltag.h) against ground
/// truth, with ViSP's detector run on the same images. Dataset mode (default): every frame of a v1
/// dataset (or, with `dataset` empty, the ViSP benchmark read in place) whose ground truth has tag
/// poses in the first camera's frame; objects named `<family>/<id>` with params size_m (and id).
/// Returns kExitFailed when a ground-truth tag is not found by ours. Image mode (`image` set):
/// detects and locates the tags of one image with the given intrinsics, tag size and family.
struct EvalAprilTagOptions {
  std::string dataset;  ///< a v1 dataset folder; empty = the ViSP AprilTag benchmark
  std::string image;    ///< single-image mode when non-empty
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  ///< image mode: pinhole intrinsics, px
  double tag_size_m = 0.0;                        ///< image mode: tag border edge, m
  std::string family = "tag36h11";                ///< image mode: AprilTag family
  std::string json;
};
int RunEvalAprilTag(const EvalAprilTagOptions& options);

struct EvalStereoOptions {
  std::string left;              ///< left rectified image (Middlebury im2.png)
  std::string right;             ///< right rectified image (im6.png)
  std::string gt;                ///< left ground-truth disparity image (disp2.png), 0 = unknown
  std::string gt_right;          ///< right ground truth for the occlusion mask; empty = look for it
  double gt_scale = 4.0;         ///< ground-truth pixel value per pixel of disparity
  int repeat = 3;                ///< runs timed; seconds_per_frame is their median
  std::vector<std::string> set;  ///< `stereo.key=value` overrides of StereoMatcherConfig
  std::string json;
};
int RunEvalStereo(const EvalStereoOptions& options);

/// `vsfix keys [STUDY]`: every key of a study's scenario file with its type, range, value (the
/// scenario's, after --set) and meaning, from the study's schema (core/schema.h).
struct KeysOptions {
  std::string study = "cubesat";
  std::string scenario;  ///< empty = the study's scenarios/*.yaml
  std::vector<std::string> set;
  bool markdown = false;  ///< a Markdown table (docs/scenario-keys.md is this output)
};
int RunKeys(const KeysOptions& options);

/// `vsfix replay DIR`: runs the perception of a recorded dataset's scenario on its frames and
/// reports it against the dataset's ground truth. Dispatches on dataset.yaml's `scenario`.
struct ReplayOptions {
  std::string dataset;
  std::string scenario;  ///< CubeSat: tuning of detector, tracker, fixtures; empty = default
  std::vector<std::string> set;  ///< CubeSat: key.path=value overrides of that scenario
  std::string out;               ///< CubeSat: folder for frames.csv and wrench.csv
  std::string json;
};
int RunReplay(const ReplayOptions& options);
/// The micron scenario (studies/micron/replay.h, printed): vein, tip and registration accuracy.
int RunReplayMicron(const ReplayOptions& options);
/// The hydraulic scenario (studies/hydraulic/study.h ReplayHydraulic, printed): the recorded
/// master and slave through the trial's fixture; `scenario` / `set` give the fixture config.
int RunReplayHydraulic(const ReplayOptions& options);
/// `vsfix run hydraulic`: one trial of scenarios/hydraulic.yaml (`run.*`), optionally recorded.
int RunHydraulicRun(const CubesatRunOptions& options);
/// `vsfix run [hydraulic | taskboard | CUBESAT.yaml]`: dispatches on the argument (apps/run.cpp).
int RunRun(const CubesatRunOptions& options);
/// The taskboard scenario (studies/taskboard ReplayTaskboard, printed): the board's pose from the
/// recorded image, the fixture sequence on the recorded motion; `scenario` / `set` as the study's.
int RunReplayTaskboard(const ReplayOptions& options);
/// `vsfix run taskboard`: one trial of scenarios/taskboard.yaml (`run.*`), optionally recorded.
int RunTaskboardRun(const CubesatRunOptions& options);
/// `vsfix run micron`: one vein trial with the fixture from vision (apps/micron_run.cpp).
int RunMicronRun(const CubesatRunOptions& options);

}  // namespace vsfix::apps
