#pragma once
/** @file
Ellipsoids {C u + d : |u| <= 1}. */

#include <Eigen/Core>

namespace clutterfly::geometry {

class HPolytope;

/** The ellipsoid {C u + d : ||u||_2 <= 1} in R^3, C symmetric positive definite (metres). */
class Ellipsoid {
 public:
  /** The unit ball at the origin. */
  Ellipsoid();

  /** @throws std::invalid_argument if C is not symmetric positive definite (checked with a
  relative symmetry tolerance of 1e-9 and a Cholesky factorization) or not finite. */
  Ellipsoid(const Eigen::Matrix3d& C, const Eigen::Vector3d& d);

  /** A ball of `radius` (metres, > 0) at `center`. */
  static Ellipsoid Ball(const Eigen::Vector3d& center, double radius);

  const Eigen::Matrix3d& C() const { return C_; }
  const Eigen::Vector3d& d() const { return d_; }

  /** Volume in m^3: (4/3) pi det(C). */
  double Volume() const;

  /** True if ||C^{-1}(x - d)|| <= 1 + tol. */
  bool Contains(const Eigen::Vector3d& x, double tol = 0.0) const;

  /** True if the ellipsoid lies in {x : A x <= b + tol}: for every row, ||C a_i|| + a_i.d <= b_i
  + tol (exact). */
  bool IsInside(const HPolytope& polytope, double tol = 0.0) const;

 private:
  Eigen::Matrix3d C_;
  Eigen::Vector3d d_;
};

}  // namespace clutterfly::geometry
