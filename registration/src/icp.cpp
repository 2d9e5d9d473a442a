// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/registration/icp.h"

#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>

#include <cmath>
#include <sstream>
#include <system_error>

#include "vsfix/core/error.h"

namespace vsfix::registration {

namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

// pcl::IterativeClosestPoint keeps its iteration count protected; this only reads it.
class CountingIcp : public pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> {
 public:
  int iterations() const { return nr_iterations_; }
};

Cloud::Ptr ToCloud(const std::vector<Eigen::Vector3f>& points) {
  auto cloud = std::make_shared<Cloud>();  // PCL's Ptr is a std::shared_ptr: its API shares clouds
  cloud->reserve(points.size());
  for (const auto& p : points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return cloud;
}

}  // namespace

void IcpConfig::Validate() const {
  auto fail = [](const std::string& field, const std::string& what, double got) {
    std::ostringstream s;
    s << "registration.icp." << field << " must be " << what << ", got " << got;
    throw core::InputError(s.str());
  };
  if (max_iterations < 1) fail("max_iterations", ">= 1", max_iterations);
  if (!(transformation_epsilon >= 0.0))
    fail("transformation_epsilon", ">= 0", transformation_epsilon);
  if (!(max_correspondence_distance_m > 0.0) || !std::isfinite(max_correspondence_distance_m))
    fail("max_correspondence_distance_m", "> 0", max_correspondence_distance_m);
}

IcpResult IcpAlign(const std::vector<Eigen::Vector3f>& source,
                   const std::vector<Eigen::Vector3f>& target, const IcpConfig& config) {
  config.Validate();
  IcpResult result;
  if (source.empty() || target.empty()) return result;
  CountingIcp icp;
  icp.setInputSource(ToCloud(source));
  icp.setInputTarget(ToCloud(target));
  icp.setMaximumIterations(config.max_iterations);
  icp.setTransformationEpsilon(config.transformation_epsilon);
  icp.setMaxCorrespondenceDistance(config.max_correspondence_distance_m);
  Cloud aligned;
  icp.align(aligned);
  result.converged = icp.hasConverged();
  result.transform = icp.getFinalTransformation().cast<double>();
  result.fitness = icp.getFitnessScore(config.max_correspondence_distance_m);
  result.iterations = icp.iterations();
  return result;
}

std::vector<Eigen::Vector3f> LoadPcdXyz(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw core::InputError(path.string() + ": no such PCD file");
  }
  Cloud cloud;
  if (pcl::io::loadPCDFile(path.string(), cloud) < 0) {
    throw core::InputError(path.string() + ": not a readable PCD file with x, y, z fields");
  }
  std::vector<Eigen::Vector3f> points;
  points.reserve(cloud.size());
  for (const auto& p : cloud) {
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
      points.emplace_back(p.x, p.y, p.z);
  }
  return points;
}

}  // namespace vsfix::registration
