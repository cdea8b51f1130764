#pragma once
/** @file
The Bernstein toolkit: every formula on Bernstein polynomials that more than one module needs,
in one place (like GCOPTER's geo_utils.hpp). A polynomial of degree d on s in [0, 1] is given by
its d+1 control points, one per row (several outputs: one per column),

  p(s) = sum_{i=0}^{d} P_i B_{i,d}(s),  B_{i,d}(s) = C(d,i) s^i (1 - s)^(d-i).

References: Farouki, "The Bernstein polynomial basis: a centennial retrospective", CAGD 29
(2012); Prautzsch, Boehm and Paluszny, "Bezier and B-Spline Techniques" (2002), ch. 2-3.

Each formula keeps the floating-point operation order of the copies it replaced, so that the
planner's outputs stay bit for bit the same (scripts/regression/). */

#include <Eigen/Core>

namespace clutterfly::trajectory {

/** Binomial coefficient C(n, k) as a double; 0 for k < 0 or k > n. Exact for n <= 50. */
double Binomial(int n, int k);

/** Falling factorial n (n-1) ... (n-k+1) = n!/(n-k)! as a double; 1 for k <= 0. */
double FallingFactorial(int n, int k);

/** (d+1) x (d+1) matrix M with monomial = M * bernstein: row k of M gives the coefficient of s^k. */
Eigen::MatrixXd BernsteinToMonomial(int degree);

/** Inverse of BernsteinToMonomial(). */
Eigen::MatrixXd MonomialToBernstein(int degree);

/** Gram matrix of the Bernstein basis of degree n on [0, 1]:
G_ab = integral_0^1 B_{a,n} B_{b,n} ds = C(n,a) C(n,b) / (C(2n, a+b) (2n+1)).
@throws std::invalid_argument if n < 0. */
Eigen::MatrixXd BernsteinGramMatrix(int n);

/** (d-k+1) x (d+1) matrix of k-th forward differences, Delta_i = sum_l (-1)^(k-l) C(k,l) P_{i+l}:
the k-th derivative has control points d!/(d-k)! * Delta P (degree d-k). Zero rows for k > d.
@throws std::invalid_argument if degree < 0 or order < 0. */
Eigen::MatrixXd ForwardDifferenceMatrix(int degree, int order);

/** Control points (rows) of the order-th derivative with respect to s (degree d - order; one
zero row once the degree reaches 0). Works on the control points by repeated differencing. */
Eigen::MatrixXd BernsteinDerivative(const Eigen::MatrixXd& control_points, int order);

/** Cost matrix Q ((d+1) x (d+1)) with integral_0^1 (p^(order)(s))^2 ds = P'Q P for the Bernstein
control points P of a scalar polynomial of degree d; the zero matrix for order > degree.
@throws std::invalid_argument if degree < 0 or order < 0. */
Eigen::MatrixXd DerivativeCostMatrix(int degree, int order);

/** Factor R ((d-order+1) x (d+1)) with integral_0^1 (p^(order)(s))^2 ds = ||R P||^2, i.e.
R'R = DerivativeCostMatrix(degree, order). For order > degree the derivative is identically
zero and R has no rows. @throws std::invalid_argument if degree < 0 or order < 0. */
Eigen::MatrixXd DerivativeCostFactor(int degree, int order);

/** Row w (size degree+1) of the order-th forward difference at s0 = 0 (at_end false,
w P = Delta^order P_0) or s0 = 1 (at_end true, Delta^order P_{d-order}): the derivative row
below divided by d!/(d-order)!, with integer entries. The zero row for order > degree.
@throws std::invalid_argument if degree < 0 or order < 0. */
Eigen::RowVectorXd ForwardDifferenceRow(int degree, int order, bool at_end);

/** Row w (size degree+1) with p^(order)(s0) = w P, for s0 = 0 (at_end false) or s0 = 1
(at_end true); the zero row for order > degree.
@throws std::invalid_argument if degree < 0 or order < 0. */
Eigen::RowVectorXd BernsteinDerivativeRow(int degree, int order, bool at_end);

/** Value at s of the polynomial with control points P (one row each, any number of columns),
by de Casteljau's algorithm: one entry per column. Stable for s in [0, 1].
@throws std::invalid_argument if P has no rows. */
Eigen::VectorXd EvaluateBernstein(const Eigen::Ref<const Eigen::MatrixXd>& control_points,
                                  double s);

/** As EvaluateBernstein() for one scalar polynomial. @throws std::invalid_argument if empty. */
double EvaluateBernsteinScalar(const Eigen::Ref<const Eigen::VectorXd>& coefficients, double s);

/** Control points of the restrictions of p to [0, s] and to [s, 1], each reparametrized to
[0, 1]: the two edges of de Casteljau's triangle. */
struct BernsteinSplit {
  Eigen::MatrixXd left;
  Eigen::MatrixXd right;
};

/** Splits the polynomial with control points P (rows) at s by de Casteljau's algorithm. Every
entry of the triangle is (1 - s) x + s y; at s = 1/2 that is exactly one rounding per entry
(the halvings are exact), which the certificate's error accounting relies on.
@throws std::invalid_argument if P has no rows. */
BernsteinSplit SplitBernstein(const Eigen::Ref<const Eigen::MatrixXd>& control_points, double s);

/** The same polynomial with degree raised to `new_degree`, exactly up to rounding:
Q_i = i/(n+1) P_{i-1} + (1 - i/(n+1)) P_i, one degree at a time.
@throws std::invalid_argument if P has no rows or new_degree < its degree. */
Eigen::MatrixXd ElevateBernstein(const Eigen::MatrixXd& control_points, int new_degree);

/** Minimum of a scalar polynomial on [0, 1] and where it is attained. */
struct IntervalMinimum {
  double value{0.0};
  /** Normalized time s in [0, 1]. */
  double argmin{0.0};
};

/** Minimum over [0, 1] of the polynomial with the given Bernstein coefficients, exactly up to
rounding: the smaller of the end values and of the values at the real roots of the derivative in
[0, 1] (companion eigenvalues, taken generously with |Im| <= 1e-3 and real part within 1e-3 of
[0, 1], polished by up to 4 Newton steps, clamped). @throws std::invalid_argument if empty. */
IntervalMinimum ExactMinimumOnUnitInterval(const Eigen::VectorXd& bernstein);

}  // namespace clutterfly::trajectory
