// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <vector>

namespace vsfix::registration {

struct IcpConfig {
  int max_iterations = 50;
  double transformation_epsilon = 1e-8;         ///< squared change of the transform to stop
  double max_correspondence_distance_m = 0.05;  ///< pairs farther apart are ignored
  /// Throws core::InputError naming the field when a value is out of range.
  void Validate() const;
};

struct IcpResult {
  /// X_TS: maps source points into the target's frame (p_T = transform * p_S, homogeneous).
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();
  bool converged = false;
  double fitness = 0.0;  ///< mean squared distance (m^2) of matched pairs after alignment
  int iterations = 0;
};

/// Point-to-point ICP (PCL's pcl::IterativeClosestPoint) of source onto target. Empty clouds give
/// converged = false (a value, not a throw); a bad config throws core::InputError.
IcpResult IcpAlign(const std::vector<Eigen::Vector3f>& source,
                   const std::vector<Eigen::Vector3f>& target, const IcpConfig& config);

/// XYZ points of a PCD file (pcl::io::loadPCDFile); non-finite points are dropped.
/// Throws core::InputError naming the file when it is missing or unreadable.
std::vector<Eigen::Vector3f> LoadPcdXyz(const std::filesystem::path& path);

}  // namespace vsfix::registration
