#include "clutterfly/geometry/ellipsoid.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

#include "clutterfly/geometry/hpolytope.h"

namespace clutterfly::geometry {

Ellipsoid::Ellipsoid() : C_(Eigen::Matrix3d::Identity()), d_(Eigen::Vector3d::Zero()) {}

Ellipsoid::Ellipsoid(const Eigen::Matrix3d& C, const Eigen::Vector3d& d) : C_(C), d_(d) {
  if (!C.allFinite() || !d.allFinite()) {
    throw std::invalid_argument("Ellipsoid: C and d must be finite");
  }
  const double asymmetry = (C - C.transpose()).norm();
  if (asymmetry > 1e-9 * C.norm()) {
    throw std::invalid_argument("Ellipsoid: C is not symmetric (|C - C^T| = " +
                                std::to_string(asymmetry) + "); expected symmetric positive "
                                "definite");
  }
  C_ = 0.5 * (C + C.transpose());
  const Eigen::LLT<Eigen::Matrix3d> llt(C_);
  if (llt.info() != Eigen::Success || !(C_.determinant() > 0.0)) {
    throw std::invalid_argument("Ellipsoid: C is not positive definite; expected symmetric "
                                "positive definite");
  }
}

Ellipsoid Ellipsoid::Ball(const Eigen::Vector3d& center, double radius) {
  if (!(radius > 0.0) || !std::isfinite(radius)) {
    throw std::invalid_argument("Ellipsoid::Ball: radius is " + std::to_string(radius) +
                                "; expected a finite value > 0");
  }
  return Ellipsoid(radius * Eigen::Matrix3d::Identity(), center);
}

double Ellipsoid::Volume() const { return 4.0 / 3.0 * std::numbers::pi * C_.determinant(); }

bool Ellipsoid::Contains(const Eigen::Vector3d& x, double tol) const {
  const Eigen::Vector3d u = C_.llt().solve(x - d_);
  return u.norm() <= 1.0 + tol;
}

bool Ellipsoid::IsInside(const HPolytope& polytope, double tol) const {
  const Eigen::MatrixX3d& A = polytope.A();
  const Eigen::VectorXd& b = polytope.b();
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    const Eigen::Vector3d a = A.row(i).transpose();
    if ((C_ * a).norm() + a.dot(d_) > b[i] + tol) return false;
  }
  return true;
}

}  // namespace clutterfly::geometry
