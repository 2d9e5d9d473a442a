// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The CubeSat scenario of paper 000 (DESIGN.md section 5, scenario 1) as a dataflow graph run by
// core::ReplayScheduler in simulated time:
//
//   world (1 kHz: sim::CubesatWorld) --robot_state--> localiser --> target_filter (LowPassNode)
//     |  ^  |                                                           '-- 1 ms --> fixture
//     |  |  '--robot_state--> fixture (1 kHz, the condition's) --> controller (1 kHz, coupling)
//     |  '------------- command (1 ms edge: the closing edge's one-tick delay) ----'
//     '--truth--> camera (30 Hz, renders from the TRUE poses) --image--> detector (15-30 ms
//                 modelled latency: grasped subsystem + ConnectorDetector) --measurement-->
//                 localiser (RobotStateBuffer: X_WT at the IMAGE stamp, ConnectorTracker in W)
//     detector --in_hand--> in_hand_hold (HoldNode, 1 kHz) -- 1 ms --> fixture
//
// Frames: one convention outside the simulator, the insertion convention (z along the insertion
// direction, away from the camera; written with a prime where the simulator's own frames are
// near): robot states, perception, the fixtures, the recordings and the replay all use T', S', B'.
// The simulator's rigid-body world (sim/cubesat_world.h: arm, mating, operator) keeps its internal
// T, S, B with z out of the backplane (T' = T F, F = RotX(pi)); the conversion happens in one
// place: the world node publishes X_WT' and the controller node turns the fixture's wrench on T'
// into the arm's on T (and CubesatScenario::Finalize derives X_TpC and X_WBp_twin once).

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "vsfix/core/config.h"
#include "vsfix/core/live.h"
#include "vsfix/core/schema.h"
#include "vsfix/core/transform.h"
#include "vsfix/datasets/dataset.h"
#include "vsfix/fixtures/arbitrator.h"
#include "vsfix/perception/camera_source_node.h"
#include "vsfix/perception/connector.h"
#include "vsfix/sim/cubesat_scene.h"
#include "vsfix/sim/cubesat_world.h"

namespace vsfix::datasets {
class DatasetWriter;
}

namespace vsfix::studies {

/// The experiment's conditions (000 section V): full multi-modal fixture, the trajectory fixture
/// alone (static position from the digital twin), the trajectory fixture's rotational guidance
/// only; and (issue 3's comparison) the multi-modal fixture with the VS fixture replaced by
/// servo::VispServoFixture (vpServo IBVS on the connector's 4 corners, as seen from the current
/// camera pose: the corners of the tracked, latency-compensated detection re-projected each tick,
/// with their depths; the raw corners_px of the last image held between images go stale as the
/// camera moves and pushed ~100 N mean against the operator), arbitrated the same way. Its Update
/// allocates on every call (vpServo's matrices), so that condition is not an allocation-free tick.
enum class CubesatCondition { kVisionCorrected, kStatic, kRotational, kVispServo };
inline constexpr CubesatCondition kCubesatConditions[] = {
    CubesatCondition::kVisionCorrected, CubesatCondition::kStatic, CubesatCondition::kRotational,
    CubesatCondition::kVispServo};
const char* ToString(CubesatCondition condition);

/// A perturbation of the true target from the digital twin: along the rails (B's y) or about z.
struct CubesatPerturbation {
  const char* name;
  double offset_m;
  double yaw_rad;
};
/// centre, front (+5 mm), back (-5 mm), left (+6 deg), right (-6 deg).
const std::vector<CubesatPerturbation>& CubesatPerturbations();

/// The fixture gains 000 shares between its trajectory and visual-servoing fixtures (one stiffness
/// for both ends of the trajectory and the VS spring, one damping, ...); Finalize() hands them to
/// CubesatScenario::trajectory, visual_servoing and arbitrator.
struct CubesatFixtureGains {
  double stiffness_n_per_m = 4000.0;
  double middle_stiffness_n_per_m = 1500.0;
  double damping_n_s_per_m = 80.0;
  double rotational_stiffness_nm_per_rad = 50.0;
  double rotational_damping_nm_s_per_rad = 2.0;
  double approach_length_m = 0.1;
  double max_beta_rate_per_s = 0.0;
  /// The commanded wrench's limits (fixtures::WrenchLimiter; 0 = that limit off).
  double max_force_n = 0.0;
  double max_torque_nm = 0.0;
  double max_force_step_n = 0.0;
  double max_torque_step_nm = 0.0;
  /// The fixture's checks of its inputs: a robot state older than this is stale (the wrench fades
  /// out at the slew limit); a target farther than the gate from the last one accepted is refused.
  double robot_state_timeout_s = 0.01;
  double target_jump_gate_m = 0.02;
  /// The arbitration rule (fixtures::ArbitratorConfig::rule): 000's eq. (8) on found / not found,
  /// or eq. (8) scaled by g(q) of the target's quality; with g's two levels and the edge-fit
  /// residual of half quality. The quality's other two scales are the detector's minimum visible
  /// fraction and the tracker's match gate (Finalize).
  fixtures::ArbitrationRule arbitration = fixtures::ArbitrationRule::kBinary;
  double quality_off = 0.2;
  double quality_full = 0.6;
  double quality_residual_px = 1.0;

  template <class Archive>
  void Serialize(Archive& a) {
    a.Field("stiffness_n_per_m", stiffness_n_per_m, core::Positive(),
            "trajectory fixture ends and visual-servoing spring (N/m; 000: 4000)");
    a.Field("middle_stiffness_n_per_m", middle_stiffness_n_per_m, core::Positive(),
            "trajectory fixture stiffness mid-way (N/m)");
    a.Field("damping_n_s_per_m", damping_n_s_per_m, core::NonNegative(),
            "translational damping of both fixtures (N s/m)");
    a.Field("rotational_stiffness_nm_per_rad", rotational_stiffness_nm_per_rad, core::NonNegative(),
            "orientation spring of both fixtures (N m/rad)");
    a.Field("rotational_damping_nm_s_per_rad", rotational_damping_nm_s_per_rad, core::NonNegative(),
            "orientation damping of both fixtures (N m s/rad)");
    a.Field("approach_length_m", approach_length_m, core::NonNegative(),
            "straight final approach along the insertion axis (m)");
    a.Field("max_beta_rate_per_s", max_beta_rate_per_s, core::NonNegative(),
            "arbitrator slew limit on the weights (1/s; 0 = eq. (8) as is)");
    a.Field("max_force_n", max_force_n, core::NonNegative(),
            "limit on the commanded force |f| at every tick (N; 0 = none)");
    a.Field("max_torque_nm", max_torque_nm, core::NonNegative(),
            "limit on the commanded torque |tau| at every tick (N m; 0 = none)");
    a.Field("max_force_step_n", max_force_step_n, core::NonNegative(),
            "slew limit: largest change of the commanded force per tick (N; 0 = none)");
    a.Field("max_torque_step_nm", max_torque_step_nm, core::NonNegative(),
            "slew limit: largest change of the commanded torque per tick (N m; 0 = none)");
    a.Field("robot_state_timeout_s", robot_state_timeout_s, core::AboveUpTo(0.0, 1.0),
            "a robot state older than this is stale: the wrench fades out (s)");
    a.Field("target_jump_gate_m", target_jump_gate_m, core::Positive(),
            "a target farther than this from the last accepted one (the twin's before the first) "
            "is refused (m)");
    a.Field("arbitration", arbitration,
            {{"binary", fixtures::ArbitrationRule::kBinary},
             {"quality", fixtures::ArbitrationRule::kQuality}},
            "beta_VS from found / not found (000 eq. (8)) or scaled by g(q) of the target's "
            "vision quality (docs/arbitration.md)");
    a.Field("quality_off", quality_off, core::FromBelow(0.0, 1.0),
            "quality rule: g(q) = 0 at and below this quality");
    a.Field("quality_full", quality_full, core::AboveUpTo(0.0, 1.0),
            "quality rule: g(q) = 1 at and above this quality (> quality_off)");
    a.Field("quality_residual_px", quality_residual_px, core::Positive(),
            "quality rule: edge-fit RMS residual that halves the quality (px)");
  }
};

/// Faults injected into the loop at node boundaries (issue 10, item 5; studies/src/cubesat/
/// faults.h): the camera edge, the detector's output, the robot-state edge and the fixture's
/// target. Times are seconds after the run's first message (the trial's start; a replay: the
/// recording's first sample). A duration, rate or size of 0 is no fault (the default: then no
/// injector is in the graph). Random draws come from a seed derived from the trial's seed.
struct CubesatFaults {
  double camera_dropout_start_s = 3.5;
  double camera_dropout_s = 0.0;
  double frame_drop_rate = 0.0;
  double frame_duplicate_rate = 0.0;
  double detector_nan_start_s = 3.5;
  double detector_nan_s = 0.0;
  double robot_state_stop_start_s = 3.5;
  double robot_state_stop_s = 0.0;
  double stamp_jump_at_s = 3.5;
  double stamp_jump_back_ms = 0.0;
  double target_jump_at_s = 3.5;
  double target_jump_s = 1.0;
  double target_jump_m = 0.0;
  // Faults of the image itself, rendered by the camera (sim::CubesatScene), not injected at an
  // edge: the detector sees only the pixels. A ramp rises linearly from its start over its
  // length to its level and stays there.
  double blur_ramp_start_s = 2.0;
  double blur_ramp_s = 4.0;
  double blur_ramp_sigma_px = 0.0;  ///< optical blur reached (px; <= camera.blur_sigma_px: none)
  double occlusion_ramp_start_s = 2.0;
  double occlusion_ramp_s = 4.0;
  double occlusion_ramp_fraction = 0.0;  ///< share of the target's height covered (0 = none)
  /// A lens the detector does not know: the camera draws through k1 (and k2 = k1^2 / 2, which
  /// keeps the lens monotonic over the field) on top of camera.distortion; the detector
  /// undistorts with camera.distortion only (0 = none).
  double lens_unmodelled_k1 = 0.0;

  /// Whether a fault of the image (blur ramp, occlusion ramp, unmodelled lens) is configured.
  bool AnyRendered() const {
    return blur_ramp_sigma_px > 0 || occlusion_ramp_fraction > 0 || lens_unmodelled_k1 != 0;
  }

  /// Whether any fault at a node boundary (an injector) is configured.
  bool Any() const {
    return camera_dropout_s > 0 || frame_drop_rate > 0 || frame_duplicate_rate > 0 ||
           detector_nan_s > 0 || robot_state_stop_s > 0 || stamp_jump_back_ms > 0 ||
           (target_jump_m > 0 && target_jump_s > 0);
  }

  template <class Archive>
  void Serialize(Archive& a) {
    a.Field("camera_dropout_start_s", camera_dropout_start_s, core::In(0.0, 3600.0),
            "camera dropout: start (s)");
    a.Field("camera_dropout_s", camera_dropout_s, core::In(0.0, 3600.0),
            "camera dropout: no frame delivered for this long (s; 0 = none)");
    a.Field("frame_drop_rate", frame_drop_rate, core::In(0.0, 1.0),
            "each frame lost on the way with this probability");
    a.Field("frame_duplicate_rate", frame_duplicate_rate, core::In(0.0, 1.0),
            "each delivered frame delivered twice with this probability");
    a.Field("detector_nan_start_s", detector_nan_start_s, core::In(0.0, 3600.0),
            "detector returning NaN: start (s)");
    a.Field("detector_nan_s", detector_nan_s, core::In(0.0, 3600.0),
            "detector returning NaN poses (status as it says) for this long (s; 0 = none)");
    a.Field("robot_state_stop_start_s", robot_state_stop_start_s, core::In(0.0, 3600.0),
            "robot state that stops: start (s)");
    a.Field("robot_state_stop_s", robot_state_stop_s, core::In(0.0, 3600.0),
            "the robot state repeats its last value for this long (s; 0 = none)");
    a.Field("stamp_jump_at_s", stamp_jump_at_s, core::In(0.0, 3600.0),
            "the first frame from this time on carries a stamp that jumps back (s)");
    a.Field("stamp_jump_back_ms", stamp_jump_back_ms, core::In(0.0, 10000.0),
            "by this much (ms; 0 = none)");
    a.Field("target_jump_at_s", target_jump_at_s, core::In(0.0, 3600.0),
            "the fixture's target jumps: start (s)");
    a.Field("target_jump_s", target_jump_s, core::In(0.0, 3600.0),
            "and stays displaced for this long (s)");
    a.Field("target_jump_m", target_jump_m, core::In(0.0, 1.0),
            "by this much along W's x (m; 0 = none)");
    a.Field("blur_ramp_start_s", blur_ramp_start_s, core::In(0.0, 3600.0), "blur ramp: start (s)");
    a.Field("blur_ramp_s", blur_ramp_s, core::In(0.0, 3600.0),
            "blur ramp: rises linearly over this long (s; 0 = a step)");
    a.Field("blur_ramp_sigma_px", blur_ramp_sigma_px, core::In(0.0, 10.0),
            "blur ramp: the rendered optical blur reaches this sigma and stays (px; 0 = none)");
    a.Field("occlusion_ramp_start_s", occlusion_ramp_start_s, core::In(0.0, 3600.0),
            "occlusion ramp: start (s)");
    a.Field("occlusion_ramp_s", occlusion_ramp_s, core::In(0.0, 3600.0),
            "occlusion ramp: rises linearly over this long (s; 0 = a step)");
    a.Field("occlusion_ramp_fraction", occlusion_ramp_fraction, core::In(0.0, 1.0),
            "occlusion ramp: a light strip on the backplane covers this share of the target's "
            "height from its +y side, and stays (0 = none)");
    a.Field("lens_unmodelled_k1", lens_unmodelled_k1, core::In(-0.5, 0.5),
            "the camera draws through this extra k1 (k2 = k1^2 / 2) the detector does not know "
            "(0 = none)");
  }
};

/// What the fault injectors did (their ground truth; the pipeline never sees it).
struct CubesatFaultInjections {
  int frames_withheld = 0;       ///< frames not delivered during the camera dropout
  int frames_dropped = 0;        ///< frames lost to the random drops
  int frames_undeliverable = 0;  ///< of those two, after the last frame delivered (no gap shows)
  int frames_duplicated = 0;     ///< frames delivered a second time
  int stamps_jumped = 0;         ///< frames sent with a stamp moved back
  int nan_detections = 0;        ///< measurements turned to NaN
  int robot_states_frozen = 0;   ///< robot states replaced by the last one before the stop
  int target_jump_samples = 0;   ///< valid targets moved
  CubesatFaultInjections& operator+=(const CubesatFaultInjections& o);
};

/// The faults the pipeline detected (each by its own check; see faults.h) and what the injectors
/// did, for a run's report.
struct CubesatFaultReport {
  int frames_dropped = 0;             ///< detector: gaps in the frame indices
  int frames_duplicate_rejected = 0;  ///< detector: a frame (index and stamp) seen again
  int stamps_rejected = 0;            ///< detector: a new frame whose stamp does not increase
  int nan_detections_rejected = 0;    ///< localiser: non-finite pose or visible fraction
  int camera_losses = 0;              ///< localiser: camera silent > vision.camera_timeout_s
  double camera_lost_s = 0.0;         ///< ... total time declared lost
  int robot_state_stale_ticks = 0;    ///< fixture: ticks on a state > robot_state_timeout_s old
  /// fixture run on every state (a recording's, live): states it reached more than
  /// robot_state_timeout_s after their stamp (behind its input; not a fault of the data)
  int robot_states_late = 0;
  int target_jumps_rejected = 0;        ///< fixture: targets beyond target_jump_gate_m
  std::int64_t nonfinite_wrenches = 0;  ///< fixture: non-finite wrenches caught by the limiter
  CubesatFaultInjections injected;
  /// Whether the pipeline saw any fault.
  bool Any() const {
    return frames_dropped || frames_duplicate_rejected || stamps_rejected ||
           nan_detections_rejected || camera_losses || robot_state_stale_ticks ||
           target_jumps_rejected || nonfinite_wrenches;
  }
};

/// The commanded fixture wrench over a run, every control tick (force and torque on the tool, T'
/// axes, after the limiter).
struct CubesatWrenchStats {
  std::int64_t ticks = 0;
  double max_force_step_n = 0.0;    ///< largest |f_k - f_k-1|
  double max_torque_step_nm = 0.0;  ///< largest |tau_k - tau_k-1|
  double peak_force_n = 0.0;
  double peak_torque_nm = 0.0;
  std::int64_t nonfinite = 0;  ///< ticks with a non-finite wrench (must stay 0)
  void Add(const core::Vector6d& w_Tp);

 private:
  core::Vector6d last_ = core::Vector6d::Zero();
};

/// Every parameter of one trial (scenarios/cubesat.yaml). Geometry is made consistent by
/// Finalize(): the loop's camera and in-hand connector are derived from the scene's.
struct CubesatScenario {
  CubesatCondition condition = CubesatCondition::kVisionCorrected;
  std::string perturbation = "centre";
  /// A calibration file (registration/calibration_file.h): its camera replaces camera.width_px
  /// ... camera.distortion, and an eye-in-hand result the in-hand camera's pose on T'.
  std::string camera_calibration;
  std::uint64_t seed = 1;  ///< participant and operator noise; renderer and latency seeds too
  /// How the participants differ, vary from trial to trial and learn (sim::DrawParticipant,
  /// sim::DrawTrialOperator); the seed picks the participant, so trial k of every condition is
  /// the same person (000's within-subject design).
  sim::ParticipantVariability participants;
  /// The participant's measured trial in its session (1-based; the experiment sets it from 000
  /// Fig. 8's order); 0 = the participant as drawn, without practice or trial-to-trial variation.
  int session_trial = 0;
  int trials = 3;   ///< experiment: trials per condition x perturbation
  int threads = 2;  ///< experiment: worker threads
  /// loop.op is the mean participant (each trial draws its own from it, CubesatParticipant) and
  /// loop.seed is replaced by `seed` when a trial runs.
  sim::CubesatLoopConfig loop;
  sim::CubesatSceneConfig scene;
  sim::InHandOffset in_hand{0.001, 0.0};  ///< true displacement of the grasped subsystem
  perception::ConnectorDetectorConfig detector;
  perception::ConnectorTrackerConfig tracker;
  fixtures::TrajectoryFixtureConfig trajectory;  ///< gains; geometry set at the trial's start
  fixtures::VisualServoingFixtureConfig visual_servoing;
  fixtures::ArbitratorConfig arbitrator;
  double camera_rate_hz = 30.0;
  double latency_min_s = 0.015;  ///< detector latency, uniform in [min, max] (DESIGN.md section 3)
  double latency_max_s = 0.030;
  bool latency_compensation = true;    ///< X_WT at the image stamp (true) or at arrival (ablation)
  double target_lowpass_tau_s = 0.05;  ///< 30 Hz target -> 1 kHz fixture low-pass
  double camera_timeout_s = 0.2;       ///< no measurement for this long: the camera is lost
  /// Handed to trajectory, visual_servoing and arbitrator by Finalize(), which overwrites their
  /// gains (set these, not those).
  CubesatFixtureGains fixtures;
  CubesatFaults faults;  ///< none by default
  /// Derived (Finalize(); replay: from the recording), in the insertion convention that every
  /// frame outside the simulator's rigid-body world uses: the camera on the tool, X_T'C, and the
  /// digital twin's target B' in W.
  core::Isometry3d X_TpC = core::Isometry3d::Identity();
  core::Isometry3d X_WBp_twin = core::Isometry3d::Identity();

  /// The scenario file's keys (core/schema.h): every key, its range and its meaning, once.
  template <class Archive>
  void Serialize(Archive& a) {
    a.Field("condition", condition,
            {{"vision_corrected", CubesatCondition::kVisionCorrected},
             {"static", CubesatCondition::kStatic},
             {"rotational", CubesatCondition::kRotational},
             {"visp_servo", CubesatCondition::kVispServo}},
            "the fixture of the trial (000 section V; visp_servo: vpServo as the VS leg)");
    a.Field("perturbation", perturbation,
            "true target against the twin: centre, front (+5 mm), back (-5 mm), left (+6 deg), "
            "right (-6 deg)");
    a.Field("seed", seed, core::NonNegative(), "participant and every noise seed");
    a.Field("trials", trials, core::In(1, 1000),
            "experiment: trials per condition x perturbation (participants)");
    a.Field("threads", threads, core::In(1, 64), "experiment: worker threads");
    a.Field("timeout_s", loop.timeout_s, core::AboveUpTo(0.0, 3600.0),
            "a trial ends unmated after this long (s)");
    a.Section("camera", [&](auto& c) {
      c.Field("calibration", camera_calibration,
              "a `vsfix calibrate ... --out` file: its camera replaces width_px .. distortion, "
              "its eye-in-hand eMc the camera's pose on the tool T' (empty: none)");
      c.Field("rate_hz", camera_rate_hz, core::AboveUpTo(0.0, 200.0), "in-hand camera rate (Hz)");
      c.Field("width_px", scene.camera.width_px, core::In(1, 16384), "image width (px)");
      c.Field("height_px", scene.camera.height_px, core::In(1, 16384), "image height (px)");
      c.Field("fx_px", scene.camera.fx_px, core::Positive(), "focal length x (px)");
      c.Field("fy_px", scene.camera.fy_px, core::Positive(), "focal length y (px)");
      c.Field("cx_px", scene.camera.cx_px, core::Finite(), "principal point x (px)");
      c.Field("cy_px", scene.camera.cy_px, core::Finite(), "principal point y (px)");
      c.Field("distortion", scene.camera.distortion, core::In(-10.0, 10.0),
              "lens distortion k1 k2 p1 p2 k3 (OpenCV's model; all 0: pinhole): the renderer "
              "draws through it, the detector undistorts each image");
      c.Field("noise_sigma_gray", scene.noise_sigma_gray, core::NonNegative(),
              "sensor noise (gray levels)");
      c.Field("blur_sigma_px", scene.blur_sigma_px, core::In(0.0, 10.0), "optical blur (px)");
      c.Field("illumination_gain_range", scene.illumination_gain_range, core::FromBelow(0.0, 1.0),
              "lighting gain uniform in [1 - r, 1 + r] per frame");
      c.Field("illumination_gradient", scene.illumination_gradient, core::FromBelow(0.0, 1.0),
              "lighting gradient across the image");
      c.Field("vignetting", scene.vignetting, core::FromBelow(0.0, 1.0),
              "the image corners get 1 - this of the centre's light");
    });
    a.Section("connector", [&](auto& c) {
      c.Field("width_m", scene.connector_width_m, core::Positive(), "housing width (m)");
      c.Field("height_m", scene.connector_height_m, core::Positive(), "housing height (m)");
      c.Field("corner_radius_m", scene.connector_corner_radius_m, core::NonNegative(),
              "rendered corner radius (m; the detector assumes sharp corners)");
      c.Field("specular_gray", scene.specular_gray, core::In(0.0, 255.0),
              "glossy housings: highlight peak where the surface faces the ray (gray levels; 0 = "
              "matte)");
      c.Field("specular_spread_deg", scene.specular_spread_deg, core::AboveUpTo(0.0, 45.0),
              "highlight falls as exp(-theta^2 / (2 this^2)), theta normal-to-ray (deg)");
    });
    a.Section("board", [&](auto& c) {
      c.Field("silkscreen_offset_m", scene.silkscreen_offset_m, core::In(0.0, 0.005),
              "bright silkscreen outline this far outside every backplane housing (m; 0 = none)");
      c.Field("silkscreen_width_m", scene.silkscreen_width_m, core::AboveUpTo(0.0, 0.002),
              "its line width (m)");
      c.Field("silkscreen_gray", scene.silkscreen_gray, core::In(0.0, 255.0), "its albedo");
      c.Field("pad_pitch_m", scene.pad_pitch_m, core::In(0.0, 0.01),
              "solder pads along both long sides of every backplane housing at this pitch (m; 0 = "
              "none)");
      c.Field("pad_width_m", scene.pad_width_m, core::Positive(), "pad width along the side (m)");
      c.Field("pad_length_m", scene.pad_length_m, core::AboveUpTo(0.0, 0.005),
              "pad length across the side (m)");
      c.Field("pad_gap_m", scene.pad_gap_m, core::In(0.0, 0.005),
              "gap between housing and pads (m)");
      c.Field("pad_gray", scene.pad_gray, core::In(0.0, 255.0), "pad albedo (tinned copper)");
      c.Field("label_prefix", scene.label_prefix,
              "silkscreen reference designators <prefix>1, 2, ... beside every backplane "
              "connector's +x end (target first; \"\" = none)");
      c.Field("label_height_m", scene.label_height_m, core::In(0.2e-3, 0.005),
              "their glyph height (m)");
      c.Field("label_offset_m", scene.label_offset_m, core::In(0.0, 0.01),
              "gap between the housing's end and its label (m)");
      c.Field("label_gray", scene.label_gray, core::In(0.0, 255.0), "their albedo");
    });
    a.Section("in_hand", [&](auto& c) {
      c.Field("dz_m", in_hand.dz_m, core::In(-0.005, 0.005),
              "true displacement of the grasped subsystem along camera z (m)");
      c.Field("ry_rad", in_hand.ry_rad, core::In(-0.05, 0.05),
              "true rotation of the grasped subsystem about the connector's y (rad)");
    });
    a.Section("vision", [&](auto& c) {
      c.Field("latency_min_s", latency_min_s, core::FromBelow(0.0, 1.0),
              "detector latency, uniform in [min, max] (s)");
      c.Field("latency_max_s", latency_max_s, core::FromBelow(0.0, 1.0), "(s, >= latency_min_s)");
      c.Field("latency_compensation", latency_compensation,
              "X_WT at the image stamp (true) or at arrival (the ablation)");
      c.Field("target_lowpass_tau_s", target_lowpass_tau_s, core::Positive(),
              "30 Hz target -> 1 kHz fixture low-pass (s)");
      c.Field("camera_timeout_s", camera_timeout_s, core::AboveUpTo(0.0, 60.0),
              "no measurement for this long: camera lost, the target invalid (s)");
      c.Field("gate_translation_m", detector.gate_translation_m, core::Positive(),
              "candidate gate around the twin's target (m)");
      c.Field("gate_rotation_rad", detector.gate_rotation_rad, core::Positive(),
              "candidate gate around the twin's target (rad)");
      c.Field("min_visible_fraction", detector.min_visible_fraction, core::In(0.0, 1.0),
              "no update below this visible fraction (000: 0.65)");
      c.Field("tracker_alpha", tracker.alpha, core::In(1e-6, 1.0),
              "exponential smoothing of the target (000: 1/7)");
    });
    a.Section("fixtures", [&](auto& c) { fixtures.Serialize(c); });
    a.Section("coupling", [&](auto& c) {
      c.Field("motion_scale", loop.coupling.motion_scale, core::AboveUpTo(0.0, 10.0),
              "alpha of 000 eq. (2)");
      c.Field("force_feedback_scale", loop.coupling.force_feedback_scale, core::NonNegative(),
              "eq. (3): the fixture force reflected to the hand x this");
    });
    a.Section("operator", [&](auto& c) { loop.op.Serialize(c); });
    a.Section("participants", [&](auto& c) { participants.Serialize(c); });
    a.Field("session_trial", session_trial, core::In(0, 100000),
            "the participant's measured trial in its session (practice, trial-to-trial "
            "variation; 0 = neither); the experiment sets it");
    a.Section("fault", [&](auto& c) { faults.Serialize(c); });
  }

  /// Applies the perturbation, the fixture gains and the consistent geometry. Throws
  /// core::InputError (field named) for an unknown perturbation or an invalid part.
  void Finalize();
};

/// scenarios/cubesat.yaml with `overrides` (--set) applied, finalized.
CubesatScenario LoadCubesatScenarioFile(const std::string& path,
                                        const std::vector<std::string>& overrides);

/// The designed grasped subsystem as the perception knows it (never the true in-hand offset).
perception::SubsystemModel SubsystemModelOf(const sim::CubesatSceneConfig& scene);
/// The fixed frame flip F = RotX(pi) between the simulator's internal frames and the insertion
/// convention (used only at the simulator's boundary: Finalize, the world and controller nodes).
core::Isometry3d FlipX();

/// A decimated (10 ms) sample of the run.
struct CubesatTraceSample {
  double time_s = 0.0;
  bool target_valid = false;
  Eigen::Vector3d target_p_W = Eigen::Vector3d::Zero();   ///< low-passed target B' in W
  double target_yaw_rad = 0.0;                            ///< its x axis angle in W's xy plane
  Eigen::Vector3d fixture_f_W = Eigen::Vector3d::Zero();  ///< fixture force on the tool (W)
  double hand_force_n = 0.0;
  double beta_pb = 1.0;  ///< translation weight of the trajectory fixture
  double d_m = 0.0;
  double height_m = 0.0;
};

/// One measurement the localiser used (in the order it used them) and the target it gave: what a
/// replay of the recording reproduces.
struct CubesatDetectionSample {
  std::int64_t frame_index = -1;
  core::Stamp stamp;  ///< the image's exposure
  core::DetectionStatus status = core::DetectionStatus::kNotFound;
  core::Isometry3d X_CB = core::Isometry3d::Identity();  ///< B' in C, as detected
  double visible_fraction = 0.0;                         ///< as estimated from the image
  double residual_px = 0.0;                              ///< edge-fit RMS residual (px)
  double quality = 0.0;     ///< fixtures::DetectionQuality of it (0 unless used)
  core::TargetPose target;  ///< the localiser's output for it (B' in W; quality: the track's)
  double latency_s = 0.0;   ///< image stamp -> used by the localiser
};

/// The outcome of a closed-loop trial on the graph.
struct CubesatRunResult {
  sim::TrialResult trial;
  std::vector<CubesatTraceSample> trace;
  int frames = 0;                        ///< images rendered
  int detections_ok = 0;                 ///< target detections used (>= 65 % visible)
  std::vector<double> target_latency_s;  ///< image stamp -> target in the world, per detection
  std::vector<CubesatDetectionSample> detections;  ///< every measurement used (first 4096)
  double max_wrench_step_n = 0.0;  ///< largest per-tick fixture force change during hand-over
  CubesatWrenchStats wrench;       ///< the commanded wrench over every tick of the trial
  CubesatFaultReport faults;       ///< faults detected (and injected)
  double wall_time_s = 0.0;
  double speed_x_realtime = 0.0;
  core::Isometry3d X_WB_true_scene = core::Isometry3d::Identity();  ///< true B' in W
};

/// The seed of the fault injectors' random draws, derived from the trial's seed.
std::uint64_t FaultSeed(const CubesatScenario& scenario);

/// The simulated participant of `scenario` in its trial: loop.op drawn for the seed's person
/// with `participants`, then that person in `session_trial`.
sim::TeleopOperatorConfig CubesatParticipant(const CubesatScenario& scenario);

/// Runs one trial; when `recorder` is given, writes images (30 Hz), robot poses (1 kHz) and the
/// ground truth (X_CB, X_WB of the target, X_CS of the in-hand connector) into it. `stop` (may be
/// empty) is polled every 0.1 s of simulated time: when it says stop, the trial ends there (the
/// recorder holds the rows so far) and core::Interrupted is thrown.
CubesatRunResult RunCubesatTrial(const CubesatScenario& scenario,
                                 datasets::DatasetWriter* recorder = nullptr,
                                 const std::function<bool()>& stop = {});

/// The dataset.yaml content of a recording of `scenario`.
datasets::DatasetInfo CubesatDatasetInfo(const CubesatScenario& scenario);

struct CubesatDisplayFrame;  // display.h

/// What a live display shows of the trial (copied under a lock the trial log only try-locks).
struct CubesatLiveStatus {
  double time_s = 0.0;          ///< simulated trial time (1 ms per world tick run)
  const char* phase = "reach";  ///< the operator's phase (sim::ToString(OperatorPhase))
  double beta_pb = 1.0;         ///< trajectory fixture's translation weight (beta_VS = 1 - it)
  double d_m = 0.0;             ///< d of eq. (8): approach distance to the target (vision)
  double height_m = 0.0;        ///< true height of the in-hand connector above the target
  double hand_force_n = 0.0;    ///< the operator's hand force on the haptic device
  bool target_valid = false;
  bool done = false;  ///< the trial ended (mated or timed out)
};

/// How a live run ends and reports.
struct CubesatLiveOptions {
  double duration_s = 0.0;  ///< > 0: stop after this wall time; 0: when the trial ends
  double status_period_s = 0.25;
  std::function<bool()> stop_requested;  ///< polled each status period (e.g. SIGINT seen)
  /// Called each status period from the calling thread (may be empty).
  std::function<void(const CubesatLiveStatus&, const core::LiveReport&)> on_status;
  /// Set: the camera is this one (a video, image sequence or device) in place of the simulator's
  /// renderer, opened on the run's clock; the world, operator and arm stay simulated. Its images
  /// must be of the scenario's camera (scene.camera: size, intrinsics, lens).
  std::function<std::unique_ptr<perception::CameraSource>(const core::SteadyClock&)> open_camera;
  perception::CameraSourceNodeOptions camera;  ///< its watchdog (the size is the scenario's)
  /// Set: called from the calling thread with each new camera frame and what the pipeline made
  /// of it (at most every display_period_s; a frame not yet taken is replaced by the next).
  std::function<void(const CubesatDisplayFrame&)> on_frame;
  double display_period_s = 1.0 / 30.0;
};

struct CubesatLiveResult {
  CubesatRunResult run;      ///< the trial so far (wall_time_s = the live run's length)
  core::LiveReport report;   ///< per-node rates, period errors, process times, drops
  CubesatLiveStatus status;  ///< the last status
  bool interrupted = false;  ///< stopped by stop_requested
  std::optional<perception::CameraSourceReport> camera;  ///< with open_camera: what it did
};

/// The same graph as RunCubesatTrial on the wall clock through core::LiveScheduler (one thread per
/// rate group: the 1 kHz world, fixture, controller, trial log + rate transitions, the 30 Hz
/// camera, and one per triggered node: detector, localiser, recorder). Modelled latencies are
/// replay-only; here the latencies are the real ones. Returns when the trial ends, duration_s
/// passes or stop_requested() is true; the recorder's last frame is written before it returns.
CubesatLiveResult RunCubesatLive(const CubesatScenario& scenario, datasets::DatasetWriter* recorder,
                                 const CubesatLiveOptions& options);

/// Oscillation / drift of the world target and of the fixture force while the visual-servoing
/// fixture acts (beta_PB < 1): the latency ablation's figures.
struct TargetStability {
  int samples = 0;
  double target_lateral_std_m = 0.0;  ///< RMS of the target position about its mean (xy)
  double target_lateral_p2p_m = 0.0;  ///< peak-to-peak of the target's xy in W
  double target_max_error_m = 0.0;    ///< largest |xy error| against the true target
  double target_yaw_std_rad = 0.0;
  double fixture_force_std_n = 0.0;  ///< RMS of the fixture force about its mean
};
TargetStability MeasureStability(const CubesatRunResult& run);

}  // namespace vsfix::studies
