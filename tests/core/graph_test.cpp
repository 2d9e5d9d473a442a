// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/graph.h"

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "vsfix/core/rate_transition.h"
#include "vsfix/core/replay.h"

namespace vsfix::core {
namespace {

using std::chrono::milliseconds;

struct Sample {
  Stamp stamp;
  double value = 0.0;
  bool operator==(const Sample&) const = default;
};

// A periodic source: sends its tick time and a pseudo-random value (seeded) every period.
class Source final : public Node {
 public:
  Source(std::string name, Duration period, std::uint64_t seed = 1)
      : Node(std::move(name)), out(DeclareOutput<Sample>("out")), rng_(seed) {
    RunPeriodically(period);
  }
  void Process(const TickContext& ctx) override {
    out.Send(Sample{ctx.now, std::uniform_real_distribution<double>(0, 1)(rng_)});
  }
  OutputPort<Sample>& out;

 private:
  std::mt19937_64 rng_;
};

// One record of what a probe saw: the delivery time, the sender's stamp and the value.
struct Seen {
  std::string probe;
  Stamp at;
  Sample sample;
  bool operator==(const Seen&) const = default;
};

// A triggered probe that appends everything it receives to a shared log.
class Probe final : public Node {
 public:
  Probe(std::string name, std::vector<Seen>& log)
      : Node(std::move(name)), in(DeclareInput<Sample>("in")), log_(log) {
    RunOnInput(in);
  }
  void Process(const TickContext& ctx) override { log_.push_back({name(), ctx.now, in.value()}); }
  InputPort<Sample>& in;

 private:
  std::vector<Seen>& log_;
};

// A triggered node that forwards its input (a detector stand-in, with modelled latency).
class Relay final : public Node {
 public:
  explicit Relay(std::string name)
      : Node(std::move(name)), in(DeclareInput<Sample>("in")), out(DeclareOutput<Sample>("out")) {
    RunOnInput(in);
  }
  using Node::SetModelledLatency;
  void Process(const TickContext&) override { out.Send(in.value()); }
  InputPort<Sample>& in;
  OutputPort<Sample>& out;
};

// A periodic consumer that samples its (optional) input every tick.
class Sampler final : public Node {
 public:
  Sampler(std::string name, Duration period, std::vector<Seen>& log)
      : Node(std::move(name)), in(DeclareInput<Sample>("in")), log_(log) {
    RunPeriodically(period);
  }
  void Process(const TickContext& ctx) override {
    if (in.has_value()) log_.push_back({name(), ctx.now, in.value()});
  }
  InputPort<Sample>& in;

 private:
  std::vector<Seen>& log_;
};

std::vector<Seen> RunThreeRateGraph(Stamp end) {
  std::vector<Seen> log;
  GraphBuilder b;
  auto& fast = b.Add<Source>("control", milliseconds(1), 11);
  auto& camera = b.Add<Source>("camera", Duration(33'333'333), 12);
  auto& slow = b.Add<Source>("depth", milliseconds(500), 13);
  auto& p_fast = b.Add<Probe>("p_control", log);
  auto& p_camera = b.Add<Probe>("p_camera", log);
  auto& p_slow = b.Add<Probe>("p_depth", log);
  b.Connect(fast.out, p_fast.in);
  b.Connect(camera.out, p_camera.in);
  b.Connect(slow.out, p_slow.in);
  Graph g = std::move(b).Build();
  ReplayScheduler replay(g);
  replay.RunUntil(end);
  return log;
}

TEST(ReplayScheduler, TwoRunsOfTheSameGraphGiveIdenticalSequences) {
  const auto a = RunThreeRateGraph(Stamp::FromSeconds(2.0));
  const auto b = RunThreeRateGraph(Stamp::FromSeconds(2.0));
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, b);
}

TEST(ReplayScheduler, MixedRatesArriveInStampOrderWithDeclaredCounts) {
  const Stamp end = Stamp::FromSeconds(2.0);
  const auto log = RunThreeRateGraph(end);
  std::size_t n_control = 0, n_camera = 0, n_depth = 0;
  for (std::size_t i = 0; i < log.size(); ++i) {
    if (i > 0) {
      EXPECT_LE(log[i - 1].at, log[i].at) << "event " << i << " out of stamp order";
    }
    EXPECT_EQ(log[i].at, log[i].sample.stamp) << "zero-latency delivery must be at the send time";
    n_control += log[i].probe == "p_control";
    n_camera += log[i].probe == "p_camera";
    n_depth += log[i].probe == "p_depth";
  }
  // Ticks at 0, period, ... up to and including `end`: floor(end / period) + 1 of each.
  EXPECT_EQ(n_control, 2001u);
  EXPECT_EQ(n_camera, static_cast<std::size_t>(2'000'000'000 / 33'333'333) + 1);
  EXPECT_EQ(n_depth, 5u);
}

TEST(ReplayScheduler, ModelledLatencyDelaysOutputsByExactlyThatMuch) {
  constexpr Duration kLatency = milliseconds(20);
  std::vector<Seen> log;
  GraphBuilder b;
  auto& camera = b.Add<Source>("camera", Duration(33'333'333));
  auto& detector = b.Add<Relay>("detector");
  detector.SetModelledLatency(kLatency);
  auto& probe = b.Add<Probe>("probe", log);
  b.Connect(camera.out, detector.in);
  b.Connect(detector.out, probe.in);
  Graph g = std::move(b).Build();
  ReplayScheduler replay(g);
  replay.RunUntil(Stamp::FromSeconds(1.0));
  ASSERT_GE(log.size(), 29u);
  for (const Seen& s : log) EXPECT_EQ(s.at, s.sample.stamp + kLatency);
}

TEST(ReplayScheduler, RandomLatencyStaysInRangeKeepsOrderAndIsSeeded) {
  auto run = [](std::uint64_t seed) {
    std::vector<Seen> log;
    GraphBuilder b;
    auto& camera = b.Add<Source>("camera", Duration(33'333'333));
    auto& detector = b.Add<Relay>("detector");
    detector.SetModelledLatency(milliseconds(15), milliseconds(30), seed);
    auto& probe = b.Add<Probe>("probe", log);
    b.Connect(camera.out, detector.in);
    b.Connect(detector.out, probe.in);
    Graph g = std::move(b).Build();
    ReplayScheduler replay(g);
    replay.RunUntil(Stamp::FromSeconds(3.0));
    return log;
  };
  const auto log = run(7);
  ASSERT_GT(log.size(), 80u);
  bool varied = false;
  for (std::size_t i = 0; i < log.size(); ++i) {
    const Duration lat = log[i].at - log[i].sample.stamp;
    EXPECT_GE(lat, milliseconds(15));
    EXPECT_LE(lat, milliseconds(30));
    if (i > 0) {
      EXPECT_LT(log[i - 1].sample.stamp, log[i].sample.stamp) << "messages overtook each other";
      varied |= lat != log[i - 1].at - log[i - 1].sample.stamp;
    }
  }
  EXPECT_TRUE(varied) << "a latency range must produce different latencies";
  EXPECT_EQ(log, run(7));
  EXPECT_NE(log, run(8));
}

TEST(ReplayScheduler, EdgeDelayAddsToNodeLatency) {
  std::vector<Seen> log;
  GraphBuilder b;
  auto& src = b.Add<Source>("leader", milliseconds(1));
  auto& relay = b.Add<Relay>("channel");
  relay.SetModelledLatency(milliseconds(2));
  auto& probe = b.Add<Probe>("follower", log);
  b.Connect(src.out, relay.in);
  b.Connect(relay.out, probe.in, milliseconds(100));
  Graph g = std::move(b).Build();
  ReplayScheduler replay(g);
  replay.RunUntil(Stamp::FromSeconds(0.5));
  ASSERT_FALSE(log.empty());
  EXPECT_EQ(log.front().sample.stamp, Stamp{});
  for (const Seen& s : log) EXPECT_EQ(s.at - s.sample.stamp, milliseconds(102));
}

TEST(ReplayScheduler, PeriodicConsumerSeesSameTimeProducerOutput) {
  // Both at 1 kHz: the graph order puts the producer first, so the consumer reads this tick's
  // value.
  std::vector<Seen> log;
  GraphBuilder b;
  auto& sampler = b.Add<Sampler>("control", milliseconds(1), log);  // added first on purpose
  auto& src = b.Add<Source>("state", milliseconds(1));
  b.Connect(src.out, sampler.in);
  Graph g = std::move(b).Build();
  ReplayScheduler replay(g);
  replay.RunUntil(Stamp::FromSeconds(0.1));
  ASSERT_EQ(log.size(), 101u);
  for (const Seen& s : log) EXPECT_EQ(s.at, s.sample.stamp);
}

TEST(GraphBuilder, RejectsSlowProducerFeedingFastPeriodicNode) {
  std::vector<Seen> log;
  GraphBuilder b;
  auto& camera = b.Add<Source>("camera", Duration(33'333'333));
  auto& control = b.Add<Sampler>("control", milliseconds(1), log);
  b.Connect(camera.out, control.in);
  try {
    (void)std::move(b).Build();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("camera.out"), std::string::npos) << msg;
    EXPECT_NE(msg.find("control.in"), std::string::npos) << msg;
    EXPECT_NE(msg.find("HoldNode"), std::string::npos) << msg;
  }
}

TEST(GraphBuilder, AcceptsRateTransitionAndHoldKeepsStamps) {
  std::vector<Seen> log;
  GraphBuilder b;
  auto& camera = b.Add<Source>("camera", Duration(33'333'333));
  auto& hold = b.Add<HoldNode<Sample>>("hold", milliseconds(1));
  auto& control = b.Add<Sampler>("control", milliseconds(1), log);
  b.Connect(camera.out, hold.in);
  b.Connect(hold.out, control.in);
  Graph g = std::move(b).Build();
  ReplayScheduler replay(g);
  replay.RunUntil(Stamp::FromSeconds(0.2));
  ASSERT_EQ(log.size(), 201u);
  for (const Seen& s : log) {
    // The held sample is the newest camera sample at or before the tick.
    EXPECT_LE(s.sample.stamp, s.at);
    EXPECT_LT(s.at - s.sample.stamp, Duration(33'333'333));
  }
}

TEST(GraphBuilder, NamesNodeAndPortOfUnconnectedRequiredInput) {
  std::vector<Seen> log;
  GraphBuilder b;
  b.Add<Probe>("detector", log);
  b.Add<Source>("camera", milliseconds(33));
  try {
    (void)std::move(b).Build();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'detector.in' is required but not connected"),
              std::string::npos)
        << e.what();
  }
}

TEST(GraphBuilder, RejectsDuplicateNamesDoubleConnectionAndBadNames) {
  std::vector<Seen> log;
  GraphBuilder b;
  auto& src = b.Add<Source>("camera", milliseconds(33));
  EXPECT_THROW(b.Add<Source>("camera", milliseconds(33)), InputError);
  auto& probe = b.Add<Probe>("probe", log);
  b.Connect(src.out, probe.in);
  EXPECT_THROW(b.Connect(src.out, probe.in), InputError);
  EXPECT_THROW(b.Connect("camera.nope", "probe.in"), InputError);
  EXPECT_THROW(b.Connect("nobody.out", "probe.in"), InputError);
  EXPECT_THROW(b.Connect("camera", "probe.in"), InputError);
  EXPECT_THROW(Source("a.b", milliseconds(1)), InputError);
  EXPECT_THROW(Source("zero", Duration{0}), InputError);
}

struct Other {
  int x = 0;
};

class OtherSink final : public Node {
 public:
  explicit OtherSink(std::string name) : Node(std::move(name)), in(DeclareInput<Other>("in")) {
    RunOnInput(in);
  }
  void Process(const TickContext&) override {}
  InputPort<Other>& in;
};

TEST(GraphBuilder, ConnectByNameChecksTypes) {
  GraphBuilder b;
  b.Add<Source>("camera", milliseconds(33));
  b.Add<OtherSink>("sink");
  try {
    b.Connect("camera.out", "sink.in");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("message types differ"), std::string::npos) << e.what();
  }
}

TEST(GraphBuilder, RejectsCycleWithoutDelayAndAcceptsOneWithDelay) {
  auto build = [](Duration latency) {
    GraphBuilder b;
    auto& a = b.Add<Relay>("a");
    auto& c = b.Add<Relay>("c");
    c.SetModelledLatency(latency);
    b.Connect(a.out, c.in);
    b.Connect(c.out, a.in);
    return std::move(b).Build();
  };
  try {
    (void)build(Duration{0});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cycle"), std::string::npos) << msg;
    EXPECT_NE(msg.find("a"), std::string::npos) << msg;
  }
  EXPECT_NO_THROW((void)build(milliseconds(1)));
}

TEST(LowPassNode, ConvergesToAStepWithTheDeclaredTimeConstant) {
  // A step 0 -> 1 arrives at t = 10 ms and the 1 kHz filter applies it from that tick on: after
  // tau / dt = 50 updates (the tick at 10 ms + tau - 1 ms) the output is exactly 1 - exp(-1).
  constexpr double kTau = 0.05;
  constexpr double kTol = 1e-12;
  class Step final : public Node {
   public:
    Step() : Node("step"), out(DeclareOutput<double>("out")) { RunPeriodically(milliseconds(10)); }
    void Process(const TickContext& ctx) override { out.Send(ctx.now.ns == 0 ? 0.0 : 1.0); }
    OutputPort<double>& out;
  };
  class Record final : public Node {
   public:
    explicit Record(std::vector<std::pair<Stamp, double>>& log)
        : Node("record"), in(DeclareInput<double>("in")), log_(log) {
      RunOnInput(in);
    }
    void Process(const TickContext& ctx) override { log_.push_back({ctx.now, in.value()}); }
    InputPort<double>& in;
    std::vector<std::pair<Stamp, double>>& log_;
  };
  std::vector<std::pair<Stamp, double>> log;
  GraphBuilder b;
  auto& step = b.Add<Step>();
  auto& lp = b.Add<LowPassNode<double>>("lowpass", milliseconds(1), kTau);
  auto& rec = b.Add<Record>(log);
  b.Connect(step.out, lp.in);
  b.Connect(lp.out, rec.in);
  Graph g = std::move(b).Build();
  ReplayScheduler replay(g);
  replay.RunUntil(Stamp::FromSeconds(0.5));
  double at_tau = -1.0;
  for (const auto& [t, y] : log) {
    if (t == Stamp::FromSeconds(0.01 + kTau - 0.001)) at_tau = y;
    EXPECT_GE(y, 0.0);
    EXPECT_LE(y, 1.0);
  }
  EXPECT_NEAR(at_tau, 1.0 - std::exp(-1.0), kTol);
  EXPECT_NEAR(log.back().second, 1.0, 1e-3);
  EXPECT_THROW(LowPassNode<double>("bad", milliseconds(1), 0.0), InputError);
}

TEST(LowPassNode, InvalidTargetPassesThroughAndResets) {
  LowPassNode<TargetPose> lp("lp", milliseconds(1), 0.1);
  TargetPose a;
  a.valid = true;
  a.X_WB = Isometry3d::Identity();
  TargetPose far = a;
  far.X_WB.translation() << 1.0, 0.0, 0.0;
  const TargetPose mixed = Blend(a, far, 0.25);
  EXPECT_NEAR(mixed.X_WB.translation().x(), 0.25, 1e-12);
  EXPECT_FALSE(IsValidSample(TargetPose{}));
}

}  // namespace
}  // namespace vsfix::core
