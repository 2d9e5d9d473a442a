// SPDX-License-Identifier: GPL-2.0-or-later
// A camera outside the simulator in the CubeSat's live graphs. On a recording's robot states with
// its images read back as an image sequence (the camera a rig would have), the vision fixture
// takes over as in the recording; when the camera stalls, the vision path ends and the fixture
// falls back to the trajectory fixture without a force step, and the run ends on time with the
// camera's reader still blocked. In the simulated world, the camera's frames drive the detector.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>

#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/writer.h"
#include "vsfix/perception/camera_source.h"
#include "vsfix/studies/cubesat/graph.h"
#include "vsfix/studies/cubesat/replay.h"
#include "vsfix/studies/statistics.h"

namespace vsfix::studies {
namespace {

namespace fs = std::filesystem;

// Delivers `frames` frames of `inner`, then blocks until released (a device that stalled).
class StallAfter final : public perception::CameraSource {
 public:
  StallAfter(std::unique_ptr<perception::CameraSource> inner, int frames)
      : inner_(std::move(inner)), frames_(frames) {}
  perception::CameraRead Read(core::ImageFrame& frame, std::string& problem) override {
    if (read_ >= frames_) {
      blocked_.store(true);
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [&] { return released_; });
      return perception::CameraRead::kEnd;
    }
    ++read_;
    return inner_->Read(frame, problem);
  }
  std::string Describe() const override { return inner_->Describe() + ", stalling"; }
  bool blocked() const { return blocked_.load(); }
  void Release() {
    const std::lock_guard lock(mutex_);
    released_ = true;
    cv_.notify_all();
  }

 private:
  std::unique_ptr<perception::CameraSource> inner_;
  int frames_;
  int read_ = 0;
  std::atomic<bool> blocked_{false};
  std::mutex mutex_;
  std::condition_variable cv_;
  bool released_ = false;
};

fs::path Record(const char* name, CubesatScenario& s) {
  s.perturbation = "centre";
  s.loop.timeout_s = 30.0;
  s.Finalize();
  const fs::path dir = fs::path(VSFIX_TEST_TMP) / "cubesat_camera_source" / name;
  fs::remove_all(dir);
  fs::create_directories(dir.parent_path());
  datasets::DatasetWriter writer(dir, CubesatDatasetInfo(s));
  const CubesatRunResult run = RunCubesatTrial(s, &writer);
  writer.Close();
  EXPECT_TRUE(run.trial.success);
  return dir;
}

TEST(CubesatCameraSource, AStalledCameraEndsTheVisionPathAndTheTrajectoryFixtureGuidesOn) {
  CubesatScenario s;
  // The arbitrator's slew (the scenario's default hands over in one tick): 0.5 s from the vision
  // to the trajectory fixture.
  constexpr double kBetaRatePerS = 2.0;
  s.fixtures.max_beta_rate_per_s = kBetaRatePerS;
  const fs::path dir = Record("stall", s);
  const std::unique_ptr<datasets::Dataset> ds = datasets::OpenDataset(dir);
  const auto& frames = ds->frames();
  ASSERT_GT(frames.size(), 150u);
  const double frame_period_s = core::ToSeconds(frames[1].stamp - frames[0].stamp);
  // The vision fixture has taken over by 4 s of the centre trial (beta_PB 0 in the recording).
  constexpr double kStallAt = 4.0;
  const int delivered = static_cast<int>(kStallAt / frame_period_s);
  StallAfter* stalling = nullptr;
  CubesatSourceLiveOptions options;
  options.open_camera = [&](const core::SteadyClock& clock) {
    perception::CameraSourceOptions co;
    co.fps = 1.0 / frame_period_s;
    auto source = std::make_unique<StallAfter>(
        perception::OpenCameraSource(
            perception::ParseCameraSourceSpec("images:" + (dir / "images/left/%06d.png").string()),
            clock, co),
        delivered);
    stalling = source.get();
    return source;
  };
  options.camera.stall_timeout = core::DurationFromSeconds(1.0);
  const CubesatSourceLiveResult r = RunCubesatLiveFromDataset(*ds, dir.string(), s, options);
  ASSERT_TRUE(r.camera.has_value());
  ASSERT_NE(stalling, nullptr);
  EXPECT_TRUE(stalling->blocked());  // the run ended without waiting on it
  const perception::CameraSourceReport& c = *r.camera;
  EXPECT_TRUE(c.stalled);
  EXPECT_EQ(c.frames_read, delivered);
  EXPECT_EQ(c.frames_sent + c.dropped_late, delivered);
  EXPECT_EQ(c.dropped_bad, 0);
  // Stalled one timeout after the last frame (it cannot come earlier; later by scheduling only).
  EXPECT_GE(c.stalled_at_s, c.last_frame_at_s + 1.0);
  ASSERT_FALSE(c.lines.empty());
  EXPECT_NE(c.lines.back().find("the vision path ends"), std::string::npos);
  EXPECT_TRUE(r.status.done);  // every robot state played
  // Before the stall the camera's frames are detected, as accurately as in the recording (its
  // frames are stamped on arrival here: ground truth by frame index).
  std::map<std::int64_t, core::Isometry3d> truth;
  for (const auto& gt : ds->ground_truth()) {
    if (gt.object == "target" && gt.frame == ds->info().cameras[0].name)
      truth[gt.stamp.ns] = gt.X_FO;
  }
  ErrorStats lateral;
  for (const CubesatDetectionSample& d : r.replay.detections) {
    if (d.status != core::DetectionStatus::kOk) continue;
    ASSERT_LT(d.frame_index, static_cast<std::int64_t>(frames.size()));
    const auto it = truth.find(frames[static_cast<std::size_t>(d.frame_index)].stamp.ns);
    ASSERT_NE(it, truth.end());
    lateral.Add((d.X_CB.translation() - it->second.translation()).head<2>().norm());
  }
  EXPECT_GT(lateral.count, delivered / 2);
  EXPECT_LT(lateral.Rms(), 0.1e-3);
  // The vision fixture acts before the stall; from the localiser's camera watchdog on (its
  // timeout after the last frame) and the arbitrator's ramp, the trajectory fixture guides alone
  // to the end.
  double min_beta_before = 1.0, max_beta_step = -1.0;
  double after_from_s = -1.0, after_to_s = -1.0;  // recorded time the trajectory fixture guided
  // When the last frame was sent (on the run's clock, as the rows are: the recording's start is
  // the scheduler's).
  const double last_frame_s = c.last_frame_at_s;
  // (The reader starts with the graph, a little before the node's first poll.)
  ASSERT_GE(last_frame_s, (delivered - 1) * frame_period_s - frame_period_s - 0.1);
  for (std::size_t i = 0; i < r.replay.wrench_rows.size(); ++i) {
    const std::vector<double>& row = r.replay.wrench_rows[i];
    const double t = row[0], beta_pb = row[1];
    // Beyond what the ramp allows over the robot samples between the two rows (their stamps:
    // 10 samples apart, more where the log's queue dropped some on a loaded machine).
    if (i > 0) {
      const std::vector<double>& prev = r.replay.wrench_rows[i - 1];
      max_beta_step = std::max(max_beta_step,
                               std::abs(beta_pb - prev[1]) - kBetaRatePerS * (t - prev[0] + 1e-3));
    }
    if (t < last_frame_s) min_beta_before = std::min(min_beta_before, beta_pb);
    if (t > last_frame_s + s.camera_timeout_s + 1.0 / kBetaRatePerS + 0.05) {
      if (after_from_s < 0) after_from_s = t;
      after_to_s = t;
      EXPECT_EQ(beta_pb, 1.0) << "at " << t << " s";
    }
  }
  EXPECT_LT(min_beta_before, 0.1);
  // > 1 s of the trajectory fixture after the stall, in recorded time (a loaded machine logs
  // fewer rows over it: the 1 kHz thread skips ticks).
  EXPECT_GT(after_to_s - after_from_s, 1.0);
  // The hand-over is the arbitrator's ramp, not a jump: between two rows beta moves by at most
  // 2 / s times the recorded time between them (+ one tick). The force steps by no more than
  // 0.1 N per command (the bound on the fall-back; the fixture runs on every recorded
  // state, in order, however late: 0.03 N measured with three busy loops on the 2 cores).
  std::printf(
      "camera %s: %lld frames sent, %lld late, stalled at %.2f s (last frame %.2f s); "
      "%d detections, lateral RMS %.4f mm; beta faster than the ramp by %.4f at most, largest "
      "force step %.4f N per tick; %d robot states reached the fixture late\n",
      c.source.c_str(), static_cast<long long>(c.frames_sent),
      static_cast<long long>(c.dropped_late), c.stalled_at_s, last_frame_s,
      static_cast<int>(lateral.count), lateral.Rms() * 1e3, max_beta_step,
      r.replay.wrench.max_force_step_n, r.replay.faults.robot_states_late);
  EXPECT_EQ(r.replay.wrench.nonfinite, 0);
  // A fixture behind its queue (a loaded machine) runs its law on the late states: never the
  // fade-out of a stopped robot, whose chatter stepped beta by 1 and the force by 7 N per tick.
  EXPECT_EQ(r.replay.faults.robot_state_stale_ticks, 0);
  EXPECT_LE(r.replay.wrench.max_force_step_n, 0.1);
  EXPECT_LE(max_beta_step, 1e-9);
  stalling->Release();
}

TEST(CubesatCameraSource, TheSimulatedWorldSeesThroughACameraOutsideTheSimulator) {
  // The recording's images as the camera of a live simulated trial of the same scenario and
  // seed: the arm starts where the recording's did, so the first seconds' frames agree with it.
  CubesatScenario s;
  const fs::path dir = Record("world", s);
  CubesatLiveOptions options;
  options.duration_s = 3.0;
  options.open_camera = [&](const core::SteadyClock& clock) {
    perception::CameraSourceOptions co;
    co.fps = 1.0 / 0.033;
    return perception::OpenCameraSource(
        perception::ParseCameraSourceSpec("images:" + (dir / "images/left/%06d.png").string()),
        clock, co);
  };
  const CubesatLiveResult r = RunCubesatLive(s, nullptr, options);
  ASSERT_TRUE(r.camera.has_value());
  EXPECT_FALSE(r.camera->stalled);
  EXPECT_GT(r.camera->frames_sent, 60);  // ~3 s at 30 Hz
  // Every frame reached the detector (how many pass its gate depends on how closely the
  // simulated arm, on a loaded machine, keeps to the recorded one's timing: not asserted).
  std::uint64_t detector_runs = 0;
  double camera_period_s = -1.0, camera_rate_hz = 0.0;
  for (const core::LiveNodeStats& n : r.report.nodes) {
    if (n.node == "camera") {
      camera_period_s = n.period_s;
      camera_rate_hz = n.achieved_rate_hz;
    }
    if (n.node == "detector") detector_runs = n.runs;
  }
  EXPECT_GE(detector_runs + 2, static_cast<std::uint64_t>(r.camera->frames_sent));
  // The camera node is the source, polled at 1 kHz (the renderer runs at the camera's 30 Hz).
  EXPECT_DOUBLE_EQ(camera_period_s, 1e-3);
  EXPECT_GT(camera_rate_hz, 500.0);
}

}  // namespace
}  // namespace vsfix::studies
