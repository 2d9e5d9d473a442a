// SPDX-License-Identifier: GPL-2.0-or-later
// libFuzzer harness: fixture-sequence JSON (vsfix-fixture-sequence v1, docs/fixture-file.md).
// Any text is either refused with an InputError or read; what is read writes back to a text that
// reads again to the same text (the file format is a fixed point after one round).

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "harness.h"
#include "vsfix/fixtures/fixture_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  vsfix::fuzz::ExpectOnlyInputErrors("fixture_file", [&] {
    const vsfix::fixtures::FixtureSequenceSpec spec =
        vsfix::fixtures::FixtureSequenceFromJson(text, "fuzz.json");
    const std::string once = vsfix::fixtures::FixtureSequenceToJson(spec);
    const std::string twice = vsfix::fixtures::FixtureSequenceToJson(
        vsfix::fixtures::FixtureSequenceFromJson(once, "fuzz-written.json"));
    vsfix::fuzz::Check(once == twice, "a written fixture file reads back to the same file");
  });
  return 0;
}
