// SPDX-License-Identifier: GPL-2.0-or-later
// Replay is the closed loop's graph with the recording as its sources: on the frames a closed-loop
// trial recorded, its replay makes the same detections and target poses, and the fixture of the
// recorded condition gives the recorded trial's wrench up to what the replay cannot know (the
// twist, estimated from recorded poses; a detection delivered up to one control tick earlier,
// since a frame is played at its exposure stamp and the simulated camera ran up to 1 ms later).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>

#include "vsfix/core/error.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/studies/cubesat/replay.h"

namespace vsfix::studies {
namespace {

namespace fs = std::filesystem;

struct Recorded {
  CubesatRunResult run;
  std::unique_ptr<datasets::Dataset> dataset;
};

Recorded RecordTrial(CubesatCondition condition, const char* perturbation, const char* name,
                     double timeout_s = 30.0, const char* tool_frame = nullptr) {
  CubesatScenario s;
  s.condition = condition;
  s.perturbation = perturbation;
  s.loop.timeout_s = timeout_s;
  s.Finalize();
  const fs::path dir = fs::path(VSFIX_TEST_TMP) / "cubesat_replay" / name;
  fs::remove_all(dir);
  fs::create_directories(dir.parent_path());
  Recorded r;
  {
    datasets::DatasetInfo info = CubesatDatasetInfo(s);
    if (tool_frame) info.tool_frame = tool_frame;
    datasets::DatasetWriter writer(dir, info);
    r.run = RunCubesatTrial(s, &writer);
    writer.Close();
  }
  r.dataset = datasets::OpenDataset(dir);
  return r;
}

CubesatScenario Tuning() {
  CubesatScenario s;
  s.Finalize();
  return s;
}

TEST(CubesatReplay, SameDetectionsAndTargetsAsTheClosedLoopAndItsWrench) {
  const Recorded rec = RecordTrial(CubesatCondition::kVisionCorrected, "front", "vc_front");
  const CubesatReplayResult replay = ReplayCubesat(*rec.dataset, "vc_front", Tuning());
  EXPECT_EQ(replay.condition, CubesatCondition::kVisionCorrected);
  std::map<std::int64_t, const CubesatDetectionSample*> closed;
  for (const CubesatDetectionSample& d : rec.run.detections) closed[d.frame_index] = &d;
  ASSERT_GT(replay.detections.size(), 100u);
  int compared = 0;
  double max_target_m = 0.0, max_target_rad = 0.0;
  for (const CubesatDetectionSample& d : replay.detections) {
    const auto it = closed.find(d.frame_index);
    if (it == closed.end()) continue;
    const CubesatDetectionSample& c = *it->second;
    ++compared;
    // Same pixels, same detector, same expected pose: the same detection, bit for bit.
    EXPECT_EQ(d.status, c.status) << "frame " << d.frame_index;
    EXPECT_TRUE(d.X_CB.matrix() == c.X_CB.matrix()) << "frame " << d.frame_index;
    EXPECT_EQ(d.visible_fraction, c.visible_fraction) << "frame " << d.frame_index;
    EXPECT_EQ(d.target.valid, c.target.valid) << "frame " << d.frame_index;
    max_target_m =
        std::max(max_target_m, (d.target.X_WB.translation() - c.target.X_WB.translation()).norm());
    max_target_rad = std::max(
        max_target_rad,
        Eigen::AngleAxisd(d.target.X_WB.linear().transpose() * c.target.X_WB.linear()).angle());
  }
  // Every frame the closed loop used, less at most the last one (played after robot.csv ends).
  EXPECT_GE(compared + 1, static_cast<int>(rec.run.detections.size()));
  // The target poses go through X_WT as robot.csv stores it (a unit quaternion in 17 digits),
  // which is the closed loop's rotation to within a few ulps.
  std::printf("compared %d detections; target difference max %.3g m, %.3g rad\n", compared,
              max_target_m, max_target_rad);
  EXPECT_LT(max_target_m, 1e-12);
  EXPECT_LT(max_target_rad, 1e-12);

  // The wrench, every 10th tick: the closed loop's fixture force in W against the replay's.
  const auto& robot = rec.dataset->robot();
  const std::size_t n = std::min(rec.run.trace.size(), replay.wrench_rows.size());
  ASSERT_GT(n, 100u);
  double max_df = 0.0, peak = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const auto& row = replay.wrench_rows[k];
    const Eigen::Vector3d f_W =
        robot[10 * k].X_WT.linear() * Eigen::Vector3d(row[3], row[4], row[5]);
    max_df = std::max(max_df, (f_W - rec.run.trace[k].fixture_f_W).norm());
    peak = std::max(peak, rec.run.trace[k].fixture_f_W.norm());
  }
  std::printf("fixture force: replay vs closed loop max difference %.3g N (peak %.2f N)\n", max_df,
              peak);
  // The twist's backward difference lags the arm's by half a tick of its acceleration (a hand's
  // ~0.1 m/s^2: 5e-5 m/s, times the fixtures' damping, ~0.01 N); a target one tick early moves the
  // low-passed target by 1/50 of a sub-millimetre step (tau 50 ms, 4000 N/m: < 0.08 N). 0.05 N is
  // under 1 % of the peak; a wrong fixture or a lost target would be newtons.
  EXPECT_LT(max_df, 0.05);
}

TEST(CubesatReplay, ReplaysTheFixtureOfTheRecordedCondition) {
  // A static recording replayed through the multi-modal fixture would hand over to the VS
  // fixture (beta_PB < 1) near the target; the static condition's trajectory fixture never does.
  const Recorded st = RecordTrial(CubesatCondition::kStatic, "front", "static_front");
  const CubesatReplayResult r = ReplayCubesat(*st.dataset, "static_front", Tuning());
  EXPECT_EQ(r.condition, CubesatCondition::kStatic);
  double min_beta = 1.0;
  for (const auto& row : r.wrench_rows) min_beta = std::min(min_beta, row[1]);
  EXPECT_EQ(min_beta, 1.0) << "the static recording was replayed through another fixture";
  const Recorded vc = RecordTrial(CubesatCondition::kVisionCorrected, "front", "vc_front2");
  const CubesatReplayResult rv = ReplayCubesat(*vc.dataset, "vc_front2", Tuning());
  double min_beta_vc = 1.0;
  for (const auto& row : rv.wrench_rows) min_beta_vc = std::min(min_beta_vc, row[1]);
  EXPECT_LT(min_beta_vc, 0.5) << "vision_corrected hands over to the VS fixture";
}

// One convention in the recording: the robot's tool pose (robot.csv), the camera on the tool
// (dataset.yaml X_TC) and the ground truth in the camera compose to the ground truth in the world.
TEST(CubesatReplay, RecordingHoldsOneFrameConvention) {
  const Recorded rec = RecordTrial(CubesatCondition::kVisionCorrected, "front", "frames", 1.0);
  const datasets::Dataset& ds = *rec.dataset;
  EXPECT_EQ(ds.info().tool_frame, "insertion");
  const core::Isometry3d X_TC = *ds.info().cameras[0].X_TC;
  std::map<std::int64_t, core::Isometry3d> X_WT, X_WB;
  for (const auto& r : ds.robot()) X_WT[r.stamp.ns] = r.X_WT;
  for (const auto& g : ds.ground_truth()) {
    if (g.object == "target" && g.frame == "world") X_WB[g.stamp.ns] = g.X_FO;
  }
  int compared = 0;
  for (const auto& g : ds.ground_truth()) {
    if (g.object != "target" || g.frame != "left") continue;
    ASSERT_TRUE(X_WT.count(g.stamp.ns) && X_WB.count(g.stamp.ns));
    const core::Isometry3d X_WB_composed = X_WT[g.stamp.ns] * X_TC * g.X_FO;
    EXPECT_LT((X_WB_composed.translation() - X_WB[g.stamp.ns].translation()).norm(), 1e-9);
    EXPECT_LT((X_WB_composed.linear() - X_WB[g.stamp.ns].linear()).norm(), 1e-9);
    // The insertion convention: the tool's z and the target's z both point along the insertion
    // (the trial starts lined up to within its yaw, so they are parallel, not opposite).
    EXPECT_GT(X_WT[g.stamp.ns].linear().col(2).dot(X_WB[g.stamp.ns].linear().col(2)), 0.99);
    ++compared;
  }
  EXPECT_GT(compared, 20);
}

TEST(CubesatReplay, RefusesARecordingThatDoesNotNameItsToolFrame) {
  const Recorded old =
      RecordTrial(CubesatCondition::kVisionCorrected, "centre", "old_frames", 0.2, "");
  try {
    ReplayCubesat(*old.dataset, "old_frames", Tuning());
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("old_frames/dataset.yaml: tool_frame is missing"),
              std::string::npos)
        << e.what();
  }
}

// A recording with its ground truth, visible fractions, target size and the robot's later samples
// taken away: what replay can no longer measure or had to assume is said, not printed as zeros.
class StrippedDataset final : public datasets::Dataset {
 public:
  StrippedDataset(const datasets::Dataset& inner, std::size_t robot_samples)
      : inner_(inner),
        info_(inner.info()),
        robot_(inner.robot().begin(), inner.robot().begin() + robot_samples) {
    for (datasets::ObjectInfo& o : info_.objects) o.params.clear();
  }
  const datasets::DatasetInfo& info() const override { return info_; }
  const std::vector<datasets::FrameRecord>& frames() const override { return inner_.frames(); }
  const std::vector<datasets::RobotSample>& robot() const override { return robot_; }
  const std::vector<datasets::GroundTruthSample>& ground_truth() const override { return none_; }
  const std::vector<datasets::KeypointSample>& keypoints() const override { return no_keys_; }
  core::ImageFrame LoadFrame(std::size_t i) const override { return inner_.LoadFrame(i); }

 private:
  const datasets::Dataset& inner_;
  datasets::DatasetInfo info_;
  std::vector<datasets::RobotSample> robot_;
  std::vector<datasets::GroundTruthSample> none_;
  std::vector<datasets::KeypointSample> no_keys_;
};

TEST(CubesatReplay, SaysWhatTheRecordingLacksInsteadOfReportingZeros) {
  const Recorded rec = RecordTrial(CubesatCondition::kVisionCorrected, "centre", "stripped", 1.0);
  // Half the robot samples: the later frames have no tool pose around them.
  const StrippedDataset stripped(*rec.dataset, rec.dataset->robot().size() / 2);
  const CubesatReplayResult r = ReplayCubesat(stripped, "stripped", Tuning());
  EXPECT_FALSE(r.has_pose_truth);
  EXPECT_FALSE(r.has_visible_truth);
  EXPECT_EQ(r.lateral_m.count, 0);
  const auto said = [&](const std::string& part) {
    for (const std::string& w : r.warnings) {
      if (w.find(part) != std::string::npos) return true;
    }
    return false;
  };
  EXPECT_TRUE(said("object 'target' has no params.width_m; the scenario's 24 mm is assumed"));
  EXPECT_TRUE(said("stripped/ground_truth.csv: no ground truth of object 'target' in camera"));
  EXPECT_TRUE(said("stripped/visibility.csv: no true visible fraction of 'target' in camera"));
  EXPECT_TRUE(said("frames lie outside its stamps"));
  // The untouched recording says nothing.
  EXPECT_TRUE(ReplayCubesat(*rec.dataset, "stripped", Tuning()).warnings.empty());
}

}  // namespace
}  // namespace vsfix::studies
