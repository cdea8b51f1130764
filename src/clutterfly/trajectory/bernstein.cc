#include "clutterfly/trajectory/bernstein.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "clutterfly/trajectory/polynomial_roots.h"

namespace clutterfly::trajectory {
namespace {

void RequireDegreeAndOrder(const char* who, int degree, int order) {
  if (degree < 0 || order < 0) {
    throw std::invalid_argument(std::string(who) + ": degree and order must be >= 0, got " +
                                std::to_string(degree) + " and " + std::to_string(order));
  }
}

void RequireRows(const char* who, Eigen::Index rows) {
  if (rows < 1) {
    throw std::invalid_argument(std::string(who) +
                                ": expected at least one control point (row), got none");
  }
}

}  // namespace

double Binomial(int n, int k) {
  if (k < 0 || k > n) return 0.0;
  k = std::min(k, n - k);
  double r = 1.0;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return std::round(r);
}

double FallingFactorial(int n, int k) {
  double r = 1.0;
  for (int i = 0; i < k; ++i) r *= (n - i);
  return r;
}

Eigen::MatrixXd BernsteinToMonomial(int degree) {
  const int n = degree;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + 1, n + 1);
  // B_{i,n}(s) = C(n,i) sum_{k=i}^{n} C(n-i, k-i) (-1)^(k-i) s^k.
  for (int i = 0; i <= n; ++i) {
    for (int k = i; k <= n; ++k) {
      M(k, i) = Binomial(n, i) * Binomial(n - i, k - i) * (((k - i) % 2) ? -1.0 : 1.0);
    }
  }
  return M;
}

Eigen::MatrixXd MonomialToBernstein(int degree) {
  const int n = degree;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + 1, n + 1);
  // s^k = sum_{i=k}^{n} C(i,k)/C(n,k) B_{i,n}(s).
  for (int k = 0; k <= n; ++k) {
    for (int i = k; i <= n; ++i) M(i, k) = Binomial(i, k) / Binomial(n, k);
  }
  return M;
}

Eigen::MatrixXd BernsteinGramMatrix(int n) {
  if (n < 0) {
    throw std::invalid_argument("BernsteinGramMatrix: n must be >= 0, got " + std::to_string(n));
  }
  Eigen::MatrixXd G(n + 1, n + 1);
  for (int a = 0; a <= n; ++a) {
    for (int b = 0; b <= n; ++b) {
      G(a, b) = Binomial(n, a) * Binomial(n, b) / (Binomial(2 * n, a + b) * (2 * n + 1));
    }
  }
  return G;
}

Eigen::MatrixXd ForwardDifferenceMatrix(int degree, int order) {
  RequireDegreeAndOrder("ForwardDifferenceMatrix", degree, order);
  const int rows = std::max(0, degree - order + 1);
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(rows, degree + 1);
  for (int i = 0; i < rows; ++i) {
    for (int l = 0; l <= order; ++l) D(i, i + l) = (((order - l) % 2) ? -1.0 : 1.0) * Binomial(order, l);
  }
  return D;
}

Eigen::MatrixXd BernsteinDerivative(const Eigen::MatrixXd& control_points, int order) {
  Eigen::MatrixXd P = control_points;
  for (int o = 0; o < order; ++o) {
    const int d = static_cast<int>(P.rows()) - 1;
    if (d <= 0) return Eigen::MatrixXd::Zero(1, P.cols());
    Eigen::MatrixXd Q(d, P.cols());
    for (int i = 0; i < d; ++i) Q.row(i) = d * (P.row(i + 1) - P.row(i));
    P = std::move(Q);
  }
  return P;
}

Eigen::MatrixXd DerivativeCostMatrix(int degree, int order) {
  RequireDegreeAndOrder("DerivativeCostMatrix", degree, order);
  if (order > degree) return Eigen::MatrixXd::Zero(degree + 1, degree + 1);
  const Eigen::MatrixXd Dk = ForwardDifferenceMatrix(degree, order);
  const Eigen::MatrixXd G = BernsteinGramMatrix(degree - order);
  const double f = FallingFactorial(degree, order);
  return f * f * Dk.transpose() * G * Dk;
}

Eigen::MatrixXd DerivativeCostFactor(int degree, int order) {
  RequireDegreeAndOrder("DerivativeCostFactor", degree, order);
  if (order > degree) return Eigen::MatrixXd::Zero(0, degree + 1);
  // D maps control points to those of the derivative. Materialized before the product: the
  // rounding of U * D differs from that of f * (U * Delta).
  const Eigen::MatrixXd D = FallingFactorial(degree, order) * ForwardDifferenceMatrix(degree, order);
  const Eigen::LLT<Eigen::MatrixXd> llt(BernsteinGramMatrix(degree - order));
  // G = U'U  =>  P'D'G D P = ||U D P||^2.
  return llt.matrixU() * D;
}

Eigen::RowVectorXd ForwardDifferenceRow(int degree, int order, bool at_end) {
  RequireDegreeAndOrder("ForwardDifferenceRow", degree, order);
  Eigen::RowVectorXd w = Eigen::RowVectorXd::Zero(degree + 1);
  if (order > degree) return w;
  const int base = at_end ? degree - order : 0;
  for (int l = 0; l <= order; ++l) w(base + l) = (((order - l) % 2) ? -1.0 : 1.0) * Binomial(order, l);
  return w;
}

Eigen::RowVectorXd BernsteinDerivativeRow(int degree, int order, bool at_end) {
  RequireDegreeAndOrder("BernsteinDerivativeRow", degree, order);
  // Integers times an integer: exact, whatever the order of the products.
  return FallingFactorial(degree, order) * ForwardDifferenceRow(degree, order, at_end);
}

Eigen::VectorXd EvaluateBernstein(const Eigen::Ref<const Eigen::MatrixXd>& control_points,
                                  double s) {
  RequireRows("EvaluateBernstein", control_points.rows());
  Eigen::MatrixXd work = control_points;
  const int n = static_cast<int>(work.rows());
  for (int level = 1; level < n; ++level) {
    for (int i = 0; i < n - level; ++i) {
      work.row(i) = (1.0 - s) * work.row(i) + s * work.row(i + 1);
    }
  }
  return work.row(0).transpose();
}

double EvaluateBernsteinScalar(const Eigen::Ref<const Eigen::VectorXd>& coefficients, double s) {
  RequireRows("EvaluateBernsteinScalar", coefficients.size());
  Eigen::VectorXd b = coefficients;
  const int n = static_cast<int>(b.size()) - 1;
  for (int r = 1; r <= n; ++r) {
    for (int i = 0; i <= n - r; ++i) b(i) = (1.0 - s) * b(i) + s * b(i + 1);
  }
  return b(0);
}

BernsteinSplit SplitBernstein(const Eigen::Ref<const Eigen::MatrixXd>& control_points, double s) {
  RequireRows("SplitBernstein", control_points.rows());
  const int n = static_cast<int>(control_points.rows());
  Eigen::MatrixXd work = control_points;
  BernsteinSplit out{Eigen::MatrixXd(n, work.cols()), Eigen::MatrixXd(n, work.cols())};
  out.left.row(0) = work.row(0);
  out.right.row(n - 1) = work.row(n - 1);
  for (int level = 1; level < n; ++level) {
    for (int i = 0; i < n - level; ++i) {
      work.row(i) = (1.0 - s) * work.row(i) + s * work.row(i + 1);
    }
    out.left.row(level) = work.row(0);
    out.right.row(n - 1 - level) = work.row(n - 1 - level);
  }
  return out;
}

Eigen::MatrixXd ElevateBernstein(const Eigen::MatrixXd& control_points, int new_degree) {
  RequireRows("ElevateBernstein", control_points.rows());
  const int d = static_cast<int>(control_points.rows()) - 1;
  if (new_degree < d) {
    throw std::invalid_argument("ElevateBernstein: new degree " + std::to_string(new_degree) +
                                " is below the current degree " + std::to_string(d));
  }
  Eigen::MatrixXd P = control_points;
  for (int n = d; n < new_degree; ++n) {
    Eigen::MatrixXd Q(n + 2, P.cols());
    Q.row(0) = P.row(0);
    Q.row(n + 1) = P.row(n);
    for (int i = 1; i <= n; ++i) {
      const double a = static_cast<double>(i) / (n + 1);
      Q.row(i) = a * P.row(i - 1) + (1.0 - a) * P.row(i);
    }
    P = std::move(Q);
  }
  return P;
}

IntervalMinimum ExactMinimumOnUnitInterval(const Eigen::VectorXd& bernstein) {
  if (bernstein.size() == 0) {
    throw std::invalid_argument("ExactMinimumOnUnitInterval: empty coefficient vector");
  }
  const int d = static_cast<int>(bernstein.size()) - 1;
  IntervalMinimum best{EvaluateBernsteinScalar(bernstein, 0.0), 0.0};
  auto consider = [&](double s) {
    s = std::clamp(s, 0.0, 1.0);
    const double v = EvaluateBernsteinScalar(bernstein, s);
    if (v < best.value) best = {v, s};
  };
  consider(1.0);
  if (d < 2) return best;
  // Derivative in monomial form: q'(s) = d * sum_i (c_{i+1} - c_i) B_{i,d-1}(s).
  const int n = d - 1;
  Eigen::VectorXd db(n + 1);
  for (int i = 0; i <= n; ++i) db(i) = d * (bernstein(i + 1) - bernstein(i));
  // Not BernsteinToMonomial(n) * db: this order of the products and sums is the one the
  // planner's results were recorded with.
  Eigen::VectorXd mono = Eigen::VectorXd::Zero(n + 1);
  for (int i = 0; i <= n; ++i) {
    // B_{i,n} = C(n,i) s^i (1-s)^(n-i) = sum_k C(n,i) C(n-i,k) (-1)^k s^(i+k)
    for (int k = 0; k <= n - i; ++k) {
      mono(i + k) += db(i) * Binomial(n, i) * Binomial(n - i, k) * ((k % 2) ? -1.0 : 1.0);
    }
  }
  const int m = EffectiveDegree(mono, 1e-14);
  if (m == 0) return best;
  const Eigen::VectorXcd z = CompanionRoots(mono, m);
  for (int i = 0; i < z.size(); ++i) {
    // Generous on the imaginary part: evaluating q at extra points can only help. The root of a
    // linear q' is taken wherever it lies (consider() clamps it).
    if (m == 1 ||
        (std::abs(z(i).imag()) <= 1e-3 && z(i).real() > -1e-3 && z(i).real() < 1.0 + 1e-3)) {
      consider(PolishRoot(mono, m, z(i).real(), 4, 1e-2));
    }
  }
  return best;
}

}  // namespace clutterfly::trajectory
