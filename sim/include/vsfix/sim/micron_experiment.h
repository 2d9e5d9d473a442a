// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The Micron study of paper 003 section IV in simulation: four tasks (hold still, circle tracing,
// move-and-hold, vein tracing) under four conditions (unaided, shelving filter, soft fixture,
// hard fixture). Here: the tasks, the configuration and the result of one trial; the trial itself
// (operator -> tool -> control law at 2 kHz) is a graph in studies/micron/graph.h. Error is the
// distance from the true tip to the closest point of the task's virtual fixture (the paper's
// protocol: "the closest point on the virtual fixture"), 3D and in the x-y plane (2D).

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "vsfix/fixtures/fixture.h"
#include "vsfix/fixtures/position_law.h"
#include "vsfix/fixtures/tremor_filter.h"
#include "vsfix/sim/micron.h"

namespace vsfix::sim {

enum class MicronCondition { kUnaided, kShelving, kSoft, kHard };
inline constexpr MicronCondition kMicronConditions[] = {
    MicronCondition::kUnaided, MicronCondition::kShelving, MicronCondition::kSoft,
    MicronCondition::kHard};
/// "unaided", "shelving", "soft", "hard" (the JSON key names).
const char* ConditionName(MicronCondition condition);

/// One task: the fixture the law enforces (also the error reference) and the planned hand motion.
struct MicronTask {
  std::string name;          ///< "hold_still", "circle", "move_hold", "vein"
  double duration_s = 10.0;  ///< simulated time of one trial
  double settle_s = 1.0;     ///< error is not counted before this (the operator has just begun)
  fixtures::CompoundFixture fixture{{fixtures::PointFixture(Eigen::Vector3d::Zero())}};
  /// The law's fixture when it is not the error reference (e.g. a vein fitted to noisy samples,
  /// scored against the true vein); empty = `fixture`.
  std::optional<fixtures::CompoundFixture> law_fixture;
  std::function<Eigen::Vector3d(double t)> intended;  ///< planned hand position at time t (m)
  bool reparameterise_curve = false;                  ///< 003 eq. (5) (used for circle tracing)
};

/// Geometry of the tasks (003 section IV-A), SI units.
struct MicronTaskConfig {
  double standoff_m = 500e-6;  ///< tip height above the surface / fiducial
  double hold_still_s = 30.0;
  double circle_diameter_m = 500e-6;
  int circle_turns = 2;
  double circle_speed_m_per_s = 250e-6;
  double square_side_m = 600e-6;
  double wall_height_m = 3e-3;
  double reach_s = 1.5;  ///< minimum-jerk reach between corners
  double corner_hold_s = 2.0;
  double sphere_diameter_m = 42e-3;
  double vein_length_m = 10e-3;
  double vein_speed_m_per_s = 1e-3;
  void Validate() const;  ///< throws core::InputError naming the field
};

MicronTask MakeHoldStillTask(const MicronTaskConfig& config);
MicronTask MakeCircleTask(const MicronTaskConfig& config);
MicronTask MakeMoveHoldTask(const MicronTaskConfig& config);

/// The true vein: a curve of `vein_length_m` on the inside of the sphere's bottom (sphere centre
/// at (0, 0, R), so the bottom is the origin), as a dense polyline (m).
std::vector<Eigen::Vector3d> MakeVeinPolyline(const MicronTaskConfig& config, int points = 400);
/// The vein-tracing task along `vein` (the true polyline, for the operator's intended path, raised
/// by the standoff) with `fixture` (a B-spline fitted from vision or from noisy samples).
MicronTask MakeVeinTask(const MicronTaskConfig& config, const std::vector<Eigen::Vector3d>& vein,
                        fixtures::Fixture fixture);

/// Controllers of the aided conditions.
struct MicronControlConfig {
  fixtures::TremorFilterConfig shelving;  ///< the shelving condition's filter on P_N
  fixtures::PositionLawConfig soft;       ///< lambda = 1/5
  fixtures::PositionLawConfig hard;       ///< lambda = 0
};

struct MicronTrialConfig {
  MicronToolConfig tool;
  OperatorConfig op;
  MicronControlConfig control;
  int trace_every_ticks = 10;  ///< decimation of the recorded tip trace (2 kHz / 10 = 200 Hz)
};

struct MicronTrialResult {
  double rms_2d_m = 0, rms_3d_m = 0, max_2d_m = 0, max_3d_m = 0;
  /// The same RMS measured as the paper does, from the sensed tip (its Kalman estimate) rather
  /// than the simulation's true tip.
  double rms_3d_sensed_m = 0;
  double saturation_fraction = 0;  ///< of counted ticks with the actuator at its range limit
  double hand_tremor_rms_m = 0;    ///< RMS of the operator's tremor component (3D), as simulated
  std::vector<Eigen::Vector3f> tip_trace;  ///< true tip, decimated (m)
  std::vector<float> error_trace_m;        ///< 3D error at the same instants
  std::size_t ticks = 0;
};

}  // namespace vsfix::sim
