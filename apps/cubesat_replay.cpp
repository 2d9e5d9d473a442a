// SPDX-License-Identifier: GPL-2.0-or-later
// The CubeSat replay (dispatched to by `vsfix replay`): studies/cubesat/replay, printed and
// written.
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <numbers>
#include <sstream>

#include "commands.h"
#include "cubesat_report.h"
#include "vsfix/core/file_io.h"
#include "vsfix/core/report.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/studies/cubesat/replay.h"

namespace vsfix::apps {

using namespace vsfix::studies;
namespace fs = std::filesystem;

int RunCubesatReplay(const CubesatReplayOptions& options) {
  constexpr double kDeg = 180.0 / std::numbers::pi;
  const fs::path dir(options.dataset);
  const std::unique_ptr<datasets::Dataset> ds = datasets::OpenDataset(dir);
  const CubesatScenario tuning = LoadCubesatScenarioFile(options.scenario, options.set);
  const CubesatReplayResult r = ReplayCubesat(*ds, dir.string(), tuning);

  std::cout << std::fixed << std::setprecision(3) << "replay " << dir.string() << ": " << r.frames
            << " frames, " << r.robot_poses << " robot poses, condition " << ToString(r.condition)
            << " (its fixture replayed)\n";
  std::cout << "per frame (every 10th; all in frames.csv):\n  frame   t s  status visible  "
               "lateral mm  yaw deg\n";
  for (std::size_t i = 0; i < r.frame_rows.size(); i += 10) {
    const auto& row = r.frame_rows[i];
    std::cout << "  " << std::setw(5) << static_cast<int>(row[0]) << std::setw(6)
              << std::setprecision(2) << row[1] << std::setw(8) << static_cast<int>(row[2])
              << std::setw(8) << row[3];
    std::ostringstream lat, yaw;
    lat << std::fixed << std::setprecision(3) << row[5] * 1e3;
    yaw << std::fixed << std::setprecision(3) << row[6] * kDeg;
    std::cout << std::setw(12) << (row[5] < 0 ? "-" : lat.str()) << std::setw(9)
              << (row[6] < 0 ? "-" : yaw.str()) << "\n";
  }
  std::cout << "connector pose vs ground truth (detections used, >= 65 % visible estimated):\n";
  if (r.has_pose_truth) {
    std::cout << "  all:            lateral RMS " << r.lateral_m.Rms() * 1e3 << " mm, yaw RMS "
              << r.yaw_rad.Rms() * kDeg << " deg over " << r.lateral_m.count << " frames\n";
  } else {
    std::cout << "  not measured: the recording has no ground truth of the target\n";
  }
  if (r.has_pose_truth && r.has_visible_truth) {
    std::cout << "  >= 65 % visible: lateral RMS " << r.lateral_visible65_m.Rms() * 1e3
              << " mm, yaw RMS " << r.yaw_visible65_rad.Rms() * kDeg << " deg over "
              << r.lateral_visible65_m.count << " frames (goal <= 0.2 mm, <= 0.3 deg)\n";
  }
  if (r.has_visible_truth) {
    std::cout << "  detected in " << std::setprecision(1) << r.DetectedFraction() * 100
              << " % of the frames >= 65 % visible";
  } else {
    std::cout << "  detection rate not measured (no true visible fraction)";
  }
  std::cout << std::setprecision(1) << "; target latency p50 " << Median(r.target_latency_s) * 1e3
            << " ms (modelled, compensated at the image stamp)\n";
  for (const std::string& w : r.warnings) std::cerr << "vsfix: warning: " << w << "\n";
  std::cout << std::fixed << "fixture wrench trace: peak force " << std::setprecision(2)
            << r.max_force_n << " N over " << r.wrench_rows.size() << " samples";
  const fs::path out_dir = options.out.empty() ? fs::path("out/replay") : fs::path(options.out);
  core::CreateOutputFolder(out_dir);
  core::WriteFileAtomic(out_dir / "frames.csv", Csv(r.frame_rows, kCubesatReplayFramesHeader));
  core::WriteFileAtomic(out_dir / "wrench.csv", Csv(r.wrench_rows, kCubesatReplayWrenchHeader));
  std::cout << " (" << (out_dir / "wrench.csv").string() << ")\n"
            << std::setprecision(2) << "replay speed: " << r.recording_s << " s recorded in "
            << r.wall_time_s << " s wall (" << std::setprecision(1) << r.SpeedXRealtime()
            << "x real time; frames decoded ahead on 2 threads)\n";
  core::Figures fig;
  ReportCubesatWrenchAndFaults(tuning, r.wrench, r.faults, std::cout, fig);
  fig.Set("frames", static_cast<std::int64_t>(r.frames));
  fig.Set("connector.detected_fraction", r.DetectedFraction());
  fig.Set("connector.lateral_rms_m", r.lateral_m.Rms());
  fig.Set("connector.yaw_rms_rad", r.yaw_rad.Rms());
  fig.Set("connector.lateral_rms_m_visible65", r.lateral_visible65_m.Rms());
  fig.Set("connector.yaw_rms_rad_visible65", r.yaw_visible65_rad.Rms());
  fig.Set("connector.frames_used", static_cast<int>(r.lateral_m.count));
  fig.Set("latency.target_p50_s", Median(r.target_latency_s));
  fig.Set("fixture.peak_force_n", r.max_force_n);
  fig.Set("condition", ToString(r.condition));
  fig.Set("replay.recording_s", r.recording_s);
  fig.Set("replay.wall_time_s", r.wall_time_s);
  fig.Set("replay.speed_x_realtime", r.SpeedXRealtime());
  fig.Set("replay.warnings", static_cast<int>(r.warnings.size()));
  fig.Set("connector.measured", r.has_pose_truth);
  fig.Set("connector.detection_rate_measured", r.has_visible_truth);
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

}  // namespace vsfix::apps
