// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/config.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "vsfix/core/error.h"
#include "vsfix_test/compare.h"
#include "vsfix_test/input_error.h"

namespace vsfix::core {
namespace {

constexpr double kTol = 1e-12;

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// Line numbers below are 1-based, as in the messages.
const char* const kScenario =
    "name: peg_in_hole\n"             // 1
    "frames: 300\n"                   // 2
    "realtime: true\n"                // 3
    "duration_s: 2.5\n"               // 4
    "seeds: [1, 2, 3]\n"              // 5
    "fixtures:\n"                     // 6
    "  trajectory:\n"                 // 7
    "    stiffness_n_per_m: 800.0\n"  // 8
    "    damping_n_s_per_m: 40\n"     // 9
    "  guidance:\n"                   // 10
    "    enabled: false\n"            // 11
    "gains:\n"                        // 12
    "  - 0.5\n"                       // 13
    "  - 1.5\n";                      // 14

Config Scenario() { return Config::FromString(kScenario, "scn.yaml"); }

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

TEST(Config, ReadsEveryTypeWithAndWithoutFallback) {
  const Config cfg = Scenario();
  EXPECT_EQ(cfg.GetString("name"), "peg_in_hole");
  EXPECT_EQ(cfg.GetInt("frames"), std::int64_t{300});
  EXPECT_TRUE(cfg.GetBool("realtime"));
  EXPECT_NEAR(cfg.GetDouble("duration_s"), 2.5, kTol);
  EXPECT_NEAR(cfg.GetDouble("frames"), 300.0, kTol) << "an integer is also a number";
  EXPECT_EQ(cfg.GetDoubles("seeds"), (std::vector<double>{1.0, 2.0, 3.0}));
  EXPECT_EQ(cfg.GetDoubles("gains"), (std::vector<double>{0.5, 1.5}));

  // Present keys win over the fallback; absent keys give it.
  EXPECT_EQ(cfg.GetInt("frames", 7), std::int64_t{300});
  EXPECT_EQ(cfg.GetInt("absent", 7), std::int64_t{7});
  EXPECT_NEAR(cfg.GetDouble("absent", 0.25), 0.25, kTol);
  EXPECT_FALSE(cfg.GetBool("absent", false));
  EXPECT_EQ(cfg.GetString("absent", "x"), "x");
  EXPECT_EQ(cfg.GetString("name", "x"), "peg_in_hole");

  EXPECT_TRUE(cfg.Has("fixtures"));
  EXPECT_TRUE(cfg.Has("fixtures.trajectory.stiffness_n_per_m"));
  EXPECT_FALSE(cfg.Has("fixtures.trajectory.nope"));
  EXPECT_FALSE(cfg.Has("name.sub")) << "a scalar has no keys below it";
  EXPECT_EQ(cfg.Keys(), (std::vector<std::string>{"name", "frames", "realtime", "duration_s",
                                                  "seeds", "fixtures", "gains"}))
      << "keys come in file order";
}

TEST(Config, NestedSectionsAndDottedKeysReadTheSameValue) {
  const Config cfg = Scenario();
  const Config trajectory = cfg.Section("fixtures").Section("trajectory");
  EXPECT_EQ(trajectory.path(), "fixtures.trajectory");
  EXPECT_EQ(cfg.Section("fixtures.trajectory").path(), "fixtures.trajectory");
  EXPECT_NEAR(trajectory.GetDouble("stiffness_n_per_m"), 800.0, kTol);
  EXPECT_NEAR(cfg.GetDouble("fixtures.trajectory.stiffness_n_per_m"), 800.0, kTol);
  EXPECT_FALSE(cfg.Section("fixtures").GetBool("guidance.enabled"));
  EXPECT_EQ(trajectory.Keys(),
            (std::vector<std::string>{"stiffness_n_per_m", "damping_n_s_per_m"}));

  // Errors inside a section name the full dotted path.
  const std::string missing = test::InputErrorOf([&] { (void)trajectory.GetDouble("mass_kg"); });
  EXPECT_TRUE(Contains(missing, "fixtures.trajectory.mass_kg")) << missing;
  const std::string not_section = test::InputErrorOf([&] { (void)cfg.Section("name"); });
  EXPECT_TRUE(Contains(not_section, "scn.yaml:1: name must be a section")) << not_section;
  const std::string no_section = test::InputErrorOf([&] { (void)cfg.Section("fixtures.contact"); });
  EXPECT_TRUE(Contains(no_section, "fixtures.contact is missing")) << no_section;
}

TEST(Config, MissingKeyNamesSourceAndDottedKey) {
  const Config cfg = Scenario();
  const std::string msg =
      test::InputErrorOf([&] { (void)cfg.GetDouble("fixtures.trajectory.max_force_n"); });
  // A missing key has no line; the message starts with the source and names the dotted key.
  EXPECT_EQ(msg.rfind("scn.yaml: fixtures.trajectory.max_force_n is missing", 0), 0u) << msg;
  EXPECT_TRUE(Contains(msg, "a number")) << msg;
  EXPECT_TRUE(Contains(test::InputErrorOf([&] { (void)cfg.GetInt("count"); }), "scn.yaml: count"));
  EXPECT_TRUE(Contains(test::InputErrorOf([&] { (void)cfg.GetBool("flag"); }), "true or false"));
  EXPECT_TRUE(Contains(test::InputErrorOf([&] { (void)cfg.GetString("label"); }), "a string"));
  EXPECT_TRUE(
      Contains(test::InputErrorOf([&] { (void)cfg.GetDoubles("list"); }), "a list of numbers"));
}

TEST(Config, WrongTypeNamesKeyLineOfValueAndExpectedType) {
  const Config cfg = Config::FromString(
      "a: 1\n"            // 1
      "rate_hz: fast\n"   // 2
      "count: 2.5\n"      // 3
      "enabled: maybe\n"  // 4
      "gains: 3\n"        // 5
      "mixed: [1, x]\n"   // 6
      "label: [a, b]\n"   // 7
      "sub:\n"            // 8
      "  k:\n"            // 9: the value of sub starts here
      "    2.0\n",        // 10: the value of sub.k sits on its own line
      "scn.yaml");
  struct Case {
    std::string expected_part;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"scn.yaml:2: rate_hz must be a number, got 'fast'",
       test::InputErrorOf([&] { (void)cfg.GetDouble("rate_hz"); })},
      {"scn.yaml:3: count must be an integer, got '2.5'",
       test::InputErrorOf([&] { (void)cfg.GetInt("count"); })},
      {"scn.yaml:4: enabled must be true or false, got 'maybe'",
       test::InputErrorOf([&] { (void)cfg.GetBool("enabled"); })},
      {"scn.yaml:5: gains must be a list of numbers, got '3'",
       test::InputErrorOf([&] { (void)cfg.GetDoubles("gains"); })},
      {"scn.yaml:6: mixed [1] must be a number, got 'x'",
       test::InputErrorOf([&] { (void)cfg.GetDoubles("mixed"); })},
      {"scn.yaml:7: label must be a string, got a list",
       test::InputErrorOf([&] { (void)cfg.GetString("label"); })},
      {"scn.yaml:9: sub must be a number, got a map",
       test::InputErrorOf([&] { (void)cfg.GetDouble("sub"); })},
      {"scn.yaml:10: sub.k must be an integer, got '2.0'",
       test::InputErrorOf([&] { (void)cfg.GetInt("sub.k"); })},
      // The optional form checks the type of a present key just the same.
      {"scn.yaml:2: rate_hz must be a number",
       test::InputErrorOf([&] { (void)cfg.GetDouble("rate_hz", 1.0); })},
  };
  for (const Case& c : cases) {
    EXPECT_TRUE(Contains(c.message, c.expected_part))
        << "expected '" << c.expected_part << "' in '" << c.message << "'";
  }
}

TEST(Config, NonFiniteNumbersAreRejected) {
  const Config cfg = Config::FromString("x: .nan\ny: -.inf\nv: [1, .nan]\nz: .NaN\n", "scn.yaml");
  const std::string nan = test::InputErrorOf([&] { (void)cfg.GetDouble("x"); });
  EXPECT_TRUE(Contains(nan, "scn.yaml:1: x must be a finite number")) << nan;
  EXPECT_TRUE(Contains(test::InputErrorOf([&] { (void)cfg.GetDouble("y"); }), "scn.yaml:2: y"));
  EXPECT_TRUE(Contains(test::InputErrorOf([&] { (void)cfg.GetDouble("z"); }), "finite"));
  EXPECT_TRUE(
      Contains(test::InputErrorOf([&] { (void)cfg.GetDoubles("v"); }), "v [1] must be finite"));
  EXPECT_TRUE(
      Contains(test::InputErrorOf([&] { (void)cfg.GetDoubleIn("x", 0.0, 1.0, 0.5); }), "finite"))
      << "NaN compares false with both bounds, so the finiteness check must come first";
}

TEST(Config, GetDoubleInChecksInclusiveBounds) {
  const Config cfg = Config::FromString("lo: 0.0\nhi: 1.0\nover: 1.5\nunder: -0.1\n", "scn.yaml");
  EXPECT_NEAR(cfg.GetDoubleIn("lo", 0.0, 1.0, 0.5), 0.0, kTol);
  EXPECT_NEAR(cfg.GetDoubleIn("hi", 0.0, 1.0, 0.5), 1.0, kTol);
  EXPECT_NEAR(cfg.GetDoubleIn("absent", 0.0, 1.0, 0.5), 0.5, kTol);
  const std::string over =
      test::InputErrorOf([&] { (void)cfg.GetDoubleIn("over", 0.0, 1.0, 0.5); });
  EXPECT_TRUE(Contains(over, "scn.yaml:3: over must be in [0, 1], got 1.5")) << over;
  const std::string under =
      test::InputErrorOf([&] { (void)cfg.GetDoubleIn("under", 0.0, 1.0, 0.5); });
  EXPECT_TRUE(Contains(under, "scn.yaml:4: under must be in [0, 1], got -0.1")) << under;
}

TEST(Config, RejectUnknownKeysNamesTheFirstUnreadKeyWithItsLine) {
  const Config cfg = Config::FromString(
      "duration_s: 2.0\n"             // 1
      "fixtures:\n"                   // 2
      "  trajectory:\n"               // 3
      "    stiffness_n_per_m: 800\n"  // 4
      "    stifness_n_per_m: 900\n"   // 5: the typo
      "  guidance:\n"                 // 6
      "    enabled: true\n"           // 7
      "seeds: [1, 2]\n",              // 8
      "scn.yaml");
  (void)cfg.GetDouble("duration_s");
  (void)cfg.Section("fixtures").Section("trajectory").GetDouble("stiffness_n_per_m");
  (void)cfg.GetBool("fixtures.guidance.enabled");
  (void)cfg.GetDoubles("seeds");
  const std::string msg = test::InputErrorOf([&] { cfg.RejectUnknownKeys(); });
  EXPECT_TRUE(Contains(msg, "scn.yaml:5: fixtures.trajectory.stifness_n_per_m unknown key")) << msg;
  EXPECT_FALSE(Contains(msg, "more")) << "only one key is unknown: " << msg;

  // Reading the last key (even with a fallback that is not needed) makes every key known.
  (void)cfg.GetInt("fixtures.trajectory.stifness_n_per_m", 0);
  EXPECT_NO_THROW(cfg.RejectUnknownKeys());
}

TEST(Config, RejectUnknownKeysCountsTheOthersAndWorksPerSection) {
  const Config cfg = Config::FromString(
      "a: 1\n"
      "b: 2\n"
      "c: [1]\n"
      "s:\n"
      "  x: 1\n"
      "  y: 2\n",
      "scn.yaml");
  const std::string all = test::InputErrorOf([&] { cfg.RejectUnknownKeys(); });
  EXPECT_TRUE(Contains(all, "scn.yaml:1: a unknown key")) << all;
  EXPECT_TRUE(Contains(all, "4 more: b, c, s.x, s.y")) << all;

  const Config s = cfg.Section("s");
  (void)s.GetInt("x");
  const std::string in_section = test::InputErrorOf([&] { s.RejectUnknownKeys(); });
  EXPECT_TRUE(Contains(in_section, "scn.yaml:6: s.y unknown key")) << in_section;
  (void)s.GetInt("y");
  EXPECT_NO_THROW(s.RejectUnknownKeys()) << "a section checks only the keys below it";
  EXPECT_THROW(cfg.RejectUnknownKeys(), InputError);
}

TEST(Config, EmptyDocumentsAndEmptySectionsHaveNoUnknownKeys) {
  EXPECT_NO_THROW(Config::FromString("", "empty.yaml").RejectUnknownKeys());
  EXPECT_NO_THROW(Config::FromString("# only a comment\n", "empty.yaml").RejectUnknownKeys());
  const Config cfg = Config::FromString("a: 1\nextras: {}\n", "scn.yaml");
  (void)cfg.GetInt("a");
  EXPECT_NO_THROW(cfg.RejectUnknownKeys()) << "an empty section holds no setting to misspell";
  EXPECT_NO_THROW(cfg.Section("extras").RejectUnknownKeys());
}

TEST(Config, ApplyOverridesReplacesValuesAndParsesThemAsYaml) {
  Config cfg = Scenario();
  cfg.ApplyOverrides({"fixtures.trajectory.stiffness_n_per_m=3", "seeds=[1,2]", "name=a=b"});
  EXPECT_NEAR(cfg.GetDouble("fixtures.trajectory.stiffness_n_per_m"), 3.0, kTol);
  EXPECT_EQ(cfg.GetDoubles("seeds"), (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(cfg.GetString("name"), "a=b") << "only the first '=' separates key and value";
  // Other values are untouched.
  EXPECT_NEAR(cfg.GetDouble("fixtures.trajectory.damping_n_s_per_m"), 40.0, kTol);

  // An override from a section is relative to it.
  Config trajectory = cfg.Section("fixtures.trajectory");
  trajectory.ApplyOverride("damping_n_s_per_m", "12.5");
  EXPECT_NEAR(cfg.GetDouble("fixtures.trajectory.damping_n_s_per_m"), 12.5, kTol);
}

TEST(Config, ApplyOverrideRejectsUnknownKeysUnlessAllowed) {
  Config cfg = Scenario();
  const std::string unknown =
      test::InputErrorOf([&] { cfg.ApplyOverrides({"fixtures.trajectory.stifness_n_per_m=3"}); });
  EXPECT_TRUE(Contains(unknown, "fixtures.trajectory.stifness_n_per_m")) << unknown;
  EXPECT_TRUE(Contains(unknown, "unknown key")) << unknown;
  const std::string no_section = test::InputErrorOf([&] { cfg.ApplyOverride("contact.k", "1"); });
  EXPECT_TRUE(Contains(no_section, "no section 'contact'")) << no_section;
  const std::string through_scalar =
      test::InputErrorOf([&] { cfg.ApplyOverride("name.first", "1"); });
  EXPECT_TRUE(Contains(through_scalar, "'name'")) << through_scalar;
  EXPECT_TRUE(Contains(through_scalar, "not a section")) << through_scalar;
  EXPECT_FALSE(cfg.Has("fixtures.trajectory.stifness_n_per_m"))
      << "a rejected override adds nothing";
  EXPECT_FALSE(cfg.Has("contact"));

  cfg.ApplyOverride("contact.stiffness_n_per_m", "5e3", /*allow_new=*/true);
  EXPECT_NEAR(cfg.GetDouble("contact.stiffness_n_per_m"), 5000.0, kTol);
  cfg.ApplyOverride("fixtures.new_gain", "2", /*allow_new=*/true);
  EXPECT_EQ(cfg.GetInt("fixtures.new_gain"), std::int64_t{2});
}

TEST(Config, ApplyOverridesRejectsMalformedAssignments) {
  Config cfg = Scenario();
  const std::string no_eq = test::InputErrorOf([&] { cfg.ApplyOverrides({"frames"}); });
  EXPECT_TRUE(Contains(no_eq, "'frames'")) << no_eq;
  EXPECT_TRUE(Contains(no_eq, "expected key.path=value")) << no_eq;
  EXPECT_TRUE(
      Contains(test::InputErrorOf([&] { cfg.ApplyOverrides({"=3"}); }), "expected key.path=value"));
  const std::string bad_yaml = test::InputErrorOf([&] { cfg.ApplyOverrides({"seeds=[1,2"}); });
  EXPECT_TRUE(Contains(bad_yaml, "--set seeds")) << bad_yaml;
  EXPECT_TRUE(Contains(bad_yaml, "not valid YAML")) << bad_yaml;
  EXPECT_EQ(cfg.GetDoubles("seeds"), (std::vector<double>{1.0, 2.0, 3.0}));
}

TEST(Config, OverriddenValueOfWrongTypeIsBlamedOnTheOverrideNotAFileLine) {
  Config cfg = Scenario();
  cfg.ApplyOverrides({"fixtures.trajectory.stiffness_n_per_m=stiff"});
  const std::string msg =
      test::InputErrorOf([&] { (void)cfg.GetDouble("fixtures.trajectory.stiffness_n_per_m"); });
  // The value came from the command line: no line of scn.yaml holds it.
  EXPECT_TRUE(Contains(msg,
                       "scn.yaml (--set): fixtures.trajectory.stiffness_n_per_m must be a "
                       "number, got 'stiff'"))
      << msg;
  // Keys that were not overridden keep their line.
  cfg.ApplyOverrides({"frames=many"});
  EXPECT_TRUE(Contains(test::InputErrorOf([&] { (void)cfg.GetInt("frames"); }),
                       "scn.yaml (--set): frames"));
  EXPECT_TRUE(Contains(test::InputErrorOf([&] { (void)cfg.GetInt("name"); }), "scn.yaml:1: name"));
}

TEST(Config, MalformedYamlNamesTheLine) {
  const std::string msg = test::InputErrorOf([] {
    (void)Config::FromString(
        "a: 1\n"       // 1
        "b: [1, 2\n"   // 2: the list is never closed
        "c: {d: 3\n",  // 3
        "scn.yaml");
  });
  EXPECT_EQ(msg.rfind("scn.yaml:", 0), 0u) << msg;
  EXPECT_TRUE(Contains(msg, "malformed YAML")) << msg;
  const std::string indent = test::InputErrorOf([] {
    (void)Config::FromString(
        "a: 1\n"     // 1
        "b: 2\n"     // 2
        "  c: 3\n",  // 3: a map value under a scalar
        "scn.yaml");
  });
  EXPECT_EQ(indent.rfind("scn.yaml:3: malformed YAML", 0), 0u) << indent;
  const std::string top =
      test::InputErrorOf([] { (void)Config::FromString("- 1\n- 2\n", "scn.yaml"); });
  EXPECT_TRUE(Contains(top, "scn.yaml: expected a YAML map")) << top;
}

TEST(Config, LoadFileReadsAFileAndNamesItsPathInErrors) {
  const std::filesystem::path dir = vsfix::test::ScratchDir("config_load_file");
  const std::filesystem::path good = dir / "scenario.yaml";
  WriteText(good, kScenario);
  const Config cfg = Config::LoadFile(good);
  EXPECT_NEAR(cfg.GetDouble("fixtures.trajectory.stiffness_n_per_m"), 800.0, kTol);
  const std::string wrong = test::InputErrorOf([&] { (void)cfg.GetBool("name"); });
  EXPECT_TRUE(Contains(wrong, good.string() + ":1: name must be true or false")) << wrong;

  const std::filesystem::path bad = dir / "bad.yaml";
  WriteText(bad, "a: 1\nb: 2\n  c: 3\n");
  const std::string malformed = test::InputErrorOf([&] { (void)Config::LoadFile(bad); });
  EXPECT_EQ(malformed.rfind(bad.string() + ":3: malformed YAML", 0), 0u) << malformed;

  const std::filesystem::path missing = dir / "no_such.yaml";
  const std::string absent = test::InputErrorOf([&] { (void)Config::LoadFile(missing); });
  EXPECT_TRUE(Contains(absent, missing.string())) << absent;
  EXPECT_TRUE(Contains(absent, "no such config file")) << absent;
  EXPECT_TRUE(Contains(test::InputErrorOf([&] { (void)Config::LoadFile(dir); }), dir.string()))
      << "a folder is not a config file";
  // A device or a FIFO is refused by kind before it is opened (reading would not end, or block).
  EXPECT_TRUE(Contains(test::InputErrorOf([&] { (void)Config::LoadFile("/dev/zero"); }),
                       "/dev/zero: is a character device, not a file"));
  const std::filesystem::path fifo = dir / "fifo.yaml";
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_TRUE(Contains(test::InputErrorOf([&] { (void)Config::LoadFile(fifo); }), "is a FIFO"));
}

TEST(Config, WhereAndFailNameSourceLineAndKey) {
  const Config cfg = Scenario();
  EXPECT_EQ(cfg.Where("frames"), "scn.yaml:2: frames");
  EXPECT_EQ(cfg.Section("fixtures").Where("trajectory.stiffness_n_per_m"),
            "scn.yaml:8: fixtures.trajectory.stiffness_n_per_m");
  EXPECT_EQ(cfg.Where("absent"), "scn.yaml: absent");
  const std::string msg = test::InputErrorOf([&] { cfg.Fail("frames", "must be even, got 300"); });
  EXPECT_EQ(msg, "scn.yaml:2: frames must be even, got 300");
}

// A YAML document is checked before anything reads it: an anchor inside itself is an infinitely
// deep tree (it overflowed the stack of RejectUnknownKeys: SIGSEGV), a key given twice was
// silently the first, a non-scalar key was a yaml-cpp conversion error ("internal error").
TEST(Config, RefusesSelfReferenceDuplicateKeysAndNonScalarKeysNamingTheLine) {
  const std::string self =
      test::InputErrorOf([] { (void)Config::FromString("a: 1\nloop: &x\n  b: *x\n", "s.yaml"); });
  EXPECT_TRUE(Contains(self, "s.yaml:2:")) << self;
  EXPECT_TRUE(Contains(self, "nested deeper than 64 levels")) << self;
  const std::string dup = test::InputErrorOf(
      [] { (void)Config::FromString("seed: 1\nloop:\n  x: 2\n  x: 3\n", "d.yaml"); });
  EXPECT_TRUE(Contains(dup, "d.yaml:4: loop key 'x' appears twice (first at line 3)")) << dup;
  const std::string key =
      test::InputErrorOf([] { (void)Config::FromString("? [a, b]\n: 1\n", "k.yaml"); });
  EXPECT_TRUE(Contains(key, "k.yaml:1:")) << key;
  EXPECT_TRUE(Contains(key, "not a plain name")) << key;
  Config ok = Config::FromString("a: &v 1\nb: *v\n", "ok.yaml");  // a plain alias is fine
  EXPECT_EQ(ok.GetInt("b"), 1);
  const std::string set = test::InputErrorOf([&] { ok.ApplyOverrides({"a=&x [*x]"}); });
  EXPECT_TRUE(Contains(set, "--set a=&x [*x]")) << set;
  EXPECT_TRUE(Contains(set, "nested deeper")) << set;
}

}  // namespace
}  // namespace vsfix::core
