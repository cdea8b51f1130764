#include "clutterfly/geometry/hpolytope.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "clutterfly/geometry/convex_hull.h"
#include "clutterfly/geometry/lp.h"
#include "clutterfly/geometry/vpolytope.h"

namespace clutterfly::geometry {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Feasibility tolerance of the LPs behind the predicates (metres, rows are unit).
constexpr double kLpTolerance = 1e-10;
// A polytope whose largest inscribed ball is smaller than this (metres) is treated as flat when
// converting to vertices (the dual hull would be numerically meaningless).
constexpr double kMinChebyshevRadius = 1e-9;

LpOptions Options() {
  LpOptions options;
  options.tolerance = kLpTolerance;
  return options;
}

std::string Num(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.9g", v);
  return buffer;
}

}  // namespace

HPolytope::HPolytope(Eigen::MatrixX3d A, Eigen::VectorXd b) : A_(std::move(A)), b_(std::move(b)) {
  if (A_.rows() != b_.size()) {
    throw std::invalid_argument("HPolytope: A has " + std::to_string(A_.rows()) +
                                " rows but b has " + std::to_string(b_.size()) +
                                " entries; expected equal");
  }
  if (!A_.allFinite() || !b_.allFinite()) {
    throw std::invalid_argument("HPolytope: A and b must be finite");
  }
  for (Eigen::Index i = 0; i < A_.rows(); ++i) {
    const double norm = A_.row(i).norm();
    if (norm < 1e-12) {
      throw std::invalid_argument("HPolytope: row " + std::to_string(i) +
                                  " of A is zero; expected a non-zero normal");
    }
    A_.row(i) /= norm;
    b_[i] /= norm;
  }
}

HPolytope HPolytope::FromBox(const Eigen::AlignedBox3d& box) {
  if (!box.min().allFinite() || !box.max().allFinite()) {
    throw std::invalid_argument("HPolytope::FromBox: the box corners must be finite");
  }
  if (box.isEmpty()) {
    throw std::invalid_argument("HPolytope::FromBox: the box is empty (min > max in some axis)");
  }
  Eigen::MatrixX3d A = Eigen::MatrixX3d::Zero(6, 3);
  Eigen::VectorXd b(6);
  for (int k = 0; k < 3; ++k) {
    A(2 * k, k) = 1.0;
    b[2 * k] = box.max()[k];
    A(2 * k + 1, k) = -1.0;
    b[2 * k + 1] = -box.min()[k];
  }
  return HPolytope(std::move(A), std::move(b));
}

bool HPolytope::Contains(const Eigen::Vector3d& x, double tol) const {
  for (Eigen::Index i = 0; i < A_.rows(); ++i) {
    if (A_.row(i).dot(x) > b_[i] + tol) return false;
  }
  return true;
}

double HPolytope::MaxViolation(const Eigen::Vector3d& x) const {
  if (A_.rows() == 0) return -kInf;
  return (A_ * x - b_).maxCoeff();
}

HPolytope HPolytope::Intersection(const HPolytope& other) const {
  Eigen::MatrixX3d A(A_.rows() + other.A_.rows(), 3);
  A << A_, other.A_;
  Eigen::VectorXd b(b_.size() + other.b_.size());
  b << b_, other.b_;
  HPolytope result;
  result.A_ = std::move(A);  // rows are already unit
  result.b_ = std::move(b);
  return result;
}

HPolytope HPolytope::Inflated(double distance) const {
  if (!(distance >= 0.0) || !std::isfinite(distance)) {
    throw std::invalid_argument("HPolytope::Inflated: distance is " + Num(distance) +
                                "; expected a finite value >= 0");
  }
  HPolytope result = *this;
  result.b_.array() += distance;
  return result;
}

HPolytope HPolytope::ReduceRedundant(double tol) const {
  if (A_.rows() <= 1 || IsEmpty()) return *this;
  std::vector<char> keep(static_cast<std::size_t>(A_.rows()), 1);
  const LpOptions options = Options();
  Eigen::MatrixXd A_lp(A_.rows(), 3);
  Eigen::VectorXd b_lp(A_.rows());
  for (Eigen::Index i = 0; i < A_.rows(); ++i) {
    // Maximize a_i.x over the other kept faces with face i relaxed by 1 (keeps the LP bounded).
    int rows = 0;
    for (Eigen::Index j = 0; j < A_.rows(); ++j) {
      if (j != i && !keep[static_cast<std::size_t>(j)]) continue;
      A_lp.row(rows) = A_.row(j);
      b_lp[rows] = j == i ? b_[j] + 1.0 : b_[j];
      ++rows;
    }
    const Eigen::Vector3d c = -A_.row(i).transpose();
    const LpResult lp = SolveSmallLp(c, A_lp.topRows(rows), b_lp.head(rows), options);
    if (lp.status == LpStatus::kOptimal && -lp.objective <= b_[i] + tol) {
      keep[static_cast<std::size_t>(i)] = 0;
    }
  }
  const auto kept = static_cast<Eigen::Index>(std::count(keep.begin(), keep.end(), 1));
  HPolytope result;
  result.A_.resize(kept, 3);
  result.b_.resize(kept);
  Eigen::Index r = 0;
  for (Eigen::Index i = 0; i < A_.rows(); ++i) {
    if (!keep[static_cast<std::size_t>(i)]) continue;
    result.A_.row(r) = A_.row(i);
    result.b_[r] = b_[i];
    ++r;
  }
  return result;
}

bool HPolytope::IsEmpty() const {
  if (A_.rows() == 0) return false;
  return MinimumMaxViolation(A_, b_, 1.0, nullptr, Options()) > kLpTolerance;
}

bool HPolytope::IsBounded() const {
  if (A_.rows() < 4 || IsEmpty()) return false;
  const LpOptions options = Options();
  for (int k = 0; k < 3; ++k) {
    for (double sign : {1.0, -1.0}) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      c[k] = sign;
      if (SolveSmallLp(c, A_, b_, options).status != LpStatus::kOptimal) return false;
    }
  }
  return true;
}

HPolytope::Ball HPolytope::ChebyshevBall() const {
  if (A_.rows() == 0) return {Eigen::Vector3d::Zero(), kInf};
  // max r  s.t.  a_i.x + r <= b_i (unit rows).
  Eigen::MatrixXd A(A_.rows(), 4);
  A.leftCols<3>() = A_;
  A.col(3).setOnes();
  Eigen::Vector4d c(0, 0, 0, -1);
  const LpResult lp = SolveSmallLp(c, A, b_, Options());
  Ball ball{lp.x.head<3>(), lp.x[3]};
  if (lp.status == LpStatus::kUnbounded) {
    ball.radius = kInf;
  } else if (lp.status == LpStatus::kOptimal) {
    // Report the radius the centre actually achieves.
    ball.radius = -MaxViolation(ball.center);
  }
  return ball;
}

bool HPolytope::Intersects(const HPolytope& other, double tol) const {
  const HPolytope both = Intersection(other);
  if (both.num_faces() == 0) return true;
  // Depth t* = min_x max_i (a_i.x - b_i): the intersection holds a ball of radius -t*.
  const double cap = 1.0 + 2.0 * std::abs(tol);
  const double depth = MinimumMaxViolation(both.A_, both.b_, cap, nullptr, Options());
  return depth < -tol;
}

double HPolytope::Distance(const Eigen::Vector3d& x) const {
  if (A_.rows() == 0 || Contains(x)) return 0.0;
  Eigen::VectorXd start;
  const double violation = MinimumMaxViolation(A_, b_, 1.0, &start, Options());
  if (violation > kLpTolerance) {
    throw std::logic_error("HPolytope::Distance: the polytope is empty");
  }
  // Primal active-set method for min |y - x|^2 s.t. A y <= b from a feasible y. In R^3 the
  // working set has at most 3 independent faces.
  Eigen::Vector3d y = start.head<3>();
  int working[3] = {-1, -1, -1};
  int size = 0;
  const double scale = 1.0 + x.norm() + y.norm();
  const int max_iterations = 50 + 10 * static_cast<int>(A_.rows());
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    const Eigen::Vector3d g = x - y;
    Eigen::Matrix<double, Eigen::Dynamic, 3, 0, 3, 3> N(size, 3);
    for (int k = 0; k < size; ++k) N.row(k) = A_.row(working[k]);
    Eigen::Vector3d p = g;
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1> lambda(size);
    if (size > 0) {
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3> NNt =
          N * N.transpose();
      lambda = NNt.ldlt().solve(N * g);
      p = g - N.transpose() * lambda;
    }
    if (p.norm() <= 1e-13 * scale) {
      int most_negative = -1;
      double lowest = -1e-13 * scale;
      for (int k = 0; k < size; ++k) {
        if (lambda[k] < lowest) {
          lowest = lambda[k];
          most_negative = k;
        }
      }
      if (most_negative < 0) break;  // KKT conditions hold
      for (int k = most_negative; k + 1 < size; ++k) working[k] = working[k + 1];
      --size;
      continue;
    }
    double alpha = 1.0;
    int blocking = -1;
    for (Eigen::Index i = 0; i < A_.rows(); ++i) {
      bool in_working = false;
      for (int k = 0; k < size; ++k) in_working = in_working || working[k] == i;
      if (in_working) continue;
      const double ap = A_.row(i).dot(p);
      if (ap <= 1e-12 * p.norm()) continue;
      const double step = std::max(0.0, (b_[i] - A_.row(i).dot(y)) / ap);
      if (step < alpha) {
        alpha = step;
        blocking = static_cast<int>(i);
      }
    }
    y += alpha * p;
    // Without a blocking face y is now the minimizer on the working faces; the next pass
    // checks its multipliers.
    if (blocking >= 0 && size < 3) working[size++] = blocking;
  }
  return (y - x).norm();
}

Eigen::AlignedBox3d HPolytope::BoundingBox() const {
  if (IsEmpty()) throw std::logic_error("HPolytope::BoundingBox: the polytope is empty");
  Eigen::AlignedBox3d box;
  const LpOptions options = Options();
  for (int k = 0; k < 3; ++k) {
    for (double sign : {1.0, -1.0}) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      c[k] = sign;
      const LpResult lp = A_.rows() == 0 ? LpResult{LpStatus::kUnbounded, {}, 0, 0, 0}
                                         : SolveSmallLp(c, A_, b_, options);
      if (lp.status != LpStatus::kOptimal) {
        throw std::logic_error("HPolytope::BoundingBox: the polytope is unbounded");
      }
      if (sign > 0) {
        box.min()[k] = lp.x[k];
      } else {
        box.max()[k] = lp.x[k];
      }
    }
  }
  return box;
}

VPolytope HPolytope::ToVPolytope() const {
  const Ball ball = ChebyshevBall();
  if (ball.radius < 0 && IsEmpty()) {
    throw std::logic_error("HPolytope::ToVPolytope: the polytope is empty");
  }
  if (std::isinf(ball.radius) || A_.rows() < 4) {
    throw std::logic_error("HPolytope::ToVPolytope: the polytope is unbounded");
  }
  if (ball.radius < kMinChebyshevRadius) {
    throw std::logic_error("HPolytope::ToVPolytope: the polytope is lower-dimensional (largest "
                           "inscribed ball radius " + Num(ball.radius) + " m)");
  }
  // Polar duality about the Chebyshev centre c: {y : a_i.y <= beta_i} with beta_i > 0 maps to the
  // points q_i = a_i / beta_i; each facet {q : n.q <= h} of their hull is the vertex c + n / h.
  const Eigen::Index m = A_.rows();
  Eigen::Matrix3Xd dual(3, m);
  for (Eigen::Index i = 0; i < m; ++i) {
    const double beta = b_[i] - A_.row(i).dot(ball.center);
    dual.col(i) = A_.row(i).transpose() / beta;
  }
  if (AffineDimension(dual) < 3) {
    throw std::logic_error("HPolytope::ToVPolytope: the polytope is unbounded");
  }
  // Only the dual's planes are used: no facet ordering, area or volume.
  const std::vector<HullFacet> facets = ComputeHullPlanes(dual);
  const double dual_scale = dual.colwise().norm().maxCoeff();
  Eigen::Matrix3Xd vertices(3, static_cast<Eigen::Index>(facets.size()));
  for (std::size_t f = 0; f < facets.size(); ++f) {
    const HullFacet& facet = facets[f];
    if (facet.offset <= 1e-12 * dual_scale) {
      throw std::logic_error("HPolytope::ToVPolytope: the polytope is unbounded");
    }
    vertices.col(static_cast<Eigen::Index>(f)) = ball.center + facet.normal / facet.offset;
  }
  return VPolytope(std::move(vertices));
}

double HPolytope::Volume() const { return ToVPolytope().Volume(); }

}  // namespace clutterfly::geometry
