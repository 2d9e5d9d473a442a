// SPDX-License-Identifier: GPL-2.0-or-later
// The reference detector: ViSP's vpDetectorAprilTag. ViSP's types and names (cMo) stop here.
#include "visp_bridge.h"

#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpImage.h>
#include <visp3/detection/vpDetectorAprilTag.h>

#include <cstring>

namespace vsfix::perception::internal {
namespace {

vpDetectorAprilTag::vpAprilTagFamily VispFamily(const std::string& family) {
  if (family == "tag16h5") return vpDetectorAprilTag::TAG_16h5;
  if (family == "tag25h9") return vpDetectorAprilTag::TAG_25h9;
  if (family == "tagCircle21h7") return vpDetectorAprilTag::TAG_CIRCLE21h7;
  if (family == "tagCircle49h12") return vpDetectorAprilTag::TAG_CIRCLE49h12;
  if (family == "tagCustom48h12") return vpDetectorAprilTag::TAG_CUSTOM48h12;
  if (family == "tagStandard41h12") return vpDetectorAprilTag::TAG_STANDARD41h12;
  if (family == "tagStandard52h13") return vpDetectorAprilTag::TAG_STANDARD52h13;
  return vpDetectorAprilTag::TAG_36h11;
}

}  // namespace

bool VispHasFamily(const std::string& family) {
#ifdef VISP_HAVE_APRILTAG_BIG_FAMILY
  (void)family;
  return true;
#else
  return family != "tagStandard41h12" && family != "tagCustom48h12" && family != "tagCircle49h12" &&
         family != "tagStandard52h13";
#endif
}

std::vector<VispRawTag> DetectWithVisp(const unsigned char* pixels, int rows, int cols,
                                       std::size_t step, const std::string& family, double size_m,
                                       double fx, double fy, double cx, double cy) {
  vpImage<unsigned char> I(static_cast<unsigned int>(rows), static_cast<unsigned int>(cols));
  for (int r = 0; r < rows; ++r) {
    std::memcpy(I[r], pixels + static_cast<std::size_t>(r) * step, static_cast<std::size_t>(cols));
  }
  vpCameraParameters cam;
  cam.initPersProjWithoutDistortion(fx, fy, cx, cy);

  vpDetectorAprilTag detector(VispFamily(family), vpDetectorAprilTag::HOMOGRAPHY_VIRTUAL_VS);
  std::vector<vpHomogeneousMatrix> cMo;
  detector.detect(I, size_m, cam, cMo);
  const std::vector<int> ids = detector.getTagsId();
  const std::vector<std::vector<vpImagePoint>> corners = detector.getTagsCorners();

  std::vector<VispRawTag> out;
  for (std::size_t i = 0; i < ids.size() && i < cMo.size() && i < corners.size(); ++i) {
    VispRawTag tag;
    tag.id = ids[i];
    for (std::size_t k = 0; k < 4 && k < corners[i].size(); ++k) {
      tag.corners_uv[k] = {corners[i][k].get_u(), corners[i][k].get_v()};
    }
    for (unsigned r = 0; r < 4; ++r) {
      for (unsigned c = 0; c < 4; ++c) tag.cMo[4 * r + c] = cMo[i][r][c];
    }
    out.push_back(tag);
  }
  return out;
}

}  // namespace vsfix::perception::internal
