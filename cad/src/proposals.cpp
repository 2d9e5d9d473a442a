// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/cad/proposals.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <iomanip>
#include <optional>
#include <sstream>

#include "vsfix/core/error.h"

namespace vsfix::cad {

using fixtures::AttractionFixture;
using fixtures::AttractionShell;
using fixtures::StepEvent;
using fixtures::StepEventKind;
using fixtures::WallOpening;

const char* ProposalTaskName(ProposalTask task) {
  switch (task) {
    case ProposalTask::kPressButton:
      return "press_button";
    case ProposalTask::kGraspPlug:
      return "grasp_plug";
    case ProposalTask::kRemovePlug:
      return "remove_plug";
    case ProposalTask::kInsertPlug:
      return "insert_plug";
    case ProposalTask::kGraspHandle:
      return "grasp_handle";
    case ProposalTask::kPullDoor:
      return "pull_door";
    case ProposalTask::kHole:
      return "hole";
  }
  return "?";
}

void ProposalRules::Validate() const { core::CheckSchema(*this, "design"); }

namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool Named(const Part& p, const char* what) {
  return Lower(p.name).find(what) != std::string::npos;
}

/// The outward (not hole) cylinder of `p` with the largest (or smallest) radius.
std::optional<FaceFeature> OuterCylinder(const Part& p, bool largest) {
  std::optional<FaceFeature> best;
  for (const FaceFeature& f : p.faces) {
    if (f.kind != FaceKind::kCylinder || f.hole) continue;
    if (!best || (largest ? f.radius_m > best->radius_m : f.radius_m < best->radius_m)) best = f;
  }
  return best;
}

std::optional<FaceFeature> Hole(const Part& p) {
  std::optional<FaceFeature> best;
  for (const FaceFeature& f : p.faces) {
    if (f.kind == FaceKind::kCylinder && f.hole && (!best || f.radius_m > best->radius_m)) best = f;
  }
  return best;
}

/// The cylinder's two axis end points, lower (smaller z in M) first.
std::pair<Eigen::Vector3d, Eigen::Vector3d> Ends(const FaceFeature& c) {
  const Eigen::Vector3d a = c.centre_m - 0.5 * c.extent_m * c.axis;
  const Eigen::Vector3d b = c.centre_m + 0.5 * c.extent_m * c.axis;
  return a.z() <= b.z() ? std::make_pair(a, b) : std::make_pair(b, a);
}

double AxisDistance(const FaceFeature& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = p - c.centre_m;
  return (q - q.dot(c.axis) * c.axis).norm();
}

std::string Mm(double m) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(2) << m * 1e3;
  return os.str();
}

std::string MmVec(const Eigen::Vector3d& v) {
  std::ostringstream os;
  os << "(" << Mm(v.x()) << ", " << Mm(v.y()) << ", " << Mm(v.z()) << ")";
  return os.str();
}

WallOpening OpeningAbout(const Eigen::Vector3d& point, const Eigen::Vector3d& axis, double r) {
  return WallOpening{point, axis, r, 0.002};
}

}  // namespace

std::vector<Proposal> ProposeFixtures(const CadModel& model, const ProposalRules& rules) {
  rules.Validate();
  const double half_b = 0.5 * rules.finger_thickness_m;
  std::vector<Proposal> out;
  auto add = [&](ProposalTask task, const Part& part, AttractionFixture fixture, StepEvent event,
                 std::string rule, std::vector<WallOpening> openings) {
    out.push_back(Proposal{static_cast<int>(out.size()), task, part.name, std::move(fixture), event,
                           std::move(rule), std::move(openings)});
  };
  // Parts in name order, so that buttons and ports are numbered the way they are named.
  std::vector<const Part*> parts;
  for (const Part& p : model.parts) parts.push_back(&p);
  std::stable_sort(parts.begin(), parts.end(),
                   [](const Part* a, const Part* b) { return a->name < b->name; });
  std::vector<const Part*> buttons, ports;
  const Part* plug = nullptr;
  const Part* handle = nullptr;
  const Part* hinge = nullptr;
  for (const Part* p : parts) {
    if (Named(*p, "button")) buttons.push_back(p);
    if (Named(*p, "port")) ports.push_back(p);
    if (Named(*p, "plug") && !plug) plug = p;
    if (Named(*p, "handle") && !handle) handle = p;
    if (Named(*p, "hinge") && !hinge) hinge = p;
  }
  std::vector<const Part*> used;

  for (std::size_t i = 0; i < buttons.size(); ++i) {
    const Part& b = *buttons[i];
    const auto side = OuterCylinder(b, true);
    const FaceFeature* top = nullptr;
    for (const FaceFeature& f : b.faces) {
      if (f.kind == FaceKind::kPlane && (!top || f.axis.z() > top->axis.z())) top = &f;
    }
    if (!side || !top) continue;
    const double r_b = side->radius_m;
    add(ProposalTask::kPressButton, b,
        AttractionFixture::Sphere(top->centre_m, {r_b, r_b + half_b, rules.c_n}),
        {StepEventKind::kButtonPressed, i, 0.0},
        "sphere on the top face centre, r_VF = r_b = " + Mm(r_b) + " mm, r_A = r_b + b/2",
        {OpeningAbout(top->centre_m, side->axis, r_b + half_b)});
    used.push_back(&b);
  }

  // The plug: its peg and the port it sits in.
  std::optional<FaceFeature> peg;
  std::size_t plug_port = ports.size();
  if (plug) peg = OuterCylinder(*plug, false);
  if (peg) {
    for (std::size_t i = 0; i < ports.size(); ++i) {
      const auto hole = Hole(*ports[i]);
      if (hole && AxisDistance(*hole, peg->centre_m) < hole->radius_m &&
          std::abs(hole->axis.dot(peg->axis)) > 0.999) {
        plug_port = i;
      }
    }
    const double r_p = peg->radius_m, h = peg->extent_m;
    const auto [low, high] = Ends(*peg);
    const Eigen::Vector3d up = (high - low).normalized();
    const StepEvent removed{StepEventKind::kPlugRemoved, plug_port < ports.size() ? plug_port : 0,
                            0.0};
    add(ProposalTask::kGraspPlug, *plug,
        AttractionFixture::Sphere(plug->centroid_m, {r_p, r_p + half_b, rules.c_n}), removed,
        "sphere on the plug's centroid, r_VF = r_p = " + Mm(r_p) + " mm, r_A = r_p + b/2",
        {OpeningAbout(low, up, r_p + half_b)});
    add(ProposalTask::kRemovePlug, *plug,
        AttractionFixture::Cylinder(low, low + (h + rules.clearance_m) * up,
                                    {r_p, r_p + half_b, rules.c_n}),
        removed,
        "cylinder on the peg axis from its seat, l = h + s = " + Mm(h) + " + " +
            Mm(rules.clearance_m) + " mm, r_VF = r_p, r_A = r_p + b/2",
        {OpeningAbout(low, up, r_p + half_b)});
    used.push_back(plug);
  }

  for (std::size_t i = 0; i < ports.size(); ++i) {
    const Part& port = *ports[i];
    used.push_back(&port);
    const auto hole = Hole(port);
    if (!hole || i == plug_port) continue;
    const double r_h = hole->radius_m;
    const double h = peg ? peg->extent_m : hole->extent_m;
    // r_A = r_p + b/2 (Table I); for a bore wider than that, r_h + b/2 (r_A must exceed r_VF).
    double r_a = (peg ? peg->radius_m : r_h) + half_b;
    if (r_a <= r_h) r_a = r_h + half_b;
    const auto [bottom, top] = Ends(*hole);
    const Eigen::Vector3d up = (top - bottom).normalized();
    add(ProposalTask::kInsertPlug, port,
        AttractionFixture::Cylinder(bottom, bottom + (h + rules.clearance_m) * up,
                                    {r_h, r_a, rules.c_n}),
        {StepEventKind::kPlugSeated, i, 0.0},
        "cylinder on the hole axis from its bottom, l = h + s, r_VF = r_h = " + Mm(r_h) +
            " mm, r_A = r_p + b/2",
        {OpeningAbout(bottom, up, r_a)});
  }

  if (handle && hinge) {
    const auto knob = OuterCylinder(*handle, true);
    const auto pin = OuterCylinder(*hinge, true);
    // A handle on the hinge axis has no arc to pull along (R = 0): no door proposals.
    const double d_h = pin ? AxisDistance(*pin, handle->centroid_m) : 0.0;
    if (knob && pin && d_h > 1e-6) {
      const double t_h = 2.0 * knob->radius_m;
      const Eigen::Vector3d q = handle->centroid_m - pin->centre_m;
      const Eigen::Vector3d centre = pin->centre_m + q.dot(pin->axis) * pin->axis;
      const StepEvent opened{StepEventKind::kDoorAngleAbove, 0, rules.door_open_rad};
      // The walls open about the knob's axis: the fingers reach it there, and the knob rises
      // out of the guard within the first degrees of the arc.
      const WallOpening at_knob = OpeningAbout(knob->centre_m, knob->axis, t_h + half_b);
      add(ProposalTask::kGraspHandle, *handle,
          AttractionFixture::Sphere(handle->centroid_m, {t_h, t_h + half_b, rules.c_n}), opened,
          "sphere on the handle's centroid, r_VF = t_H = " + Mm(t_h) + " mm, r_A = t_H + b/2",
          {at_knob});
      add(ProposalTask::kPullDoor, *handle,
          AttractionFixture::Torus(centre, pin->axis, d_h, {t_h, t_h + half_b, rules.c_n}), opened,
          "torus about the hinge axis, R = d_H = " + Mm(d_h) + " mm, r_VF = t_H, r_A = t_H + b/2",
          {at_knob});
      used.push_back(handle);
      used.push_back(hinge);
    }
  }

  // Any other bore: 001 Table I's "hole" (a cylinder along it, l = its depth + s).
  for (const Part* p : parts) {
    if (std::find(used.begin(), used.end(), p) != used.end()) continue;
    for (const FaceFeature& f : p->faces) {
      if (f.kind != FaceKind::kCylinder || !f.hole) continue;
      const auto [bottom, top] = Ends(f);
      const Eigen::Vector3d up = (top - bottom).normalized();
      add(ProposalTask::kHole, *p,
          AttractionFixture::Cylinder(bottom, bottom + (f.extent_m + rules.clearance_m) * up,
                                      {f.radius_m, f.radius_m + half_b, rules.c_n}),
          {StepEventKind::kKey, 0, 0.0},
          "cylinder on a bore, r_VF = " + Mm(f.radius_m) + " mm, l = depth + s",
          {OpeningAbout(bottom, up, f.radius_m + half_b)});
    }
  }
  return out;
}

std::vector<fixtures::ForbiddenRegion> ProposeWalls(const CadModel& model,
                                                    const ProposalRules& rules) {
  rules.Validate();
  const Part* base = nullptr;
  auto footprint = [](const Part& p) {
    return (p.max_m.x() - p.min_m.x()) * (p.max_m.y() - p.min_m.y());
  };
  for (const Part& p : model.parts) {
    if (Named(p, "base")) {
      base = &p;
      break;
    }
    if (!base || footprint(p) > footprint(*base)) base = &p;
  }
  if (!base) return {};
  double top = base->max_m.z();
  bool buttons = false;
  for (const Part& p : model.parts) {
    if (!Named(p, "button")) continue;
    top = buttons ? std::max(top, p.max_m.z()) : p.max_m.z();
    buttons = true;
  }
  const Eigen::Vector3d low = base->min_m;
  const Eigen::Vector3d high(base->max_m.x(), base->max_m.y(), top + rules.clearance_m);
  return {
      fixtures::ForbiddenRegion::InsideBox(fixtures::Box(low, high), rules.wall_stiffness_n_per_m)};
}

std::string WallTable(const std::vector<fixtures::ForbiddenRegion>& walls) {
  std::ostringstream os;
  for (const fixtures::ForbiddenRegion& w : walls) {
    os << std::left << std::setw(12) << fixtures::ForbiddenShapeName(w.Shape());
    if (const auto* box = std::get_if<fixtures::Box>(&w.Geometry())) {
      os << "from " << MmVec(box->PoseWB() * box->MinB()) << " to "
         << MmVec(box->PoseWB() * box->MaxB()) << " mm";
    }
    os << ", k = " << w.Stiffness() << " N/m: the board up to the buttons' tops + s, open only "
       << "where the active step opens it\n";
  }
  return os.str();
}

fixtures::FixtureSequenceSpec SequenceFromPicks(const std::vector<Proposal>& proposals,
                                                const std::string& picks) {
  fixtures::FixtureSequenceSpec spec;
  spec.frame = "model";
  std::stringstream steps(picks);
  std::string step_text;
  while (std::getline(steps, step_text, ',')) {
    fixtures::SequenceStep step;
    std::stringstream ids(step_text);
    std::string id_text;
    const Proposal* last = nullptr;
    while (std::getline(ids, id_text, '+')) {
      std::size_t used = 0;
      int id = -1;
      try {
        id = std::stoi(id_text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != id_text.size() || id < 0 ||
          id >= static_cast<int>(proposals.size())) {
        throw core::InputError("--pick: \"" + id_text + "\" in \"" + picks +
                               "\" is not a proposal id (0-" +
                               std::to_string(proposals.size() - 1) +
                               "); give steps as ids joined by '+', separated by ','");
      }
      last = &proposals[static_cast<std::size_t>(id)];
      step.name += std::string(step.name.empty() ? "" : " + ") + ProposalTaskName(last->task);
      step.fixtures.push_back(last->fixture);
      // A step of two proposals about one axis (the knob's grasp and pull) opens it once.
      for (const WallOpening& o : last->openings) {
        const bool known =
            std::any_of(step.openings.begin(), step.openings.end(), [&](const auto& w) {
              return w.point_m == o.point_m && w.axis == o.axis && w.radius_m == o.radius_m &&
                     w.blend_m == o.blend_m;
            });
        if (!known) step.openings.push_back(o);
      }
    }
    if (!last) throw core::InputError("--pick: an empty step in \"" + picks + "\"");
    step.advance = last->event;
    spec.steps.push_back(std::move(step));
  }
  if (spec.steps.empty()) throw core::InputError("--pick: no steps in \"" + picks + "\"");
  spec.Validate();
  return spec;
}

std::string ProposalTable(const std::vector<Proposal>& proposals) {
  std::ostringstream os;
  os << std::left << std::setw(4) << "id" << std::setw(14) << "task" << std::setw(13) << "part"
     << std::setw(10) << "primitive" << std::setw(27) << "centre / start (mm)" << std::setw(24)
     << "axis / end" << std::setw(8) << "R mm" << std::setw(8) << "r_VF mm" << std::setw(8)
     << "r_A mm"
     << "rule\n";
  for (const Proposal& p : proposals) {
    const fixtures::AttractionFixture& f = p.fixture;
    std::string a, b, big_r = "-";
    if (const auto* s = std::get_if<fixtures::PointFixture>(&f.Core())) {
      a = MmVec(s->Position());
      b = "-";
    } else if (const auto* c = std::get_if<fixtures::Segment>(&f.Core())) {
      a = MmVec(c->Start());
      b = MmVec(c->End());
    } else {
      const auto& t = std::get<fixtures::Circle>(f.Core());
      a = MmVec(t.Centre());
      std::ostringstream axis;
      axis << std::fixed << std::setprecision(3) << "[" << t.Normal().x() << ", " << t.Normal().y()
           << ", " << t.Normal().z() << "]";
      b = axis.str();
      big_r = Mm(t.Radius());
    }
    os << std::left << std::setw(4) << p.id << std::setw(14) << ProposalTaskName(p.task)
       << std::setw(13) << p.part << std::setw(10) << fixtures::AttractionShapeName(f.Shape())
       << std::setw(27) << a << std::setw(24) << b << std::setw(8) << big_r << std::setw(8)
       << Mm(f.Shell().r_vf_m) << std::setw(8) << Mm(f.Shell().r_a_m) << p.rule << "\n";
  }
  return os.str();
}

}  // namespace vsfix::cad
