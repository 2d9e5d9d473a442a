// SPDX-License-Identifier: GPL-2.0-or-later
// libFuzzer harness: the STEP loader (OpenCascade's XDE reader behind cad::ReadStep) and the
// Table I proposals over what it read. Any file is refused with an InputError or read.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "harness.h"
#include "vsfix/cad/cad_model.h"
#include "vsfix/cad/proposals.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = vsfix::fuzz::ScratchDir() / "model.step";
  vsfix::fuzz::WriteBytes(path, std::string_view(reinterpret_cast<const char*>(data), size));
  vsfix::fuzz::ExpectOnlyInputErrors("step", [&] {
    const vsfix::cad::CadModel model = vsfix::cad::ReadStep(path);
    const auto proposals = vsfix::cad::ProposeFixtures(model, vsfix::cad::ProposalRules{});
    (void)vsfix::cad::ProposalTable(proposals);
  });
  return 0;
}
