// SPDX-License-Identifier: GPL-2.0-or-later
// `vsfix design MODEL.step`: 001 Algorithm 1 steps 1-6. Reads the STEP assembly, lists its parts
// and the fixture proposals of 001 Table I as a table, and writes the picked ones as a fixture
// file. With --write-board it first builds the project's task board and, having read it back,
// prints how far each proposal is from the geometry the board was built from.
#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "commands.h"
#include "vsfix/cad/cad_model.h"
#include "vsfix/cad/proposals.h"
#include "vsfix/cad/task_board.h"
#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"
#include "vsfix/fixtures/fixture_file.h"

namespace vsfix::apps {

int RunDesign(const DesignOptions& o) {
  cad::ProposalRules rules;
  rules.finger_thickness_m = o.finger_thickness_m;
  rules.clearance_m = o.clearance_m;
  rules.c_n = o.c_n;
  rules.door_open_rad = o.door_open_rad;
  rules.wall_stiffness_n_per_m = o.wall_stiffness_n_per_m;
  rules.Validate();
  if (!o.out.empty() && o.picks.empty()) {
    throw core::InputError("--out needs --pick: say which proposals make the steps");
  }
  const cad::TaskBoardDesign board;
  auto make_parent = [](const std::string& file) {
    const std::filesystem::path parent = std::filesystem::path(file).parent_path();
    if (!parent.empty()) core::CreateOutputFolder(parent);
  };
  if (o.write_board) {
    make_parent(o.model);
    cad::WriteTaskBoardStep(board, o.model);
    std::cout << "wrote the task board (9 parts) as STEP AP242 to " << o.model << "\n";
  }
  const cad::CadModel model = cad::ReadStep(o.model);
  std::size_t faces = 0;
  for (const cad::Part& p : model.parts) faces += p.faces.size();
  std::cout << model.source << ": " << model.parts.size() << " parts, " << faces
            << " planar / cylindrical / toroidal faces; mate constraints: none read (OpenCascade "
               "7.6 does not import STEP kinematics; parts are matched by name)\n\n";
  const auto proposals = cad::ProposeFixtures(model, rules);
  if (proposals.empty()) {
    throw core::InputError(o.model +
                           ": no part matched a rule (button, plug, port, handle + "
                           "hinge) and no part has a bore; nothing to propose");
  }
  std::cout << cad::ProposalTable(proposals);
  const auto walls = cad::ProposeWalls(model, rules);
  std::cout << "\nwalls" << (o.no_walls ? " (not written: --no-walls)" : "") << ":\n"
            << cad::WallTable(walls);
  if (o.write_board) {
    const auto checks = cad::CheckTaskBoardProposals(board, rules, proposals);
    double worst = cad::CheckTaskBoardWalls(board, rules, walls);
    for (const auto& c : checks) worst = std::max(worst, c.error_m);
    std::cout << "\nagainst the board's design: " << checks.size()
              << " Table I proposals and the guard, largest deviation " << std::scientific
              << std::setprecision(2) << worst << " m (goal 1e-6 m)\n"
              << std::defaultfloat;
  }
  if (!o.picks.empty()) {
    fixtures::FixtureSequenceSpec spec = cad::SequenceFromPicks(proposals, o.picks);
    if (!o.no_walls) spec.walls = walls;
    std::cout << "\nsequence of " << spec.steps.size() << " steps:\n";
    for (std::size_t i = 0; i < spec.steps.size(); ++i) {
      std::cout << "  " << i + 1 << ". " << spec.steps[i].name << " (ends on "
                << fixtures::StepEventName(spec.steps[i].advance.kind) << ")\n";
    }
    if (!o.out.empty()) {
      make_parent(o.out);
      fixtures::WriteFixtureFile(o.out, spec);
      std::cout << "wrote " << o.out << "\n";
    }
  }
  return kExitOk;
}

}  // namespace vsfix::apps
