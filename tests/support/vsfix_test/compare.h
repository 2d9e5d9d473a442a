// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>

namespace vsfix::test {

/// Compares two matrices entry by entry and names every entry that differs by more than tol.
template <class A, class B>
::testing::AssertionResult MatricesNear(const Eigen::MatrixBase<A>& a,
                                        const Eigen::MatrixBase<B>& b, double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure() << "sizes differ: " << a.rows() << "x" << a.cols()
                                         << " vs " << b.rows() << "x" << b.cols();
  }
  std::ostringstream diff;
  int bad = 0;
  for (Eigen::Index r = 0; r < a.rows(); ++r) {
    for (Eigen::Index c = 0; c < a.cols(); ++c) {
      const double d = std::abs(a(r, c) - b(r, c));
      if (!(d <= tol)) {
        ++bad;
        diff << " (" << r << "," << c << "): " << a(r, c) << " vs " << b(r, c) << " (|d| = " << d
             << ")";
      }
    }
  }
  if (bad == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << bad << " entries differ by more than " << tol << ":" << diff.str();
}

/// Compares two poses as 4x4 matrices, naming the entries that differ.
inline ::testing::AssertionResult PosesNear(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                                            double tol) {
  return MatricesNear(a.matrix(), b.matrix(), tol);
}

/// A fresh, empty scratch folder for one test (under the build tree). The folder is named after the
/// running test as well as `name`, so tests that ctest runs in parallel never share one.
inline std::filesystem::path ScratchDir(const std::string& name) {
  std::string owner = "no_test";
  if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info()) {
    owner = std::string(info->test_suite_name()) + "." + info->name();
    for (char& c : owner) {
      if (c == '/') c = '_';
    }
  }
  const std::filesystem::path dir = std::filesystem::path(VSFIX_TEST_TMP) / owner / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace vsfix::test
