// SPDX-License-Identifier: GPL-2.0-or-later
// The project's task board, built from OpenCascade primitives and booleans and written as a STEP
// AP242 assembly with one named prototype per part, each placed by its own location (so a reader
// must compose placements to find the geometry).
#include "vsfix/cad/task_board.h"

#include <unistd.h>

#include <BRepAlgoAPI_Cut.hxx>
#include <BRepAlgoAPI_Fuse.hxx>
#include <BRepPrimAPI_MakeBox.hxx>
#include <BRepPrimAPI_MakeCylinder.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <Interface_Static.hxx>
#include <STEPCAFControl_Writer.hxx>
#include <STEPControl_Controller.hxx>
#include <STEPControl_StepModelType.hxx>
#include <Standard_Failure.hxx>
#include <TDF_Label.hxx>
#include <TDataStd_Name.hxx>
#include <TDocStd_Document.hxx>
#include <TopLoc_Location.hxx>
#include <TopoDS_Shape.hxx>
#include <XCAFApp_Application.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>
#include <utility>

#include "occt_common.h"
#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"

namespace vsfix::cad {

namespace {

void Require(bool ok, const char* what) {
  if (!ok) throw core::InputError(std::string("task board design: ") + what);
}

TopoDS_Shape Cylinder(double r, double h, double z0 = 0.0) {
  return BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, z0), gp::DZ()), r, h).Shape();
}

gp_Trsf Translation(double x, double y, double z) {
  gp_Trsf t;
  t.SetTranslation(gp_Vec(x, y, z));
  return t;
}

}  // namespace

void TaskBoardDesign::Validate() const {
  const std::pair<const char*, double> sizes[] = {
      {"length_m", length_m},
      {"width_m", width_m},
      {"thickness_m", thickness_m},
      {"button_radius_m", button_radius_m},
      {"button_height_m", button_height_m},
      {"port_outer_radius_m", port_outer_radius_m},
      {"port_height_m", port_height_m},
      {"hole_radius_m", hole_radius_m},
      {"hole_depth_m", hole_depth_m},
      {"peg_radius_m", peg_radius_m},
      {"peg_length_m", peg_length_m},
      {"grip_radius_m", grip_radius_m},
      {"grip_length_m", grip_length_m},
      {"door_length_m", door_length_m},
      {"door_width_m", door_width_m},
      {"door_thickness_m", door_thickness_m},
      {"hinge_radius_m", hinge_radius_m},
      {"handle_radius_m", handle_radius_m},
      {"handle_height_m", handle_height_m},
  };
  for (const auto& [name, v] : sizes) {
    core::RequireField(std::isfinite(v) && v > 0.0, std::string("task board design.") + name,
                       "> 0 and finite", v);
  }
  Require(peg_radius_m < hole_radius_m, "the peg must be narrower than the bore");
  Require(hole_radius_m < port_outer_radius_m, "the bore must be narrower than its housing");
  Require(hole_depth_m < port_height_m, "the bore must be shallower than its housing");
  Require(peg_length_m > hole_depth_m, "the peg must stand out of the bore");
  Require(grip_radius_m > peg_radius_m, "the grip must be wider than the peg");
  Require(door_x_m >= 0 && door_x_m + door_length_m <= length_m && door_y_m >= 0 &&
              door_y_m + door_width_m <= width_m,
          "the door must lie on the base plate");
  Require(handle_xy_m.x() > door_x_m && handle_xy_m.x() < door_x_m + door_length_m &&
              handle_xy_m.y() > door_y_m && handle_xy_m.y() < door_y_m + door_width_m,
          "the handle must stand on the door");
  Require(2.0 * hinge_radius_m <= door_thickness_m + 1e-12, "the hinge pin must fit the door edge");
}

void WriteTaskBoardStep(const TaskBoardDesign& d, const std::filesystem::path& path) {
  d.Validate();
  internal::SilenceOcct();
  core::CheckOutputPath(path, "the task board STEP file");
  const std::filesystem::path tmp =
      path.parent_path() / (path.filename().string() + ".partial-" + std::to_string(::getpid()));
  try {
    // The translator's parameters exist once its controller is initialised (set before, they are
    // silently ignored) and the writer takes the schema when it is constructed.
    STEPControl_Controller::Init();
    if (!Interface_Static::SetCVal("xstep.cascade.unit", "M") ||  // we build in metres
        !Interface_Static::SetCVal("write.step.unit", "MM") ||
        !Interface_Static::SetCVal("write.step.schema", "AP242DIS")) {
      throw core::InputError(path.string() + ": OpenCascade refused the STEP writer's settings");
    }
    STEPCAFControl_Writer writer;
    Handle(TDocStd_Document) doc;
    XCAFApp_Application::GetApplication()->NewDocument("MDTV-XCAF", doc);
    const Handle(XCAFDoc_ShapeTool) tool = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
    const TDF_Label board = tool->NewShape();
    TDataStd_Name::Set(board, "task_board");
    auto add = [&](const TopoDS_Shape& shape, const char* name, const gp_Trsf& X) {
      const TDF_Label proto = tool->AddShape(shape, false);
      TDataStd_Name::Set(proto, name);
      tool->AddComponent(board, proto, TopLoc_Location(X));
    };

    add(BRepPrimAPI_MakeBox(gp_Pnt(0, 0, -d.thickness_m), d.length_m, d.width_m, d.thickness_m)
            .Shape(),
        "base", gp_Trsf());
    const TopoDS_Shape button = Cylinder(d.button_radius_m, d.button_height_m);
    add(button, "button_blue", Translation(d.button_blue_xy_m.x(), d.button_blue_xy_m.y(), 0));
    add(Cylinder(d.button_radius_m, d.button_height_m), "button_red",
        Translation(d.button_red_xy_m.x(), d.button_red_xy_m.y(), 0));
    // A housing with a bore from its top; the bore's cutter overshoots the top so the cut is
    // clean.
    const double bore_bottom = d.port_height_m - d.hole_depth_m;
    auto port = [&] {
      return BRepAlgoAPI_Cut(Cylinder(d.port_outer_radius_m, d.port_height_m),
                             Cylinder(d.hole_radius_m, d.hole_depth_m + 0.001, bore_bottom))
          .Shape();
    };
    add(port(), "port_a", Translation(d.port_a_xy_m.x(), d.port_a_xy_m.y(), 0));
    add(port(), "port_b", Translation(d.port_b_xy_m.x(), d.port_b_xy_m.y(), 0));
    const TopoDS_Shape plug =
        BRepAlgoAPI_Fuse(Cylinder(d.peg_radius_m, d.peg_length_m),
                         Cylinder(d.grip_radius_m, d.grip_length_m, d.peg_length_m))
            .Shape();
    add(plug, "plug", Translation(d.port_a_xy_m.x(), d.port_a_xy_m.y(), bore_bottom));
    add(BRepPrimAPI_MakeBox(d.door_length_m, d.door_width_m, d.door_thickness_m).Shape(), "door",
        Translation(d.door_x_m, d.door_y_m, 0));
    // The pin is built along its local z and turned onto +y: Rx(-90 deg) maps z to y.
    gp_Trsf hinge;
    hinge.SetRotation(gp_Ax1(gp::Origin(), gp::DX()), -std::numbers::pi / 2);
    hinge.SetTranslationPart(gp_Vec(d.door_x_m, d.door_y_m, 0.5 * d.door_thickness_m));
    add(Cylinder(d.hinge_radius_m, d.door_width_m), "hinge", hinge);
    add(Cylinder(d.handle_radius_m, d.handle_height_m), "handle",
        Translation(d.handle_xy_m.x(), d.handle_xy_m.y(), d.door_thickness_m));
    tool->UpdateAssemblies();

    writer.SetNameMode(true);
    if (!writer.Transfer(doc, STEPControl_AsIs)) {
      throw core::InputError(path.string() + ": OpenCascade could not translate the board to STEP");
    }
    if (writer.Write(tmp.c_str()) != IFSelect_RetDone) {
      std::filesystem::remove(tmp);
      throw core::InputError(path.string() +
                             ": could not write the STEP file (is the folder "
                             "writable?)");
    }
    XCAFApp_Application::GetApplication()->Close(doc);
  } catch (const Standard_Failure& e) {
    std::filesystem::remove(tmp);
    throw core::InputError(path.string() + ": OpenCascade failed building the board: " +
                           (e.GetMessageString() ? e.GetMessageString() : "unknown error"));
  }
  std::error_code ec;
  if (const std::string kind = core::NonRegularFileKind(path);
      !kind.empty() && kind != "missing" && kind != "a dangling symlink") {
    std::filesystem::remove(tmp);
    throw core::InputError(path.string() + ": is " + kind +
                           ", not a file the STEP board can replace");
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw core::InputError(path.string() +
                           ": could not move the STEP file into place: " + ec.message());
  }
}

}  // namespace vsfix::cad
