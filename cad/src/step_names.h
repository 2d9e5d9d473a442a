// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The entity instance names of a STEP file (ISO 10303-21: "#12 = ...", "#12" as a reference),
// checked before OpenCascade reads it (private header).

#include <string>
#include <string_view>

namespace vsfix::cad::internal {

/// Throws core::InputError "FILE: line L: WHAT" for the first of these in `text` (a Part 21
/// exchange structure; strings, comments and what follows END-ISO-10303-21; skipped, each as
/// OpenCascade's lexer reads it, so that the names checked are the names it resolves):
/// - an instance name that is not 1 .. 2147483647 (OpenCascade converts it with atoi: a larger one
///   wraps into the negative numbers it uses internally for SCOPE, ENDSCOPE and sub-lists);
/// - a name defined twice;
/// - a reference to a name never defined;
/// - a string or comment not closed, a ')' that closes nothing, a '(' still open at a ';', lists
///   nested deeper than kMaxStepListDepth.
/// Why: OpenCascade 7.6 resolves references with one hash lookup each when every name is defined
/// once, and falls back to a scan of the whole file per unresolved reference otherwise
/// (StepData_StepReaderData::SetEntityNumbers); a mutated 86 kB file spent more than 20 s there
/// (fuzz/step_fuzz.cpp on CI). A file that passes takes the linear path. No library checks this
/// for us: OpenCascade's own check runs inside the slow pass.
void CheckStepInstanceNames(std::string_view text, const std::string& file);

/// Deeper than any exchange structure a CAD system writes (complex entities and lists of lists
/// nest a few levels); OpenCascade's parser keeps a record per level.
inline constexpr int kMaxStepListDepth = 64;

}  // namespace vsfix::cad::internal
