// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/sim/cubesat_loop.h"

#include "vsfix/core/clock.h"

namespace vsfix::sim {

CubesatLoop::CubesatLoop(const CubesatLoopConfig& config, FixtureFunction fixture)
    : fixture_(std::move(fixture)), world_(config), controller_(config) {
  Reset(config.seed);
}

void CubesatLoop::Reset(std::uint64_t seed) {
  world_.Reset(seed);
  controller_.Reset(world_.sensors());
  pending_ = world_.HoldCommand();
}

bool CubesatLoop::Tick() {
  if (!world_.running()) return false;
  const WorldSensors& s = world_.sensors();
  core::Vector6d w_VF_T = core::Vector6d::Zero();
  if (fixture_) {
    FixtureQuery q;
    q.time_s = s.time_s;
    q.X_WT = s.X_WT;
    q.V_WT_T = s.V_WT_T;
    q.X_WS = world_.arm().X_WS();
    const FixtureWrench fw = fixture_(q);
    // w_T = Ad(X_WT)^T w_W, i.e. TransformWrench(X_TW, w_W).
    w_VF_T = fw.frame == FixtureWrench::Frame::kTool
                 ? fw.w
                 : core::TransformWrench(s.X_WT.inverse(), fw.w);
  }
  // The command of this tick's sensors acts next tick, as on the scenario graph's closing edge.
  const WorldCommand next = controller_.Update(s, w_VF_T);
  const bool running = world_.Step(pending_);
  pending_ = next;
  return running;
}

TrialResult CubesatLoop::Run(std::uint64_t seed) {
  Reset(seed);
  const core::SteadyClock clock;
  const core::Stamp start = clock.Now();
  while (Tick()) {
  }
  const double wall = core::ToSeconds(clock.Now() - start);
  TrialResult r = world_.result();
  r.wall_time_s = wall;
  r.speed_x_realtime = wall > 0.0 ? r.duration_s / wall : 0.0;
  return r;
}

}  // namespace vsfix::sim
