// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix replay DIR` on a micron dataset (recorded by `vsfix experiment micron --record DIR`):
// studies/micron/replay (the vein and tip trackers at the recorded rates against the ground truth,
// and the paper's DLT registration against the recorded cameras), printed. Deterministic.
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "commands.h"
#include "vsfix/core/report.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/studies/micron/replay.h"

namespace vsfix::apps {

using namespace vsfix::studies;

int RunReplayMicron(const ReplayOptions& options) {
  const std::unique_ptr<datasets::Dataset> ds = datasets::OpenDataset(options.dataset);
  const MicronReplayResult r = ReplayMicron(*ds, options.dataset);
  const MicronVisionStats& st = r.stats;
  const registration::DltResult& dlt_L = r.dlt_left;
  const registration::DltResult& dlt_R = r.dlt_right;
  const double recorded_px = r.recorded_tip_reproj_rms_px;
  core::Figures fig;
  fig.Set("registration.correspondences", static_cast<std::int64_t>(r.correspondences));
  fig.Set("registration.recorded_tip_reproj_rms_px", recorded_px);
  fig.Set("registration.left.status", registration::ToString(dlt_L.status));
  fig.Set("registration.right.status", registration::ToString(dlt_R.status));
  std::ostringstream recorded_line;
  recorded_line << std::fixed << std::setprecision(2) << "true tip through the recorded cameras vs "
                << "tracked tip " << recorded_px << " px RMS; ";
  std::string registration_line =
      recorded_line.str() + "DLT failed: " + dlt_L.message + " " + dlt_R.message;
  if (dlt_L.ok() && dlt_R.ok()) {
    const double vein_px = r.vein_projection_rms_px;
    const double tip_3d = r.tip_3d_rms_m;
    fig.Set("registration.left.reproj_rms_px", dlt_L.reprojection_rms_px);
    fig.Set("registration.right.reproj_rms_px", dlt_R.reprojection_rms_px);
    fig.Set("registration.vein_projection_rms_px", vein_px);
    fig.Set("registration.tip_3d_rms_m", tip_3d);
    std::ostringstream line;
    line << recorded_line.str() << std::fixed << std::setprecision(2) << "DLT from "
         << r.correspondences << " tracked tips: reprojection " << dlt_L.reprojection_rms_px
         << " / " << dlt_R.reprojection_rms_px
         << " px (left / right), true vein through DLT vs recorded "
         << "cameras " << vein_px << " px RMS (a trace along one curve constrains the DLT poorly "
         << "off it), tip triangulated through DLT (in-sample) " << std::setprecision(1)
         << tip_3d * 1e6 << " um RMS";
    registration_line = line.str();
  }

  fig.Set("frames", st.frames);
  fig.Set("vein.updates", st.vein_updates);
  fig.Set("vein.filled_updates", st.vein_filled);
  fig.Set("vein.failed_updates", st.vein_failed);
  fig.Set("vein.rms_3d_m", st.VeinRms());
  fig.Set("vein.max_3d_m", st.vein_max);
  fig.Set("vein.filled_rms_3d_m", st.FilledRms());
  fig.Set("vein.filled_max_3d_m", st.filled_max);
  fig.Set("tip.frames", st.tip_frames);
  fig.Set("tip.found", st.tip_found);
  fig.Set("tip.rms_3d_m", st.TipRms());
  fig.Set("tip.max_3d_m", st.tip_max);

  const double wall_s = r.wall_time_s;
  std::cout << std::fixed << std::setprecision(1) << "replay micron: " << options.dataset << ", "
            << st.frames << " stereo frames (vein every " << r.frames_per_vein << ") in " << wall_s
            << " s\n"
            << "vein: " << st.vein_updates << " updates (" << st.vein_filled << " filled by ICP, "
            << st.vein_failed << " without a curve), 3D error vs true vein RMS "
            << st.VeinRms() * 1e6 << " um, max " << st.vein_max * 1e6 << " um; filled updates RMS "
            << st.FilledRms() * 1e6 << " um, max " << st.filled_max * 1e6 << " um\n";
  for (const auto& [status, n] : r.vein_statuses) std::cout << "  " << n << " x " << status << "\n";
  std::cout << "tip: found in " << st.tip_found << "/" << st.tip_frames
            << " frames, 3D error vs true tip RMS " << st.TipRms() * 1e6 << " um, max "
            << st.tip_max * 1e6 << " um\n"
            << "registration: " << registration_line << "\n";
  if (!options.json.empty()) fig.WriteJson(options.json);
  return kExitOk;
}

}  // namespace vsfix::apps
