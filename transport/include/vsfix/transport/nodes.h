// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// A graph edge cut in two (docs/dds.md): a PublishNode at the producer's end writes every message
// it is sent to a DDS topic; a SubscribeNode in the other process takes them each period and sends
// them on. `Local` is the edge's message type in the graph, `Wire` the topic's (dds.h); a plain
// function converts between them when they differ.

#include <atomic>
#include <string>
#include <type_traits>
#include <utility>

#include "vsfix/core/graph.h"
#include "vsfix/transport/dds.h"

namespace vsfix::transport {

/// Runs once per message on its input `in` and writes it.
template <class Local, class Wire = Local>
class PublishNode final : public core::Node {
 public:
  using Convert = Wire (*)(const Local&);
  PublishNode(std::string name, Participant& participant, const std::string& topic,
              const core::SteadyClock& clock, Convert convert = nullptr)
      : core::Node(std::move(name)),
        in(DeclareInput<Local>("in")),
        writer_(participant, topic, clock),
        convert_(convert) {
    RunOnInput(in);
  }
  void Process(const core::TickContext&) override {
    if constexpr (std::is_same_v<Local, Wire>) {
      writer_.Write(in.value());
    } else {
      writer_.Write(convert_(in.value()));
    }
  }
  const Writer<Wire>& writer() const { return writer_; }

  core::InputPort<Local>& in;

 private:
  Writer<Wire> writer_;
  Convert convert_;
};

/// Each period, takes every sample waiting and sends it on `out` in order. With a silence timeout
/// (> 0) and a `silenced` function, once samples have come and none has for that long, sends
/// silenced(last) once: the edge's consumer learns that its producer went away (a target becomes
/// invalid) instead of holding the last value for ever; the next sample ends the silence.
template <class Local, class Wire = Local>
class SubscribeNode final : public core::Node {
 public:
  using Convert = Local (*)(const Wire&);
  using Silenced = Local (*)(const Local&, core::Stamp now);
  SubscribeNode(std::string name, Participant& participant, const std::string& topic,
                const core::SteadyClock& clock, core::Duration period,
                core::Duration offset = core::Duration{0}, Convert convert = nullptr)
      : core::Node(std::move(name)),
        out(DeclareOutput<Local>("out")),
        reader_(participant, topic, clock),
        convert_(convert) {
    RunPeriodically(period, offset);
  }
  void SetSilence(core::Duration timeout, Silenced silenced) {
    silence_timeout_ = timeout;
    silenced_ = silenced;
  }
  void Process(const core::TickContext& ctx) override {
    bool any = false;
    while (reader_.Take(wire_)) {
      if constexpr (std::is_same_v<Local, Wire>) {
        last_ = wire_;
      } else {
        last_ = convert_(wire_);
      }
      out.Send(last_);
      any = true;
    }
    if (any) {
      last_arrival_ = ctx.now;
      have_ = true;
      silent_.store(false, std::memory_order_relaxed);
    } else if (have_ && !silent() && silenced_ && silence_timeout_.count() > 0 &&
               ctx.now - last_arrival_ > silence_timeout_) {
      silent_.store(true, std::memory_order_relaxed);
      silences_.fetch_add(1, std::memory_order_relaxed);
      out.Send(silenced_(last_, ctx.now));
    }
  }
  EdgeStats Stats() const { return reader_.Stats(); }
  /// How many times the producer fell silent for longer than the timeout.
  int silences() const { return silences_.load(std::memory_order_relaxed); }
  /// Whether it is silent now (readable from any thread).
  bool silent() const { return silent_.load(std::memory_order_relaxed); }

  core::OutputPort<Local>& out;

 private:
  Reader<Wire> reader_;
  Convert convert_;
  Wire wire_{};
  Local last_{};
  core::Stamp last_arrival_;
  bool have_ = false;
  std::atomic<bool> silent_{false};
  core::Duration silence_timeout_{0};
  Silenced silenced_ = nullptr;
  std::atomic<int> silences_{0};
};

}  // namespace vsfix::transport
