// SPDX-License-Identifier: GPL-2.0-or-later
// ConnectorTracker: the connector detections of successive images associated, smoothed in W.
#include <cmath>

#include "vsfix/core/error.h"
#include "vsfix/perception/connector.h"

namespace vsfix::perception {

namespace {

bool Positive(double v) { return v > 0.0 && std::isfinite(v); }

}  // namespace

void ConnectorTrackerConfig::Validate() const {
  if (!Positive(match_translation_m)) {
    core::FailField("perception.connector_tracker.match_translation_m", "> 0", match_translation_m);
  }
  if (!Positive(match_rotation_rad)) {
    core::FailField("perception.connector_tracker.match_rotation_rad", "> 0", match_rotation_rad);
  }
  if (!(alpha > 0.0 && alpha <= 1.0))
    core::FailField("perception.connector_tracker.alpha", "in (0, 1]", alpha);
  if (max_missed < 0)
    core::FailField("perception.connector_tracker.max_missed", ">= 0", max_missed);
  if (max_tracks < 1)
    core::FailField("perception.connector_tracker.max_tracks", ">= 1", max_tracks);
}

ConnectorTracker::ConnectorTracker(ConnectorTrackerConfig config)
    : config_((config.Validate(), config)) {
  tracks_.reserve(static_cast<std::size_t>(config_.max_tracks));
}

void ConnectorTracker::Reset() {
  tracks_.clear();
  next_id_ = 0;
}

TrackedConnector ConnectorTracker::Update(const ConnectorDetection& detection,
                                          const std::optional<core::Isometry3d>& X_AB_expected,
                                          const core::Isometry3d& X_AC) {
  if (detection.status == core::DetectionStatus::kOk) {
    const core::Isometry3d X_AB = X_AC * detection.X_CB;
    Track* match = nullptr;
    double best = 1e18;
    for (Track& t : tracks_) {
      const double dt = core::TranslationDistance(t.state.X_AB, X_AB);
      const double dr = core::RotationDistance(t.state.X_AB, X_AB);
      if (dt > config_.match_translation_m || dr > config_.match_rotation_rad) continue;
      const double score = dt / config_.match_translation_m + dr / config_.match_rotation_rad;
      if (score < best) {
        best = score;
        match = &t;
      }
    }
    for (Track& t : tracks_) {
      if (&t != match) ++t.missed;
    }
    if (match != nullptr) {
      // 000 III-C 3: exponential smoothing, translation lerp and rotation slerp.
      match->state.X_AB = core::Interpolate(match->state.X_AB, X_AB, config_.alpha);
      match->state.stamp = detection.stamp;
      match->state.quality = detection.quality;
      ++match->state.updates;
      match->missed = 0;
    }
    std::erase_if(tracks_, [&](const Track& t) { return t.missed > config_.max_missed; });
    if (match == nullptr) {
      if (static_cast<int>(tracks_.size()) >= config_.max_tracks) {
        // Make room: drop the track missed the longest.
        auto worst =
            std::max_element(tracks_.begin(), tracks_.end(),
                             [](const Track& a, const Track& b) { return a.missed < b.missed; });
        tracks_.erase(worst);
      }
      Track t;
      t.state.valid = true;
      t.state.track_id = next_id_++;
      t.state.stamp = detection.stamp;
      t.state.X_AB = X_AB;
      t.state.updates = 1;
      t.state.quality = detection.quality;
      tracks_.push_back(t);
    }
  }
  TrackedConnector out;
  double best = 1e18;
  for (const Track& t : tracks_) {
    double score;
    if (X_AB_expected) {
      score = core::TranslationDistance(*X_AB_expected, t.state.X_AB) +
              0.05 * core::RotationDistance(*X_AB_expected, t.state.X_AB);
    } else {
      score = -static_cast<double>(t.state.stamp.ns) + 1e-3 * t.missed;
    }
    if (score < best) {
      best = score;
      out = t.state;
    }
  }
  return out;
}

}  // namespace vsfix::perception
