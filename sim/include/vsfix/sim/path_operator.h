// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The operator of paper 004's maintenance tasks: it holds the stylus of a 3-DOF haptic master
// (the shared HapticDevice of teleop_operator.h, translations only) and traces a path at its own
// speed; its hand is an impedance (the endpoint stiffness and damping of the human arm, the values
// TeleopOperatorConfig cites) around the point it means the stylus to be at; its aim wanders (a
// slow Ornstein-Uhlenbeck deviation: it looks at the slave through cameras, 004 Fig. 1c); and it
// slows down when it feels a force against its motion (004 section 3.2: the augmentation "alerts
// the operator to slow down"), modelled as the speed v0 / (1 + F_against / F_yield), adapted with
// a reaction time constant. Written from human-motor parameters; not fitted to a figure of 004.

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

#include "vsfix/core/schema.h"

namespace vsfix::sim {

struct PathOperatorConfig {
  double rate_hz = 1000.0;
  /// Intended speed of the stylus along the path (m/s, master side). 004's preliminary study
  /// traced its circle in 30.6 / 22.5 / 13.5 / 8.8 s.
  double speed_m_per_s = 0.02;
  double hand_stiffness_n_per_m = 300.0;  ///< as TeleopOperatorConfig (Mussa-Ivaldi et al. 1985)
  double hand_damping_n_s_per_m = 15.0;
  /// The force against its motion at which it halves its speed (N): a light touch is enough to
  /// make a person slow down in path following (an estimate, of the order of the device forces
  /// it is told to heed).
  double yield_force_n = 0.3;
  double reaction_time_constant_s = 0.25;  ///< speed adapts with this (visuomotor reaction)
  /// The aim's wander around the path: RMS (m) and correlation time (s) of an OU deviation.
  double aim_wander_rms_m = 3e-3;
  double aim_wander_time_constant_s = 0.5;
  /// The intended point does not run ahead of the stylus' own progress by more than this (m):
  /// the operator moves the stylus, watching it, not a point of its own far ahead.
  double max_lead_m = 5e-3;
  /// The trial ends once the stylus is within this of the path's end (m) after covering it.
  double end_tolerance_m = 2e-3;

  void Validate() const;  ///< throws core::InputError naming the field

  template <class Archive>
  void Serialize(Archive& a) {
    a.Field("speed_m_per_s", speed_m_per_s, core::Positive(), "intended stylus speed (m/s)");
    a.Field("hand_stiffness_n_per_m", hand_stiffness_n_per_m, core::Positive(),
            "hand endpoint stiffness (N/m)");
    a.Field("hand_damping_n_s_per_m", hand_damping_n_s_per_m, core::NonNegative(),
            "hand endpoint damping (N s/m)");
    a.Field("yield_force_n", yield_force_n, core::Positive(),
            "force against the motion that halves the speed (N)");
    a.Field("reaction_time_constant_s", reaction_time_constant_s, core::Positive(),
            "speed adaptation (s)");
    a.Field("aim_wander_rms_m", aim_wander_rms_m, core::NonNegative(), "aim wander (m RMS)");
    a.Field("aim_wander_time_constant_s", aim_wander_time_constant_s, core::Positive(),
            "its correlation time (s)");
    a.Field("max_lead_m", max_lead_m, core::Positive(), "intended point ahead of the stylus (m)");
    a.Field("end_tolerance_m", end_tolerance_m, core::Positive(), "end of the task (m)");
  }
};

/// One operator on one path (a polyline in travel order, master frame). Step() allocation-free.
class PathOperator {
 public:
  /// Throws core::InputError for an invalid config or a path of fewer than 2 points.
  PathOperator(const PathOperatorConfig& config, std::vector<Eigen::Vector3d> path,
               std::uint64_t seed);
  void Reset();
  /// One tick: the stylus at p (m) moving at v (m/s), the device pushing with f_device (N). Returns
  /// the force the hand applies to the stylus (N).
  Eigen::Vector3d Step(const Eigen::Vector3d& p, const Eigen::Vector3d& v,
                       const Eigen::Vector3d& f_device);
  bool done() const { return done_; }
  double progress_m() const { return s_; }
  double length_m() const { return arc_.back(); }
  double speed_m_per_s() const { return speed_; }
  const Eigen::Vector3d& intended() const { return intended_; }

 private:
  Eigen::Vector3d At(double s, Eigen::Vector3d* tangent) const;
  double Progress(const Eigen::Vector3d& p) const;  // arc length of p's nearest point near s_

  PathOperatorConfig config_;
  std::vector<Eigen::Vector3d> path_;
  std::vector<double> arc_;
  double dt_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_;
  double s_ = 0.0;      // arc length of the intended point
  double speed_ = 0.0;  // current speed along the path
  Eigen::Vector3d wander_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d intended_ = Eigen::Vector3d::Zero();
  bool done_ = false;
  std::size_t segment_ = 0;  // segment of the stylus' last progress (searched near it)
};

}  // namespace vsfix::sim
