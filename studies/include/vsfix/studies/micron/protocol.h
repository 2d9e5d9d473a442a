// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The Micron study of paper 003 section IV (Table I) in simulation: the tasks (hold still, circle,
// move-and-hold, vein; and the vein task again with the fixture from vision, "vein_vision", beside
// the same fixture from ground truth, "vein_gt") x the four conditions x trials, each trial the
// closed-loop graph of studies::RunMicronTrial; the vision trials take their fixture from the
// vision nodes, with cameras registered from a calibration motion per operator (seed). The command
// line prints the result beside the paper.

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vsfix/core/config.h"
#include "vsfix/core/schema.h"
#include "vsfix/registration/bspline_fit.h"
#include "vsfix/sim/micron_experiment.h"
#include "vsfix/sim/stereo_microscope.h"
#include "vsfix/studies/micron/graph.h"
#include "vsfix/studies/micron/vision.h"

namespace vsfix::studies {

/// Every parameter of the study (scenarios/micron.yaml).
struct MicronStudyConfig {
  int trials = 7;
  std::uint64_t seed = 1;
  int threads = 2;
  sim::MicronTrialConfig trial;  ///< trial.control is made from the four below by Finalize()
  /// How the operators differ: trial i's operator is MicronTrialFor(*this, i).op.
  sim::MicronOperatorVariability participants;
  fixtures::TremorFilterConfig shelving{fixtures::TremorFilterKind::kShelving, 2.0, 0.2};
  fixtures::TremorFilterConfig fixture_filter;  ///< F_T of eq. (4)/(5), soft and hard alike
  double soft_lambda = 0.2;                     ///< 003: soft fixtures, lambda = 1/5
  double hard_lambda = 0.0;                     ///< 003: hard fixtures
  sim::MicronTaskConfig tasks;
  int vein_samples = 40;
  double vein_sample_noise_m = 20e-6;
  registration::BSplineFitConfig vein_fit{3, 12, 1e-3};
  // The vein task again with the fixture from the vision path (task "vein_vision").
  bool vision = true;
  int vision_trials = 0;  // 0 = trials
  // Unaided and shelving do not use the fixture; false runs vein_vision for soft and hard only.
  bool vision_all_conditions = true;
  MicronVisionConfig vision_config;
  /// The simulated stereo microscope (its sphere is tasks.sphere_diameter_m's, set by Finalize).
  sim::StereoMicroscopeConfig microscope;

  /// The keys of scenarios/micron.yaml (core/schema.h).
  template <class Archive>
  void Serialize(Archive& a) {
    a.Field("trials", trials, core::In(1, 1000), "per task and condition (003: seven)");
    a.Field("seed", seed, core::NonNegative(), "trial i of every task and condition: seed + i");
    a.Field("threads", threads, core::In(1, 64), "worker threads (results do not depend on it)");
    a.Section("tool", [&](auto& c) {
      auto& t = trial.tool;
      c.Field("rate_hz", t.rate_hz, core::Positive(), "sensing and control rate (Hz)");
      c.Field("range_m", t.range_m, core::Positive(), "tip travel relative to the handle (m)");
      c.Field("sensor_noise_m", t.sensor_noise_m, core::NonNegative(),
              "position sensor noise per axis, white (m)");
      c.Field("latency_s", t.latency_s, core::In(0.0, 0.1), "position-controller latency (s)");
      c.Field("actuator_time_constant_s", t.actuator_time_constant_s, core::Positive(),
              "first-order actuator lag (s)");
      c.Field("feedforward", t.feedforward, "Kalman velocity feedforward (003 II-C)");
      c.Field("kalman_jerk_psd", t.kalman.jerk_psd, core::Positive(),
              "jerk PSD of the Kalman model (m^2/s^5)");
    });
    a.Section("operator", [&](auto& c) {
      auto& o = trial.op;
      c.Field("tremor_rms_m", o.tremor_rms_m, core::NonNegative(), "tremor per axis (m RMS)");
      c.Field("tremor_low_hz", o.tremor_low_hz, core::Positive(), "tremor band low edge (Hz)");
      c.Field("tremor_high_hz", o.tremor_high_hz, core::Positive(), "tremor band high edge (Hz)");
      c.Field("tremor_rolloff_hz", o.tremor_rolloff_hz, core::Positive(),
              "limb low-pass above the tremor band (Hz)");
      c.Field("drift_velocity_rms_m_per_s", o.drift_velocity_rms_m_per_s, core::NonNegative(),
              "slow drift of the gross hand position (m/s RMS)");
      c.Field("drift_time_constant_s", o.drift_time_constant_s, core::Positive(),
              "correlation time of the drift (s)");
      c.Field("visual_rate_hz", o.visual_rate_hz, core::Positive(), "camera / display rate (Hz)");
      c.Field("visual_delay_s", o.visual_delay_s, core::NonNegative(),
              "visuomotor reaction time (s)");
      c.Field("visual_gain_per_s", o.visual_gain_per_s, core::NonNegative(),
              "correction rate of a seen error (1/s)");
      c.Field("lateral_perception_noise_m", o.lateral_perception_noise_m, core::NonNegative(),
              "what one resolves in x-y through the microscope (m)");
      c.Field("depth_perception_noise_m", o.depth_perception_noise_m, core::NonNegative(),
              "depth judged through the microscope (m)");
      c.Field("aim_error_m", o.aim_error_m, core::NonNegative(),
              "first aim off by this per axis (m)");
    });
    a.Section("participants", [&](auto& c) { participants.Serialize(c); });
    a.Section("control", [&](auto& c) {
      c.Section("shelving", [&](auto& f) { shelving.Serialize(f); });
      c.Section("fixture_filter", [&](auto& f) { fixture_filter.Serialize(f); });
      c.Field("soft_lambda", soft_lambda, core::In(0.0, 1.0), "soft fixtures (003: 1/5)");
      c.Field("hard_lambda", hard_lambda, core::In(0.0, 1.0), "hard fixtures (003: 0)");
    });
    a.Section("tasks", [&](auto& c) {
      c.Field("standoff_m", tasks.standoff_m, core::Positive(), "tip above the surface (m)");
      c.Field("hold_still_s", tasks.hold_still_s, core::Positive(), "hold-still duration (s)");
      c.Field("circle_diameter_m", tasks.circle_diameter_m, core::Positive(), "(m)");
      c.Field("circle_turns", tasks.circle_turns, core::In(1, 100), "turns traced");
      c.Field("circle_speed_m_per_s", tasks.circle_speed_m_per_s, core::Positive(), "(m/s)");
      c.Field("square_side_m", tasks.square_side_m, core::Positive(), "move-and-hold square (m)");
      c.Field("wall_height_m", tasks.wall_height_m, core::Positive(), "box walls (m)");
      c.Field("reach_s", tasks.reach_s, core::Positive(), "time to reach a corner (s)");
      c.Field("corner_hold_s", tasks.corner_hold_s, core::Positive(), "hold at a corner (s)");
      c.Field("sphere_diameter_m", tasks.sphere_diameter_m, core::Positive(), "eye phantom (m)");
      c.Field("vein_length_m", tasks.vein_length_m, core::Positive(), "(m)");
      c.Field("vein_speed_m_per_s", tasks.vein_speed_m_per_s, core::Positive(), "(m/s)");
    });
    a.Section("vein_fixture", [&](auto& c) {
      c.Field("samples", vein_samples, core::In(1, 100000),
              "noisy samples of the true vein the B-spline is fitted to (>= control_points)");
      c.Field("sample_noise_m", vein_sample_noise_m, core::NonNegative(), "(m)");
      c.Field("control_points", vein_fit.control_points, core::In(2, 1000), "of the B-spline");
      c.Field("smoothness", vein_fit.smoothness, core::NonNegative(), "second-difference penalty");
    });
    a.Section("stereo_microscope", [&](auto& c) {
      c.Field("distortion", microscope.distortion, core::In(-10.0, 10.0),
              "lens k1 k2 p1 p2 k3 of both cameras (OpenCV's model on each camera's normalised "
              "coordinates; all 0: pinhole): the renderer draws through it, the recording declares "
              "it, the trackers undistort each image");
      c.Field("noise_sigma", microscope.noise_sigma, core::In(0.0, 64.0),
              "sensor noise per channel (8-bit grey levels)");
    });
    a.Section("vision", [&](auto& c) {
      c.Field("enabled", vision, "run task vein_vision (the fixture from the stereo microscope)");
      c.Field("camera_rate_hz", vision_config.camera_rate_hz, core::Positive(),
              "video rate: tip tracking (Hz)");
      c.Field("vein_rate_hz", vision_config.vein_rate_hz, core::Positive(),
              "vein depth + spline rate (Hz, <= camera_rate_hz; 003: >= 2)");
      c.Field("vein_latency_s", vision_config.vein_latency_s, core::NonNegative(),
              "frame exposure -> new fixture in force (s)");
      c.Field("trials", vision_trials, core::In(0, 1000), "per condition; 0 = `trials`");
      c.Field("all_conditions", vision_all_conditions,
              "also unaided and shelving (no fixture in their loop)");
      c.Field("record_duration_s", vision_config.record_duration_s, core::NonNegative(),
              "--record: frames after this trial time are not recorded (0 = all)");
      [[maybe_unused]] static constexpr std::initializer_list<core::Choice<MicronRegistration>>
          kMethods = {{"static", MicronRegistration::kStatic},
                      {"lms", MicronRegistration::kLms},
                      {"ceres", MicronRegistration::kCeres},
                      {"intrinsics", MicronRegistration::kIntrinsics}};
      auto& v = vision_config;
      c.Field("registration", v.registration, kMethods,
              "cameras after the calibration: static DLT, LMS (003 eq. 1), the Ceres window of "
              "the 3x4 matrix, or the Ceres window of the intrinsics (extrinsics fixed)");
      c.Field("calibration", v.calibration,
              "calibration file with the microscope's stereo DLT pair (vsfix calibrate micron "
              "--out): the sessions start from it, no calibration motion (empty: the motion)");
      c.Field("calibration_s", v.calibration_s, core::AboveUpTo(0.0, 600.0),
              "calibration motion filmed before each session (s)");
      c.Field("calibration_centre_m", v.calibration_centre_m, core::Finite(),
              "centre of the calibration motion's box (m, W)");
      c.Field("calibration_half_extent_m", v.calibration_half_extent_m, core::Positive(),
              "half size of that box per axis (m; 3D: the DLT needs depth)");
      c.Field("calibration_min_spread", v.dlt.min_spread_ratio, core::AboveUpTo(0.0, 1.0),
              "least / largest singular value of the calibration's points, else refused");
      c.Field("lms_eta", v.lms_eta, core::AboveUpTo(0.0, 1.0),
              "LMS step in the calibration's normalised units");
      c.Field("registration_latency_s", v.registration_latency_s, core::AboveUpTo(0.0, 1.0),
              "tracked frame -> updated cameras in force (s)");
      c.Field("intrinsics_estimate_rates", v.intrinsics.estimate_rates,
              "registration intrinsics: f, cx, cy linear in time over its window");
      c.Field("intrinsics_window_length", v.intrinsics.window_length, core::In(10, 1000000),
              "registration intrinsics: samples kept (>= its 10 before the first solve)");
    });
  }

  /// Checks the ranges, hands the filters and lambdas to trial.control and the rates to the
  /// filters, and checks every part. Throws core::InputError naming the field.
  void Finalize();
};

/// The trial config of the study's trial `trial`: the operator drawn for it
/// (sim::DrawMicronOperator with the study's seed and participants).
sim::MicronTrialConfig MicronTrialFor(const MicronStudyConfig& config, int trial);

/// scenarios/micron.yaml (or `path`) with `overrides` (--set) applied: any schema key may be set.
MicronStudyConfig LoadMicronStudyFile(const std::string& path,
                                      const std::vector<std::string>& overrides);

/// 003 Table I: mean of the 3D max error over seven trials (um) per task, in the order unaided,
/// shelving, soft, hard (vein_gt and vein_vision are compared with the vein row).
const std::map<std::string, std::array<double, 4>>& MicronPaperMaxUm();

/// One trial of the study: indices into MicronStudy::tasks and sim::kMicronConditions.
struct MicronJob {
  std::size_t task = 0;
  std::size_t condition = 0;
  int trial = 0;  ///< the operator: seed = config seed + trial, the same in every condition
};

/// Every trial of the study, run.
struct MicronStudy {
  MicronStudyConfig config;
  std::vector<sim::MicronTask> tasks;
  std::vector<MicronJob> jobs;
  std::vector<sim::MicronTrialResult> results;    ///< by job
  std::vector<char> ran;                          ///< by job: run here (a shard runs some)
  std::vector<MicronVisionStats> job_vision;      ///< by job (vein_vision jobs)
  std::array<MicronVisionStats, 4> vision_stats;  ///< vein_vision trials, by condition
  int vision_trials = 0;
  /// The registration's calibration of each vision trial's session (by trial index).
  std::vector<MicronCalibration> calibrations;
  std::vector<char> calibrated_sessions;  ///< by session: calibrated here (a shard's some)
  /// vision.calibration's cameras, when the scenario names a file (every session's).
  std::optional<MicronCalibration> file_calibration;
  double wall_time_s = 0.0;
  double fit_rms_m = 0.0;  ///< vein fixture (fitted to noisy samples) vs the true vein
  double fit_max_m = 0.0;
  double reference_max_m = 0.0;  ///< reference spline of vein_gt / vein_vision vs the true vein
  // What a recording of a vision trial needs (set when vision or `with_scope`).
  std::unique_ptr<sim::StereoMicroscope> scope;
  std::vector<Eigen::Vector3d> vein_truth;            ///< dense true vein (m, W)
  std::optional<fixtures::BSplineCurve> truth_curve;  ///< the true vein raised by the standoff
};

/// Runs the study (progress on stderr). `with_scope` builds the stereo microscope even when the
/// vision task is off (for RecordMicronVeinTrial). With `shards` > 1, runs only the jobs j with
/// j % shards == shard (and the calibrations of their sessions); study.ran says which.
MicronStudy RunMicronStudy(const MicronStudyConfig& config, bool with_scope = false, int shard = 0,
                           int shards = 1);
/// The study without its trials: tasks, jobs, the microscope (with `with_scope` or vision), the
/// true vein and the reference spline (no calibrations or results).
MicronStudy PrepareMicronStudy(const MicronStudyConfig& config, bool with_scope = false);
/// study.vision_stats from study.job_vision, merged in job order (a run's, or a merge's).
void MergeMicronVisionStats(MicronStudy& study);

/// 003 Table I's four tasks. vein_gt and vein_vision are scored against the true vein, not their
/// own fixture, so they are not rows of 003's table (they are printed beside the vein row's
/// figure).
inline constexpr std::array<std::string_view, 4> kMicronPaperTasks = {"hold_still", "circle",
                                                                      "move_hold", "vein"};
bool IsMicronPaperTask(std::string_view task);

/// 003's comparisons in one of its four tasks, over the trials' max 3D errors: each condition's
/// mean over hard's (unaided, shelving, soft), ours and 003 Table I's, and the two-tailed p of hard
/// against unaided and against shelving (003: p < 0.05 in every task, "a two-tailed t-test"):
/// Welch's unpaired test and the paired test over the trials (trial i is one operator in every
/// condition).
struct MicronComparison {
  std::string task;
  std::array<double, 3> ratio_to_hard{};
  std::array<double, 3> paper_ratio_to_hard{};
  double p_hard_vs_unaided = 0.0;   ///< Welch
  double p_hard_vs_shelving = 0.0;  ///< Welch
  double paired_p_hard_vs_unaided = 0.0;
  double paired_p_hard_vs_shelving = 0.0;
};
/// The comparisons of the paper's four tasks (hold_still, circle, move_hold, vein).
std::vector<MicronComparison> CompareMicronConditions(const MicronStudy& study);

/// One vein-tracing trial (hard fixture, trial 0) with the vision fixture, recorded as a v1
/// dataset in `dir`: stereo frames, the true tip ("tip") and the true vein ("vein") as ground
/// truth. Needs study.scope. Throws core::InputError for a folder it cannot write.
struct MicronRecording {
  std::size_t frames = 0;
  double max_3d_m = 0.0;
  double wall_time_s = 0.0;
};
MicronRecording RecordMicronVeinTrial(const MicronStudy& study, const std::string& dir);

/// One vein-tracing trial (trial 0's operator) with the fixture from vision, scored against the
/// true vein raised by the standoff: `vsfix run micron`. Calibrates the cameras first when the
/// study has no calibration. Needs study.scope.
struct MicronVeinTrialOptions {
  sim::MicronCondition condition = sim::MicronCondition::kHard;
  std::string record_dir;  ///< record it (as RecordMicronVeinTrial) when set
  std::function<void(const MicronDisplayFrame&)> on_frame;  ///< the display's frames
  double display_pace = 0.0;                                ///< see MicronVisionInput::display_pace
};
struct MicronVeinTrial {
  sim::MicronTrialResult result;
  MicronVisionStats vision;
  double calibration_truth_rms_px = 0.0;  ///< MicronCalibration::truth_rms_px of its cameras
  std::size_t frames_recorded = 0;
  double wall_time_s = 0.0;
};
MicronVeinTrial RunMicronVeinTrial(const MicronStudy& study, const MicronVeinTrialOptions& options);

/// Points of a task's fixture geometry in the x-y plane (columns part, x_m, y_m), for the plots.
std::vector<std::vector<double>> MicronTargetPolyline(const sim::MicronTask& task);

}  // namespace vsfix::studies
