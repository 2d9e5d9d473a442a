// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/sim/leader_follower.h"

#include <algorithm>
#include <cmath>

#include "vsfix/core/error.h"

namespace vsfix::sim {

void WallConfig::Validate(const std::string& prefix) const {
  core::CheckSchema(*this, prefix);
  if (std::abs(normal_W.norm() - 1.0) > 1e-9) {
    core::FailField(prefix + ".normal", "a unit vector (norm 1)", normal_W.norm());
  }
}

Wall::Wall(const WallConfig& config) : config_((config.Validate(), config)) {}

Eigen::Vector3d Wall::Force(const Eigen::Vector3d& p_W, const Eigen::Vector3d& v_W) {
  const Eigen::Vector3d& n = config_.normal_W;
  const double depth_m = (config_.point_W - p_W).dot(n);
  if (depth_m <= 0.0) return Eigen::Vector3d::Zero();
  // Damping only while penetrating, and the surface only pushes (no sticking on the way out).
  const double f_n = config_.stiffness_n_per_m * depth_m - config_.damping_n_s_per_m * v_W.dot(n);
  return std::max(0.0, f_n) * n;
}

void LeaderFollowerConfig::SetRoundTrip(double round_trip_s) {
  forward.delay_s = servo::OneWayDelayOfRoundTrip(round_trip_s);
  backward.delay_s = servo::OneWayDelayOfRoundTrip(round_trip_s);
}

void LeaderFollowerConfig::Validate() const {
  core::CheckSchema(*this, "leader_follower");
  forward.Validate("leader_follower.forward");
  backward.Validate("leader_follower.backward");
  passivity.Validate("leader_follower.passivity");
}

LeaderArm::LeaderArm(const LeaderFollowerConfig& config)
    : config_(config), dt_(1.0 / config.rate_hz), pc_(config.passivity, dt_) {}

void LeaderArm::Reset(const Eigen::Vector3d& x_m, LeaderFollowerState& s) {
  pc_.Reset();
  s.x_leader_m = x_m;
  s.v_leader_m_per_s.setZero();
  s.f_hand_n.setZero();
  s.leader = servo::LeaderPassivityOutput{};
}

LeaderPacket LeaderArm::Step(const FollowerPacket& from_follower, const LeaderFollowerInput& input,
                             LeaderFollowerState& s) {
  servo::LeaderPassivityInput leader_in;
  leader_in.f_desired_n = from_follower.f_measured_n;
  leader_in.v_leader_m_per_s = s.v_leader_m_per_s;
  leader_in.remote_e_in_j = from_follower.e_in_j;
  leader_in.remote_reflected_j = from_follower.reflected_j;
  s.leader = pc_.Update(leader_in);
  const LeaderPacket sent{s.v_leader_m_per_s, s.x_leader_m, s.leader.port.e_in_j,
                          s.leader.port.reflected_j};
  s.f_hand_n = config_.hand_stiffness_n_per_m * (input.x_hand_m - s.x_leader_m) +
               config_.hand_damping_n_s_per_m * (input.v_hand_m_per_s - s.v_leader_m_per_s);
  const Eigen::Vector3d f_leader = s.f_hand_n -
                                   config_.leader_damping_n_s_per_m * s.v_leader_m_per_s +
                                   s.leader.f_rendered_n + input.f_fixture_n;
  s.v_leader_m_per_s += (dt_ / config_.leader_mass_kg) * f_leader;
  s.x_leader_m += dt_ * s.v_leader_m_per_s;
  return sent;
}

FollowerArm::FollowerArm(const LeaderFollowerConfig& config)
    : config_(config),
      dt_(1.0 / config.rate_hz),
      damping_n_s_per_m_(2.0 * config.follower_damping_ratio *
                         std::sqrt(config.follower_stiffness_n_per_m * config.follower_mass_kg)),
      pc_(config.passivity, dt_),
      noise_(0.0, 1.0) {}

void FollowerArm::Reset(const Eigen::Vector3d& x_m, LeaderFollowerState& s) {
  pc_.Reset();
  noise_rng_.seed(config_.sensor_seed);
  noise_.reset();
  s.x_follower_m = x_m;
  s.v_follower_m_per_s.setZero();
  s.x_command_m = x_m;
  s.f_environment_n.setZero();
  s.f_measured_n.setZero();
  s.follower = servo::FollowerPassivityOutput{};
}

FollowerPacket FollowerArm::Step(const LeaderPacket& from_leader, bool received,
                                 const Eigen::Vector3d& f_environment_n, LeaderFollowerState& s) {
  s.f_environment_n = f_environment_n;
  s.f_measured_n = s.f_environment_n;
  if (config_.sensor_noise_n > 0.0) {
    for (int i = 0; i < 3; ++i) s.f_measured_n[i] += config_.sensor_noise_n * noise_(noise_rng_);
  }
  servo::FollowerPassivityInput follower_in;
  follower_in.v_desired_m_per_s = from_leader.v_leader_m_per_s;
  if (received) {  // before the first packet there is no leader position to pull to
    follower_in.v_desired_m_per_s +=
        config_.drift_compensation_per_s * (from_leader.x_leader_m - s.x_command_m);
  }
  follower_in.f_measured_n = s.f_measured_n;
  follower_in.remote_e_in_j = from_leader.e_in_j;
  follower_in.remote_reflected_j = from_leader.reflected_j;
  s.follower = pc_.Update(follower_in);
  const Eigen::Vector3d& v_c = s.follower.v_command_m_per_s;
  s.x_command_m += dt_ * v_c;
  const Eigen::Vector3d f_follower =
      config_.follower_stiffness_n_per_m * (s.x_command_m - s.x_follower_m) +
      damping_n_s_per_m_ * (v_c - s.v_follower_m_per_s) + s.f_environment_n;
  s.v_follower_m_per_s += (dt_ / config_.follower_mass_kg) * f_follower;
  s.x_follower_m += dt_ * s.v_follower_m_per_s;
  return FollowerPacket{s.f_measured_n, s.follower.port.e_in_j, s.follower.port.reflected_j,
                        s.x_follower_m};
}

void FinishLeaderFollowerTick(double period_s, LeaderFollowerState& s) {
  s.tick += 1;
  s.time_s = static_cast<double>(s.tick) * period_s;
  s.drift_m = (s.x_follower_m - s.x_leader_m).norm();
  s.channel_energy_j = s.leader.port.e_in_j + s.follower.port.e_in_j - s.leader.port.e_out_j -
                       s.follower.port.e_out_j;
}

LeaderFollowerSim::LeaderFollowerSim(const LeaderFollowerConfig& config,
                                     std::unique_ptr<Environment> environment)
    : config_((config.Validate(), config)),
      dt_(1.0 / config.rate_hz),
      environment_(std::move(environment)),
      forward_(config.forward, dt_, "leader_follower.forward"),
      backward_(config.backward, dt_, "leader_follower.backward"),
      leader_(config_),
      follower_(config_) {
  if (!environment_) throw core::InputError("leader_follower: the environment is missing");
  Reset(Eigen::Vector3d::Zero());
}

void LeaderFollowerSim::Reset(const Eigen::Vector3d& x_m) {
  forward_.Reset();
  backward_.Reset();
  state_ = LeaderFollowerState{};
  leader_.Reset(x_m, state_);
  follower_.Reset(x_m, state_);
}

const LeaderFollowerState& LeaderFollowerSim::Step(const LeaderFollowerInput& input) {
  LeaderFollowerState& s = state_;
  const std::int64_t k = s.tick;
  // The leader first: the follower's packets reach it one tick later than the channel's delay.
  forward_.Send(k, leader_.Step(backward_.Receive(k).packet, input, s));
  const servo::Delivery<LeaderPacket>& from_leader = forward_.Receive(k);
  const Eigen::Vector3d f_environment = environment_->Force(s.x_follower_m, s.v_follower_m_per_s);
  backward_.Send(k, follower_.Step(from_leader.packet, from_leader.received, f_environment, s));
  FinishLeaderFollowerTick(dt_, s);
  return s;
}

}  // namespace vsfix::sim
