// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/sim/micron_experiment.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "vsfix/core/error.h"

namespace vsfix::sim {

namespace {

// Minimum-jerk blend from 0 to 1 over s in [0, 1].
double MinimumJerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
}

// The nearest projection over all fixtures of a compound (the error reference of a box is its
// nearest wall, whichever the law has active).
fixtures::ProjectionResult NearestProjection(const fixtures::CompoundFixture& compound,
                                             const Eigen::Vector3d& p) {
  fixtures::ProjectionResult best = fixtures::Project(compound.At(0), p);
  for (std::size_t i = 1; i < compound.Size(); ++i) {
    const fixtures::ProjectionResult r = fixtures::Project(compound.At(i), p);
    if (r.distance < best.distance) best = r;
  }
  return best;
}

}  // namespace

const char* ConditionName(MicronCondition condition) {
  switch (condition) {
    case MicronCondition::kUnaided:
      return "unaided";
    case MicronCondition::kShelving:
      return "shelving";
    case MicronCondition::kSoft:
      return "soft";
    case MicronCondition::kHard:
      return "hard";
  }
  return "?";
}

void MicronTaskConfig::Validate() const {
  auto check = [](double v, const char* field) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      std::ostringstream msg;
      msg << "micron.tasks." << field << " must be > 0, got " << v;
      throw core::InputError(msg.str());
    }
  };
  check(standoff_m, "standoff_m");
  check(hold_still_s, "hold_still_s");
  check(circle_diameter_m, "circle_diameter_m");
  check(circle_turns, "circle_turns");
  check(circle_speed_m_per_s, "circle_speed_m_per_s");
  check(square_side_m, "square_side_m");
  check(wall_height_m, "wall_height_m");
  check(reach_s, "reach_s");
  check(corner_hold_s, "corner_hold_s");
  check(sphere_diameter_m, "sphere_diameter_m");
  check(vein_length_m, "vein_length_m");
  check(vein_speed_m_per_s, "vein_speed_m_per_s");
  if (vein_length_m > 0.8 * sphere_diameter_m) {
    throw core::InputError("micron.tasks.vein_length_m must fit in the sphere's bottom half");
  }
}

MicronTask MakeHoldStillTask(const MicronTaskConfig& config) {
  config.Validate();
  MicronTask task;
  task.name = "hold_still";
  task.duration_s = config.hold_still_s + 1.0;
  const Eigen::Vector3d goal(0.0, 0.0, config.standoff_m);  // above the fiducial at the origin
  task.fixture = fixtures::CompoundFixture({fixtures::PointFixture(goal)});
  task.intended = [goal](double) { return goal; };
  return task;
}

MicronTask MakeCircleTask(const MicronTaskConfig& config) {
  config.Validate();
  MicronTask task;
  task.name = "circle";
  const double r = 0.5 * config.circle_diameter_m;
  const double trace_s =
      config.circle_turns * 2.0 * std::numbers::pi * r / config.circle_speed_m_per_s;
  task.duration_s = 1.0 + trace_s;
  const Eigen::Vector3d centre(0.0, 0.0, config.standoff_m);
  task.fixture = fixtures::CompoundFixture({fixtures::Circle(centre, Eigen::Vector3d::UnitZ(), r)});
  task.reparameterise_curve = true;  // 003: eq. (5) for circle tracing
  const double omega = config.circle_speed_m_per_s / r;
  task.intended = [centre, r, omega](double t) {
    const double a = omega * std::max(0.0, t - 1.0);
    return Eigen::Vector3d(centre + r * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0));
  };
  return task;
}

MicronTask MakeMoveHoldTask(const MicronTaskConfig& config) {
  config.Validate();
  MicronTask task;
  task.name = "move_hold";
  const double s = config.square_side_m;
  const double z = config.standoff_m;
  // The walls start below the surface so the free Z range includes the standoff.
  const std::vector<Eigen::Vector3d> corners = {
      {0.0, 0.0, 0.0}, {s, 0.0, 0.0}, {s, s, 0.0}, {0.0, s, 0.0}};
  task.fixture = fixtures::CompoundFixture(
      fixtures::MakeBoxWalls(corners[0], corners[1], corners[2], corners[3], config.wall_height_m));
  const double reach = config.reach_s, hold = config.corner_hold_s;
  task.duration_s = 1.0 + 4.0 * (reach + hold);
  task.intended = [corners, reach, hold, z](double t) {
    // Hold at corner 0, then go round: 0 -> 1 -> 2 -> 3 -> 0, holding at each corner.
    const double segment = reach + hold;
    const double u = std::max(0.0, t - 1.0);
    const int i = std::min(3, static_cast<int>(u / segment));
    const double local = u - i * segment;
    const Eigen::Vector3d& a = corners[i];
    const Eigen::Vector3d& b = corners[(i + 1) % 4];
    Eigen::Vector3d p = a + MinimumJerk(local / reach) * (b - a);
    p.z() = z;
    return p;
  };
  return task;
}

std::vector<Eigen::Vector3d> MakeVeinPolyline(const MicronTaskConfig& config, int points) {
  config.Validate();
  const double R = 0.5 * config.sphere_diameter_m;
  const double L = config.vein_length_m;
  std::vector<Eigen::Vector3d> vein;
  vein.reserve(static_cast<std::size_t>(points));
  for (int i = 0; i < points; ++i) {
    // A gently curving path in plan view (a vessel is not straight), dropped onto the sphere.
    const double s = static_cast<double>(i) / (points - 1);
    const double x = L * (s - 0.5);
    const double y = 0.12 * L * std::sin(1.5 * std::numbers::pi * s) - 0.05 * L;
    const double zz = R - std::sqrt(R * R - x * x - y * y);
    vein.emplace_back(x, y, zz);
  }
  return vein;
}

MicronTask MakeVeinTask(const MicronTaskConfig& config, const std::vector<Eigen::Vector3d>& vein,
                        fixtures::Fixture fixture) {
  config.Validate();
  if (vein.size() < 2) throw core::InputError("micron vein: the polyline needs >= 2 points");
  MicronTask task;
  task.name = "vein";
  std::vector<double> arc(vein.size(), 0.0);
  for (std::size_t i = 1; i < vein.size(); ++i)
    arc[i] = arc[i - 1] + (vein[i] - vein[i - 1]).norm();
  const double length = arc.back();
  task.duration_s = 1.0 + length / config.vein_speed_m_per_s;
  task.fixture = fixtures::CompoundFixture({std::move(fixture)});
  const Eigen::Vector3d up(0.0, 0.0, config.standoff_m);  // 003: a 500 um *vertical* distance
  const double speed = config.vein_speed_m_per_s;
  task.intended = [vein, arc, length, up, speed](double t) {
    const double d = std::clamp(speed * std::max(0.0, t - 1.0), 0.0, length);
    const auto it = std::upper_bound(arc.begin(), arc.end(), d);
    const std::size_t j = std::clamp<std::size_t>(it - arc.begin(), 1, arc.size() - 1);
    const double w = (d - arc[j - 1]) / std::max(1e-15, arc[j] - arc[j - 1]);
    return Eigen::Vector3d(vein[j - 1] + w * (vein[j] - vein[j - 1]) + up);
  };
  return task;
}

MicronTrialResult RunMicronTrial(const MicronTask& task, MicronCondition condition,
                                 const MicronTrialConfig& config, std::uint64_t seed,
                                 MicronFixtureSource* fixture_source) {
  const double rate = config.tool.rate_hz;
  const double dt = 1.0 / rate;
  // Independent, reproducible streams for the tool's sensors and the operator.
  MicronTool tool(config.tool, seed * 2 + 1);
  Operator op(config.op, rate, seed * 2 + 2);
  fixtures::TremorFilterConfig shelving_config = config.control.shelving;
  shelving_config.sample_rate_hz = rate;
  fixtures::TremorFilter3d shelving(shelving_config);
  fixtures::PositionLawConfig law_config =
      condition == MicronCondition::kSoft ? config.control.soft : config.control.hard;
  law_config.filter.sample_rate_hz = rate;
  law_config.reparameterise_curve = task.reparameterise_curve;
  fixtures::PositionBasedLaw law(fixture_source     ? fixture_source->Initial()
                                 : task.law_fixture ? *task.law_fixture
                                                    : task.fixture,
                                 law_config);
  // Camera frames fall on the control tick nearest to k * camera period.
  const double camera_period_s = fixture_source ? fixture_source->camera_period_s() : 0.0;
  if (fixture_source && !(camera_period_s > dt)) {
    throw core::InputError("micron fixture source: camera period must exceed the control period");
  }
  std::int64_t next_frame = 0;

  const Eigen::Vector3d start = task.intended(0.0);
  tool.Reset(start);
  op.Reset();
  law.Reset(start);
  shelving.Reset(start);

  MicronTrialResult result;
  const auto ticks = static_cast<std::size_t>(task.duration_s * rate);
  result.tip_trace.reserve(ticks / static_cast<std::size_t>(config.trace_every_ticks) + 1);
  result.error_trace_m.reserve(result.tip_trace.capacity());
  double sum2_2d = 0, sum2_3d = 0, sum2_sensed = 0, tremor2 = 0;
  std::size_t counted = 0, saturated = 0;
  Eigen::Vector3d visible = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < ticks; ++k) {
    const double t = k * dt;
    if (fixture_source &&
        static_cast<double>(k) + 0.5 >= static_cast<double>(next_frame) * camera_period_s * rate) {
      // Between ticks: the camera images the tip where the previous tick left it; a new fixture
      // (allocated by the source) is swapped in before this tick's law update.
      std::optional<fixtures::CompoundFixture> fixture =
          fixture_source->OnCamera(next_frame * camera_period_s, tool.state().tip_true);
      if (fixture) law.SetFixture(std::move(*fixture));
      ++next_frame;
    }
    const Eigen::Vector3d hand = op.Step(task.intended(t), visible);
    const MicronToolState& st = tool.Sense(hand);
    const Eigen::Vector3d plan = task.intended(t);
    bool enabled = true;
    switch (condition) {
      case MicronCondition::kUnaided:
        enabled = false;
        tool.Command(Eigen::Vector3d::Zero(), false);
        break;
      case MicronCondition::kShelving:
        tool.Command(shelving.Update(st.null_position), true);
        break;
      case MicronCondition::kSoft:
      case MicronCondition::kHard:
        tool.Command(law.Update(st.null_position).P_T, true);
        break;
    }
    const fixtures::ProjectionResult ref = NearestProjection(task.fixture, st.tip_true);
    const Eigen::Vector3d r = st.tip_true - ref.point;
    // What the operator steers by sight (003 section III-I): unaided or with the shelving filter,
    // the tip against where it means the tip to be; with fixtures, the null-position cue (the blue
    // circle: where the tip would be without the fixture) against that same plan.
    visible = (condition == MicronCondition::kSoft || condition == MicronCondition::kHard)
                  ? Eigen::Vector3d(st.null_position - plan)
                  : Eigen::Vector3d(st.tip_true - plan);
    if (t >= task.settle_s) {
      const double e3 = r.norm(), e2 = r.head<2>().norm();
      sum2_3d += e3 * e3;
      sum2_2d += e2 * e2;
      const double es = NearestProjection(task.fixture, st.tip_estimate).distance;
      sum2_sensed += es * es;
      result.max_3d_m = std::max(result.max_3d_m, e3);
      result.max_2d_m = std::max(result.max_2d_m, e2);
      tremor2 += op.tremor().squaredNorm();
      saturated += (enabled && tool.state().saturated) ? 1 : 0;
      ++counted;
    }
    if (k % static_cast<std::size_t>(config.trace_every_ticks) == 0) {
      result.tip_trace.push_back(st.tip_true.cast<float>());
      result.error_trace_m.push_back(static_cast<float>(r.norm()));
    }
  }
  if (counted > 0) {
    result.rms_3d_m = std::sqrt(sum2_3d / counted);
    result.rms_2d_m = std::sqrt(sum2_2d / counted);
    result.rms_3d_sensed_m = std::sqrt(sum2_sensed / counted);
    result.hand_tremor_rms_m = std::sqrt(tremor2 / counted);
    result.saturation_fraction = static_cast<double>(saturated) / counted;
  }
  result.ticks = ticks;
  return result;
}

}  // namespace vsfix::sim
