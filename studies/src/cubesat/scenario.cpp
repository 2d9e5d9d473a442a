// SPDX-License-Identifier: GPL-2.0-or-later
// The CubeSat scenario: its names, consistent geometry (Finalize), YAML read through its schema,
// and the dataset.yaml of a recording of it.
#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "vsfix/core/error.h"
#include "vsfix/core/schema.h"
#include "vsfix/fixtures/wrench_limiter.h"
#include "vsfix/registration/calibration_file.h"
#include "vsfix/studies/cubesat/graph.h"

namespace vsfix::studies {

using core::Isometry3d;

const char* ToString(CubesatCondition condition) {
  switch (condition) {
    case CubesatCondition::kVisionCorrected:
      return "vision_corrected";
    case CubesatCondition::kStatic:
      return "static";
    case CubesatCondition::kRotational:
      return "rotational";
    case CubesatCondition::kVispServo:
      return "visp_servo";
  }
  return "?";
}

const std::vector<CubesatPerturbation>& CubesatPerturbations() {
  static const std::vector<CubesatPerturbation> kAll = {
      {"centre", 0.0, 0.0},
      {"front", 0.005, 0.0},
      {"back", -0.005, 0.0},
      {"left", 0.0, 6.0 * std::numbers::pi / 180.0},
      {"right", 0.0, -6.0 * std::numbers::pi / 180.0}};
  return kAll;
}

core::Isometry3d FlipX() {
  Isometry3d F = Isometry3d::Identity();
  F.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return F;
}

perception::SubsystemModel SubsystemModelOf(const sim::CubesatSceneConfig& c) {
  perception::SubsystemModel m;
  m.X_CS_nominal = c.X_CS_nominal;
  m.connector = {c.connector_width_m, c.connector_height_m};
  m.pcb_width_m = c.pcb_width_m;
  m.pcb_height_m = c.pcb_height_m;
  m.holes_S = c.holes_S;
  m.hole_diameter_m = c.hole_diameter_m;
  return m;
}

std::uint64_t FaultSeed(const CubesatScenario& s) {
  // Its own stream: the trial's other seeds are seed * small primes + offsets.
  return s.seed * 0x9E3779B97F4A7C15ull + 0xFA0715ull;
}

sim::TeleopOperatorConfig CubesatParticipant(const CubesatScenario& s) {
  return sim::DrawTrialOperator(sim::DrawParticipant(s.loop.op, s.participants, s.seed),
                                s.participants, s.seed, s.session_trial);
}

void CubesatScenario::Finalize() {
  core::CheckSchema(*this, "cubesat");
  std::optional<Isometry3d> X_TpC_calibrated;
  if (!camera_calibration.empty()) {
    const registration::CalibrationFile c = registration::ReadCalibrationFile(camera_calibration);
    if (!c.has_camera()) {
      throw core::InputError("cubesat.camera.calibration: " + camera_calibration +
                             " holds no camera section, only a stereo DLT pair (a microscope's: "
                             "the Micron's vision.calibration reads it)");
    }
    scene.camera.width_px = c.width_px;
    scene.camera.height_px = c.height_px;
    scene.camera.fx_px = c.fx_px;
    scene.camera.fy_px = c.fy_px;
    scene.camera.cx_px = c.cx_px;
    scene.camera.cy_px = c.cy_px;
    scene.camera.distortion = c.distortion;
    if (c.hand_eye == "eye_to_hand") {
      throw core::InputError("cubesat.camera.calibration: " + camera_calibration +
                             " is an eye-to-hand calibration; the CubeSat's camera is in the "
                             "hand (eye_in_hand, eMc)");
    }
    if (c.hand_eye == "eye_in_hand") X_TpC_calibrated = c.X();
  }
  bool found = false;
  for (const CubesatPerturbation& p : CubesatPerturbations()) {
    if (perturbation == p.name) {
      loop.perturbation_m = p.offset_m;
      loop.perturbation_yaw_rad = p.yaw_rad;
      found = true;
    }
  }
  if (!found) {
    throw core::InputError(
        "cubesat.perturbation must be one of centre, front, back, left, right, "
        "got '" +
        perturbation + "'");
  }
  if (!(latency_max_s >= latency_min_s && latency_max_s < 1.0)) {
    core::FailField("cubesat.vision.latency_max_s", ">= latency_min_s and < 1", latency_max_s);
  }
  // Checked here with the scenario's key (the arbitrator's own check would name its field).
  if (!(fixtures.quality_full > fixtures.quality_off)) {
    core::FailField("cubesat.fixtures.quality_full", "> fixtures.quality_off",
                    fixtures.quality_full);
  }
  // The gains 000 shares between the two fixtures.
  trajectory.stiffness.start_stiffness_n_per_m = fixtures.stiffness_n_per_m;
  trajectory.stiffness.end_stiffness_n_per_m = fixtures.stiffness_n_per_m;
  visual_servoing.stiffness_n_per_m = fixtures.stiffness_n_per_m;
  trajectory.stiffness.middle_stiffness_n_per_m = fixtures.middle_stiffness_n_per_m;
  trajectory.damping_n_s_per_m = fixtures.damping_n_s_per_m;
  visual_servoing.damping_n_s_per_m = fixtures.damping_n_s_per_m;
  trajectory.rotational_stiffness_nm_per_rad = fixtures.rotational_stiffness_nm_per_rad;
  visual_servoing.rotational_stiffness_nm_per_rad = fixtures.rotational_stiffness_nm_per_rad;
  trajectory.rotational_damping_nm_s_per_rad = fixtures.rotational_damping_nm_s_per_rad;
  visual_servoing.rotational_damping_nm_s_per_rad = fixtures.rotational_damping_nm_s_per_rad;
  trajectory.approach_length_m = fixtures.approach_length_m;
  arbitrator.max_beta_rate_per_s = fixtures.max_beta_rate_per_s;
  // The quality rule: its own levels, and the scales the perception already has (the visible
  // fraction below which the detector stops updating, the tracker's match gate).
  arbitrator.rule = fixtures.arbitration;
  arbitrator.quality_off = fixtures.quality_off;
  arbitrator.quality_full = fixtures.quality_full;
  arbitrator.quality_residual_px = fixtures.quality_residual_px;
  arbitrator.quality_min_visible_fraction = detector.min_visible_fraction;
  arbitrator.quality_agreement_m = tracker.match_translation_m;
  vsfix::fixtures::WrenchLimiterConfig{fixtures.max_force_n, fixtures.max_torque_nm,
                                       fixtures.max_force_step_n, fixtures.max_torque_step_nm}
      .Validate();
  scene.Validate();
  perception::ConnectorModel{scene.connector_width_m, scene.connector_height_m}.Validate();
  detector.Validate();
  tracker.Validate();
  trajectory.stiffness.Validate();
  visual_servoing.Validate();
  arbitrator.Validate();
  // One geometry: the camera on the tool is where the scene has it relative to the in-hand
  // connector (X_TC = X_TS0 F X_CS_nominal^-1, X_TS0 the designed grasp), and the true in-hand
  // connector carries the in-hand displacement the perception must find.
  // A calibrated camera pose (eMc on T') comes first instead: the in-hand connector is then seen
  // where the designed grasp puts it from that camera (X_CS = X_TC^-1 X_TS0 F).
  const Isometry3d F = FlipX();
  const Isometry3d X_TS0 = sim::ImpedanceArmConfig{}.X_TS;
  if (X_TpC_calibrated) {
    loop.arm.X_TC = F * *X_TpC_calibrated;  // F is its own inverse
    scene.X_CS_nominal = loop.arm.X_TC.inverse() * X_TS0 * F;
  }
  loop.arm.X_TC = X_TS0 * F * scene.X_CS_nominal.inverse();
  scene.X_TC = loop.arm.X_TC;
  loop.arm.X_TS = loop.arm.X_TC * sim::ApplyInHandOffset(scene.X_CS_nominal, in_hand) * F;
  // The simulator's frames in the insertion convention (the one place, with the world and
  // controller nodes, where the two meet).
  X_TpC = F * loop.arm.X_TC;
  X_WBp_twin = loop.X_WB_twin * F;
  loop.Validate();
}

CubesatScenario LoadCubesatScenarioFile(const std::string& path,
                                        const std::vector<std::string>& overrides) {
  return core::LoadSchemaFile<CubesatScenario>(
      path.empty() ? std::string(VSFIX_SCENARIOS_DIR) + "/cubesat.yaml" : path, overrides);
}

datasets::DatasetInfo CubesatDatasetInfo(const CubesatScenario& s) {
  datasets::DatasetInfo info;
  info.name = std::string("cubesat-") + ToString(s.condition) + "-" + s.perturbation;
  info.scenario = "cubesat";
  info.condition = ToString(s.condition);
  info.tool_frame = "insertion";
  info.seed = s.seed;
  datasets::CameraInfo cam;
  cam.name = "left";
  cam.width_px = s.scene.camera.width_px;
  cam.height_px = s.scene.camera.height_px;
  cam.K = s.scene.camera.K();
  // OpenCV's order; a pinhole camera writes none.
  if (s.scene.camera.HasDistortion()) {
    const auto& d = s.scene.camera.distortion;
    cam.distortion.assign(d.data(), d.data() + d.size());
  }
  cam.X_TC = s.X_TpC;  // on T', the tool frame robot.csv holds
  info.cameras.push_back(cam);
  info.rates_hz["camera"] = s.camera_rate_hz;
  info.rates_hz["robot"] = s.loop.rate_hz;
  datasets::ObjectInfo target;
  target.name = "target";
  target.X_WO_nominal = s.X_WBp_twin;
  target.params["width_m"] = s.scene.connector_width_m;
  target.params["height_m"] = s.scene.connector_height_m;
  target.params["corner_radius_m"] = s.scene.connector_corner_radius_m;
  info.objects.push_back(target);
  datasets::ObjectInfo subsystem;
  subsystem.name = "subsystem";
  // Rides in the hand: its nominal pose is given in the camera frame (X_CS_nominal).
  subsystem.X_WO_nominal = s.scene.X_CS_nominal;
  info.objects.push_back(subsystem);
  return info;
}

}  // namespace vsfix::studies
