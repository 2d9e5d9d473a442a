// SPDX-License-Identifier: GPL-2.0-or-later
#include "nodes.h"

#include <cmath>

#include "vsfix/core/transform.h"

namespace vsfix::studies::internal {

CubesatFixture::CubesatFixture(const CubesatScenario& s, const Isometry3d& X_WTp_start)
    : condition_(s.condition),
      connector_w_m_(s.scene.connector_width_m),
      connector_h_m_(s.scene.connector_height_m),
      X_TpC_(s.X_TpC) {
  X_TpSp_nominal_ = X_TpC_ * s.scene.X_CS_nominal;
  // The trajectory fixture from the start to the digital twin's plugging pose (with the designed
  // in-hand offset; 000 section IV-A).
  fixtures::TrajectoryFixtureConfig tc = s.trajectory;
  tc.X_WT_start = X_WTp_start;
  tc.X_WG = s.X_WBp_twin * X_TpSp_nominal_.inverse();
  fixture_.emplace(tc, s.visual_servoing, s.arbitrator);
  if (condition_ == CubesatCondition::kVispServo) {
    // Same spring as the VS fixture at the feature level: D * lambda = stiffness.
    servo::VispServoFixtureConfig vc;
    vc.K = s.scene.camera.K();
    vc.X_TC = X_TpC_;  // C on T'
    vc.damping_n_s_per_m = s.visual_servoing.stiffness_n_per_m / vc.gain_per_s;
    vc.rotational_damping_nm_s_per_rad =
        s.visual_servoing.rotational_stiffness_nm_per_rad / vc.gain_per_s;
    visp_.emplace(vc, connector_w_m_, connector_h_m_);
    fixture_->SetVisualServoingLeg(&*visp_);
  }
}

FixtureCommand CubesatFixture::Update(Stamp stamp, const Isometry3d& X_WTp,
                                      const core::Vector6d& V_WT_W, const Isometry3d& X_TpSp,
                                      const core::TargetPose& target) {
  core::Vector6d w_Tp = core::Vector6d::Zero();
  FixtureCommand c;
  c.stamp = stamp;
  if (condition_ == CubesatCondition::kVisionCorrected ||
      condition_ == CubesatCondition::kVispServo) {
    // visp_servo: the same multi-modal fixture and arbitration, vpServo as its VS leg.
    fixtures::MultiModalInput in;
    in.X_WT = X_WTp;
    in.V_WT_W = V_WT_W;
    in.X_TS = X_TpSp;
    in.X_WB = target.X_WB;
    in.target_valid = target.valid;
    in.target_quality = target.quality;
    const fixtures::MultiModalOutput out = fixture_->Update(in);
    w_Tp = out.w_T;
    c.beta_pb = out.weights.beta_PB(3);
    c.d_m = out.d_m;
  } else {
    const fixtures::TrajectoryFixtureOutput out = fixture_->trajectory().Update({X_WTp, V_WT_W});
    w_Tp = out.w_T;
    if (condition_ == CubesatCondition::kRotational) w_Tp.tail<3>().setZero();
  }
  c.w_Tp = w_Tp;
  return c;
}

}  // namespace vsfix::studies::internal
