// SPDX-License-Identifier: GPL-2.0-or-later
// CAD to fixtures (001 Algorithm 1, Table I): the project's task board is built with OpenCascade,
// written as STEP AP242, re-read, and the proposals checked against the geometry it was built
// from; broken STEP files are refused with one line.

#include <gtest/gtest.h>
#include <unistd.h>

#include <BRepPrimAPI_MakeSphere.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <STEPControl_Writer.hxx>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "vsfix/cad/cad_model.h"
#include "vsfix/cad/proposals.h"
#include "vsfix/cad/task_board.h"
#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"

namespace vsfix::cad {
namespace {

// STEP stores lengths as decimal text in mm; 1e-6 m is the bound for the proposals.
constexpr double kTolM = 1e-6;
// cad/src/step_names.h: kMaxStepListDepth (a private header of the library).
constexpr int kDeepestList = 64;

class TaskBoardStep : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One folder per process and suite: ctest runs the tests of this suite in parallel processes,
    // and one process removing the folder at its tear-down broke another one's set-up (a skipped
    // test); within a process, the file a suite read is a protected input of the next one.
    std::string suite = ::testing::UnitTest::GetInstance()->current_test_suite()->name();
    std::replace(suite.begin(), suite.end(), '/', '_');
    dir_ = std::filesystem::temp_directory_path() /
           ("vsfix_cad_test-" + std::to_string(::getpid()) + "-" + suite);
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    WriteTaskBoardStep(design_, dir_ / "board.step");
    model_ = new CadModel(ReadStep(dir_ / "board.step"));
    proposals_ = new std::vector<Proposal>(ProposeFixtures(*model_, rules_));
  }
  static void TearDownTestSuite() {
    delete proposals_;
    delete model_;
    std::filesystem::remove_all(dir_);
  }
  static const Proposal& Find(ProposalTask task, const std::string& part) {
    for (const Proposal& p : *proposals_) {
      if (p.task == task && p.part == part) return p;
    }
    ADD_FAILURE() << "no " << ProposalTaskName(task) << " proposal for " << part << "\n"
                  << ProposalTable(*proposals_);
    return proposals_->front();
  }
  static inline std::filesystem::path dir_;
  static inline TaskBoardDesign design_;
  static inline ProposalRules rules_;
  static inline CadModel* model_ = nullptr;
  static inline std::vector<Proposal>* proposals_ = nullptr;
};

TEST_F(TaskBoardStep, ReadsEveryPartWithItsName) {
  std::vector<std::string> names;
  for (const Part& p : model_->parts) names.push_back(p.name);
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"base", "button_blue", "button_red", "door", "handle",
                                             "hinge", "plug", "port_a", "port_b"}));
  for (const Part& p : model_->parts) EXPECT_GT(p.volume_m3, 0.0) << p.name;
}

TEST_F(TaskBoardStep, ButtonSpheresSitOnTheButtonFacesWithTableOneRadii) {
  const double r_b = design_.button_radius_m, b = rules_.finger_thickness_m;
  for (const auto& [name, xy] : {std::pair{"button_blue", design_.button_blue_xy_m},
                                 std::pair{"button_red", design_.button_red_xy_m}}) {
    const Proposal& p = Find(ProposalTask::kPressButton, name);
    ASSERT_EQ(p.fixture.Shape(), fixtures::AttractionShape::kSphere);
    const auto& centre = std::get<fixtures::PointFixture>(p.fixture.Core()).Position();
    EXPECT_LT((centre - Eigen::Vector3d(xy.x(), xy.y(), design_.button_height_m)).norm(), kTolM);
    EXPECT_NEAR(p.fixture.Shell().r_vf_m, r_b, kTolM);
    EXPECT_NEAR(p.fixture.Shell().r_a_m, r_b + b / 2, kTolM);
    EXPECT_EQ(p.event.kind, fixtures::StepEventKind::kButtonPressed);
  }
  EXPECT_EQ(Find(ProposalTask::kPressButton, "button_blue").event.index, 0u);
  EXPECT_EQ(Find(ProposalTask::kPressButton, "button_red").event.index, 1u);
}

TEST_F(TaskBoardStep, PlugGetsAGraspSphereAndARemovalCylinderOfLengthHPlusS) {
  const auto& d = design_;
  const double r_p = d.peg_radius_m, b = rules_.finger_thickness_m;
  const double seat = d.port_height_m - d.hole_depth_m;
  // Centroid of peg + grip (two coaxial cylinders).
  const double v1 = r_p * r_p * d.peg_length_m,
               v2 = d.grip_radius_m * d.grip_radius_m * d.grip_length_m;
  const double z =
      seat + (v1 * d.peg_length_m / 2 + v2 * (d.peg_length_m + d.grip_length_m / 2)) / (v1 + v2);
  const Proposal& grasp = Find(ProposalTask::kGraspPlug, "plug");
  const auto& c = std::get<fixtures::PointFixture>(grasp.fixture.Core()).Position();
  EXPECT_LT((c - Eigen::Vector3d(d.port_a_xy_m.x(), d.port_a_xy_m.y(), z)).norm(), kTolM);
  EXPECT_NEAR(grasp.fixture.Shell().r_vf_m, r_p, kTolM);
  EXPECT_NEAR(grasp.fixture.Shell().r_a_m, r_p + b / 2, kTolM);

  const Proposal& remove = Find(ProposalTask::kRemovePlug, "plug");
  const auto& axis = std::get<fixtures::Segment>(remove.fixture.Core());
  const Eigen::Vector3d start(d.port_a_xy_m.x(), d.port_a_xy_m.y(), seat);
  EXPECT_LT((axis.Start() - start).norm(), kTolM);
  EXPECT_LT(
      (axis.End() - (start + Eigen::Vector3d(0, 0, d.peg_length_m + rules_.clearance_m))).norm(),
      kTolM);
  EXPECT_EQ(remove.event.kind, fixtures::StepEventKind::kPlugRemoved);
  EXPECT_EQ(remove.event.index, 0u);  // port_a
}

TEST_F(TaskBoardStep, FreePortGetsAnInsertionCylinderFromTheBoreBottom) {
  const auto& d = design_;
  const Proposal& insert = Find(ProposalTask::kInsertPlug, "port_b");
  const auto& axis = std::get<fixtures::Segment>(insert.fixture.Core());
  const Eigen::Vector3d bottom(d.port_b_xy_m.x(), d.port_b_xy_m.y(),
                               d.port_height_m - d.hole_depth_m);
  EXPECT_LT((axis.Start() - bottom).norm(), kTolM);
  EXPECT_NEAR(axis.Length(), d.peg_length_m + rules_.clearance_m, kTolM);
  EXPECT_NEAR(insert.fixture.Shell().r_vf_m, d.hole_radius_m, kTolM);
  EXPECT_NEAR(insert.fixture.Shell().r_a_m, d.peg_radius_m + rules_.finger_thickness_m / 2, kTolM);
  EXPECT_EQ(insert.event.index, 1u);
  // The occupied port is proposed for removal only.
  for (const Proposal& p : *proposals_) EXPECT_FALSE(p.part == "port_a") << p.rule;
}

TEST_F(TaskBoardStep, DoorGetsATorusAboutTheHingeThroughTheHandle) {
  const auto& d = design_;
  const double hinge_z = 0.5 * d.door_thickness_m;
  const Eigen::Vector3d knob(d.handle_xy_m.x(), d.handle_xy_m.y(),
                             d.door_thickness_m + 0.5 * d.handle_height_m);
  const Proposal& grasp = Find(ProposalTask::kGraspHandle, "handle");
  EXPECT_LT((std::get<fixtures::PointFixture>(grasp.fixture.Core()).Position() - knob).norm(),
            kTolM);
  EXPECT_NEAR(grasp.fixture.Shell().r_vf_m, 2 * d.handle_radius_m, kTolM);
  const Proposal& pull = Find(ProposalTask::kPullDoor, "handle");
  const auto& circle = std::get<fixtures::Circle>(pull.fixture.Core());
  EXPECT_LT((circle.Centre() - Eigen::Vector3d(d.door_x_m, d.handle_xy_m.y(), hinge_z)).norm(),
            kTolM);
  EXPECT_NEAR(std::abs(circle.Normal().y()), 1.0, 1e-9);
  EXPECT_NEAR(circle.Radius(), std::hypot(d.handle_xy_m.x() - d.door_x_m, knob.z() - hinge_z),
              kTolM);
  EXPECT_EQ(pull.event.kind, fixtures::StepEventKind::kDoorAngleAbove);
}

TEST_F(TaskBoardStep, PicksMakeTheFiveStepSequenceOfTheStudy) {
  auto id = [&](ProposalTask t, const char* part) { return std::to_string(Find(t, part).id); };
  const std::string picks =
      id(ProposalTask::kPressButton, "button_blue") + "," + id(ProposalTask::kGraspPlug, "plug") +
      "+" + id(ProposalTask::kRemovePlug, "plug") + "," + id(ProposalTask::kInsertPlug, "port_b") +
      "," + id(ProposalTask::kGraspHandle, "handle") + "+" + id(ProposalTask::kPullDoor, "handle") +
      "," + id(ProposalTask::kPressButton, "button_red");
  const auto spec = SequenceFromPicks(*proposals_, picks);
  ASSERT_EQ(spec.steps.size(), 5u);
  EXPECT_EQ(spec.steps[1].fixtures.size(), 2u);
  EXPECT_EQ(spec.steps[1].advance.kind, fixtures::StepEventKind::kPlugRemoved);
  EXPECT_EQ(spec.steps[4].advance.index, 1u);
  EXPECT_THROW(SequenceFromPicks(*proposals_, "0,,1"), core::InputError);
  EXPECT_THROW(SequenceFromPicks(*proposals_, "0,99"), core::InputError);
  EXPECT_THROW(SequenceFromPicks(*proposals_, "0,1x"), core::InputError);
}

TEST_F(TaskBoardStep, EveryTableOneProposalIsWithinAMicrometreOfTheDesign) {
  const auto checks = CheckTaskBoardProposals(design_, rules_, *proposals_);
  EXPECT_EQ(checks.size(), 7u);
  for (const ProposalCheck& c : checks) EXPECT_LT(c.error_m, kTolM) << c.what;
}

TEST_F(TaskBoardStep, TheGuardCoversTheBoardUpToTheButtonsPlusTheClearance) {
  // Against the design's numbers: the base plate's box up to the buttons' tops + s.
  const auto walls = ProposeWalls(*model_, rules_);
  EXPECT_LT(CheckTaskBoardWalls(design_, rules_, walls), kTolM);
  ASSERT_EQ(walls.size(), 1u);
  EXPECT_EQ(walls[0].Stiffness(), rules_.wall_stiffness_n_per_m);
  // Closed over the red button while the blue one's step is open; open at the blue one.
  const fixtures::WallOpening& blue = Find(ProposalTask::kPressButton, "button_blue").openings[0];
  const Eigen::Vector3d red_face(design_.button_red_xy_m.x(), design_.button_red_xy_m.y(),
                                 design_.button_height_m);
  const Eigen::Vector3d blue_face(design_.button_blue_xy_m.x(), design_.button_blue_xy_m.y(),
                                  design_.button_height_m);
  const std::vector<fixtures::WallOpening> open = {blue};
  EXPECT_NEAR(walls[0].Evaluate(red_face, open).force_n.z(),
              rules_.wall_stiffness_n_per_m * rules_.clearance_m, 1e-9);
  EXPECT_EQ(walls[0].Evaluate(blue_face, open).force_n.norm(), 0.0);
  // The door's steps open it about the knob, which is below the guard's top.
  const Eigen::Vector3d knob(design_.handle_xy_m.x(), design_.handle_xy_m.y(),
                             design_.door_thickness_m + 0.5 * design_.handle_height_m);
  EXPECT_GT(walls[0].Evaluate(knob).force_n.norm(), 1.0);
  for (ProposalTask t : {ProposalTask::kGraspHandle, ProposalTask::kPullDoor}) {
    const auto& openings = Find(t, "handle").openings;
    ASSERT_EQ(openings.size(), 1u);
    EXPECT_EQ(walls[0].Evaluate(knob, openings).force_n.norm(), 0.0);
  }
  // Other rules, another guard.
  ProposalRules high = rules_;
  high.clearance_m = 0.03;
  EXPECT_LT(CheckTaskBoardWalls(design_, high, ProposeWalls(*model_, high)), kTolM);
  EXPECT_GT(CheckTaskBoardWalls(design_, high, walls), 0.019);
}

TEST_F(TaskBoardStep, ProposalsFollowTheRulesWhenTheyChange) {
  ProposalRules wide = rules_;
  wide.finger_thickness_m = 0.04;
  wide.clearance_m = 0.02;
  const auto proposals = ProposeFixtures(*model_, wide);
  for (const ProposalCheck& c : CheckTaskBoardProposals(design_, wide, proposals)) {
    EXPECT_LT(c.error_m, kTolM) << c.what;
  }
  wide.finger_thickness_m = 0.0;
  EXPECT_THROW(ProposeFixtures(*model_, wide), core::InputError);
}

// Malformed copies of the board's STEP file that crashed OpenCascade's translator (found by
// fuzz/step_fuzz.cpp, kept in fuzz/regressions/step). Each is read or refused with an InputError
// naming it, the process lives, and the next good file reads exactly as before.
class TaskBoardStepRegression : public TaskBoardStep,
                                public ::testing::WithParamInterface<const char*> {};

TEST_P(TaskBoardStepRegression, SurvivesAFileThatCrashedOpenCascadesTranslator) {
  const auto bad = std::filesystem::path(VSFIX_SOURCE_DIR) / "fuzz/regressions/step" / GetParam();
  ASSERT_TRUE(std::filesystem::is_regular_file(bad)) << bad;
  try {
    const CadModel broken = ReadStep(bad);
    EXPECT_LT(broken.parts.size(), model_->parts.size()) << "the broken entity is dropped";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
  }
  const CadModel again = ReadStep(dir_ / "board.step");
  ASSERT_EQ(again.parts.size(), model_->parts.size());
  for (std::size_t i = 0; i < again.parts.size(); ++i) {
    EXPECT_EQ(again.parts[i].name, model_->parts[i].name);
    EXPECT_EQ(again.parts[i].faces.size(), model_->parts[i].faces.size());
  }
}

INSTANTIATE_TEST_SUITE_P(
    Fuzzed, TaskBoardStepRegression,
    // - one bit flipped: the translator dereferences a null point (SIGSEGV in
    //   StepGeom_CartesianPoint::NbCoordinates), which OpenCascade's handlers turn into an
    //   exception at the read;
    // - an ORIENTED_EDGE whose edge element is itself (#70 -> #70): unbounded recursion in
    //   StepShape_OrientedEdge::EdgeStart / EdgeEnd, a stack overflow, survivable only because
    //   the handlers run on an alternate signal stack (cad/src/occt_common.h).
    ::testing::Values("null-cartesian-point.step", "self-referencing-oriented-edge.step"),
    [](const ::testing::TestParamInfo<const char*>& info) {
      std::string name = info.param;
      name = name.substr(0, name.find('.'));
      std::replace(name.begin(), name.end(), '-', '_');
      return name;
    });

// The instance names are checked before OpenCascade reads the file (cad/src/step_names.h): a
// name defined twice or a dangling reference sends OpenCascade's resolver into a scan of the
// whole file per reference (more than 20 s on a mutated board under the fuzzer), and a name past
// INT32_MAX wraps into its internal SCOPE / sub-list codes.
TEST_F(TaskBoardStep, RefusesBrokenInstanceNamesNamingTheLine) {
  const std::string good = core::ReadFile(dir_ / "board.step");
  auto line_of = [&](std::size_t pos) {
    return 1 + static_cast<int>(std::count(good.begin(), good.begin() + pos, '\n'));
  };
  const std::size_t def20 = good.find("\n#20 =") + 1;
  const std::size_t def21 = good.find("\n#21 =") + 1;
  const std::size_t ref2 = good.find(",#2);");
  const std::size_t data = good.find("DATA;") + 5;
  ASSERT_NE(def20, std::string::npos + 1);
  ASSERT_NE(def21, std::string::npos + 1);
  ASSERT_NE(ref2, std::string::npos);
  ASSERT_NE(data, std::string::npos + 5);
  struct Case {
    const char* name;
    std::string text;
    std::string expected;
  };
  auto replaced = [&](std::size_t pos, std::size_t len, const std::string& with) {
    std::string t = good;
    return t.replace(pos, len, with);
  };
  auto nested = [&](int levels) {
    return replaced(
        data, 0, "\n#999999 = X(" + std::string(levels - 1, '(') + std::string(levels, ')') + ";");
  };
  const std::vector<Case> cases = {
      {"twice", replaced(def21, 3, "#20"),
       "line " + std::to_string(line_of(def21)) + ": entity #20 is defined again (first at line " +
           std::to_string(line_of(def20)) + ")"},
      {"dangling", replaced(ref2, 3, ",#999999"),
       "line " + std::to_string(line_of(ref2)) + ": #999999 is referenced but never defined"},
      {"wraps", replaced(def20, 3, "#4294967295"),
       "line " + std::to_string(line_of(def20)) +
           ": entity instance name #4294967295 is not in 1 .. 2147483647"},
      {"zero", replaced(def20, 3, "#0"), "entity instance name #0 is not in 1 .. 2147483647"},
      {"string", replaced(good.rfind("ENDSEC;"), 0, "#999999 = X('abc;\n"),
       "a string opened here is not closed"},
      {"comment", replaced(data, 0, "/* "), "a comment opened here is not closed"},
      {"close", replaced(data, 0, ")"), "')' closes no '('"},
      {"open", replaced(data, 0, "\n#999999 = X((1);"),
       "the statement ends with the '(' of line " + std::to_string(line_of(data) + 1) +
           " still open"},
      {"deep", nested(kDeepestList + 1), "lists nested deeper than 64 levels"},
      // OpenCascade ends a string at a quote before ',' or ')', so 'x'') is a string "x'" and
      // a ')': the definitions after it are its to resolve (the standard would read on in the
      // string to the next lone quote, and miss the second #999998).
      {"occ_string",
       replaced(data, 0,
                "\n#999997 = X('x'');\n#999998 = X(#999997);\n#999998 = X(#999997);\n#999996 = "
                "X('y'');"),
       "entity #999998 is defined again"},
      // A double quote between the closing quote and the ',' is skipped by OpenCascade too.
      {"occ_dquote", replaced(data, 0, "\n#999997 = X('a'\", #999995, 'b');"),
       "#999995 is referenced but never defined"},
      // END-ISO inside a name is no end for OpenCascade: the check reads on.
      {"end_in_name", replaced(data, 0, "\n#999997 = AEND-ISO-10303-21;\n#999996 = X(#999995);"),
       "#999995 is referenced but never defined"},
  };
  for (const Case& c : cases) {
    const auto path = dir_ / (std::string("board-") + c.name + ".step");
    core::WriteFileAtomic(path, c.text);
    try {
      ReadStep(path);
      ADD_FAILURE() << c.name << ": read";
    } catch (const core::InputError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path.string() + ": line ", 0), 0u) << c.name << ": " << what;
      EXPECT_NE(what.find(c.expected), std::string::npos) << c.name << ": " << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << c.name << ": one line";
    }
  }
  // What only looks like names, lists or statement ends inside strings and comments is not one;
  // and 64 levels of lists are allowed.
  std::string quoted = good;
  const std::size_t product = quoted.find("PRODUCT('task_board'");
  ASSERT_NE(product, std::string::npos);
  quoted.replace(product + 8, 12, "'task ''#31337;( board'");
  quoted.insert(quoted.find("DATA;") + 5, "\n/* #31337 = ) ; ' */");
  const auto quoted_path = dir_ / "board-quoted.step";
  core::WriteFileAtomic(quoted_path, quoted);
  EXPECT_EQ(ReadStep(quoted_path).parts.size(), model_->parts.size());
  // After the end keyword OpenCascade reads nothing: neither does the check.
  const auto tail_path = dir_ / "board-tail.step";
  core::WriteFileAtomic(tail_path, good + "#1 = X('unclosed;\n#1 = Y(#424242;\n");
  EXPECT_EQ(ReadStep(tail_path).parts.size(), model_->parts.size());
  const auto deep_path = dir_ / "board-deep-enough.step";
  core::WriteFileAtomic(deep_path, nested(kDeepestList));
  EXPECT_EQ(ReadStep(deep_path).parts.size(), model_->parts.size());
}

TEST(ReadStep, RefusesASolidWithNoUsableFace) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("vsfix_cad_ball-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = dir / "ball.step";
  {
    STEPControl_Writer writer;
    writer.Transfer(BRepPrimAPI_MakeSphere(10.0).Shape(), STEPControl_AsIs);
    ASSERT_EQ(writer.Write(path.c_str()), IFSelect_RetDone);
  }
  try {
    ReadStep(path);
    ADD_FAILURE() << "a ball has no planar, cylindrical or toroidal face";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no planar, cylindrical or toroidal face"),
              std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(ReadStep, RefusesFilesThatAreNotUsableStep) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("vsfix_cad_bad-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  auto message = [](const std::filesystem::path& p) -> std::string {
    try {
      ReadStep(p);
    } catch (const core::InputError& e) {
      return e.what();
    }
    return "(accepted)";
  };
  EXPECT_NE(message(dir / "missing.step").find("no such STEP file"), std::string::npos);
  std::ofstream(dir / "garbage.step") << "this is not ISO-10303-21\n";
  EXPECT_NE(message(dir / "garbage.step").find("garbage.step: not a STEP file"), std::string::npos)
      << message(dir / "garbage.step");
  // A valid STEP file with no product: parses, but holds no solid.
  std::ofstream(dir / "empty.step")
      << "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('empty'),'2;1');\n"
         "FILE_NAME('empty.step','2026-12-17',(''),(''),'','','');\n"
         "FILE_SCHEMA(('AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }'));\n"
         "ENDSEC;\nDATA;\nENDSEC;\nEND-ISO-10303-21;\n";
  const std::string empty = message(dir / "empty.step");
  EXPECT_NE(empty.find("empty.step: "), std::string::npos) << empty;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vsfix::cad
