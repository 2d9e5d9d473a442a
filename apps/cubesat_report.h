// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The fixture-wrench and fault lines of the CubeSat reports (`vsfix run`, `vsfix replay`), printed
// and set in the --json figures (docs/json-keys.md).

#include <iomanip>
#include <ostream>
#include <sstream>
#include <string>

#include "vsfix/core/report.h"
#include "vsfix/studies/cubesat/arbitration.h"
#include "vsfix/studies/cubesat/graph.h"

namespace vsfix::apps {

/// Whether the wrench stayed inside the scenario's limits at every tick (a limit of 0 is none).
inline bool CubesatLimitsHeld(const studies::CubesatFixtureGains& g,
                              const studies::CubesatWrenchStats& w) {
  constexpr double kTol = 1e-9;  // the limiter's rounding
  const auto held = [](double limit, double got) { return limit <= 0.0 || got <= limit + kTol; };
  return w.nonfinite == 0 && held(g.max_force_n, w.peak_force_n) &&
         held(g.max_torque_nm, w.peak_torque_nm) && held(g.max_force_step_n, w.max_force_step_n) &&
         held(g.max_torque_step_nm, w.max_torque_step_nm);
}

inline void ReportCubesatWrenchAndFaults(const studies::CubesatScenario& s,
                                         const studies::CubesatWrenchStats& w,
                                         const studies::CubesatFaultReport& f, std::ostream& out,
                                         core::Figures& fig) {
  const studies::CubesatFixtureGains& g = s.fixtures;
  const auto limit = [](double v, const char* unit) {
    std::ostringstream o;
    if (v > 0) {
      o << std::defaultfloat << v << " " << unit;
    } else {
      o << "none";
    }
    return o.str();
  };
  const bool held = CubesatLimitsHeld(g, w);
  out << std::fixed << std::setprecision(3) << "fixture wrench   peak " << w.peak_force_n << " N / "
      << w.peak_torque_nm << " N m, largest step " << std::setprecision(4) << w.max_force_step_n
      << " N / " << w.max_torque_step_nm << " N m per tick over " << w.ticks << " ticks; limits "
      << limit(g.max_force_n, "N") << " / " << limit(g.max_torque_nm, "N m") << ", step "
      << limit(g.max_force_step_n, "N") << " / " << limit(g.max_torque_step_nm, "N m")
      << (held ? ": held" : ": EXCEEDED") << "\n";
  std::ostringstream seen;
  const auto item = [&](long n, const char* what) {
    if (n != 0) seen << (seen.tellp() > 0 ? ", " : "") << what << " " << n;
  };
  item(f.frames_dropped, "frames dropped");
  item(f.frames_duplicate_rejected, "duplicate frames rejected");
  item(f.stamps_rejected, "stamps rejected");
  item(f.nan_detections_rejected, "NaN detections rejected");
  if (f.camera_losses > 0) {
    seen << (seen.tellp() > 0 ? ", " : "") << "camera lost " << f.camera_losses << "x for "
         << std::setprecision(3) << f.camera_lost_s << " s";
  }
  item(f.robot_state_stale_ticks, "stale robot-state ticks");
  item(f.robot_states_late, "robot states the fixture reached late");
  item(f.target_jumps_rejected, "target jumps rejected");
  item(static_cast<long>(f.nonfinite_wrenches), "non-finite wrenches caught");
  out << "faults seen      " << (seen.tellp() > 0 ? seen.str() : std::string("none")) << "\n";
  const studies::CubesatFaultInjections& i = f.injected;
  if (s.faults.Any()) {
    out << "faults injected  frames withheld " << i.frames_withheld << ", dropped "
        << i.frames_dropped << " (" << i.frames_undeliverable << " after the last delivered)"
        << ", duplicated " << i.frames_duplicated << ", stamps jumped " << i.stamps_jumped
        << ", NaN detections " << i.nan_detections << ", robot states frozen "
        << i.robot_states_frozen << ", target samples jumped " << i.target_jump_samples << "\n";
  }
  if (s.faults.AnyRendered()) {
    std::ostringstream r;  // default notation, whatever the report's stream uses
    r << "faults rendered  blur ramp to " << s.faults.blur_ramp_sigma_px
      << " px, occlusion ramp to " << s.faults.occlusion_ramp_fraction
      << " of the target's height, unmodelled lens k1 " << s.faults.lens_unmodelled_k1
      << "; arbitration " << studies::ToString(s.arbitrator.rule) << "\n";
    out << r.str();
  }
  fig.Set("fixture.max_force_step_n", w.max_force_step_n);
  fig.Set("fixture.max_torque_step_nm", w.max_torque_step_nm);
  fig.Set("fixture.peak_force_n", w.peak_force_n);
  fig.Set("fixture.peak_torque_nm", w.peak_torque_nm);
  fig.Set("fixture.ticks", w.ticks);
  fig.Set("fixture.nonfinite_ticks", w.nonfinite);
  fig.Set("fixture.limits_held", held);
  fig.Set("fixture.limits.max_force_n", g.max_force_n);
  fig.Set("fixture.limits.max_torque_nm", g.max_torque_nm);
  fig.Set("fixture.limits.max_force_step_n", g.max_force_step_n);
  fig.Set("fixture.limits.max_torque_step_nm", g.max_torque_step_nm);
  fig.Set("faults.frames_dropped", f.frames_dropped);
  fig.Set("faults.frames_duplicate_rejected", f.frames_duplicate_rejected);
  fig.Set("faults.stamps_rejected", f.stamps_rejected);
  fig.Set("faults.nan_detections_rejected", f.nan_detections_rejected);
  fig.Set("faults.camera_losses", f.camera_losses);
  fig.Set("faults.camera_lost_s", f.camera_lost_s);
  fig.Set("faults.robot_state_stale_ticks", f.robot_state_stale_ticks);
  fig.Set("faults.robot_states_late", f.robot_states_late);
  fig.Set("faults.target_jumps_rejected", f.target_jumps_rejected);
  fig.Set("faults.nonfinite_wrenches", f.nonfinite_wrenches);
  fig.Set("faults.injected.frames_withheld", i.frames_withheld);
  fig.Set("faults.injected.frames_dropped", i.frames_dropped);
  fig.Set("faults.injected.frames_undeliverable", i.frames_undeliverable);
  fig.Set("faults.injected.frames_duplicated", i.frames_duplicated);
  fig.Set("faults.injected.stamps_jumped", i.stamps_jumped);
  fig.Set("faults.injected.nan_detections", i.nan_detections);
  fig.Set("faults.injected.robot_states_frozen", i.robot_states_frozen);
  fig.Set("faults.injected.target_jump_samples", i.target_jump_samples);
}

}  // namespace vsfix::apps
