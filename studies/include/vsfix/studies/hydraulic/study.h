// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The hydraulic telemanipulator study of paper 004 (section 4): a simulated operator traces each
// maintenance path with a 3-DOF haptic master in coordinated mode (P_sd = P_s0 + k_s (P_m - P_m0),
// eq. 5 about the home pose) while the master renders the path fixture (vf), the augmented
// fixture (avf) or the fixture with the conventional slave position-referenced force; the 4-DOF
// hydraulic arm follows through the closed-form IK. One trial is a graph at the control rate:
//
//   operator -> master -> coordinator (IK) -> arm -> fixture -> monitor
//   master.implement -> operator (one tick later), fixture.force -> master, operator (one tick)
//
// Metrics as 004 reports them: mean and max radial error at the master implement (to the path,
// eq. 8) and at the slave end-effector (to the command, eq. 6), completion time, and the largest
// per-tick change of the master force (004 Fig. 11: the forces are continuous).

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "vsfix/core/schema.h"
#include "vsfix/datasets/dataset.h"
#include "vsfix/fixtures/augmented_fixture.h"
#include "vsfix/sim/hydraulic_arm.h"
#include "vsfix/sim/path_operator.h"
#include "vsfix/sim/teleop_operator.h"

namespace vsfix::datasets {
class DatasetWriter;
}

namespace vsfix::studies {

inline constexpr fixtures::MaintenancePath kMaintenancePaths[] = {
    fixtures::MaintenancePath::kLine, fixtures::MaintenancePath::kHorizontalCircle,
    fixtures::MaintenancePath::kSquare, fixtures::MaintenancePath::kVerticalCircle};
inline constexpr fixtures::AugmentedMode kAugmentedModes[] = {
    fixtures::AugmentedMode::kVf, fixtures::AugmentedMode::kAvf,
    fixtures::AugmentedMode::kConventional};

/// scenarios/hydraulic.yaml.
struct HydraulicScenario {
  int trials = 5;  ///< simulated participants, each in every path x mode
  std::uint64_t seed = 1;
  int threads = 2;
  double rate_hz = 1000.0;  ///< master, fixture and joint control
  double scale = 2.0;       ///< k_s of eq. (5)
  /// The slave's home (m, base frame): the master's origin maps here; inside the arm's task box.
  Eigen::Vector3d slave_home_m = Eigen::Vector3d(0.95, 0.10, 0.60);
  /// Master-side path sizes (m): the line's length, the circles' diameters, the square's side.
  double line_m = 0.08;
  double circle_m = 0.075;
  double square_m = 0.05;
  /// The master (a PHANToM Desktop-like device: 160 x 120 x 120 mm, 7.9 N peak), translations
  /// only, as the shared HapticDevice (mass with the hand's, damping).
  double device_mass_kg = 0.3;
  double device_damping_n_s_per_m = 1.0;
  double device_max_force_n = 7.9;
  /// Its workspace (m): a box about the master's origin, bounded by mechanical stops (a stiff,
  /// damped wall; the motors' force limit does not apply to them).
  Eigen::Vector3d device_workspace_m = Eigen::Vector3d(0.16, 0.12, 0.12);
  double device_stop_stiffness_n_per_m = 5000.0;
  double device_stop_damping_n_s_per_m = 20.0;
  sim::HydraulicArmConfig arm;
  sim::PathOperatorConfig op;
  /// Between-person spread: each participant's speed and yield force are the configured ones
  /// times exp(N(0, spread^2)).
  double participant_spread = 0.2;
  fixtures::AugmentedFixtureConfig fixture;
  double max_duration_s = 120.0;  ///< a trial that has not ended by then is cut (and counted)
  int trace_every_ticks = 20;     ///< decimation of the traces for the plots
  /// 004 section 3.1's preliminary study: the horizontal circle with the fixture alone at these
  /// operator speeds (master m/s), error against speed.
  Eigen::Vector4d speed_study_m_per_s = Eigen::Vector4d(0.008, 0.011, 0.018, 0.027);
  /// `vsfix run hydraulic`: the one trial it runs (and records).
  fixtures::MaintenancePath run_path = fixtures::MaintenancePath::kHorizontalCircle;
  fixtures::AugmentedMode run_mode = fixtures::AugmentedMode::kAvf;
  int run_participant = 0;

  template <class Archive>
  void Serialize(Archive& a) {
    a.Field("trials", trials, core::In(1, 1000), "simulated participants");
    a.Field("seed", seed, core::NonNegative(), "participant i's draws are seeded from (seed, i)");
    a.Field("threads", threads, core::In(1, 64), "worker threads (results do not depend on it)");
    a.Field("rate_hz", rate_hz, core::In(100.0, 20000.0), "control rate (Hz)");
    a.Field("scale", scale, core::AboveUpTo(0.0, 100.0), "k_s: slave motion per master motion");
    a.Field("slave_home_m", slave_home_m, core::Finite(), "where the master's origin maps (m)");
    a.Section("paths", [&](auto& s) {
      s.Field("line_m", line_m, core::AboveUpTo(0.0, 0.16), "line length, master (m)");
      s.Field("circle_m", circle_m, core::AboveUpTo(0.0, 0.12), "circle diameters, master (m)");
      s.Field("square_m", square_m, core::AboveUpTo(0.0, 0.12), "square side, master (m)");
    });
    a.Section("master", [&](auto& s) {
      s.Field("mass_kg", device_mass_kg, core::Positive(), "device + hand mass (kg)");
      s.Field("damping_n_s_per_m", device_damping_n_s_per_m, core::NonNegative(),
              "device viscous friction (N s/m)");
      s.Field("max_force_n", device_max_force_n, core::Positive(), "force saturation (N)");
      s.Field("workspace_m", device_workspace_m, core::AboveUpTo(0.0, 2.0),
              "workspace box about the origin, x y z (m; the paths must fit in it)");
      s.Field("stop_stiffness_n_per_m", device_stop_stiffness_n_per_m, core::Positive(),
              "the workspace's mechanical stops (N/m)");
      s.Field("stop_damping_n_s_per_m", device_stop_damping_n_s_per_m, core::NonNegative(),
              "their damping while moving outward (N s/m)");
    });
    a.Section("arm", [&](auto& s) { arm.Serialize(s); });
    a.Section("operator", [&](auto& s) {
      op.Serialize(s);
      s.Field("participant_spread", participant_spread, core::In(0.0, 1.0),
              "between-person log-sd of speed and yield force");
    });
    a.Section("fixture", [&](auto& s) { fixture.Serialize(s); });
    a.Field("max_duration_s", max_duration_s, core::AboveUpTo(0.0, 3600.0), "trial cut-off (s)");
    a.Field("trace_every_ticks", trace_every_ticks, core::In(1, 100000), "trace decimation");
    a.Field("speed_study_m_per_s", speed_study_m_per_s, core::Positive(),
            "operator speeds of the preliminary study (m/s, master)");
    a.Section("run", [&](auto& r) {
      [[maybe_unused]] static constexpr std::initializer_list<
          core::Choice<fixtures::MaintenancePath>>
          kPaths = {{"line", fixtures::MaintenancePath::kLine},
                    {"horizontal_circle", fixtures::MaintenancePath::kHorizontalCircle},
                    {"square", fixtures::MaintenancePath::kSquare},
                    {"vertical_circle", fixtures::MaintenancePath::kVerticalCircle}};
      [[maybe_unused]] static constexpr std::initializer_list<core::Choice<fixtures::AugmentedMode>>
          kModes = {{"vf", fixtures::AugmentedMode::kVf},
                    {"avf", fixtures::AugmentedMode::kAvf},
                    {"conventional", fixtures::AugmentedMode::kConventional}};
      r.Field("path", run_path, kPaths, "`vsfix run hydraulic`: the path traced");
      r.Field("mode", run_mode, kModes, "`vsfix run hydraulic`: the master's force");
      r.Field("participant", run_participant, core::In(0, 999),
              "`vsfix run hydraulic`: the simulated participant (as trial i of the study)");
    });
  }

  /// Checks ranges and parts; throws core::InputError naming the key.
  void Finalize();
};

/// scenarios/hydraulic.yaml (or `path`) with `overrides` (--set).
HydraulicScenario LoadHydraulicScenarioFile(const std::string& path,
                                            const std::vector<std::string>& overrides);

/// One participant's operator: the scenario's with its speed and yield force drawn.
sim::PathOperatorConfig ParticipantOperator(const HydraulicScenario& s, int trial);

struct HydraulicTrialResult {
  double master_error_mean_m = 0, master_error_max_m = 0;  ///< |E_i|, eq. (8)
  double slave_error_mean_m = 0, slave_error_max_m = 0;    ///< |E_s|, eq. (6), true tip
  double slave_path_error_mean_m = 0;  ///< the true tip's distance to the scaled path
  double time_s = 0;                   ///< until the operator reached the path's end
  bool completed = false;              ///< false: cut at max_duration_s
  double force_mean_n = 0, force_max_n = 0;
  double force_step_max_n = 0;     ///< largest per-tick change of the master force
  double augmenting_fraction = 0;  ///< of the ticks with |E_s| > |E_th|
  int ik_failures = 0;             ///< ticks whose command was outside the arm's limits
  // Decimated traces (m): the desired and actual slave positions, the master force (N).
  std::vector<Eigen::Vector3f> slave_desired, slave_actual;
  std::vector<float> force_trace_n, force_au_trace_n, t_trace_s;
};

/// One trial: `path` in `mode` with participant `trial`'s operator at `speed_m_per_s` (0 = the
/// participant's). Deterministic for (scenario, trial). With `recorder` (opened with
/// HydraulicDatasetInfo), every control tick until the operator is done is recorded: the master
/// stream (implement position and velocity, the fixture's force, the operator's done flag),
/// robot.csv (the slave tip from the Hall sensors and their joint angles) and the true slave tip
/// as ground truth.
HydraulicTrialResult RunHydraulicTrial(const HydraulicScenario& s, fixtures::MaintenancePath path,
                                       fixtures::AugmentedMode mode, int trial,
                                       double speed_m_per_s = 0.0,
                                       datasets::DatasetWriter* recorder = nullptr);

/// The dataset.yaml of a recorded trial: scenario "hydraulic", condition = the mode, no camera,
/// rates_hz.control, objects "path" (params path_index 0-3 in kMaintenancePaths' order, size_m,
/// scale, home_x_m / home_y_m / home_z_m, workspace_x_m / _y_m / _z_m, arm_l1_m .. arm_l4_m,
/// participant: the recorded geometry and trial), "fixture" (params: the fixture
/// config it ran with, under its scenario keys) and "slave_tip" (the ground truth), and the
/// stream "master" (kHydraulicMasterColumns).
datasets::DatasetInfo HydraulicDatasetInfo(const HydraulicScenario& s,
                                           fixtures::MaintenancePath path,
                                           fixtures::AugmentedMode mode, int trial);
inline const std::vector<std::string> kHydraulicMasterColumns = {
    "x_m",        "y_m",  "z_m",  "vx_m_per_s", "vy_m_per_s",
    "vz_m_per_s", "fx_n", "fy_n", "fz_n",       "operator_done"};

/// `vsfix replay` of a hydraulic recording: the recorded master and slave streams played through
/// the trial's coordinator (eq. 5 + IK), fixture (the recorded mode) and monitor on the replay
/// scheduler. The path geometry, the arm and the master's workspace are the recording's; the
/// fixture config is the scenario's `s` (a config that differs from the recorded one is said in
/// `differences`, as is a recording cut short, of which the ticks every table holds are replayed).
struct HydraulicReplayResult {
  HydraulicTrialResult figures;  ///< 004's measures, as the trial computes them
  fixtures::MaintenancePath path = fixtures::MaintenancePath::kLine;
  fixtures::AugmentedMode mode = fixtures::AugmentedMode::kVf;
  std::size_t ticks = 0;
  /// The recomputed fixture force against the recorded one, largest |difference| (N): 0 when
  /// the replay's fixture and inputs are the recorded ones.
  double force_difference_max_n = 0.0;
  std::vector<std::string> differences;  ///< warnings, one sentence each
  double wall_time_s = 0.0;
};
/// Throws core::InputError naming the file and field for a recording that is not a hydraulic
/// trial's (a missing object or stream column, streams that do not share the control ticks).
HydraulicReplayResult ReplayHydraulic(const datasets::Dataset& ds, const std::string& dir,
                                      const HydraulicScenario& s);

/// The arm's steady-state error: from rest at the home pose, a step of `step_m` along each axis
/// and back, held for `hold_s`; the largest error per axis over the last half of each hold (m).
/// What the controller and the sensors leave (004's E_th came from the same measurement).
Eigen::Vector3d HydraulicSteadyStateError(const HydraulicScenario& s, double step_m = 0.02,
                                          double hold_s = 4.0);

/// Every trial of the study.
struct HydraulicJob {
  std::size_t path = 0, mode = 0;
  int trial = 0;
  double speed_m_per_s = 0.0;  ///< > 0: the preliminary speed study (path = horizontal circle)
};
struct HydraulicStudy {
  HydraulicScenario scenario;
  std::vector<HydraulicJob> jobs;
  std::vector<HydraulicTrialResult> results;  ///< by job
  std::vector<char> ran;                      ///< by job: run here (a shard runs some)
  /// The arm's (HydraulicSteadyStateError): measured by the unsharded run and by shard 0.
  Eigen::Vector3d steady_state_error_m = Eigen::Vector3d::Zero();
  double wall_time_s = 0.0;
};
/// paths x modes x participants, then the speed study (vf, horizontal circle, participant 0 at
/// each speed).
std::vector<HydraulicJob> HydraulicJobs(const HydraulicScenario& s);
/// Runs the study's jobs (progress on stderr); with `shards` > 1 only the jobs j with
/// j % shards == shard (study.ran says which).
HydraulicStudy RunHydraulicStudy(const HydraulicScenario& s, int shard = 0, int shards = 1);

}  // namespace vsfix::studies
