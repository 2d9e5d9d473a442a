// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/transform.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vsfix::core {
namespace {

// Below this angle (rad) the closed forms lose accuracy to cancellation (or are 0/0 at 0), so the
// coefficients come from their Taylor series. The series are kept to theta^4: at theta = 1e-3 the
// first dropped term is below 1e-19, far under double rounding of the leading term.
constexpr double kSmallAngle = 1e-3;
// When cos(theta) is below this (theta > 120 deg) LogSO3 reads the axis from the symmetric part of
// R instead of dividing the skew part by sin(theta) -> 0; 1 - cos(theta) stays >= 1.5 there.
constexpr double kLargeAngleCos = -0.5;

Eigen::Matrix3d Hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d W;
  W << 0.0, -w.z(), w.y(),  //
      w.z(), 0.0, -w.x(),   //
      -w.y(), w.x(), 0.0;
  return W;
}

// sin(theta) * n for R = Rot(n, theta): the vee of the skew part of R.
Eigen::Vector3d SkewPartVee(const Eigen::Matrix3d& R) {
  return 0.5 * Eigen::Vector3d(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
}

// Coefficients of the series in W = hat(w), theta = |w|:
//   ExpSO3 = I + a W + b W^2,  V = I + b W + c W^2,  V^-1 = I - W / 2 + d W^2, with
//   a = sin(t) / t,  b = (1 - cos(t)) / t^2,  c = (t - sin(t)) / t^3,
//   d = (1 - (t / 2) cot(t / 2)) / t^2.
struct SeriesCoefficients {
  double a;
  double b;
  double c;
};

SeriesCoefficients ExpCoefficients(double theta) {
  const double t2 = theta * theta;
  if (theta < kSmallAngle) {
    return {1.0 - t2 / 6.0 * (1.0 - t2 / 20.0), 0.5 - t2 / 24.0 * (1.0 - t2 / 30.0),
            1.0 / 6.0 - t2 / 120.0 * (1.0 - t2 / 42.0)};
  }
  const double s = std::sin(theta);
  const double half_s = std::sin(0.5 * theta);
  // 1 - cos(t) = 2 sin^2(t / 2) avoids the cancellation of the direct form.
  return {s / theta, 2.0 * half_s * half_s / t2, (theta - s) / (t2 * theta)};
}

double InverseVCoefficient(double theta) {
  const double t2 = theta * theta;
  if (theta < kSmallAngle) return 1.0 / 12.0 + t2 / 720.0 * (1.0 + t2 / 42.0);
  const double half = 0.5 * theta;
  return (1.0 - half * std::cos(half) / std::sin(half)) / t2;
}

// cos(theta) of R = Rot(n, theta), clamped against rounding.
double CosAngle(const Eigen::Matrix3d& R) { return std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0); }

}  // namespace

Eigen::Vector3d LogSO3(const Eigen::Matrix3d& R) {
  const Eigen::Vector3d sin_axis = SkewPartVee(R);
  const double cos_theta = CosAngle(R);
  // atan2 of sin and cos stays accurate at 0 and at pi, where acos or asin alone would not.
  const double theta = std::atan2(sin_axis.norm(), cos_theta);

  if (cos_theta >= kLargeAngleCos) {
    // theta / sin(theta) is well conditioned here; only 0 / 0 at theta = 0 needs the series.
    const double t2 = theta * theta;
    const double scale =
        theta < kSmallAngle ? 1.0 + t2 / 6.0 * (1.0 + 7.0 * t2 / 60.0) : theta / std::sin(theta);
    return scale * sin_axis;
  }

  // Near pi sin(theta) -> 0, so the axis comes from the symmetric part:
  //   (R + R^T) / 2 = cos(theta) I + (1 - cos(theta)) n n^T.
  // The column of n n^T with the largest diagonal entry (n_k^2 >= 1/3) is n_k n; normalising it
  // gives n up to sign, and the sign is the one of the (small but nonzero) skew part sin(theta) n.
  const Eigen::Matrix3d nnT =
      (0.5 * (R + R.transpose()) - cos_theta * Eigen::Matrix3d::Identity()) / (1.0 - cos_theta);
  Eigen::Index k = 0;
  nnT.diagonal().maxCoeff(&k);
  Eigen::Vector3d axis = nnT.col(k).normalized();
  // At theta == pi exactly both signs are the same rotation; any choice is right.
  if (axis.dot(sin_axis) < 0.0) axis = -axis;
  return theta * axis;
}

Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  const SeriesCoefficients k = ExpCoefficients(theta);
  const Eigen::Matrix3d W = Hat(w);
  return Eigen::Matrix3d::Identity() + k.a * W + k.b * (W * W);
}

Vector6d Log(const Isometry3d& X) {
  const Eigen::Vector3d w = LogSO3(X.linear());
  const Eigen::Matrix3d W = Hat(w);
  const Eigen::Matrix3d V_inv =
      Eigen::Matrix3d::Identity() - 0.5 * W + InverseVCoefficient(w.norm()) * (W * W);
  Vector6d xi;
  xi << w, V_inv * X.translation();
  return xi;
}

Isometry3d Exp(const Vector6d& xi) {
  const Eigen::Vector3d w = xi.head<3>();
  const double theta = w.norm();
  const SeriesCoefficients k = ExpCoefficients(theta);
  const Eigen::Matrix3d W = Hat(w);
  const Eigen::Matrix3d W2 = W * W;
  Isometry3d X = Isometry3d::Identity();
  X.linear() = Eigen::Matrix3d::Identity() + k.a * W + k.b * W2;
  X.translation() = (Eigen::Matrix3d::Identity() + k.b * W + k.c * W2) * xi.tail<3>();
  return X;
}

Isometry3d Interpolate(const Isometry3d& X_A0, const Isometry3d& X_A1, double s) {
  const Eigen::Quaterniond q_A0(X_A0.linear());
  const Eigen::Quaterniond q_A1(X_A1.linear());
  // Eigen's slerp flips the sign of one end when their dot product is negative (shortest arc).
  // Its near-identical branch is a plain lerp, so renormalise for extrapolation (s far from
  // [0, 1]).
  const Eigen::Quaterniond q_As = q_A0.slerp(s, q_A1).normalized();
  Isometry3d X_As = Isometry3d::Identity();
  X_As.linear() = q_As.toRotationMatrix();
  X_As.translation() = (1.0 - s) * X_A0.translation() + s * X_A1.translation();
  return X_As;
}

Isometry3d InterpolateAt(Stamp t0, const Isometry3d& X_A0, Stamp t1, const Isometry3d& X_A1,
                         Stamp t) {
  if (t0 == t1) return X_A0;
  // Differences first: absolute stamps (~1e18 ns) would lose nanoseconds as doubles.
  const double s = static_cast<double>((t - t0).count()) / static_cast<double>((t1 - t0).count());
  return Interpolate(X_A0, X_A1, s);
}

Matrix6d Adjoint(const Isometry3d& X_AB) {
  const Eigen::Matrix3d& R = X_AB.linear();
  Matrix6d Ad;
  Ad.topLeftCorner<3, 3>() = R;
  Ad.topRightCorner<3, 3>().setZero();
  Ad.bottomLeftCorner<3, 3>() = Hat(X_AB.translation()) * R;
  Ad.bottomRightCorner<3, 3>() = R;
  return Ad;
}

Vector6d TransformTwist(const Isometry3d& X_AB, const Vector6d& V_B) {
  const Eigen::Matrix3d& R = X_AB.linear();
  const Eigen::Vector3d w_A = R * V_B.head<3>();
  Vector6d V_A;
  V_A << w_A, X_AB.translation().cross(w_A) + R * V_B.tail<3>();
  return V_A;
}

Vector6d TransformWrench(const Isometry3d& X_AB, const Vector6d& F_B) {
  // Adjoint(X_AB)^-T = [[R, p^ R], [0, R]]: the force is rotated and the torque is moved to A's
  // origin (tau_A = R tau_B + p x f_A).
  const Eigen::Matrix3d& R = X_AB.linear();
  const Eigen::Vector3d f_A = R * F_B.tail<3>();
  Vector6d F_A;
  F_A << R * F_B.head<3>() + X_AB.translation().cross(f_A), f_A;
  return F_A;
}

double RotationDistance(const Isometry3d& X_A0, const Isometry3d& X_A1) {
  const Eigen::Matrix3d R_01 = X_A0.linear().transpose() * X_A1.linear();
  return std::atan2(SkewPartVee(R_01).norm(), CosAngle(R_01));
}

double TranslationDistance(const Isometry3d& X_A0, const Isometry3d& X_A1) {
  return (X_A1.translation() - X_A0.translation()).norm();
}

Isometry3d PoseFromXyzQuat(double x, double y, double z, double qx, double qy, double qz,
                           double qw) {
  const Eigen::Quaterniond q(qw, qx, qy, qz);  // Eigen's constructor takes w first.
  Isometry3d X = Isometry3d::Identity();
  X.linear() = q.toRotationMatrix();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

bool IsUnitQuaternion(double qx, double qy, double qz, double qw, double tol) {
  if (!std::isfinite(qx) || !std::isfinite(qy) || !std::isfinite(qz) || !std::isfinite(qw)) {
    return false;
  }
  const double norm = std::sqrt(qx * qx + qy * qy + qz * qz + qw * qw);
  return std::abs(norm - 1.0) <= tol;
}

std::array<double, 7> XyzQuatFromPose(const Isometry3d& X, double* quaternion_norm) {
  // Eigen's matrix -> quaternion conversion does not assume orthonormality, so a bad rotation shows
  // up as a quaternion whose norm is not 1.
  Eigen::Quaterniond q(Eigen::Matrix3d(X.linear()));
  const double norm = q.norm();
  if (quaternion_norm != nullptr) *quaternion_norm = norm;
  if (norm > 0.0 && std::isfinite(norm)) q.coeffs() /= norm;
  const Eigen::Vector3d p = X.translation();
  return {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
}

double OrthonormalityError(const Eigen::Matrix3d& R) {
  if (!R.allFinite()) return std::numeric_limits<double>::infinity();
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
}

bool IsRotation(const Eigen::Matrix3d& R, double tol) {
  return OrthonormalityError(R) <= tol && R.determinant() > 0.0;
}

}  // namespace vsfix::core
