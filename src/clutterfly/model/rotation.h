#pragma once
/** @file
Roll-pitch-yaw angles in the Z-Y-X (yaw, then pitch, then roll) convention:
R_WB = Rz(yaw) Ry(pitch) Rx(roll), body to world. The body rates w_B (rad/s, body frame) and the
Euler-angle rates are related by w_B = E(roll, pitch) [roll', pitch', yaw']:

  p = roll' - sin(pitch) yaw'
  q = cos(roll) pitch' + sin(roll) cos(pitch) yaw'
  r = -sin(roll) pitch' + cos(roll) cos(pitch) yaw'

singular at pitch = +-90 degrees. Templates accept any scalar with sin/cos (automatic
differentiation types included). */

#include <cmath>

#include <Eigen/Core>

namespace clutterfly::model {

/** R_WB from roll, pitch, yaw (radians). */
template <typename T>
Eigen::Matrix<T, 3, 3> RotationFromRpy(const T& roll, const T& pitch, const T& yaw) {
  using std::cos;
  using std::sin;
  const T cr = cos(roll), sr = sin(roll), cp = cos(pitch), sp = sin(pitch), cy = cos(yaw),
          sy = sin(yaw);
  Eigen::Matrix<T, 3, 3> R;
  R(0, 0) = cy * cp;
  R(0, 1) = cy * sp * sr - sy * cr;
  R(0, 2) = cy * sp * cr + sy * sr;
  R(1, 0) = sy * cp;
  R(1, 1) = sy * sp * sr + cy * cr;
  R(1, 2) = sy * sp * cr - cy * sr;
  R(2, 0) = -sp;
  R(2, 1) = cp * sr;
  R(2, 2) = cp * cr;
  return R;
}

/** E with w_B = E [roll', pitch', yaw']. */
template <typename T>
Eigen::Matrix<T, 3, 3> EulerRateToBodyRate(const T& roll, const T& pitch) {
  using std::cos;
  using std::sin;
  const T cr = cos(roll), sr = sin(roll), cp = cos(pitch), sp = sin(pitch);
  Eigen::Matrix<T, 3, 3> E;
  E(0, 0) = T(1.0);
  E(0, 1) = T(0.0);
  E(0, 2) = -sp;
  E(1, 0) = T(0.0);
  E(1, 1) = cr;
  E(1, 2) = sr * cp;
  E(2, 0) = T(0.0);
  E(2, 1) = -sr;
  E(2, 2) = cr * cp;
  return E;
}

/** [roll', pitch', yaw'] from the body rates (inverse of EulerRateToBodyRate; divides by
cos(pitch)). */
template <typename T>
Eigen::Matrix<T, 3, 1> EulerRatesFromBodyRates(const T& roll, const T& pitch,
                                               const Eigen::Matrix<T, 3, 1>& w_B) {
  using std::cos;
  using std::sin;
  const T cr = cos(roll), sr = sin(roll), cp = cos(pitch), sp = sin(pitch);
  const T sr_wy_cr_wz = sr * w_B(1) + cr * w_B(2);
  Eigen::Matrix<T, 3, 1> rates;
  rates(0) = w_B(0) + sp / cp * sr_wy_cr_wz;
  rates(1) = cr * w_B(1) - sr * w_B(2);
  rates(2) = sr_wy_cr_wz / cp;
  return rates;
}

/** Roll, pitch, yaw (radians; roll, yaw in (-pi, pi], pitch in [-pi/2, pi/2]) of R_WB. */
Eigen::Vector3d RpyFromRotation(const Eigen::Matrix3d& R_WB);

/** The angle a - b wrapped to (-pi, pi]. */
double WrapAngle(double angle);

/** Skew-symmetric matrix [v]x with [v]x u = v x u. */
Eigen::Matrix3d Hat(const Eigen::Vector3d& v);

/** Inverse of Hat() applied to the skew part of M: (M - M^T)/2 -> vector. */
Eigen::Vector3d VeeOfSkewPart(const Eigen::Matrix3d& M);

}  // namespace clutterfly::model
