// SPDX-License-Identifier: GPL-2.0-or-later
// The Micron vein-tracing task with its fixture from the vision nodes of the trial's graph
// (studies/micron/graph.h), cameras registered from a calibration motion: the calibration and the
// cameras against the true ones, the fixture against the true vein, the task error against the
// ground-truth-sample fixture, and record -> validate -> replay of one trial.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "vsfix/core/random.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/validate.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/registration/bspline_fit.h"
#include "vsfix/sim/micron_experiment.h"
#include "vsfix/sim/stereo_microscope.h"
#include "vsfix/studies/micron/graph.h"
#include "vsfix/studies/micron/replay.h"
#include "vsfix/studies/micron/vision.h"
#include "vsfix_test/lens_dataset.h"

namespace vsfix::studies {
namespace {

namespace fs = std::filesystem;

// Tolerances from the tracker's measured accuracy (tests/perception/vein_test.cpp): one frame's
// vein is within 21 um RMS / 60 um max of the truth with the true cameras, a filled one within
// 1.5 x that. The cameras are registered here (within 1 px of the true ones over the calibrated
// volume, tests/studies/micron_graph_test.cpp): 1 px is 16.7 um at the vein (0.1 m / 6000 px)
// sideways, in each camera, so a triangulated point may move sideways by up to twice that. In
// depth one pixel of disparity is 83 um (20 mm baseline); both cameras are calibrated from the
// same tip motion, so their errors are largely common and the disparity error is a fraction of a
// pixel: the tolerance below takes the lateral bound, and the measured maximum (~95 um over a
// study, README) stays inside it with ~30 um to spare. Over a whole trial (every 2 Hz update,
// most of them filled while the tool covers the vein):
constexpr double kRegistrationTolM = 2.0 * 0.1 / 6000.0;
constexpr double kFixtureRmsTolM = 25e-6;
constexpr double kFixtureMaxTolM = 1.5 * 60e-6 + kRegistrationTolM;
// Tip: the extreme point of the painted blob, 40 um off the tip's centre, plus ~1 px of disparity.
constexpr double kTipRmsTolM = 120e-6;
// Hard fixture: the tip follows its fixture, so the task error with the vision fixture may exceed
// the one with the ground-truth-sample fixture by at most the vision fixture's own error (both are
// scored against the true vein): its RMS tolerance for the RMS, its max tolerance for the max.
constexpr double kTaskRmsMarginM = kFixtureRmsTolM;
constexpr double kTaskMaxMarginM = kFixtureMaxTolM;

class MicronVision : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    truth_ = new std::vector<Eigen::Vector3d>(sim::MakeVeinPolyline(tasks_, 2000));
    scope_ = new sim::StereoMicroscope(sim::StereoMicroscopeConfig{}, *truth_);
  }
  static void TearDownTestSuite() {
    delete scope_;
    delete truth_;
  }

  void RecordShortTrial(const std::filesystem::path& dir);

  // The vein task scored against the true vein raised by the standoff, with `law` as the law's
  // fixture (ignored when a fixture source is given).
  static sim::MicronTask VeinTask(const fixtures::Fixture& law) {
    std::vector<Eigen::Vector3d> raised;
    for (std::size_t i = 0; i < truth_->size(); i += 5) {
      raised.push_back((*truth_)[i] + Eigen::Vector3d(0, 0, tasks_.standoff_m));
    }
    const fixtures::BSplineCurve truth_curve =
        registration::FitBSplineCurve(raised, {3, 40, 1e-9}).curve;
    sim::MicronTask task =
        sim::MakeVeinTask(tasks_, sim::MakeVeinPolyline(tasks_), fixtures::Fixture(truth_curve));
    task.law_fixture = fixtures::CompoundFixture({law});
    return task;
  }

  // As `vsfix experiment micron` builds the fixture of task vein: 40 samples with 20 um noise.
  static fixtures::BSplineCurve GroundTruthSampleFixture() {
    const std::vector<Eigen::Vector3d> vein = sim::MakeVeinPolyline(tasks_);
    std::mt19937_64 rng(7919 + 13);
    std::normal_distribution<double> noise(0.0, 20e-6);
    std::vector<Eigen::Vector3d> samples;
    for (int i = 0; i < 40; ++i) {
      const std::size_t j = static_cast<std::size_t>(std::lround(i * (vein.size() - 1) / 39.0));
      samples.push_back(vein[j] + Eigen::Vector3d(0, 0, tasks_.standoff_m) +
                        core::DrawVector<3>(noise, rng));
    }
    return registration::FitBSplineCurve(samples, {3, 12, 1e-3}).curve;
  }

  static MicronVisionConfig Vision() {
    MicronVisionConfig c;
    c.standoff_m = tasks_.standoff_m;
    return c;
  }

  // The vision path of a trial of session `seed`, calibrated as the study does.
  static MicronVisionInput VisionInput(const MicronVisionConfig& config, std::uint64_t seed) {
    MicronVisionInput v;
    v.scope = scope_;
    v.vein_truth_W = truth_;
    v.config = config;
    v.calibration = CalibrateMicronCameras(*scope_, config, sim::MicronToolConfig{}, seed);
    return v;
  }

  static inline const sim::MicronTaskConfig tasks_{};
  static std::vector<Eigen::Vector3d>* truth_;
  static sim::StereoMicroscope* scope_;
};
std::vector<Eigen::Vector3d>* MicronVision::truth_ = nullptr;
sim::StereoMicroscope* MicronVision::scope_ = nullptr;

TEST_F(MicronVision, HardFixtureFromVisionTracksTheTrueVeinAsWellAsTheGroundTruthFixture) {
  const fixtures::BSplineCurve gt_fixture = GroundTruthSampleFixture();
  const sim::MicronTask task = VeinTask(gt_fixture);
  const sim::MicronTrialConfig trial;
  constexpr std::uint64_t kSeed = 1;
  const sim::MicronTrialResult gt =
      RunMicronTrial(task, sim::MicronCondition::kHard, trial, kSeed).result;
  const MicronVisionInput input = VisionInput(Vision(), kSeed);
  const MicronTrialRun run =
      RunMicronTrial(task, sim::MicronCondition::kHard, trial, kSeed, &input);
  const sim::MicronTrialResult& vision = run.result;
  const MicronVisionStats& st = run.vision;
  std::printf(
      "vision fixture vs true vein: %lld updates (%lld filled, %lld failed), RMS %.1f um, max %.1f "
      "um; tip RMS %.1f um (%lld/%lld found)\nhard task error vs true vein: GT-sample fixture RMS "
      "%.1f max %.1f um, vision fixture RMS %.1f max %.1f um\n",
      static_cast<long long>(st.vein_updates), static_cast<long long>(st.vein_filled),
      static_cast<long long>(st.vein_failed), st.VeinRms() * 1e6, st.vein_max * 1e6,
      st.TipRms() * 1e6, static_cast<long long>(st.tip_found),
      static_cast<long long>(st.tip_frames), gt.rms_3d_m * 1e6, gt.max_3d_m * 1e6,
      vision.rms_3d_m * 1e6, vision.max_3d_m * 1e6);

  // The fixture came from vision at 2 Hz through the whole trace, with the tool hiding part of
  // the vein (the ICP fill was exercised) and never losing it.
  const double duration_s = task.duration_s;
  EXPECT_GE(st.vein_updates, static_cast<std::int64_t>(2.0 * duration_s));
  EXPECT_GE(st.vein_filled, 3);
  EXPECT_EQ(st.vein_failed, 0);
  EXPECT_LT(st.VeinRms(), kFixtureRmsTolM);
  EXPECT_LT(st.vein_max, kFixtureMaxTolM);
  EXPECT_EQ(st.tip_found, st.tip_frames);
  EXPECT_LT(st.TipRms(), kTipRmsTolM);

  EXPECT_LT(vision.rms_3d_m, gt.rms_3d_m + kTaskRmsMarginM);
  EXPECT_LT(vision.max_3d_m, gt.max_3d_m + kTaskMaxMarginM);
}

// The trial where the tool sat near the vein's start while an update looked fully visible (the
// stored vein projected onto red pixels everywhere) yet was not measured to that end: stored as
// the reference, it was 148 um off there. The visible-length check now treats the unmeasured end
// as hidden and fills it from the stored vein.
TEST_F(MicronVision, AnUpdateMissingAnEndIsFilledNotStored) {
  const sim::MicronTask task = VeinTask(GroundTruthSampleFixture());
  constexpr std::uint64_t kSeed = 6;
  const MicronVisionInput input = VisionInput(Vision(), kSeed);
  const MicronVisionStats st =
      RunMicronTrial(task, sim::MicronCondition::kShelving, sim::MicronTrialConfig{}, kSeed, &input)
          .vision;
  std::printf("shelving seed 6: %lld updates (%lld filled), fixture RMS %.1f um, max %.1f um\n",
              static_cast<long long>(st.vein_updates), static_cast<long long>(st.vein_filled),
              st.VeinRms() * 1e6, st.vein_max * 1e6);
  EXPECT_EQ(st.vein_failed, 0);
  EXPECT_LT(st.VeinRms(), kFixtureRmsTolM);
  EXPECT_LT(st.vein_max, kFixtureMaxTolM);
}

// The registration node is in the loop: with a calibration whose left principal point is 4 px off
// (a focus change after calibrating, 003's reason for adaptive registration), LMS follows the
// tracked tip during the vein task and the vein fixture improves; the static DLT keeps the offset.
// The task's tip moves in a near-plane 500 um above the vein, so LMS fits that plane (the
// a-priori residual falls to the tracker's noise) but cannot tell the offset from the depth
// column there: the cameras on the vein itself improve much less (printed, measured in the
// README), which is why the calibration motion comes first.
TEST_F(MicronVision, LmsAndTheIntrinsicsWindowFollowAPrincipalPointShiftDuringTheTask) {
  const sim::MicronTask task = VeinTask(GroundTruthSampleFixture());
  constexpr std::uint64_t kSeed = 2;
  constexpr double kShiftPx = 4.0;
  MicronVisionInput lms = VisionInput(Vision(), kSeed);
  Eigen::Matrix3d shift = Eigen::Matrix3d::Identity();
  shift(0, 2) = kShiftPx;
  const registration::CameraMatrix M = lms.calibration.left.M / lms.calibration.left.M(2, 3);
  lms.calibration.left.M = shift * M;
  MicronVisionInput fixed = lms;
  fixed.config.registration = MicronRegistration::kStatic;
  // The shifted calibration against the true cameras, over the same points the node scores.
  std::vector<Eigen::Vector3d> points;
  for (std::size_t i = 0; i < truth_->size(); i += 20) points.push_back((*truth_)[i]);
  MicronVisionStats start;
  start.AddCameraError(lms.calibration.left.M, lms.calibration.right.M, scope_->CameraMatrixLeft(),
                       scope_->CameraMatrixRight(), points);

  const MicronTrialRun a = RunMicronTrial(task, sim::MicronCondition::kHard, {}, kSeed, &lms);
  const MicronTrialRun b = RunMicronTrial(task, sim::MicronCondition::kHard, {}, kSeed, &fixed);
  std::printf(
      "left principal point %.0f px off: cameras vs truth %.2f px at the start, %.2f px "
      "mean over the trial with LMS; vein fixture RMS %.1f um (LMS) vs %.1f um (static); "
      "a-priori residual %.2f px (LMS) vs %.2f px (static)\n",
      kShiftPx, start.camera_px.Rms(), a.vision.camera_px.Rms(), a.vision.VeinRms() * 1e6,
      b.vision.VeinRms() * 1e6, a.vision.residual_px.Rms(), b.vision.residual_px.Rms());
  EXPECT_GT(a.vision.registration_updates, 100);
  EXPECT_EQ(b.vision.registration_updates, 0);
  // The shift is 4 px in one camera: 2.9 px RMS over both; LMS (time constant 1 / eta = 100
  // frames, a third of the task) brings the tracked tip to within the calibration's 0.5 px noise,
  // so over the whole task (transient included) the residual at least halves.
  EXPECT_GT(b.vision.residual_px.Rms(), 0.9 * kShiftPx / std::sqrt(2.0));
  EXPECT_LT(a.vision.residual_px.Rms(), 0.5 * b.vision.residual_px.Rms());
  EXPECT_LT(a.vision.camera_px.Rms(), start.camera_px.Rms());
  EXPECT_LT(a.vision.VeinRms(), b.vision.VeinRms());

  // The Ceres window of the intrinsics keeps the calibrated R, t: the same near-plane of tips
  // then determines the principal point, so the cameras recover on the vein below it too, not
  // only on the tip's plane (issue 14 item 5).
  MicronVisionInput intrinsics = lms;
  intrinsics.config.registration = MicronRegistration::kIntrinsics;
  const MicronTrialRun c =
      RunMicronTrial(task, sim::MicronCondition::kHard, {}, kSeed, &intrinsics);
  std::printf(
      "intrinsics window: cameras vs truth %.2f px mean over the trial (LMS %.2f px); vein "
      "fixture RMS %.1f um; a-priori residual %.2f px\n",
      c.vision.camera_px.Rms(), a.vision.camera_px.Rms(), c.vision.VeinRms() * 1e6,
      c.vision.residual_px.Rms());
  EXPECT_GT(c.vision.registration_updates, 100);
  EXPECT_LT(c.vision.camera_px.Rms(), a.vision.camera_px.Rms());
  EXPECT_LT(c.vision.camera_px.Rms(), 0.5 * start.camera_px.Rms());
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Records 1.5 s of the hard vision trial (seed 3) into dir / "rec": the unoccluded view and 46
// frames, enough for 4 vein updates with the tool in view.
void MicronVision::RecordShortTrial(const fs::path& dir) {
  fs::remove_all(dir);
  MicronVisionConfig vision = Vision();
  vision.record_duration_s = 1.5;
  datasets::DatasetWriter writer(dir / "rec", MicronDatasetInfo(*scope_, vision, 3));
  MicronVisionInput input = VisionInput(vision, 3);
  input.recorder = &writer;
  const sim::MicronTask task = VeinTask(GroundTruthSampleFixture());
  RunMicronTrial(task, sim::MicronCondition::kHard, sim::MicronTrialConfig{}, 3, &input);
  writer.Close();
  EXPECT_EQ(writer.frames_written(), 1u + 46u);  // the unoccluded view + 1.5 s at 30 Hz
}

TEST_F(MicronVision, RecordedTrialValidatesAndReplaysDeterministically) {
  const fs::path dir =
      fs::temp_directory_path() / ("vsfix_micron_vision_test_" + std::to_string(::getpid()));
  RecordShortTrial(dir);
  const std::vector<datasets::Problem> problems = datasets::ValidateDataset(dir / "rec");
  for (const auto& p : problems) ADD_FAILURE() << datasets::FormatProblem(p);

  apps::ReplayOptions options;
  options.dataset = (dir / "rec").string();
  options.json = (dir / "a.json").string();
  ASSERT_EQ(apps::RunReplayMicron(options), apps::kExitOk);
  options.json = (dir / "b.json").string();
  ASSERT_EQ(apps::RunReplayMicron(options), apps::kExitOk);
  const std::string a = ReadFile(dir / "a.json");
  EXPECT_EQ(a, ReadFile(dir / "b.json")) << "replay is not deterministic";
  for (const char* key : {"\"rms_3d_m\"", "\"filled_rms_3d_m\"", "\"tip\"", "\"vein\""}) {
    EXPECT_NE(a.find(key), std::string::npos) << key << " missing in " << a;
  }
  fs::remove_all(dir);
}

// The stereo microscope through a declared lens (issue 14 item 1, the vein and tip path): the
// recording's images distorted by a barrel lens that moves the border 1.4 % inwards (7 px; k2 =
// k1^2 / 2), declared in both cameras. The replay undistorts each image onto the recorded K
// before the trackers and must keep the pinhole replay's accuracy within the 1.5x; the same
// images with the lens left out must be tracked worse.
TEST_F(MicronVision, ReplayThroughADeclaredLensKeepsTheTrackersAccuracy) {
  const fs::path dir =
      fs::temp_directory_path() / ("vsfix_micron_lens_test_" + std::to_string(::getpid()));
  RecordShortTrial(dir);
  const std::unique_ptr<datasets::Dataset> ds = datasets::OpenDataset(dir / "rec");
  constexpr double kK1 = -1.0, kK2 = 0.5;
  const test::LensDataset declared(*ds, kK1, kK2, true);
  const test::LensDataset undeclared(*ds, kK1, kK2, false);
  const MicronReplayResult pinhole = ReplayMicron(*ds, dir.string());
  const MicronReplayResult lens = ReplayMicron(declared, dir.string());
  const MicronReplayResult ignored = ReplayMicron(undeclared, dir.string());
  auto row = [](const char* label, const MicronReplayResult& r) {
    std::printf("%-28s tip %zu/%zu found, RMS %.1f um; vein %lld updates, RMS %.1f um\n", label,
                static_cast<std::size_t>(r.stats.tip_found),
                static_cast<std::size_t>(r.stats.tip_frames), r.stats.TipRms() * 1e6,
                static_cast<long long>(r.stats.vein_updates), r.stats.VeinRms() * 1e6);
  };
  row("pinhole (the recording)", pinhole);
  row("lens declared", lens);
  row("the same lens, not declared", ignored);
  ASSERT_GT(pinhole.stats.tip_found, 0);
  ASSERT_GT(pinhole.stats.vein_updates, 0);
  EXPECT_EQ(lens.stats.tip_found, pinhole.stats.tip_found);
  EXPECT_LE(lens.stats.TipRms(), 1.5 * pinhole.stats.TipRms());
  EXPECT_LE(lens.stats.VeinRms(), 1.5 * pinhole.stats.VeinRms());
  EXPECT_GT(ignored.stats.TipRms(), lens.stats.TipRms());
  fs::remove_all(dir);
}

// A recording of the pinhole microscope rendered again through `scope` (the same scene: the tool
// where the recorded truth has it, each frame's render seed as the trial drew it), the lens
// declared in both cameras when `declare`. The same path and noise as the recording, so a
// comparison of the two replays isolates the lens.
class RerenderedDataset final : public datasets::Dataset {
 public:
  RerenderedDataset(const datasets::Dataset& inner, const sim::StereoMicroscope& scope,
                    std::uint64_t seed, bool declare)
      : inner_(inner), scope_(scope), seed_(seed), info_(inner.info()) {
    const auto& k = scope.config().distortion;
    if (declare) {
      for (datasets::CameraInfo& c : info_.cameras) c.distortion.assign(k.data(), k.data() + 5);
    }
    for (const datasets::GroundTruthSample& g : inner.ground_truth()) {
      if (g.object == "tip") tip_at_[g.stamp.ns] = g.X_FO.translation();
    }
  }
  const datasets::DatasetInfo& info() const override { return info_; }
  const std::vector<datasets::FrameRecord>& frames() const override { return inner_.frames(); }
  const std::vector<datasets::RobotSample>& robot() const override { return inner_.robot(); }
  const std::vector<datasets::GroundTruthSample>& ground_truth() const override {
    return inner_.ground_truth();
  }
  const std::vector<datasets::KeypointSample>& keypoints() const override {
    return inner_.keypoints();
  }
  core::ImageFrame LoadFrame(std::size_t i) const override {
    core::ImageFrame frame = inner_.LoadFrame(i);
    // Frame 0 is the unoccluded view (VeinTrackerNode's seed); frame n the trial's camera frame
    // n - 1 (CameraNode's seed).
    const auto it = tip_at_.find(frame.stamp.ns);
    const Eigen::Vector3d tip =
        it != tip_at_.end() ? it->second : Eigen::Vector3d::Constant(std::nan(""));
    const std::uint64_t seed = seed_ * 1000003 + (frame.index == 0 ? 999983 : frame.index - 1);
    sim::StereoFrame rendered = scope_.Render(tip, seed);
    frame.left = rendered.left;
    frame.right = rendered.right;
    return frame;
  }

 private:
  const datasets::Dataset& inner_;
  const sim::StereoMicroscope& scope_;
  std::uint64_t seed_;
  datasets::DatasetInfo info_;
  std::map<std::int64_t, Eigen::Vector3d> tip_at_;
};

// The microscope itself drawn through a lens (issue 14 item 1, end to end: the renderer casts each
// pixel's ray through the inverse lens, tests/sim/stereo_microscope_test.cpp). Replay: the short
// recording rendered again through k1 = -0.1 and -0.2 (1-9 px at this field's edges: its principal
// points lie 600 px beside the image), the lens declared, keeps the pinhole replay's accuracy
// within the 1.5x; with the lens left out (the recorded, unregistered cameras) it is far
// worse.
TEST_F(MicronVision, ReplayOfTheMicroscopeDrawnThroughALensKeepsTheTrackersAccuracy) {
  const fs::path dir =
      fs::temp_directory_path() / ("vsfix_micron_scope_lens_" + std::to_string(::getpid()));
  RecordShortTrial(dir);
  const std::unique_ptr<datasets::Dataset> ds = datasets::OpenDataset(dir / "rec");
  // Rendered again without a lens, the frames are the recorded ones (PNG is lossless): the
  // re-rendering is the recorded scene.
  const RerenderedDataset same(*ds, *scope_, 3, false);
  for (const std::size_t i : {std::size_t{0}, std::size_t{20}}) {
    const core::ImageFrame a = ds->LoadFrame(i), b = same.LoadFrame(i);
    EXPECT_EQ(cv::norm(a.left, b.left, cv::NORM_INF), 0.0) << "frame " << i;
    EXPECT_EQ(cv::norm(a.right, b.right, cv::NORM_INF), 0.0) << "frame " << i;
  }
  const MicronReplayResult pinhole = ReplayMicron(*ds, dir.string());
  ASSERT_GT(pinhole.stats.tip_found, 0);
  ASSERT_GT(pinhole.stats.vein_updates, 0);
  auto row = [](const std::string& label, const MicronReplayResult& r) {
    std::printf("%-30s tip %lld/%lld found, RMS %.1f um; vein %lld updates, RMS %.1f um\n",
                label.c_str(), static_cast<long long>(r.stats.tip_found),
                static_cast<long long>(r.stats.tip_frames), r.stats.TipRms() * 1e6,
                static_cast<long long>(r.stats.vein_updates), r.stats.VeinRms() * 1e6);
  };
  row("pinhole (the recording)", pinhole);
  for (const double k1 : {-0.1, -0.2}) {
    sim::StereoMicroscopeConfig config;
    config.distortion[0] = k1;
    const sim::StereoMicroscope scope(config, *truth_);
    const MicronReplayResult lens =
        ReplayMicron(RerenderedDataset(*ds, scope, 3, true), dir.string());
    row("k1 " + std::to_string(k1).substr(0, 4) + ", declared", lens);
    EXPECT_EQ(lens.stats.tip_found, pinhole.stats.tip_found) << "k1 " << k1;
    EXPECT_LE(lens.stats.TipRms(), 1.5 * pinhole.stats.TipRms()) << "k1 " << k1;
    EXPECT_LE(lens.stats.VeinRms(), 1.5 * pinhole.stats.VeinRms()) << "k1 " << k1;
    if (k1 != -0.2) continue;
    const MicronReplayResult ignored =
        ReplayMicron(RerenderedDataset(*ds, scope, 3, false), dir.string());
    row("k1 -0.2, not declared", ignored);
    EXPECT_GT(ignored.stats.TipRms(), 2.0 * lens.stats.TipRms());
    EXPECT_GT(ignored.stats.VeinRms(), 2.0 * lens.stats.VeinRms());
  }
  fs::remove_all(dir);
}

// The closed loop on the microscope with a lens: its vision nodes undistort both images with the
// scope's model before calibration, registration and tracking, and its recording declares the
// lens. Each lens changes the registered cameras a little, so the tool's path and its occlusions
// differ between the trials; the figures are over the whole trial (356 frames, 25 vein updates).
TEST_F(MicronVision, TheLoopOnTheMicroscopeWithALensKeepsItsAccuracy) {
  const fs::path dir =
      fs::temp_directory_path() / ("vsfix_micron_loop_lens_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const sim::MicronTask task = VeinTask(GroundTruthSampleFixture());
  constexpr std::uint64_t kSeed = 3;
  auto run = [&](double k1) {
    sim::StereoMicroscopeConfig config;
    config.distortion[0] = k1;
    const sim::StereoMicroscope scope(config, *truth_);
    MicronVisionConfig vision = Vision();
    vision.record_duration_s = 0.2;
    const fs::path rec = dir / std::to_string(k1);
    datasets::DatasetWriter writer(rec, MicronDatasetInfo(scope, vision, kSeed));
    MicronVisionInput input;
    input.scope = &scope;
    input.vein_truth_W = truth_;
    input.config = vision;
    input.calibration = CalibrateMicronCameras(scope, vision, sim::MicronToolConfig{}, kSeed);
    input.recorder = &writer;
    const MicronVisionStats st =
        RunMicronTrial(task, sim::MicronCondition::kHard, sim::MicronTrialConfig{}, kSeed, &input)
            .vision;
    writer.Close();
    std::printf(
        "k1 %+.1f: DLT vs true cameras %.2f px; tip RMS %.1f um (%lld/%lld found); vision "
        "fixture RMS %.1f um; cameras during the trial %.2f px RMS\n",
        k1, input.calibration.truth_rms_px, st.TipRms() * 1e6, static_cast<long long>(st.tip_found),
        static_cast<long long>(st.tip_frames), st.VeinRms() * 1e6, st.camera_px.Rms());
    // The recording declares the lens of both cameras.
    const std::unique_ptr<datasets::Dataset> ds = datasets::OpenDataset(rec);
    for (const datasets::CameraInfo& c : ds->info().cameras) {
      if (k1 == 0.0) {
        EXPECT_TRUE(c.distortion.empty()) << c.name;
      } else {
        EXPECT_EQ(c.distortion, std::vector<double>({k1, 0.0, 0.0, 0.0, 0.0})) << c.name;
      }
    }
    return std::make_pair(input.calibration.truth_rms_px, st);
  };
  const auto [pinhole_dlt_px, pinhole] = run(0.0);
  ASSERT_GT(pinhole.tip_found, 0);
  ASSERT_GT(pinhole.vein_updates, 0);
  for (const double k1 : {-0.1, -0.2}) {
    const auto [dlt_px, lens] = run(k1);
    EXPECT_LE(dlt_px, 1.5 * pinhole_dlt_px) << "k1 " << k1;
    EXPECT_EQ(lens.tip_found, pinhole.tip_found) << "k1 " << k1;
    EXPECT_LE(lens.TipRms(), 1.5 * pinhole.TipRms()) << "k1 " << k1;
    EXPECT_LE(lens.VeinRms(), 1.5 * pinhole.VeinRms()) << "k1 " << k1;
    EXPECT_LE(lens.camera_px.Rms(), 1.5 * pinhole.camera_px.Rms()) << "k1 " << k1;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vsfix::studies
