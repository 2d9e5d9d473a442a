// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The CubeSat closed loop in one process (paper 000 section V): the world (cubesat_world.h) and its
// controller with a pluggable fixture wrench, with the one-tick command delay the scenario graph
// puts on its closing edge (the command computed from tick k's sensors acts during tick k + 1).
// For tests and benchmarks of the plant (world + controller) alone; the scenario runs the same
// parts as graph nodes.

#include <cstdint>
#include <functional>

#include "vsfix/sim/cubesat_world.h"

namespace vsfix::sim {

/// What a fixture sees at each tick.
struct FixtureQuery {
  double time_s = 0.0;
  core::Isometry3d X_WT = core::Isometry3d::Identity();  ///< measured tool pose
  core::Vector6d V_WT_T = core::Vector6d::Zero();        ///< tool body twist
  core::Isometry3d X_WS = core::Isometry3d::Identity();  ///< in-hand connector pose
};

/// A fixture's wrench on the tool, in one of two frames.
struct FixtureWrench {
  enum class Frame {
    kTool,   ///< about T's origin, T axes (w_T)
    kWorld,  ///< about W's origin, W axes (w_W); converted with core::TransformWrench
  };
  core::Vector6d w = core::Vector6d::Zero();  ///< [N m; N]
  Frame frame = Frame::kTool;
};

/// The pluggable fixture: called once per 1 kHz tick; must not allocate or throw. An empty
/// function means no fixture.
using FixtureFunction = std::function<FixtureWrench(const FixtureQuery&)>;

/// The loop. Reset() prepares a trial (allocates the trace), Tick() advances 1 ms (allocation-free,
/// never throws), Run() = Reset + ticks until engaged or timeout, timed on a steady clock.
class CubesatLoop {
 public:
  /// Throws core::InputError for an invalid config.
  CubesatLoop(const CubesatLoopConfig& config, FixtureFunction fixture = {});

  void Reset(std::uint64_t seed);
  /// One tick; returns false once the trial is over.
  bool Tick();
  TrialResult Run(std::uint64_t seed);

  const CubesatWorld& world() const { return world_; }
  /// The result so far (final after Tick() returned false).
  const TrialResult& result() const { return world_.result(); }

 private:
  FixtureFunction fixture_;
  CubesatWorld world_;
  CubesatController controller_;
  WorldCommand pending_;  ///< computed last tick, acts this tick
};

}  // namespace vsfix::sim
