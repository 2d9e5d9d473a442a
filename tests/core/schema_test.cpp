// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/schema.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <string>

#include "vsfix/core/config.h"
#include "vsfix/core/error.h"
#include "vsfix_test/input_error.h"

namespace vsfix::core {
namespace {

enum class Mode { kFast, kSlow };

struct Inner {
  double gain = 2.0;
  int steps = 5;
  template <class A>
  void Serialize(A& a) {
    a.Field("gain", gain, Positive(), "a gain");
    a.Field("steps", steps, In(1, 10), "how many");
  }
};

struct Outer {
  double rate_hz = 100.0;
  std::uint64_t seed = 1;
  std::int8_t small = 0;
  bool enabled = true;
  std::string name = "a";
  Mode mode = Mode::kFast;
  Inner inner;
  template <class A>
  void Serialize(A& a) {
    a.Field("rate_hz", rate_hz, AboveUpTo(0.0, 1000.0), "the rate");
    a.Field("seed", seed, NonNegative());
    a.Field("small", small, Finite());
    a.Field("enabled", enabled);
    a.Field("name", name);
    a.Field("mode", mode, {{"fast", Mode::kFast}, {"slow", Mode::kSlow}});
    a.Section("inner", [&](auto& s) { inner.Serialize(s); });
  }
};

Outer Read(const std::string& yaml) {
  const Config cfg = Config::FromString(yaml, "s.yaml");
  Outer o;
  ReadSchema(cfg, o);
  return o;
}

TEST(Bounds, TextAndMembership) {
  EXPECT_EQ(Positive().Text(), "> 0");
  EXPECT_EQ(NonNegative().Text(), ">= 0");
  EXPECT_EQ(In(0, 1).Text(), "in [0, 1]");
  EXPECT_EQ(AboveUpTo(0, 3600).Text(), "in (0, 3600]");
  EXPECT_EQ(Finite().Text(), "finite");
  EXPECT_FALSE(Positive().Contains(0.0));
  EXPECT_TRUE(NonNegative().Contains(0.0));
  EXPECT_TRUE(AboveUpTo(0, 3600).Contains(3600.0));
  EXPECT_FALSE(AboveUpTo(0, 3600).Contains(3600.0000001));
  // Never a non-finite number, whatever the bounds.
  EXPECT_FALSE(Finite().Contains(std::numeric_limits<double>::infinity()));
  EXPECT_FALSE(Finite().Contains(std::numeric_limits<double>::quiet_NaN()));
}

TEST(SchemaReader, AbsentKeysKeepTheirValuesAndPresentOnesAreRead) {
  const Outer o = Read("rate_hz: 250\nmode: slow\ninner:\n  steps: 7\n");
  EXPECT_EQ(o.rate_hz, 250.0);
  EXPECT_EQ(o.mode, Mode::kSlow);
  EXPECT_EQ(o.inner.steps, 7);
  EXPECT_EQ(o.inner.gain, 2.0);
  EXPECT_EQ(o.seed, 1u);
  EXPECT_EQ(o.name, "a");
}

TEST(SchemaReader, OutOfRangeNamesFileLineKeyRangeAndValue) {
  EXPECT_EQ(test::InputErrorOf([] { Read("a: 1\nrate_hz: -3\n"); }),
            "s.yaml:2: rate_hz must be in (0, 1000], got -3");
  EXPECT_EQ(test::InputErrorOf([] { Read("inner:\n  gain: 0\n"); }),
            "s.yaml:2: inner.gain must be > 0, got 0");
  EXPECT_EQ(test::InputErrorOf([] { Read("inner:\n  steps: 11\n"); }),
            "s.yaml:2: inner.steps must be an integer in [1, 10], got 11");
}

TEST(SchemaReader, IntegersAreCheckedAgainstTheirTypeBeforeTheCast) {
  EXPECT_EQ(test::InputErrorOf([] { Read("small: 300\n"); }),
            "s.yaml:1: small must be an integer in [-128, 127], got 300");
  EXPECT_EQ(test::InputErrorOf([] { Read("seed: -1\n"); }),
            "s.yaml:1: seed must be an integer in [0, 18446744073709551615], got '-1'");
  // The whole unsigned 64-bit range, beyond what a signed read holds.
  EXPECT_EQ(Read("seed: 18446744073709551615\n").seed, 18446744073709551615ull);
  EXPECT_EQ(Read("small: -128\n").small, -128);
}

TEST(SchemaReader, ChoicesListTheNames) {
  EXPECT_EQ(test::InputErrorOf([] { Read("mode: medium\n"); }),
            "s.yaml:1: mode must be one of fast, slow, got 'medium'");
}

TEST(SchemaReader, UnknownKeysAreRefusedAtAnyDepth) {
  const std::string e = test::InputErrorOf([] { Read("inner:\n  gian: 3\n"); });
  EXPECT_NE(e.find("s.yaml:2: inner.gian unknown key"), std::string::npos) << e;
}

TEST(SchemaReader, SetOverridesGoThroughTheSameChecks) {
  // A schema key may be set when the file leaves it out; a key outside the schema may not.
  Config cfg = Config::FromString("rate_hz: 10\n", "s.yaml");
  Outer o;
  ApplySchemaOverrides(cfg, o, {"inner.steps=3", "mode=slow"});
  ReadSchema(cfg, o);
  EXPECT_EQ(o.inner.steps, 3);
  EXPECT_EQ(o.mode, Mode::kSlow);
  Config bad = Config::FromString("rate_hz: 10\n", "s.yaml");
  ApplySchemaOverrides(bad, Outer{}, {"inner.gain=-1"});
  const std::string e = test::InputErrorOf([&] { ReadSchema(bad, o); });
  EXPECT_NE(e.find("inner.gain must be > 0, got -1"), std::string::npos) << e;
  EXPECT_NE(test::InputErrorOf([] {
              Config c = Config::FromString("rate_hz: 10\n", "s.yaml");
              ApplySchemaOverrides(c, Outer{}, {"inner.gian=1"});
            }).find("inner.gian"),
            std::string::npos);
}

TEST(SchemaChecker, ValuesSetInCodeAreCheckedWithThePrefixedKey) {
  Outer o;
  o.inner.steps = 0;
  EXPECT_EQ(test::InputErrorOf([&] { CheckSchema(o, "study"); }),
            "study.inner.steps must be in [1, 10], got 0");
  o = Outer{};
  EXPECT_NO_THROW(CheckSchema(o, "study"));
}

TEST(SchemaLister, ListsEveryKeyWithItsPathTypeRangeAndValue) {
  Outer o;
  o.rate_hz = 250;
  const auto keys = ListSchema(o);
  ASSERT_EQ(keys.size(), 8u);
  EXPECT_EQ(keys[0].key, "rate_hz");
  EXPECT_EQ(keys[0].type, "number");
  EXPECT_EQ(keys[0].range, "in (0, 1000]");
  EXPECT_EQ(keys[0].value, "250");
  EXPECT_EQ(keys[0].doc, "the rate");
  EXPECT_EQ(keys[5].key, "mode");
  EXPECT_EQ(keys[5].type, "one of fast | slow");
  EXPECT_EQ(keys[5].value, "fast");
  EXPECT_EQ(keys[7].key, "inner.steps");
  EXPECT_EQ(keys[7].type, "integer");
  const std::string md = SchemaMarkdown(keys);
  EXPECT_NE(md.find("| `inner.gain` | number | > 0 | 2 | a gain |"), std::string::npos) << md;
  EXPECT_NE(md.find("one of fast \\| slow"), std::string::npos) << md;
}

struct WithVector {
  Eigen::Vector3d range_m{1e-3, 1e-3, 5e-4};
  template <class A>
  void Serialize(A& a) {
    a.Field("range_m", range_m, Positive(), "travel");
  }
};

TEST(SchemaReader, VectorsNeedTheirLengthAndEveryComponentInRange) {
  const auto read = [](const std::string& yaml) {
    WithVector w;
    ReadSchema(Config::FromString(yaml, "v.yaml"), w);
    return w;
  };
  EXPECT_EQ(read("range_m: [1, 2, 3]\n").range_m, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(test::InputErrorOf([&] { read("range_m: [1, 2]\n"); }),
            "v.yaml:1: range_m must be a list of 3 numbers, each > 0, got [1, 2]");
  EXPECT_EQ(test::InputErrorOf([&] { read("range_m: [1, 0, 3]\n"); }),
            "v.yaml:1: range_m must be a list of 3 numbers, each > 0, got [1, 0, 3]");
  WithVector bad;
  bad.range_m.z() = -1;
  EXPECT_EQ(test::InputErrorOf([&] { CheckSchema(bad, "tool"); }),
            "tool.range_m[2] must be > 0, got -1");
  const auto keys = ListSchema(WithVector{});
  ASSERT_EQ(keys.size(), 1u);
  EXPECT_EQ(keys[0].type, "3 numbers");
  EXPECT_EQ(keys[0].value, "[0.001, 0.001, 0.0005]");
}

}  // namespace
}  // namespace vsfix::core
