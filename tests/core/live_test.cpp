// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/live.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "vsfix/core/error.h"
#include "vsfix/core/graph.h"
#include "vsfix/core/rate_transition.h"

// Properties of a live run that hold on any machine, however loaded: message accounting, order,
// that every rate group runs, and that Stop and the destructor end the threads. Nothing here
// asserts an achieved rate, a latency or a jitter (bench/graph_bench.cpp measures those).

namespace vsfix::core {
namespace {

using std::chrono::microseconds;
using std::chrono::milliseconds;

constexpr Duration kControlPeriod = milliseconds(1);
constexpr Duration kCameraPeriod = Duration(33'333'333);
// Longer than the camera period, so the detector's trigger queue must overflow.
constexpr Duration kDetectorWork = milliseconds(80);
constexpr std::size_t kQueueCapacity = 2;

struct Sample {
  Stamp stamp;
  std::int64_t index = 0;
};

// A periodic source sending its tick time and a running index.
class Source final : public Node {
 public:
  Source(std::string name, Duration period, Duration offset = Duration{0})
      : Node(std::move(name)), out(DeclareOutput<Sample>("out")) {
    RunPeriodically(period, offset);
  }
  void Process(const TickContext& ctx) override { out.Send(Sample{ctx.now, index_++}); }
  OutputPort<Sample>& out;

 private:
  std::int64_t index_ = 0;
};

// A detector stand-in: triggered by each image, slower than the camera. Records the stamps it saw.
class SlowDetector final : public Node {
 public:
  explicit SlowDetector(std::string name)
      : Node(std::move(name)), image(DeclareInput<Sample>("image")) {
    RunOnInput(image);
  }
  void Start() override { seen_.reserve(1024); }
  void Process(const TickContext&) override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      seen_.push_back(image.value().stamp);
    }
    processed_.fetch_add(1);
    std::this_thread::sleep_for(kDetectorWork);
  }
  std::uint64_t processed() const { return processed_.load(); }
  std::vector<Stamp> seen() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return seen_;
  }
  InputPort<Sample>& image;

 private:
  mutable std::mutex mutex_;  // the test thread reads seen_ while the run goes on
  std::vector<Stamp> seen_;
  std::atomic<std::uint64_t> processed_{0};
};

// The 1 kHz control tick: reads the robot state (same rate) and the held camera sample.
class Control final : public Node {
 public:
  explicit Control(std::string name)
      : Node(std::move(name)),
        state(DeclareInput<Sample>("state")),
        target(DeclareInput<Sample>("target")) {
    RunPeriodically(kControlPeriod);
  }
  void Process(const TickContext&) override {
    ticks_.fetch_add(1);
    if (target.has_value()) with_target_.fetch_add(1);
  }
  std::uint64_t ticks() const { return ticks_.load(); }
  std::uint64_t with_target() const { return with_target_.load(); }
  InputPort<Sample>& state;
  InputPort<Sample>& target;

 private:
  std::atomic<std::uint64_t> ticks_{0};
  std::atomic<std::uint64_t> with_target_{0};
};

struct Rig {
  Source* robot;
  Source* camera;
  SlowDetector* detector;
  Control* control;
  Graph graph;  // owns the nodes above
};

// robot (1 kHz, its own thread: offset 0.5 ms) -> control (1 kHz)
// camera (30 Hz) -> detector (triggered, slow)
//                -> hold (1 kHz) -> control
Rig MakeRig() {
  GraphBuilder b;
  auto& robot = b.Add<Source>("robot", kControlPeriod, microseconds(500));
  auto& camera = b.Add<Source>("camera", kCameraPeriod);
  auto& detector = b.Add<SlowDetector>("detector");
  auto& hold = b.Add<HoldNode<Sample>>("hold", kControlPeriod);
  auto& control = b.Add<Control>("control");
  b.Connect(robot.out, control.state);
  b.Connect(camera.out, detector.image);
  b.Connect(camera.out, hold.in);
  b.Connect(hold.out, control.target);
  return Rig{&robot, &camera, &detector, &control, std::move(b).Build()};
}

LiveOptions Options() {
  LiveOptions options;
  options.trigger_queue_capacity = kQueueCapacity;
  return options;
}

const LiveNodeStats& StatsOf(const LiveReport& report, const std::string& node) {
  for (const auto& s : report.nodes) {
    if (s.node == node) return s;
  }
  ADD_FAILURE() << "no statistics for node " << node;
  static const LiveNodeStats kNone;
  return kNone;
}

// Sleeps for `wall`, then (on a loaded machine) on until `done()` holds or a generous deadline
// passes; the properties below are then checked whatever the timing was.
template <class Done>
void RunFor(Duration wall, Done&& done) {
  std::this_thread::sleep_for(wall);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!done() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(10));
  }
}

TEST(LiveScheduler, SlowTriggeredNodeDropsButAccountsForEveryMessage) {
  Rig rig = MakeRig();
  const SteadyClock clock;
  LiveScheduler live(rig.graph, clock, Options());
  live.Start();
  EXPECT_TRUE(live.running());
  // On a loaded machine, run on until there were clearly more images than the detector could have
  // processed or held.
  RunFor(milliseconds(500), [&] {
    return rig.camera->out.sent() >= rig.detector->processed() + kQueueCapacity + 3 &&
           rig.control->with_target() > 0;
  });
  const std::uint64_t before_stop = rig.detector->processed();
  live.Stop();
  EXPECT_FALSE(live.running());
  // Stop waits for the detector's current run, not for the images queued behind it (one more run
  // may start in the microseconds between the two reads).
  EXPECT_LE(rig.detector->processed(), before_stop + 1);

  const InputPortBase& image = rig.detector->image;
  const std::uint64_t received = image.received();
  const std::uint64_t processed = rig.detector->processed();
  const std::uint64_t dropped = image.dropped();
  EXPECT_EQ(received, rig.camera->out.sent()) << "every image sent reached the queue";
  ASSERT_GE(received, processed + dropped);
  const std::uint64_t queued = received - processed - dropped;
  EXPECT_LE(queued, kQueueCapacity) << "received " << received << " = processed " << processed
                                    << " + dropped " << dropped << " + queued " << queued;
  EXPECT_GT(dropped, 0u) << "received " << received << ", processed " << processed;

  // The queue drops the oldest and keeps FIFO order, so stamps only increase.
  const std::vector<Stamp> seen = rig.detector->seen();
  ASSERT_EQ(seen.size(), processed);
  for (std::size_t i = 1; i < seen.size(); ++i) {
    EXPECT_LT(seen[i - 1], seen[i]) << "image " << i << " out of order";
  }

  const LiveReport report = live.Report();
  const LiveNodeStats& detector = StatsOf(report, "detector");
  EXPECT_EQ(detector.runs, processed);
  EXPECT_EQ(detector.dropped, dropped);
  EXPECT_EQ(detector.period_s, 0.0) << "a triggered node has no declared period";
  const LiveNodeStats& control = StatsOf(report, "control");
  EXPECT_GT(control.runs, 0u);
  EXPECT_EQ(control.runs, rig.control->ticks());
  EXPECT_DOUBLE_EQ(control.period_s, ToSeconds(kControlPeriod));
  EXPECT_GT(rig.control->with_target(), 0u) << "the held camera sample reached the 1 kHz tick";
  EXPECT_GT(StatsOf(report, "hold").runs, 0u);
  EXPECT_GT(StatsOf(report, "robot").runs, 0u);
  EXPECT_GT(report.elapsed_s, 0.0);
}

// A sink marked to drain on stop (a recorder) processes what is still queued for it when the
// scheduler stops: nothing sent to it is left behind, only what a full queue dropped (counted).
// Deterministic on any machine: the sink's first run blocks until Stop() has begun, by when its
// queue is full (the test waits for a drop), so exactly the queue's capacity is left to drain.
class DrainingSink final : public Node {
 public:
  DrainingSink() : Node("sink"), in(DeclareInput<Sample>("in")) {
    RunOnInput(in);
    MarkDrainOnStop();
  }
  void Process(const TickContext&) override {
    if (processed_.load() == 0) {
      while (live_.load()->running()) std::this_thread::sleep_for(milliseconds(1));
    }
    processed_.fetch_add(1);
  }
  std::uint64_t processed() const { return processed_.load(); }
  void Watch(LiveScheduler* live) { live_.store(live); }
  InputPort<Sample>& in;

 private:
  std::atomic<LiveScheduler*> live_{nullptr};
  std::atomic<std::uint64_t> processed_{0};
};

TEST(LiveScheduler, ADrainingSinkProcessesItsQueueWhenStopped) {
  GraphBuilder b;
  Source& source = b.Add<Source>("source", kControlPeriod);
  DrainingSink& sink = b.Add<DrainingSink>();
  b.Connect(source.out, sink.in);
  Graph graph = std::move(b).Build();
  const SteadyClock clock;
  LiveScheduler live(graph, clock, Options());
  sink.Watch(&live);
  live.Start();
  RunFor(milliseconds(10), [&] { return sink.in.dropped() > 0; });
  ASSERT_GT(sink.in.dropped(), 0u) << "the source never filled the sink's queue";
  EXPECT_EQ(sink.processed(), 0u) << "the first run is still blocked";
  live.Stop();
  const std::uint64_t received = sink.in.received(), dropped = sink.in.dropped();
  EXPECT_EQ(sink.processed(), 1 + kQueueCapacity) << "the blocked run, then the full queue";
  EXPECT_EQ(sink.processed() + dropped, received) << "nothing left in the queue";
  EXPECT_EQ(StatsOf(live.Report(), "sink").runs, sink.processed());
}

TEST(LiveScheduler, StopIsIdempotentAndFreezesTheRun) {
  Rig rig = MakeRig();
  const SteadyClock clock;
  LiveScheduler live(rig.graph, clock, Options());
  live.Start();
  live.Start();  // a second Start while running does nothing
  RunFor(milliseconds(50), [&] { return rig.control->ticks() > 0; });
  live.Stop();
  const LiveReport first = live.Report();
  const std::uint64_t ticks = rig.control->ticks();
  const std::uint64_t images = rig.camera->out.sent();
  live.Stop();
  EXPECT_FALSE(live.running());
  std::this_thread::sleep_for(milliseconds(20));
  EXPECT_EQ(rig.control->ticks(), ticks) << "no tick after Stop";
  EXPECT_EQ(rig.camera->out.sent(), images);
  const LiveReport second = live.Report();
  EXPECT_EQ(second.elapsed_s, first.elapsed_s);
  ASSERT_EQ(second.nodes.size(), first.nodes.size());
  for (std::size_t i = 0; i < first.nodes.size(); ++i) {
    EXPECT_EQ(second.nodes[i].runs, first.nodes[i].runs) << first.nodes[i].node;
  }
  EXPECT_GT(StatsOf(first, "control").runs, 0u);
}

TEST(LiveScheduler, DestructorStopsARunningScheduler) {
  Rig rig = MakeRig();
  const SteadyClock clock;
  {
    LiveScheduler live(rig.graph, clock, Options());
    live.Start();
    RunFor(milliseconds(50),
           [&] { return rig.control->ticks() > 0 && rig.detector->processed() > 0; });
    ASSERT_TRUE(live.running());
  }  // joins every thread, including the detector in the middle of its 80 ms of work
  const std::uint64_t ticks = rig.control->ticks();
  const std::uint64_t detected = rig.detector->processed();
  EXPECT_GT(ticks, 0u);
  std::this_thread::sleep_for(milliseconds(20));
  EXPECT_EQ(rig.control->ticks(), ticks) << "a thread outlived its scheduler";
  EXPECT_EQ(rig.detector->processed(), detected);
  // The outputs are detached again: sending outside a run reaches no scheduler.
  rig.camera->out.Send(Sample{});
  EXPECT_EQ(rig.detector->image.received(), rig.camera->out.sent() - 1);
}

// A node that meets bad input mid-run (a corrupt recorded frame) throws; on a live thread that used
// to end the process through std::terminate. Now its thread stops, failed() says so, the other
// threads run on until Stop(), and Stop() rethrows the error on the caller's thread.
class ThrowsOnThirdRun final : public Node {
 public:
  ThrowsOnThirdRun() : Node("bad_source"), out(DeclareOutput<Sample>("out")) {
    RunPeriodically(milliseconds(2));
  }
  void Process(const TickContext& ctx) override {
    if (++runs_ == 3) throw InputError("frames/000002.png: corrupt");
    out.Send(Sample{ctx.now, runs_});
  }
  OutputPort<Sample>& out;

 private:
  std::int64_t runs_ = 0;
};

TEST(LiveScheduler, ANodesExceptionStopsItsThreadAndIsRethrownByStop) {
  GraphBuilder b;
  b.Add<ThrowsOnThirdRun>();
  Source& other = b.Add<Source>("other", milliseconds(1));
  Graph graph = std::move(b).Build();
  const SteadyClock clock;
  LiveScheduler live(graph, clock, Options());
  live.Start();
  RunFor(milliseconds(20), [&] { return live.failed(); });
  ASSERT_TRUE(live.failed());
  const std::uint64_t before = other.out.sent();
  RunFor(milliseconds(20), [&] { return other.out.sent() > before + 5; });
  EXPECT_GT(other.out.sent(), before) << "the other thread stopped too";
  try {
    live.Stop();
    ADD_FAILURE() << "Stop() did not rethrow";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "frames/000002.png: corrupt");
  }
  EXPECT_NO_THROW(live.Stop()) << "the error is reported once";
}

}  // namespace
}  // namespace vsfix::core
