// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/sim/hydraulic_arm.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "vsfix/core/error.h"

namespace vsfix::sim {

namespace {

bool Positive(double v) { return v > 0.0 && std::isfinite(v); }

}  // namespace

void KodiakGeometry::Validate() const {
  if (!Positive(l1_m)) core::FailField("hydraulic.arm.geometry.l1_m", "> 0", l1_m);
  if (!Positive(l2_m)) core::FailField("hydraulic.arm.geometry.l2_m", "> 0", l2_m);
  if (!Positive(l3_m)) core::FailField("hydraulic.arm.geometry.l3_m", "> 0", l3_m);
  if (!Positive(l4_m)) core::FailField("hydraulic.arm.geometry.l4_m", "> 0", l4_m);
  for (int j = 0; j < 4; ++j) {
    if (!(lower_rad[j] < upper_rad[j])) {
      core::FailField(std::string("hydraulic.arm.geometry ") + KodiakJointName(j) + " limits",
                      "lower < upper", lower_rad[j]);
    }
  }
}

const char* KodiakJointName(int joint) {
  static constexpr const char* kNames[] = {"arm", "shoulder", "main elbow", "extended elbow"};
  return joint >= 0 && joint < 4 ? kNames[joint] : "?";
}

Eigen::Vector3d KodiakForward(const KodiakGeometry& g, const JointVector4& q) {
  const double a2 = q[1], a3 = q[1] + q[2], a4 = q[1] + q[2] + q[3];
  const double r = g.l1_m + g.l2_m * std::cos(a2) + g.l3_m * std::cos(a3) + g.l4_m * std::cos(a4);
  const double z = g.l2_m * std::sin(a2) + g.l3_m * std::sin(a3) + g.l4_m * std::sin(a4);
  return {r * std::cos(q[0]), r * std::sin(q[0]), z};
}

std::string Describe(const IkResult& r) {
  constexpr double kDeg = KodiakGeometry::kDeg;
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  switch (r.status) {
    case IkStatus::kOk:
      return "ok";
    case IkStatus::kNonFinite:
      return "the target is not finite";
    case IkStatus::kUnreachable:
      return "unreachable: the target is beyond the shoulder-elbow links' reach";
    case IkStatus::kOutsideLimits:
      s << KodiakJointName(r.joint) << ' ' << r.angle_rad / kDeg << " deg is "
        << (r.angle_rad < r.limit_rad ? "below" : "above") << " its limit " << r.limit_rad / kDeg
        << " deg";
      return s.str();
  }
  return "?";
}

IkResult KodiakInverse(const KodiakGeometry& g, const Eigen::Vector3d& p_O,
                       const JointVector4* near) {
  IkResult out;
  if (!p_O.allFinite()) {
    out.status = IkStatus::kNonFinite;
    return out;
  }
  // 004 eq. (1): the arm turns the plane of the other joints toward the target.
  const double t1 = std::atan2(p_O.y(), p_O.x());
  // The shoulder-to-tool-flange target in that plane: k1 (horizontal, the horizontal tool and
  // the shoulder offset removed) and k2 (vertical).
  const double k1 = p_O.x() * std::cos(t1) + p_O.y() * std::sin(t1) - g.l1_m - g.l4_m;
  const double k2 = p_O.z();
  // The elbow triangle (eq. 2-3): cos(theta3) from the law of cosines; two branches.
  const double c3 =
      (k1 * k1 + k2 * k2 - g.l2_m * g.l2_m - g.l3_m * g.l3_m) / (2.0 * g.l2_m * g.l3_m);
  if (!(std::abs(c3) <= 1.0)) {
    out.status = IkStatus::kUnreachable;
    return out;
  }
  // The elbow-up branch (theta3 < 0: the main elbow folds the forearm down, as on the Kodiak and
  // an excavator) first, then the other; the first whose four angles are inside the limits wins,
  // or with `near` the one of those nearest it. When neither is inside, the one that misses by
  // less is reported.
  double best_miss = 1e300, best_distance = 1e300;
  bool found = false;
  for (const double sign : {-1.0, 1.0}) {
    const double t3 = sign * std::acos(c3);
    const double t2 =
        std::atan2(k2, k1) - std::atan2(g.l3_m * std::sin(t3), g.l2_m + g.l3_m * std::cos(t3));
    const JointVector4 q(t1, t2, t3, -(t2 + t3));  // eq. (4): the tool stays horizontal
    int joint = -1;
    double miss = 0.0, limit = 0.0;
    for (int j = 0; j < 4; ++j) {
      const double below = g.lower_rad[j] - q[j], above = q[j] - g.upper_rad[j];
      if (below > 0.0 || above > 0.0) {
        if (joint < 0) {
          joint = j;
          limit = below > 0.0 ? g.lower_rad[j] : g.upper_rad[j];
        }
        miss += std::max(below, above);
      }
    }
    if (joint < 0) {
      const double distance = near != nullptr ? (q - *near).squaredNorm() : 0.0;
      if (!found || distance < best_distance) {
        found = true;
        best_distance = distance;
        out.status = IkStatus::kOk;
        out.q = q;
        out.joint = -1;
      }
      if (near == nullptr) return out;
      continue;
    }
    if (!found && miss < best_miss) {
      best_miss = miss;
      out.status = IkStatus::kOutsideLimits;
      out.q = q;
      out.joint = joint;
      out.angle_rad = q[joint];
      out.limit_rad = limit;
    }
  }
  return out;
}

void HydraulicJointConfig::Validate() const {
  if (!Positive(valve_time_constant_s)) {
    core::FailField("hydraulic.arm.joint.valve_time_constant_s", "> 0", valve_time_constant_s);
  }
  if (!(deadband >= 0.0 && deadband < 0.9)) {
    core::FailField("hydraulic.arm.joint.deadband", "in [0, 0.9)", deadband);
  }
  if (!Positive(max_speed_rad_per_s)) {
    core::FailField("hydraulic.arm.joint.max_speed_rad_per_s", "> 0", max_speed_rad_per_s);
  }
  if (!Positive(kp_per_rad)) core::FailField("hydraulic.arm.joint.kp_per_rad", "> 0", kp_per_rad);
  if (!Positive(error_knee_rad)) {
    core::FailField("hydraulic.arm.joint.error_knee_rad", "> 0", error_knee_rad);
  }
  if (!(ki_per_rad_s >= 0.0) || !std::isfinite(ki_per_rad_s)) {
    core::FailField("hydraulic.arm.joint.ki_per_rad_s", ">= 0", ki_per_rad_s);
  }
  if (!(sensor_resolution_rad >= 0.0) || !std::isfinite(sensor_resolution_rad)) {
    core::FailField("hydraulic.arm.joint.sensor_resolution_rad", ">= 0", sensor_resolution_rad);
  }
  if (!(sensor_noise_rad >= 0.0) || !std::isfinite(sensor_noise_rad)) {
    core::FailField("hydraulic.arm.joint.sensor_noise_rad", ">= 0", sensor_noise_rad);
  }
}

void HydraulicArmConfig::Validate() const {
  core::CheckSchema(*this, "hydraulic.arm");
  geometry.Validate();
  joint.Validate();
}

HydraulicArm::HydraulicArm(const HydraulicArmConfig& config, std::uint64_t seed)
    : config_((config.Validate(), config)),
      dt_(1.0 / config.rate_hz),
      rng_(seed),
      noise_(0.0, 1.0) {
  Reset(JointVector4::Zero());
}

double HydraulicArm::Measure(double q) {
  const HydraulicJointConfig& j = config_.joint;
  const double noisy = q + j.sensor_noise_rad * noise_(rng_);
  return j.sensor_resolution_rad > 0.0
             ? j.sensor_resolution_rad * std::round(noisy / j.sensor_resolution_rad)
             : noisy;
}

void HydraulicArm::Reset(const JointVector4& q) {
  q_ = q;
  spool_.setZero();
  integral_.setZero();
  for (int i = 0; i < 4; ++i) q_meas_[i] = Measure(q_[i]);
}

void HydraulicArm::Step(const JointVector4& q_desired) {
  const HydraulicJointConfig& j = config_.joint;
  const KodiakGeometry& g = config_.geometry;
  const double spool_alpha = 1.0 - std::exp(-dt_ / j.valve_time_constant_s);
  for (int i = 0; i < 4; ++i) {
    // Nonlinear PI on the measured angle; the integral is frozen while the command saturates.
    const double e = q_desired[i] - q_meas_[i];
    const double p = j.kp_per_rad * (1.0 + std::abs(e) / j.error_knee_rad) * e;
    const double u_raw = p + j.ki_per_rad_s * (integral_[i] + e * dt_);
    if (std::abs(u_raw) < 1.0) integral_[i] += e * dt_;
    const double pi = p + j.ki_per_rad_s * integral_[i];
    // Deadband compensation, ramped in so that noise at rest does not chatter the spool.
    const double comp =
        j.deadband_compensation * j.deadband * std::min(1.0, std::abs(pi) / j.compensation_ramp);
    const double u = std::clamp(pi + std::copysign(comp, pi), -1.0, 1.0);
    spool_[i] += spool_alpha * (u - spool_[i]);
    // No flow inside the spool's overlap; beyond it the flow (speed) grows to saturation.
    const double open = std::abs(spool_[i]) - j.deadband;
    const double speed =
        open > 0.0 ? std::copysign(j.max_speed_rad_per_s * open / (1.0 - j.deadband), spool_[i])
                   : 0.0;
    // The cylinder's end stops are the joint limits.
    q_[i] = std::clamp(q_[i] + speed * dt_, g.lower_rad[i], g.upper_rad[i]);
    q_meas_[i] = Measure(q_[i]);
  }
}

}  // namespace vsfix::sim
