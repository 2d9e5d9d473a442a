// SPDX-License-Identifier: GPL-2.0-or-later
// The Cyclone DDS C API behind transport/dds.h: one domain per process and domain id (created with
// the loopback configuration unless CYCLONEDDS_URI is set), best-effort keep-last topics of the
// generated fixed-size types, and the conversions between them and our messages.
#include "vsfix/transport/dds.h"

#include <dds/dds.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <map>
#include <mutex>
#include <vector>

#include "vsfix/core/error.h"
#include "vsfix_msgs.h"

namespace vsfix::transport {
namespace {

// This machine only: the loopback interface, unicast discovery of the participant indices on
// 127.0.0.1, no multicast (a container or CI machine often has no multicast route).
constexpr const char* kLoopbackConfig =
    "<CycloneDDS><Domain id=\"any\">"
    "<General><Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>"
    "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>"
    "</Domain></CycloneDDS>";

std::string DdsError(dds_return_t rc) { return dds_strretcode(rc); }

// The domains this process made, shared by its participants (Cyclone allows one per id and
// process; deleting it deletes every participant in it).
struct DomainRegistry {
  std::mutex mutex;
  struct Domain {
    dds_entity_t handle = 0;  // 0: Cyclone's own, from CYCLONEDDS_URI
    int participants = 0;
    bool from_environment = false;
  };
  std::map<int, Domain> domains;
};
DomainRegistry& Domains() {
  static DomainRegistry registry;
  return registry;
}

std::int64_t EpochNs(const core::SteadyClock& clock) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             clock.ToTimePoint(core::Stamp{0}).time_since_epoch())
      .count();
}

builtin_interfaces_msg_dds__Time_ ToWire(core::Stamp stamp, std::int64_t epoch_ns) {
  // CLOCK_MONOTONIC, floored to whole seconds: nanosec stays in [0, 1e9) for any stamp.
  const std::int64_t ns = stamp.ns + epoch_ns;
  std::int64_t sec = ns / 1'000'000'000;
  std::int64_t rest = ns % 1'000'000'000;
  if (rest < 0) {
    rest += 1'000'000'000;
    --sec;
  }
  builtin_interfaces_msg_dds__Time_ t;
  t.sec = static_cast<std::int32_t>(sec);
  t.nanosec = static_cast<std::uint32_t>(rest);
  return t;
}
/// False for a time that is not one (nanosec >= 1e9, as another publisher might send).
bool FromWire(const builtin_interfaces_msg_dds__Time_& t, std::int64_t epoch_ns,
              core::Stamp& stamp) {
  if (t.nanosec >= 1'000'000'000u) return false;
  stamp = core::Stamp{std::int64_t{t.sec} * 1'000'000'000 + std::int64_t{t.nanosec} - epoch_ns};
  return true;
}

geometry_msgs_msg_dds__Pose_ ToWire(const core::Isometry3d& X) {
  const Eigen::Quaterniond q(X.rotation());
  geometry_msgs_msg_dds__Pose_ p;
  p.position = {X.translation().x(), X.translation().y(), X.translation().z()};
  p.orientation = {q.x(), q.y(), q.z(), q.w()};
  return p;
}
/// False for a pose that is not one (non-finite, or a quaternion far from unit).
bool FromWire(const geometry_msgs_msg_dds__Pose_& p, core::Isometry3d& X) {
  const Eigen::Quaterniond q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
  const Eigen::Vector3d t(p.position.x, p.position.y, p.position.z);
  if (!q.coeffs().allFinite() || !t.allFinite() || std::abs(q.norm() - 1.0) > 1e-6) return false;
  X = core::Isometry3d::Identity();
  X.linear() = q.normalized().toRotationMatrix();
  X.translation() = t;
  return true;
}

// Our message <-> its wire type. Encode never fails; Decode refuses what is not a message.
template <class T>
struct WireOf;

template <>
struct WireOf<core::RobotState> {
  using Type = vsfix_msgs_msg_dds__RobotState_;
  static const dds_topic_descriptor_t* Descriptor() {
    return &vsfix_msgs_msg_dds__RobotState__desc;
  }
  static void Encode(const core::RobotState& m, std::int64_t epoch, Type& w) {
    w.stamp = ToWire(m.stamp, epoch);
    w.pose = ToWire(m.X_WT);
    for (int i = 0; i < 6; ++i) {
      w.twist[i] = m.V_WT_W[i];
      w.wrench[i] = m.w_T[i];
    }
  }
  static bool Decode(const Type& w, std::int64_t epoch, core::RobotState& m) {
    if (!FromWire(w.stamp, epoch, m.stamp)) return false;
    for (int i = 0; i < 6; ++i) {
      m.V_WT_W[i] = w.twist[i];
      m.w_T[i] = w.wrench[i];
    }
    m.q.resize(0);
    return FromWire(w.pose, m.X_WT) && m.V_WT_W.allFinite() && m.w_T.allFinite();
  }
};

template <>
struct WireOf<core::TargetPose> {
  using Type = vsfix_msgs_msg_dds__TargetPose_;
  static const dds_topic_descriptor_t* Descriptor() {
    return &vsfix_msgs_msg_dds__TargetPose__desc;
  }
  static void Encode(const core::TargetPose& m, std::int64_t epoch, Type& w) {
    w.stamp = ToWire(m.stamp, epoch);
    w.object_id = m.object_id;
    w.valid = m.valid;
    w.pose = ToWire(m.X_WB);
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 6; ++c) w.covariance[6 * r + c] = m.covariance(r, c);
    }
    w.quality = m.quality;
  }
  static bool Decode(const Type& w, std::int64_t epoch, core::TargetPose& m) {
    if (!FromWire(w.stamp, epoch, m.stamp)) return false;
    m.object_id = w.object_id;
    m.valid = w.valid;
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 6; ++c) m.covariance(r, c) = w.covariance[6 * r + c];
    }
    m.quality = w.quality;
    return FromWire(w.pose, m.X_WB) && m.covariance.allFinite() && std::isfinite(m.quality) &&
           m.quality >= 0.0 && m.quality <= 1.0;
  }
};

template <>
struct WireOf<StampedPose> {
  using Type = vsfix_msgs_msg_dds__StampedPose_;
  static const dds_topic_descriptor_t* Descriptor() {
    return &vsfix_msgs_msg_dds__StampedPose__desc;
  }
  static void Encode(const StampedPose& m, std::int64_t epoch, Type& w) {
    w.stamp = ToWire(m.stamp, epoch);
    w.valid = m.valid;
    w.pose = ToWire(m.X);
  }
  static bool Decode(const Type& w, std::int64_t epoch, StampedPose& m) {
    if (!FromWire(w.stamp, epoch, m.stamp)) return false;
    m.valid = w.valid;
    return FromWire(w.pose, m.X);
  }
};

template <>
struct WireOf<SimTruth> {
  using Type = vsfix_msgs_msg_dds__SimTruth_;
  static const dds_topic_descriptor_t* Descriptor() { return &vsfix_msgs_msg_dds__SimTruth__desc; }
  static void Encode(const SimTruth& m, std::int64_t epoch, Type& w) {
    w.stamp = ToWire(m.stamp, epoch);
    w.tool = ToWire(m.X_WT);
    w.target = ToWire(m.X_WBp);
  }
  static bool Decode(const Type& w, std::int64_t epoch, SimTruth& m) {
    if (!FromWire(w.stamp, epoch, m.stamp)) return false;
    return FromWire(w.tool, m.X_WT) && FromWire(w.target, m.X_WBp);
  }
};

template <>
struct WireOf<Packet> {
  using Type = vsfix_msgs_msg_dds__Packet_;
  static const dds_topic_descriptor_t* Descriptor() { return &vsfix_msgs_msg_dds__Packet__desc; }
  static void Encode(const Packet& m, std::int64_t epoch, Type& w) {
    w.stamp = ToWire(m.stamp, epoch);
    w.size = std::min<std::uint32_t>(m.size, kPacketValues);
    for (std::size_t i = 0; i < kPacketValues; ++i) w.values[i] = i < w.size ? m.values[i] : 0.0;
  }
  static bool Decode(const Type& w, std::int64_t epoch, Packet& m) {
    if (!FromWire(w.stamp, epoch, m.stamp) || w.size > kPacketValues) return false;
    m.size = w.size;
    for (std::size_t i = 0; i < kPacketValues; ++i) {
      m.values[i] = i < w.size ? w.values[i] : 0.0;
      if (!std::isfinite(m.values[i])) return false;
    }
    return true;
  }
};

dds_entity_t MakeTopic(Participant& p, const dds_topic_descriptor_t* descriptor,
                       const std::string& name);

}  // namespace

struct Participant::Impl {
  int domain_id = 0;
  dds_entity_t participant = 0;
  bool from_environment = false;
};

Participant::Participant(const DdsOptions& options) : impl_(std::make_unique<Impl>()) {
  if (options.domain_id < 0 || options.domain_id > 232) {
    throw core::InputError("dds domain " + std::to_string(options.domain_id) +
                           ": expected 0 .. 232");
  }
  impl_->domain_id = options.domain_id;
  const char* uri = std::getenv("CYCLONEDDS_URI");
  impl_->from_environment = !options.loopback_only || (uri != nullptr && uri[0] != '\0');
  DomainRegistry& reg = Domains();
  const std::lock_guard lock(reg.mutex);
  auto it = reg.domains.find(options.domain_id);
  if (it == reg.domains.end()) {
    dds_entity_t domain = 0;
    if (!impl_->from_environment) {
      domain = dds_create_domain(static_cast<dds_domainid_t>(options.domain_id), kLoopbackConfig);
      if (domain < 0) {
        throw core::InputError("dds domain " + std::to_string(options.domain_id) +
                               ": Cyclone DDS refused the loopback configuration (" +
                               DdsError(domain) + ")");
      }
    }
    it = reg.domains
             .emplace(options.domain_id, DomainRegistry::Domain{domain, 0, impl_->from_environment})
             .first;
  } else if (it->second.from_environment != impl_->from_environment) {
    // One configuration per domain and process (Cyclone's rule): say so rather than join the
    // other one's.
    throw core::InputError("dds domain " + std::to_string(options.domain_id) +
                           ": already joined by this process with " +
                           (it->second.from_environment ? "CYCLONEDDS_URI's configuration"
                                                        : "the loopback configuration"));
  }
  impl_->participant =
      dds_create_participant(static_cast<dds_domainid_t>(options.domain_id), nullptr, nullptr);
  if (impl_->participant < 0) {
    std::string why = DdsError(impl_->participant);
    if (it->second.participants == 0) {
      if (it->second.handle > 0) dds_delete(it->second.handle);
      reg.domains.erase(it);
    }
    throw core::InputError("dds domain " + std::to_string(options.domain_id) +
                           ": no participant (" + why +
                           (impl_->from_environment ? "; check CYCLONEDDS_URI" : "") + ")");
  }
  ++it->second.participants;
}

Participant::~Participant() {
  dds_delete(impl_->participant);
  DomainRegistry& reg = Domains();
  const std::lock_guard lock(reg.mutex);
  auto it = reg.domains.find(impl_->domain_id);
  if (it != reg.domains.end() && --it->second.participants == 0) {
    if (it->second.handle > 0) dds_delete(it->second.handle);
    reg.domains.erase(it);
  }
}

bool Participant::from_environment() const { return impl_->from_environment; }

namespace {

dds_entity_t MakeTopic(Participant& p, const dds_topic_descriptor_t* descriptor,
                       const std::string& name) {
  const dds_entity_t topic =
      dds_create_topic(p.impl().participant, descriptor, name.c_str(), nullptr, nullptr);
  if (topic < 0) {
    throw core::InputError("dds topic " + name + ": " + DdsError(topic) +
                           " (another type on the same topic?)");
  }
  return topic;
}

/// Sensor-stream QoS (ROS 2's SensorDataQoS): best effort, volatile, keep last `depth`.
dds_qos_t* StreamQos(std::int32_t depth) {
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, depth);
  return qos;
}

}  // namespace

template <class T>
struct Writer<T>::Impl {
  dds_entity_t writer = 0;
  std::int64_t epoch_ns = 0;
  std::uint32_t seq = 0;
  std::atomic<std::uint64_t> written{0};
  std::atomic<std::uint64_t> failed{0};
  typename WireOf<T>::Type wire{};
};

template <class T>
Writer<T>::Writer(Participant& participant, const std::string& topic,
                  const core::SteadyClock& clock)
    : impl_(std::make_unique<Impl>()) {
  const dds_entity_t t = MakeTopic(participant, WireOf<T>::Descriptor(), topic);
  dds_qos_t* qos = StreamQos(1);
  impl_->writer = dds_create_writer(participant.impl().participant, t, qos, nullptr);
  dds_delete_qos(qos);
  if (impl_->writer < 0) {
    throw core::InputError("dds writer " + topic + ": " + DdsError(impl_->writer));
  }
  impl_->epoch_ns = EpochNs(clock);
}

template <class T>
Writer<T>::~Writer() {
  dds_delete(impl_->writer);
}

template <class T>
void Writer<T>::Write(const T& msg) {
  WireOf<T>::Encode(msg, impl_->epoch_ns, impl_->wire);
  impl_->wire.seq = impl_->seq++;
  if (dds_write(impl_->writer, &impl_->wire) == DDS_RETCODE_OK) {
    impl_->written.fetch_add(1, std::memory_order_relaxed);
  } else {
    impl_->failed.fetch_add(1, std::memory_order_relaxed);
  }
}

template <class T>
std::uint64_t Writer<T>::written() const {
  return impl_->written.load(std::memory_order_relaxed);
}
template <class T>
std::uint64_t Writer<T>::failed() const {
  return impl_->failed.load(std::memory_order_relaxed);
}

template <class T>
struct Reader<T>::Impl {
  std::string topic;
  dds_entity_t reader = 0;
  std::int64_t epoch_ns = 0;
  const core::SteadyClock* clock = nullptr;
  typename WireOf<T>::Type wire{};
  T decoded{};
  // Written by the taking thread only; read by Stats() from another (relaxed: figures of a
  // running reader are approximate, exact once taking has stopped).
  std::atomic<std::uint64_t> received{0}, lost{0}, restarts{0}, bad{0}, interleaved{0};
  std::atomic<std::int64_t> first_ns{-1}, last_ns{-1};
  std::vector<std::atomic<double>> latency_s;  // ring of the newest window samples
  std::atomic<std::uint64_t> latency_count{0};
  // The last sequence number of each publisher seen (a few: the live one and the ones a restart
  // replaced; the one heard from longest ago makes room).
  struct Publisher {
    dds_instance_handle_t handle = 0;
    std::uint32_t last_seq = 0;
    std::uint64_t heard = 0;  // when, in samples taken
  };
  std::array<Publisher, 8> publishers{};
  std::uint64_t samples = 0;
  dds_instance_handle_t last_handle = 0;  // the publisher of the last sample
  /// Counts a loss (a gap in the publisher's numbers) or a new publisher (a restart, unless it is
  /// the first one) for a sample. A number at or below the last one (a duplicate, out of order)
  /// is no loss and does not move the last one back.
  void Count(dds_instance_handle_t handle, std::uint32_t seq) {
    ++samples;
    const bool switched = samples > 1 && handle != last_handle;
    last_handle = handle;
    Publisher* oldest = &publishers[0];
    for (Publisher& p : publishers) {
      if (p.heard > 0 && p.handle == handle) {
        if (switched) interleaved.fetch_add(1, std::memory_order_relaxed);
        if (seq > p.last_seq) {
          if (seq > p.last_seq + 1) {
            lost.fetch_add(seq - p.last_seq - 1, std::memory_order_relaxed);
          }
          p.last_seq = seq;
        }
        p.heard = samples;
        return;
      }
      if (p.heard < oldest->heard) oldest = &p;
    }
    if (samples > 1) restarts.fetch_add(1, std::memory_order_relaxed);
    *oldest = {handle, seq, samples};
  }
};

template <class T>
Reader<T>::Reader(Participant& participant, const std::string& topic,
                  const core::SteadyClock& clock, std::size_t window)
    : impl_(std::make_unique<Impl>()) {
  impl_->topic = topic;
  impl_->latency_s = std::vector<std::atomic<double>>(std::max<std::size_t>(window, 1));
  const dds_entity_t t = MakeTopic(participant, WireOf<T>::Descriptor(), topic);
  // Deep enough for 1 kHz samples between two polls of a reader that fell behind by 64 ms.
  dds_qos_t* qos = StreamQos(64);
  impl_->reader = dds_create_reader(participant.impl().participant, t, qos, nullptr);
  dds_delete_qos(qos);
  if (impl_->reader < 0) {
    throw core::InputError("dds reader " + topic + ": " + DdsError(impl_->reader));
  }
  impl_->epoch_ns = EpochNs(clock);
  impl_->clock = &clock;
}

template <class T>
Reader<T>::~Reader() {
  dds_delete(impl_->reader);
}

template <class T>
bool Reader<T>::Take(T& out) {
  Impl& m = *impl_;
  while (true) {
    void* sample = &m.wire;
    dds_sample_info_t info;
    if (dds_take(m.reader, &sample, &info, 1, 1) <= 0) return false;
    if (!info.valid_data) continue;  // a writer that went away, not a sample
    // Counted before decoding, so that a refused sample is not also a gap.
    m.Count(info.publication_handle, m.wire.seq);
    if (!WireOf<T>::Decode(m.wire, m.epoch_ns, m.decoded)) {
      m.bad.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    out = m.decoded;  // only a sample that is one
    const double latency = static_cast<double>(dds_time() - info.source_timestamp) * 1e-9;
    const std::uint64_t k = m.latency_count.fetch_add(1, std::memory_order_relaxed);
    m.latency_s[k % m.latency_s.size()].store(latency, std::memory_order_relaxed);
    const std::int64_t now = m.clock->Now().ns;
    if (m.first_ns.load(std::memory_order_relaxed) < 0) {
      m.first_ns.store(now, std::memory_order_relaxed);
    }
    m.last_ns.store(now, std::memory_order_relaxed);
    m.received.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
}

template <class T>
EdgeStats Reader<T>::Stats() const {
  const Impl& m = *impl_;
  EdgeStats s;
  s.topic = m.topic;
  s.received = m.received.load(std::memory_order_relaxed);
  s.lost = m.lost.load(std::memory_order_relaxed);
  s.restarts = m.restarts.load(std::memory_order_relaxed);
  s.interleaved = m.interleaved.load(std::memory_order_relaxed);
  s.bad = m.bad.load(std::memory_order_relaxed);
  const std::int64_t first = m.first_ns.load(std::memory_order_relaxed);
  const std::int64_t last = m.last_ns.load(std::memory_order_relaxed);
  if (first >= 0) {
    s.first_s = static_cast<double>(first) * 1e-9;
    s.last_s = static_cast<double>(last) * 1e-9;
    if (last > first && s.received > 1) {
      s.rate_hz = static_cast<double>(s.received - 1) / (s.last_s - s.first_s);
    }
  }
  const std::uint64_t n = std::min<std::uint64_t>(m.latency_count.load(), m.latency_s.size());
  std::vector<double> lat(n);
  for (std::uint64_t i = 0; i < n; ++i) lat[i] = m.latency_s[i].load(std::memory_order_relaxed);
  if (!lat.empty()) {
    std::sort(lat.begin(), lat.end());
    auto at = [&](double q) {
      return lat[std::min<std::size_t>(
          lat.size() - 1, static_cast<std::size_t>(q * static_cast<double>(lat.size())))];
    };
    s.latency_p50_s = at(0.5);
    s.latency_p99_s = at(0.99);
    s.latency_max_s = lat.back();
  }
  return s;
}

std::string TwoWritersError(const EdgeStats& edge, int domain_id, const std::string& study,
                            const std::string& who, const std::string& role) {
  if (edge.interleaved <= kMaxInterleaved) return {};
  std::string e = study + ": two " + who + " publish on " + edge.topic + " in DDS domain ";
  e += std::to_string(domain_id) + " at once (" + std::to_string(edge.interleaved) +
       " samples interleaved): run one per domain (--domain N, or ROS_DOMAIN_ID) or stop the "
       "other --role ";
  return e + role;
}

template class Writer<core::RobotState>;
template class Writer<core::TargetPose>;
template class Writer<StampedPose>;
template class Writer<SimTruth>;
template class Writer<Packet>;
template class Reader<core::RobotState>;
template class Reader<core::TargetPose>;
template class Reader<StampedPose>;
template class Reader<SimTruth>;
template class Reader<Packet>;

}  // namespace vsfix::transport
