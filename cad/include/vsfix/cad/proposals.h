// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Fixture proposals from CAD features by the rules of 001 Table I, and a fixture sequence made of
// the proposals a person picks (001 Algorithm 1 steps 4-6; Fig. 3 panels 3-4).
//
// Parts are recognised by name (case-insensitive substrings, the way a CAD user names them; 001
// reads mate constraints instead, which OpenCascade 7.6 does not import):
//   - "button": r_b = radius of its largest outward cylindrical face; the sphere sits on the centre
//     of its top cap (the planar face whose outward normal points most along +z), r_VF = r_b,
//     r_A = r_b + b/2 (b = finger thickness). Event: button_pressed.
//   - "plug": r_p = radius of its smallest outward cylindrical face (the peg), h = that face's
//     extent; a grasp sphere at the part's centroid (r_VF = r_p, r_A = r_p + b/2) and a removal
//     cylinder along the peg's axis from the peg's lower end, length h + s (s = clearance),
//     r_VF = r_p, r_A = r_p + b/2. Event: plug_removed (port of the hole the peg sits in).
//   - "port": r_h = radius of its hole (an inward cylindrical face); an insertion cylinder along
//   the
//     hole's axis from the hole's bottom, length h + s (h of the plug when there is one, else the
//     hole's depth), r_VF = r_h, r_A = r_p + b/2 (r_h + b/2 without a plug). Event: plug_seated.
//     Ports are numbered in order of their names; a port the plug sits in is proposed for removal
//     only.
//   - "handle" with a "hinge": t_H = diameter of the handle's largest outward cylindrical face,
//     d_H = distance of the handle's centroid from the hinge axis (the axis of the hinge's largest
//     cylindrical face); a grasp sphere at the handle's centroid (r_VF = t_H, r_A = t_H + b/2) and
//     a torus about the hinge axis through the handle's centroid, R = d_H, r_VF = t_H,
//     r_A = t_H + b/2. Event: door_angle_above (the configured opening angle).
//   - any other hole (inward cylinder) of any part: a generic cylinder (001 Table I "hole").
// Every proposal says which rule made it, so the table can be checked against the drawing.

#include <string>
#include <vector>

#include "vsfix/cad/cad_model.h"
#include "vsfix/core/schema.h"
#include "vsfix/fixtures/fixture_sequence.h"

namespace vsfix::cad {

/// The physical task features of 001 Table I that the CAD does not hold.
struct ProposalRules {
  double finger_thickness_m = 0.02;  ///< b, the gripper finger's thickness
  double clearance_m = 0.01;         ///< s, how far above its seat the peg must be lifted
  double c_n = 4.0;                  ///< C of every proposal (001: 4 N)
  double door_open_rad = 1.0;        ///< the door step ends when the hinge angle exceeds this
  /// k of the guard's wall (ProposeWalls), rendered on the leader: a few kN/m, stiff against the
  /// operator's hand (400 N/m). A hand aiming 7 cm past a button's face under a guard 10 mm above
  /// it pushes with at most 400 N/m x 8 cm = 32 N: 6.4 mm into the guard at 5 kN/m, short of the
  /// button.
  double wall_stiffness_n_per_m = 5000.0;

  /// Throws core::InputError naming the field.
  void Validate() const;

  template <class Archive>
  void Serialize(Archive& a) {
    a.Field("finger_thickness_m", finger_thickness_m, core::Positive(), "b of 001 Table I (m)");
    a.Field("clearance_m", clearance_m, core::NonNegative(), "s of 001 Table I (m)");
    a.Field("c_n", c_n, core::NonNegative(), "C of eq. 2 (N)");
    a.Field("door_open_rad", door_open_rad, core::AboveUpTo(0.0, 3.2),
            "door step ends above (rad)");
    a.Field("wall_stiffness_n_per_m", wall_stiffness_n_per_m, core::AboveUpTo(0.0, 1e6),
            "the guard's wall stiffness (N/m)");
  }
};

/// The task a proposal serves (001 Table I, "Procedure").
enum class ProposalTask {
  kPressButton,
  kGraspPlug,
  kRemovePlug,
  kInsertPlug,
  kGraspHandle,
  kPullDoor,
  kHole
};
/// "press_button", "grasp_plug", "remove_plug", "insert_plug", "grasp_handle", "pull_door", "hole".
const char* ProposalTaskName(ProposalTask task);

/// One proposal (an aggregate: the fixture has no default).
struct Proposal {
  int id;
  ProposalTask task;
  std::string part;                     ///< the part it was made from
  fixtures::AttractionFixture fixture;  ///< in the model frame M
  fixtures::StepEvent event;            ///< the event that ends a step made of it
  std::string rule;                     ///< which Table I rule, with the feature values used
  /// Where a step made of it opens the walls (the button's, plug's, port's or knob's axis).
  std::vector<fixtures::WallOpening> openings;
};

/// The proposals for a model, in part order. Throws core::InputError when the rules are invalid.
std::vector<Proposal> ProposeFixtures(const CadModel& model, const ProposalRules& rules);

/// A fixture sequence from picks: `picks` lists steps separated by ',' and, within a step, proposal
/// ids joined by '+' (e.g. "0,2+3,4,6+7,1": press, remove plug, insert, open door, press). Each
/// step is named after its proposals' tasks and ends on the last proposal's event; a step with a
/// button, plug, port or handle proposal opens the walls about that axis (radius r_A, 2 mm blend).
/// The spec has no walls (ProposeWalls) and is in frame "model": place it before use.
/// Throws core::InputError naming the pick that is malformed or not a proposal id.
fixtures::FixtureSequenceSpec SequenceFromPicks(const std::vector<Proposal>& proposals,
                                                const std::string& picks);

/// The walls of a fixture file: a guard over the board, the inside of an axis-aligned box over
/// the footprint of the part named "base" (else of the part with the largest footprint), from its
/// bottom to the highest top of the buttons (or the base's top without buttons) plus the
/// clearance s, with stiffness `wall_stiffness_n_per_m`. It acts on the tool point: that stays
/// out of it except where the active step opens it (its proposals' openings), so the tool does
/// not press an inactive button nor touch the plate away from the target. What the tool holds
/// (a plug's peg, 3 cm under the tool point) is not guarded, nor is what stands above the guard
/// (the knob's top, the plug). Empty for a model without parts.
std::vector<fixtures::ForbiddenRegion> ProposeWalls(const CadModel& model,
                                                    const ProposalRules& rules);

/// One line per wall: shape, extents (mm), stiffness, what it guards.
std::string WallTable(const std::vector<fixtures::ForbiddenRegion>& walls);

/// One line per proposal: id, task, part, primitive, centre / axis (mm), radii (mm), rule.
std::string ProposalTable(const std::vector<Proposal>& proposals);

}  // namespace vsfix::cad
