// SPDX-License-Identifier: GPL-2.0-or-later
// STEP through OpenCascade's XDE: the assembly tree, part names and placements, and the analytic
// faces of each part, converted to metres in the model frame.
#include <BRepAdaptor_Surface.hxx>
#include <BRepBndLib.hxx>
#include <BRepGProp.hxx>
#include <BRepLProp_SLProps.hxx>
#include <BRepTools.hxx>
#include <Bnd_Box.hxx>
#include <GProp_GProps.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <Interface_Static.hxx>
#include <OSD_Signal.hxx>
#include <STEPCAFControl_Reader.hxx>
#include <Standard_ErrorHandler.hxx>
#include <Standard_Failure.hxx>
#include <TDF_Label.hxx>
#include <TDF_LabelSequence.hxx>
#include <TDataStd_Name.hxx>
#include <TDocStd_Document.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Face.hxx>
#include <TopoDS_Shape.hxx>
#include <XCAFApp_Application.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <gp_Cylinder.hxx>
#include <gp_Pln.hxx>
#include <gp_Torus.hxx>
#include <sstream>
#include <system_error>

#include "occt_common.h"
#include "step_names.h"
#include "vsfix/cad/cad_model.h"
#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"

namespace vsfix::cad {

const char* FaceKindName(FaceKind kind) {
  switch (kind) {
    case FaceKind::kPlane:
      return "plane";
    case FaceKind::kCylinder:
      return "cylinder";
    case FaceKind::kTorus:
      return "torus";
  }
  return "?";
}

namespace {

Eigen::Vector3d ToEigen(const gp_XYZ& p) { return {p.X(), p.Y(), p.Z()}; }
Eigen::Vector3d ToEigen(const gp_Pnt& p) { return ToEigen(p.XYZ()); }
Eigen::Vector3d ToEigen(const gp_Dir& d) { return ToEigen(d.XYZ()); }

std::string NameOf(const TDF_Label& label) {
  Handle(TDataStd_Name) name;
  if (!label.FindAttribute(TDataStd_Name::GetID(), name)) return {};
  return TCollection_AsciiString(name->Get()).ToCString();
}

Eigen::Isometry3d ToIsometry(const TopLoc_Location& loc) {
  const gp_Trsf t = loc.Transformation();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = t.Value(r + 1, c + 1);
    X.translation()(r) = t.Value(r + 1, 4);
  }
  return X;
}

/// The analytic face `f` (its location applied), or nothing for other surface kinds.
bool Feature(const TopoDS_Face& f, FaceFeature* out) {
  const BRepAdaptor_Surface a(f);
  GProp_GProps g;
  BRepGProp::SurfaceProperties(f, g);
  out->area_m2 = g.Mass();
  const bool reversed = f.Orientation() == TopAbs_REVERSED;
  switch (a.GetType()) {
    case GeomAbs_Plane: {
      gp_Dir n = a.Plane().Axis().Direction();
      if (reversed) n.Reverse();
      out->kind = FaceKind::kPlane;
      out->centre_m = ToEigen(g.CentreOfMass());
      out->axis = ToEigen(n);
      return true;
    }
    case GeomAbs_Cylinder: {
      const gp_Cylinder c = a.Cylinder();
      double u0, u1, v0, v1;
      BRepTools::UVBounds(f, u0, u1, v0, v1);
      const Eigen::Vector3d o = ToEigen(c.Location()), z = ToEigen(c.Axis().Direction());
      out->kind = FaceKind::kCylinder;
      out->axis = z;
      out->radius_m = c.Radius();
      out->extent_m = v1 - v0;
      out->centre_m = o + 0.5 * (v0 + v1) * z;
      // The material's outward normal at the middle of the face: towards the axis for a bore.
      BRepLProp_SLProps props(a, 0.5 * (u0 + u1), 0.5 * (v0 + v1), 1, 1e-9);
      if (props.IsNormalDefined()) {
        gp_Dir n = props.Normal();
        if (reversed) n.Reverse();
        const Eigen::Vector3d p = ToEigen(props.Value());
        const Eigen::Vector3d radial = p - (o + (p - o).dot(z) * z);
        out->hole = ToEigen(n).dot(radial) < 0.0;
      }
      return true;
    }
    case GeomAbs_Torus: {
      const gp_Torus t = a.Torus();
      out->kind = FaceKind::kTorus;
      out->centre_m = ToEigen(t.Location());
      out->axis = ToEigen(t.Axis().Direction());
      out->radius_m = t.MajorRadius();
      out->minor_radius_m = t.MinorRadius();
      return true;
    }
    default:
      return false;
  }
}

void AddPart(const TopoDS_Shape& shape, const TopLoc_Location& loc, std::string name,
             std::vector<Part>* parts) {
  if (!TopExp_Explorer(shape, TopAbs_SOLID).More()) return;
  Part p;
  p.name = std::move(name);
  p.X_MP = ToIsometry(loc);
  GProp_GProps g;
  BRepGProp::VolumeProperties(shape, g);
  p.volume_m3 = g.Mass();
  p.centroid_m = ToEigen(g.CentreOfMass());
  Bnd_Box box;
  BRepBndLib::AddOptimal(shape, box, false, false);
  double x0, y0, z0, x1, y1, z1;
  box.Get(x0, y0, z0, x1, y1, z1);
  p.min_m = {x0, y0, z0};
  p.max_m = {x1, y1, z1};
  for (TopExp_Explorer e(shape, TopAbs_FACE); e.More(); e.Next()) {
    FaceFeature f;
    if (Feature(TopoDS::Face(e.Current()), &f)) {
      p.faces.push_back(f);
    } else {
      ++p.other_faces;
    }
  }
  parts->push_back(std::move(p));
}

void Walk(const TDF_Label& label, const TopLoc_Location& loc, const std::string& instance_name,
          std::vector<Part>* parts) {
  if (XCAFDoc_ShapeTool::IsAssembly(label)) {
    TDF_LabelSequence components;
    XCAFDoc_ShapeTool::GetComponents(label, components);
    for (int i = 1; i <= components.Length(); ++i) {
      const TDF_Label c = components.Value(i);
      TDF_Label referred;
      if (!XCAFDoc_ShapeTool::GetReferredShape(c, referred)) continue;
      Walk(referred, loc * XCAFDoc_ShapeTool::GetLocation(c), NameOf(c), parts);
    }
    return;
  }
  // The shape's name (the part as designed) wins over the instance's, which STEP writers fill
  // with generated ids; the instance name is used when the shape has none.
  std::string name = NameOf(label);
  if (name.empty()) name = instance_name;
  const TopoDS_Shape shape = XCAFDoc_ShapeTool::GetShape(label);
  AddPart(shape.Moved(loc), loc * shape.Location(), name, parts);
}

}  // namespace

CadModel ReadStep(const std::filesystem::path& path) {
  internal::SilenceOcct();
  const std::string file = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw core::InputError(file + ": no such STEP file");
  }
  core::ProtectInput(path);
  // Read once: OpenCascade parses the very bytes the names' check passed.
  const std::string text = core::ReadFile(path);
  internal::CheckStepInstanceNames(text, file);
  CadModel model;
  model.source = file;
  try {
    Handle(TDocStd_Document) doc;
    XCAFApp_Application::GetApplication()->NewDocument("MDTV-XCAF", doc);
    // Closed on every way out: the application keeps each open document, and a file that failed
    // to parse used to leave its own open for the rest of the process.
    struct CloseDocument {
      Handle(TDocStd_Document) & doc;
      ~CloseDocument() {
        try {
          if (!doc.IsNull() && doc->IsOpened()) XCAFApp_Application::GetApplication()->Close(doc);
        } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor does not throw
        }
      }
    } close_document{doc};
    STEPCAFControl_Reader reader;  // initialises the translator's parameters
    // Lengths in metres: the translator converts from the file's unit.
    if (!Interface_Static::SetCVal("xstep.cascade.unit", "M")) {
      throw core::InputError(file + ": OpenCascade refused the STEP reader's unit setting");
    }
    reader.SetNameMode(true);
    IFSelect_ReturnStatus read = IFSelect_RetVoid;
    bool transferred = false;
    {
      // OpenCascade's translator dereferences missing entities of some malformed files
      // (StepGeom_CartesianPoint::NbCoordinates on a null point, found by fuzz/step_fuzz.cpp).
      // Its own remedy turns the signal into a Standard_Failure thrown here (caught below).
      const internal::ScopedOcctSignals signals;
      OCC_CATCH_SIGNALS
      std::istringstream stream(text);
      read = reader.ChangeReader().ReadStream(file.c_str(), stream);
      if (read == IFSelect_RetDone) transferred = reader.Transfer(doc);
    }
    if (read != IFSelect_RetDone) {
      throw core::InputError(file + ": not a STEP file (OpenCascade could not parse it)");
    }
    if (!transferred) {
      throw core::InputError(file +
                             ": the STEP file parsed but holds no shape OpenCascade can "
                             "transfer");
    }
    const Handle(XCAFDoc_ShapeTool) tool = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
    TDF_LabelSequence roots;
    tool->GetFreeShapes(roots);
    {
      const internal::ScopedOcctSignals signals;
      OCC_CATCH_SIGNALS
      for (int i = 1; i <= roots.Length(); ++i) {
        Walk(roots.Value(i), TopLoc_Location(), std::string(), &model.parts);
      }
    }
  } catch (const OSD_Signal& e) {
    throw core::InputError(file + ": OpenCascade crashed reading it (" + e.DynamicType()->Name() +
                           "); the file is malformed");
  } catch (const Standard_Failure& e) {
    throw core::InputError(file + ": OpenCascade failed reading it (" + e.DynamicType()->Name() +
                           ": " + (e.GetMessageString() ? e.GetMessageString() : "no message") +
                           "); the file is malformed");
  } catch (const core::InputError&) {
    throw;
  } catch (const std::exception& e) {  // e.g. std::bad_alloc on a huge model
    throw core::InputError(file + ": reading it failed: " + e.what());
  }
  if (model.parts.empty()) throw core::InputError(file + ": the STEP file holds no solid");
  std::size_t faces = 0;
  for (const Part& p : model.parts) faces += p.faces.size();
  if (faces == 0) {
    throw core::InputError(file +
                           ": no planar, cylindrical or toroidal face in any solid; nothing to "
                           "make a fixture from");
  }
  return model;
}

}  // namespace vsfix::cad
