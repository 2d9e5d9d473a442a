// SPDX-License-Identifier: GPL-2.0-or-later
// The task board's proposals as 001 Table I defines them, from the design's numbers alone (no
// OpenCascade), to check what the CAD pipeline found.
#include <algorithm>
#include <cmath>

#include "vsfix/cad/task_board.h"
#include "vsfix/core/error.h"

namespace vsfix::cad {

namespace {

struct Expected {
  ProposalTask task;
  const char* part;
  fixtures::AttractionShape shape;
  Eigen::Vector3d a, b;  ///< sphere: centre, -; cylinder: start, end; torus: centre, axis
  double major_radius_m;
  double r_vf_m, r_a_m;
};

double Error(const Expected& e, const Proposal& p) {
  const auto& f = p.fixture;
  double err = std::max(std::abs(f.Shell().r_vf_m - e.r_vf_m), std::abs(f.Shell().r_a_m - e.r_a_m));
  if (const auto* s = std::get_if<fixtures::PointFixture>(&f.Core())) {
    err = std::max(err, (s->Position() - e.a).norm());
  } else if (const auto* c = std::get_if<fixtures::Segment>(&f.Core())) {
    err = std::max({err, (c->Start() - e.a).norm(), (c->End() - e.b).norm()});
  } else {
    const auto& t = std::get<fixtures::Circle>(f.Core());
    // The axis' sign is free; a tilt by angle a moves the circle's points by R sin a.
    const double cos_tilt = std::min(1.0, std::abs(t.Normal().dot(e.b)));
    err = std::max({err, (t.Centre() - e.a).norm(), std::abs(t.Radius() - e.major_radius_m),
                    e.major_radius_m * std::sqrt(1.0 - cos_tilt * cos_tilt)});
  }
  return err;
}

}  // namespace

double CheckTaskBoardWalls(const TaskBoardDesign& d, const ProposalRules& rules,
                           const std::vector<fixtures::ForbiddenRegion>& walls) {
  const fixtures::Box* box =
      walls.size() == 1 ? std::get_if<fixtures::Box>(&walls[0].Geometry()) : nullptr;
  if (box == nullptr) {
    std::string what = "task board check: expected one box wall (the guard), got ";
    what += std::to_string(walls.size());
    throw core::InputError(what + " walls");
  }
  const Eigen::Vector3d low(0.0, 0.0, -d.thickness_m);
  const Eigen::Vector3d high(d.length_m, d.width_m, d.button_height_m + rules.clearance_m);
  if (walls[0].Stiffness() != rules.wall_stiffness_n_per_m) {
    throw core::InputError("task board check: the guard's stiffness is not the rules'");
  }
  return std::max((box->PoseWB() * box->MinB() - low).norm(),
                  (box->PoseWB() * box->MaxB() - high).norm());
}

std::vector<ProposalCheck> CheckTaskBoardProposals(const TaskBoardDesign& d,
                                                   const ProposalRules& rules,
                                                   const std::vector<Proposal>& proposals) {
  const double half_b = 0.5 * rules.finger_thickness_m;
  const double seat = d.port_height_m - d.hole_depth_m;
  const double lift = d.peg_length_m + rules.clearance_m;
  const double v_peg = d.peg_radius_m * d.peg_radius_m * d.peg_length_m;
  const double v_grip = d.grip_radius_m * d.grip_radius_m * d.grip_length_m;
  const double plug_z =
      seat + (v_peg * 0.5 * d.peg_length_m + v_grip * (d.peg_length_m + 0.5 * d.grip_length_m)) /
                 (v_peg + v_grip);
  const Eigen::Vector3d knob(d.handle_xy_m.x(), d.handle_xy_m.y(),
                             d.door_thickness_m + 0.5 * d.handle_height_m);
  const Eigen::Vector3d hinge(d.door_x_m, d.handle_xy_m.y(), 0.5 * d.door_thickness_m);
  const double t_h = 2.0 * d.handle_radius_m;
  using fixtures::AttractionShape;
  const Eigen::Vector3d none = Eigen::Vector3d::Zero();
  auto at = [](const Eigen::Vector2d& xy, double z) { return Eigen::Vector3d(xy.x(), xy.y(), z); };
  const std::vector<Expected> expected = {
      {ProposalTask::kPressButton, "button_blue", AttractionShape::kSphere,
       at(d.button_blue_xy_m, d.button_height_m), none, 0.0, d.button_radius_m,
       d.button_radius_m + half_b},
      {ProposalTask::kPressButton, "button_red", AttractionShape::kSphere,
       at(d.button_red_xy_m, d.button_height_m), none, 0.0, d.button_radius_m,
       d.button_radius_m + half_b},
      {ProposalTask::kGraspPlug, "plug", AttractionShape::kSphere, at(d.port_a_xy_m, plug_z), none,
       0.0, d.peg_radius_m, d.peg_radius_m + half_b},
      {ProposalTask::kRemovePlug, "plug", AttractionShape::kCylinder, at(d.port_a_xy_m, seat),
       at(d.port_a_xy_m, seat + lift), 0.0, d.peg_radius_m, d.peg_radius_m + half_b},
      {ProposalTask::kInsertPlug, "port_b", AttractionShape::kCylinder, at(d.port_b_xy_m, seat),
       at(d.port_b_xy_m, seat + lift), 0.0, d.hole_radius_m, d.peg_radius_m + half_b},
      {ProposalTask::kGraspHandle, "handle", AttractionShape::kSphere, knob, none, 0.0, t_h,
       t_h + half_b},
      {ProposalTask::kPullDoor, "handle", AttractionShape::kTorus, hinge, Eigen::Vector3d::UnitY(),
       (knob - hinge).norm(), t_h, t_h + half_b},
  };
  std::vector<ProposalCheck> out;
  for (const Expected& e : expected) {
    const auto it = std::find_if(proposals.begin(), proposals.end(), [&](const Proposal& p) {
      return p.task == e.task && p.part == e.part && p.fixture.Shape() == e.shape;
    });
    const std::string what = std::string(e.part) + " " + ProposalTaskName(e.task);
    if (it == proposals.end()) {
      throw core::InputError("task board check: no " + what + " proposal was made");
    }
    out.push_back({it->id, what, Error(e, *it)});
  }
  return out;
}

}  // namespace vsfix::cad
