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

}  // namespace vsfix::sim
