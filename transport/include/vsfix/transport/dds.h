// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Graph edges carried between processes over Eclipse Cyclone DDS (DESIGN.md section 1;
// docs/dds.md). A Writer publishes one edge's messages on a topic; a Reader in another process
// takes them. The wire types (transport/idl/vsfix_msgs.idl) follow ROS 2's DDS names: topic
// "rt/vsfix/target" of type vsfix_msgs::msg::dds_::TargetPose_, built from geometry_msgs' Pose,
// Twist and Wrench.
//
// Time: a stamp of this process's run clock (core::SteadyClock, zero at its construction) goes on
// the wire as CLOCK_MONOTONIC (stamp + the clock's epoch) and comes off it as a stamp of the
// reader's run clock, so two processes on one machine agree on when a thing was measured. Between
// machines, CLOCK_MONOTONIC is not shared: see docs/dds.md.
//
// No DDS header here: the C API and the generated types stay in transport/src.

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "vsfix/core/clock.h"
#include "vsfix/core/messages.h"
#include "vsfix/core/stamp.h"
#include "vsfix/core/transform.h"

namespace vsfix::transport {

/// vsfix_msgs/StampedPose: a pose that may be missing.
struct StampedPose {
  core::Stamp stamp;
  bool valid = false;
  core::Isometry3d X = core::Isometry3d::Identity();
};

/// vsfix_msgs/SimTruth: a simulator's true poses at a tick, for a renderer in another process.
struct SimTruth {
  core::Stamp stamp;
  core::Isometry3d X_WT = core::Isometry3d::Identity();   ///< true tool pose (simulator's T)
  core::Isometry3d X_WBp = core::Isometry3d::Identity();  ///< true target B' (insertion convention)
};

/// vsfix_msgs/Packet: a control loop's packet of up to kPacketValues doubles (the first `size`
/// count; a reader refuses a size past the capacity or a non-finite value).
inline constexpr std::size_t kPacketValues = 32;
struct Packet {
  core::Stamp stamp;
  std::uint32_t size = 0;
  std::array<double, kPacketValues> values{};
};

/// The topics vsfix uses (ROS 2 names: "rt/" + the topic).
inline constexpr const char* kRobotStateTopic = "rt/vsfix/robot_state";
inline constexpr const char* kTargetTopic = "rt/vsfix/target";
inline constexpr const char* kInHandTopic = "rt/vsfix/in_hand";
inline constexpr const char* kSimTruthTopic = "rt/vsfix/sim/truth";
/// The task board's teleoperator split at its network (studies/taskboard/split.h).
inline constexpr const char* kTeleopLeaderTopic = "rt/vsfix/teleop/leader";
inline constexpr const char* kTeleopFollowerTopic = "rt/vsfix/teleop/follower";
inline constexpr const char* kTeleopGripperTopic = "rt/vsfix/teleop/gripper";
inline constexpr const char* kTeleopBoardTopic = "rt/vsfix/teleop/board";

struct DdsOptions {
  /// DDS domain (ROS_DOMAIN_ID); 0 .. 232, Cyclone's range for its port mapping.
  int domain_id = 0;
  /// Where the processes meet. Unset CYCLONEDDS_URI: this machine only (the loopback interface,
  /// unicast discovery on 127.0.0.1, no multicast: works in containers and CI). CYCLONEDDS_URI
  /// set: Cyclone's configuration from it (another machine, another interface), as Cyclone reads
  /// it.
  bool loopback_only = true;
};

/// One DDS participant of this process in `domain_id`. Throws core::InputError for a domain out of
/// range or a configuration Cyclone refuses (its reason in the message).
class Participant {
 public:
  explicit Participant(const DdsOptions& options = {});
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  /// Whether the configuration came from CYCLONEDDS_URI (else the loopback one).
  bool from_environment() const;

  struct Impl;
  Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

/// What a Reader saw of its topic.
struct EdgeStats {
  std::string topic;
  std::uint64_t received = 0;  ///< samples taken
  std::uint64_t lost = 0;      ///< gaps in each publisher's sequence numbers
  std::uint64_t restarts = 0;  ///< publishers after the first (a restarted or a second writer)
  /// Samples from a publisher other than the one heard last that had been heard before: two
  /// writers publishing at once (a second controller or vision process on the domain). A restart
  /// does not interleave: the old writer has stopped (at most its last samples in flight).
  std::uint64_t interleaved = 0;
  std::uint64_t bad =
      0;  ///< samples refused: a non-finite or non-unit pose, a quality out of [0, 1]
  double first_s = -1.0;  ///< reader's run clock at the first / last sample (s; -1: none)
  double last_s = -1.0;
  double rate_hz = 0.0;  ///< (received - 1) / (last - first)
  /// Write (the writer's DDS source timestamp) to take (this reader's poll), over the newest
  /// samples (up to the reader's window): includes up to one poll period of waiting.
  double latency_p50_s = 0.0;
  double latency_p99_s = 0.0;
  double latency_max_s = 0.0;
};

/// Samples of a topic's two writers interleaving past which a process of a split takes it for a
/// second process of the other role on its domain (a restarted writer's old samples in flight
/// interleave a few at most).
inline constexpr std::uint64_t kMaxInterleaved = 20;

/// "" while `edge` has interleaved at most kMaxInterleaved samples; else the one line a split
/// process stops with: "<study>: two <who> publish on <topic> in DDS domain <domain> at once (N
/// samples interleaved): run one per domain (--domain N, or ROS_DOMAIN_ID) or stop the other
/// --role <role>".
std::string TwoWritersError(const EdgeStats& edge, int domain_id, const std::string& study,
                            const std::string& who, const std::string& role);

/// Publishes messages of T (core::RobotState, core::TargetPose, StampedPose, SimTruth or Packet) on
/// `topic`: best effort, keep last, as a sensor stream. Write() does not allocate in our code and
/// never throws (a sample Cyclone refuses is counted in failed()).
template <class T>
class Writer {
 public:
  Writer(Participant& participant, const std::string& topic, const core::SteadyClock& clock);
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  void Write(const T& msg);
  std::uint64_t written() const;
  std::uint64_t failed() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Takes messages of T from `topic` without blocking. Stats() keeps the latencies of the last
/// `window` samples (allocated once, here).
template <class T>
class Reader {
 public:
  Reader(Participant& participant, const std::string& topic, const core::SteadyClock& clock,
         std::size_t window = 1 << 16);
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  /// The oldest sample not taken yet into `out` (stamp in this process's run clock); false when
  /// none is waiting (`out` untouched; a malformed sample is counted and skipped). No allocation
  /// in our code.
  bool Take(T& out);
  /// Callable from another thread while one thread takes (relaxed atomic counters: a running
  /// reader's figures are approximate, exact once taking has stopped).
  EdgeStats Stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsfix::transport
