// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// A small leader-follower teleoperator at 1 kHz (001 section IV: two "structurally identical"
// arms, hand-guided leader, follower with a wrist force-torque sensor, round-trip delay 0 / 100 /
// 250 ms, TDPA-ER), reduced to the translation of each end effector: two 3-D point masses in one
// shared world frame W (no scaling, no offset), written from physical parameters.
//
//   operator hand --spring-damper--> leader --v_L, E_L_in, R_L--> [delay] --> follower PC
//        ^                              ^                                          |
//        |                   leader PC <-- [delay] <-- F_e, E_F_in, R_F, x_F ---- follower
//                                                                                 |  impedance
//                                                                        environment (a wall)
//
// One tick k, in this order: the leader receives the newest follower packet, its PC turns the
// received force into F_r, it sends (v_L(k), E_L_in, R_L) at k and integrates; the follower
// receives the newest leader packet (a packet sent at k with zero delay arrives at k), its
// sensor measures F_e at its current state, its PC turns v_d into v_c, x_cmd integrates v_c, it
// integrates and sends (F_e, E_F_in, R_F, x_F) at k. So the follower's packets reach the leader
// one tick later than the channel's delay (the leader runs first). Semi-implicit Euler
// (velocity first, then position with the new velocity) on both bodies.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <random>
#include <string>

#include "vsfix/core/schema.h"
#include "vsfix/servo/delay_channel.h"
#include "vsfix/servo/passivity.h"

namespace vsfix::sim {

/// What the follower touches: the force it exerts on the follower. Force() is called once per
/// tick and may advance the environment's own state by that tick (a task board's buttons, plug
/// and door); it must not allocate or throw.
class Environment {
 public:
  virtual ~Environment() = default;
  /// Force on the follower (N, W) with the follower at p_W (m) moving at v_W (m/s).
  virtual Eigen::Vector3d Force(const Eigen::Vector3d& p_W, const Eigen::Vector3d& v_W) = 0;
};

/// A stiff half-space: the free side is where (p - point) . normal > 0.
struct WallConfig {
  Eigen::Vector3d point_W = Eigen::Vector3d(0.02, 0.0, 0.0);   ///< a point of the surface (m)
  Eigen::Vector3d normal_W = Eigen::Vector3d(-1.0, 0.0, 0.0);  ///< unit, out of the wall
  /// A rigid task-board surface seen through a compliant gripper and sensor: tens of kN/m.
  double stiffness_n_per_m = 20000.0;
  double damping_n_s_per_m = 20.0;  ///< only while penetrating

  /// Throws core::InputError naming `prefix`.field (normal must be a unit vector).
  void Validate(const std::string& prefix = "wall") const;

  template <class Archive>
  void Serialize(Archive& a) {
    a.Field("point_m", point_W, core::Finite(), "a point of the wall's surface (m, W)");
    a.Field("normal", normal_W, core::In(-1.0, 1.0), "unit normal out of the wall (W)");
    a.Field("stiffness_n_per_m", stiffness_n_per_m, core::Positive(), "contact stiffness (N/m)");
    a.Field("damping_n_s_per_m", damping_n_s_per_m, core::NonNegative(),
            "contact damping while penetrating (N s/m)");
  }
};

/// Penetration depth d = (point - p) . n; force n max(0, k d - b v . n) while d > 0, else 0: it
/// only ever pushes out of the wall.
class Wall final : public Environment {
 public:
  explicit Wall(const WallConfig& config);  ///< throws core::InputError
  Eigen::Vector3d Force(const Eigen::Vector3d& p_W, const Eigen::Vector3d& v_W) override;
  const WallConfig& config() const { return config_; }

 private:
  WallConfig config_;
};

struct LeaderFollowerConfig {
  double rate_hz = 1000.0;  ///< 001 section IV-C: one 1 kHz control loop for both arms
  // Leader: a hand-guided arm's apparent Cartesian mass and joint friction (estimates).
  double leader_mass_kg = 2.0;
  double leader_damping_n_s_per_m = 5.0;
  // The operator's hand holding the leader: spring-damper to the intended hand position (arm
  // endpoint stiffness of a few hundred N/m and damping 10-20 N s/m in posture; Mussa-Ivaldi,
  // Hogan and Bizzi 1985).
  double hand_stiffness_n_per_m = 400.0;
  double hand_damping_n_s_per_m = 20.0;
  // Follower: apparent mass under a Cartesian impedance tracking x_cmd (stiffness in the usual
  // range of a torque-controlled arm's Cartesian impedance).
  double follower_mass_kg = 2.0;
  double follower_stiffness_n_per_m = 3000.0;
  double follower_damping_ratio = 1.0;  ///< D = 2 zeta sqrt(K m) (1 = critical)
  double sensor_noise_n = 0.0;          ///< force-torque sensor noise, std dev per axis (N)
  /// Position drift compensation at the follower (after Artigas et al., IROS 2010): the velocity
  /// handed to the follower's passivity controller is v_L + k (x_L - x_cmd), x_L the leader's
  /// position in the same packet. It goes through the PC like the leader's velocity, so the
  /// channel stays passive; in free space (no force, nothing to clip) it pulls the follower's
  /// command back onto the leader with time constant 1 / k. 0 = off (textbook TDPA).
  double drift_compensation_per_s = 0.0;
  std::uint64_t sensor_seed = 7;
  /// Leader -> follower and follower -> leader; 001: each is half the round trip.
  servo::DelayChannelConfig forward;
  servo::DelayChannelConfig backward;
  servo::PassivityConfig passivity;

  /// Both directions `round_trip_s / 2` (001 Fig. 5), jitter and losses unchanged.
  void SetRoundTrip(double round_trip_s);

  /// Throws core::InputError naming the field (e.g. "leader_follower.leader_mass_kg must be > 0,
  /// got 0").
  void Validate() const;

  template <class Archive>
  void Serialize(Archive& a) {
    a.Field("rate_hz", rate_hz, core::AboveUpTo(0.0, 100000.0), "control rate (Hz)");
    a.Field("leader_mass_kg", leader_mass_kg, core::Positive(), "leader apparent mass (kg)");
    a.Field("leader_damping_n_s_per_m", leader_damping_n_s_per_m, core::NonNegative(),
            "leader viscous friction (N s/m)");
    a.Field("hand_stiffness_n_per_m", hand_stiffness_n_per_m, core::Positive(),
            "operator hand stiffness (N/m)");
    a.Field("hand_damping_n_s_per_m", hand_damping_n_s_per_m, core::NonNegative(),
            "operator hand damping (N s/m)");
    a.Field("follower_mass_kg", follower_mass_kg, core::Positive(), "follower apparent mass (kg)");
    a.Field("follower_stiffness_n_per_m", follower_stiffness_n_per_m, core::Positive(),
            "follower Cartesian stiffness (N/m)");
    a.Field("follower_damping_ratio", follower_damping_ratio, core::NonNegative(),
            "follower impedance damping ratio");
    a.Field("sensor_noise_n", sensor_noise_n, core::NonNegative(),
            "force sensor noise per axis (N, std dev)");
    a.Field("sensor_seed", sensor_seed, core::NonNegative(), "force sensor noise seed");
    a.Field("drift_compensation_per_s", drift_compensation_per_s, core::In(0.0, 100.0),
            "follower drift compensation gain k (1/s; 0 = off)");
    a.Section("forward", [&](auto& s) { forward.Serialize(s); });
    a.Section("backward", [&](auto& s) { backward.Serialize(s); });
    a.Section("passivity", [&](auto& s) { passivity.Serialize(s); });
  }
};

/// Leader -> follower packet.
struct LeaderPacket {
  Eigen::Vector3d v_leader_m_per_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d x_leader_m = Eigen::Vector3d::Zero();  ///< for drift compensation
  double e_in_j = 0.0;                                   ///< E_L_in
  double reflected_j = 0.0;                              ///< R_L
};

/// Follower -> leader packet.
struct FollowerPacket {
  Eigen::Vector3d f_measured_n = Eigen::Vector3d::Zero();  ///< F_e as the sensor measured it
  double e_in_j = 0.0;                                     ///< E_F_in
  double reflected_j = 0.0;                                ///< R_F
  Eigen::Vector3d x_follower_m = Eigen::Vector3d::Zero();  ///< for displays and drift checks
};

/// The operator's side of one tick.
struct LeaderFollowerInput {
  Eigen::Vector3d x_hand_m = Eigen::Vector3d::Zero();        ///< intended hand position (W)
  Eigen::Vector3d v_hand_m_per_s = Eigen::Vector3d::Zero();  ///< its rate
  Eigen::Vector3d f_fixture_n = Eigen::Vector3d::Zero();     ///< F_VF on the leader (001 eq. 1)
};

/// The state after a tick (W axes, SI).
struct LeaderFollowerState {
  std::int64_t tick = 0;  ///< ticks done
  double time_s = 0.0;
  Eigen::Vector3d x_leader_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_leader_m_per_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d x_follower_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_follower_m_per_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d x_command_m = Eigen::Vector3d::Zero();      ///< integral of v_c
  Eigen::Vector3d f_environment_n = Eigen::Vector3d::Zero();  ///< true contact force this tick
  Eigen::Vector3d f_measured_n = Eigen::Vector3d::Zero();     ///< F_e (with sensor noise)
  Eigen::Vector3d f_hand_n = Eigen::Vector3d::Zero();         ///< the hand's force on the leader
  servo::LeaderPassivityOutput leader;      ///< F_r and the leader port's energies
  servo::FollowerPassivityOutput follower;  ///< v_c and the follower port's energies
  double drift_m = 0.0;  ///< |x_F - x_L|: position drift (meaningful at rest in free space)
  /// E_L_in + E_F_in - E_L_out - E_F_out: energy stored in the channel; < 0 means the channel
  /// has generated energy (not passive).
  double channel_energy_j = 0.0;
};

/// The leader's half of a tick: its passivity controller turns the newest follower packet's
/// force into F_r, it sends (v_L, x_L, E_L_in, R_L) as they were at the start of the tick, then
/// integrates the hand's spring-damper, its friction, F_r and F_VF. Writes the leader's fields of
/// a LeaderFollowerState (x_leader_m, v_leader_m_per_s, f_hand_n, leader). Allocation-free.
class LeaderArm {
 public:
  /// `config` must be valid (LeaderFollowerConfig::Validate).
  explicit LeaderArm(const LeaderFollowerConfig& config);
  /// At rest at x_m, the passivity controller reset.
  void Reset(const Eigen::Vector3d& x_m, LeaderFollowerState& s);
  /// One tick; `from_follower` is the newest packet held (value-initialised before the first).
  /// Returns the packet to send.
  LeaderPacket Step(const FollowerPacket& from_follower, const LeaderFollowerInput& input,
                    LeaderFollowerState& s);

 private:
  LeaderFollowerConfig config_;
  double dt_;
  servo::LeaderPassivity pc_;
};

/// The follower's half of a tick: the sensor measures the environment's force F_e (plus noise),
/// its passivity controller turns the newest leader packet's velocity (plus drift compensation)
/// into v_c, x_cmd integrates v_c, the impedance integrates, and it sends (F_e, E_F_in, R_F, x_F)
/// with x_F after the tick. Writes the follower's fields of a LeaderFollowerState
/// (x_follower_m, v_follower_m_per_s, x_command_m, f_environment_n, f_measured_n, follower).
/// Allocation-free.
class FollowerArm {
 public:
  /// `config` must be valid (LeaderFollowerConfig::Validate).
  explicit FollowerArm(const LeaderFollowerConfig& config);
  /// At rest at x_m with the command there, the passivity controller reset, the noise reseeded.
  void Reset(const Eigen::Vector3d& x_m, LeaderFollowerState& s);
  /// One tick. `from_leader` is the newest leader packet held and `received` whether one has
  /// arrived (before it there is no leader position to pull to); `f_environment_n` the contact
  /// force on the follower at its state at the start of the tick.
  FollowerPacket Step(const LeaderPacket& from_leader, bool received,
                      const Eigen::Vector3d& f_environment_n, LeaderFollowerState& s);

 private:
  LeaderFollowerConfig config_;
  double dt_;
  double damping_n_s_per_m_;
  servo::FollowerPassivity pc_;
  std::mt19937_64 noise_rng_;
  std::normal_distribution<double> noise_;
};

/// The tick's bookkeeping once both halves have run: the tick count and time, the drift and the
/// channel's stored energy.
void FinishLeaderFollowerTick(double period_s, LeaderFollowerState& s);

/// The simulation: a LeaderArm and a FollowerArm over two DelayChannels, the environment in one
/// object. Reset() places both arms at rest; Step() advances one tick (allocation-free, never
/// throws). The task board study runs the same two arms as graph nodes with the delay on the
/// graph's edges (studies/src/taskboard/trial.cpp).
class LeaderFollowerSim {
 public:
  /// Throws core::InputError for an invalid config or a null environment.
  LeaderFollowerSim(const LeaderFollowerConfig& config, std::unique_ptr<Environment> environment);

  /// Both arms at rest at x_m, the command at x_m, channels and passivity reset, noise reseeded.
  void Reset(const Eigen::Vector3d& x_m);
  const LeaderFollowerState& Step(const LeaderFollowerInput& input);

  const LeaderFollowerState& state() const { return state_; }
  const LeaderFollowerConfig& config() const { return config_; }
  const Environment& environment() const { return *environment_; }
  double period_s() const { return dt_; }
  const servo::DelayChannel<LeaderPacket>& forward() const { return forward_; }
  const servo::DelayChannel<FollowerPacket>& backward() const { return backward_; }

 private:
  LeaderFollowerConfig config_;
  double dt_;
  std::unique_ptr<Environment> environment_;
  servo::DelayChannel<LeaderPacket> forward_;
  servo::DelayChannel<FollowerPacket> backward_;
  LeaderArm leader_;
  FollowerArm follower_;
  LeaderFollowerState state_;
};

}  // namespace vsfix::sim
