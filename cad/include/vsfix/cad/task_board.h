// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// The project's own task board (after 001 Fig. 1 / 4 and the Robothon board it cites), built with
// OpenCascade and written as a STEP assembly, so that the CAD pipeline can be checked against
// geometry known exactly. Board frame B (= the STEP's model frame): origin at a corner of the
// base plate's top face, x along its length, y along its width, z up (out of the board); metres.
//
// Parts (their names are what the proposal rules match):
//   "base"          plate length x width x thickness, top face at z = 0;
//   "button_blue",
//   "button_red"    cylinders of radius button_radius, button_height tall, standing on the plate;
//   "port_a",
//   "port_b"        cylindrical housings of radius port_outer_radius, port_height tall, each with a
//                   bore of radius hole_radius and depth hole_depth from its top;
//   "plug"          a peg (radius peg_radius, length peg_length) seated to the bottom of port_a's
//                   bore, with a grip (radius grip_radius, length grip_length) on top;
//   "door"          a plate door_length x door_width x door_thickness lying on the base, hinged
//                   along y at its x-min edge;
//   "hinge"         the hinge pin along y (radius hinge_radius) at the door's hinge edge;
//   "handle"        a knob (radius handle_radius, handle_height tall) standing on the door.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "vsfix/cad/proposals.h"

namespace vsfix::cad {

struct TaskBoardDesign {
  double length_m = 0.30, width_m = 0.20, thickness_m = 0.02;
  Eigen::Vector2d button_blue_xy_m{0.05, 0.05}, button_red_xy_m{0.05, 0.15};
  double button_radius_m = 0.005, button_height_m = 0.004;  ///< 001: 5 mm radius button face
  Eigen::Vector2d port_a_xy_m{0.12, 0.05}, port_b_xy_m{0.12, 0.15};
  double port_outer_radius_m = 0.008, port_height_m = 0.012;
  double hole_radius_m = 0.0021, hole_depth_m = 0.010;
  double peg_radius_m = 0.0020, peg_length_m = 0.015;
  double grip_radius_m = 0.004, grip_length_m = 0.030;
  /// The door's hinge edge (x) and its extent; it lies on the base plate's top.
  double door_x_m = 0.18, door_length_m = 0.08, door_y_m = 0.07, door_width_m = 0.06;
  double door_thickness_m = 0.004, hinge_radius_m = 0.002;
  /// The knob's centre on the door (x, y) and its size.
  Eigen::Vector2d handle_xy_m{0.25, 0.10};
  double handle_radius_m = 0.004, handle_height_m = 0.012;

  /// Throws core::InputError when a size is not positive or parts would overlap (the peg wider
  /// than the bore, the door off the plate, ...).
  void Validate() const;
};

/// Builds the board with OpenCascade and writes it as a STEP AP242 assembly (atomically: a
/// temporary file, then a rename). Throws core::InputError for an invalid design or an unwritable
/// path.
void WriteTaskBoardStep(const TaskBoardDesign& design, const std::filesystem::path& path);

/// One proposal against the geometry the board was built from (computed from the design, not
/// from the CAD): the largest deviation of its centre / axis end points and radii (m).
struct ProposalCheck {
  int id = 0;
  std::string what;      ///< e.g. "button_blue press_button"
  double error_m = 0.0;  ///< max |proposed - designed| over its points and radii
};

/// The largest deviation (m) of the walls from the guard the design implies (ProposeWalls: the
/// base plate's box up to the buttons' height + s). Throws core::InputError when `walls` is not
/// that one box.
double CheckTaskBoardWalls(const TaskBoardDesign& design, const ProposalRules& rules,
                           const std::vector<fixtures::ForbiddenRegion>& walls);

/// The proposals 001 Table I gives for `design` under `rules`, each compared with the proposal of
/// the same task and part in `proposals`. Throws core::InputError when one is missing.
std::vector<ProposalCheck> CheckTaskBoardProposals(const TaskBoardDesign& design,
                                                   const ProposalRules& rules,
                                                   const std::vector<Proposal>& proposals);

}  // namespace vsfix::cad
