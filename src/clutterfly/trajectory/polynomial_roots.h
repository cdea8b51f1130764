#pragma once
/** @file
Real roots of polynomials in monomial form, by the eigenvalues of the companion matrix polished
by Newton steps (the approach of GCOPTER's root_finder.hpp, without its Sturm sequences). Shared
by the exact extrema of Bernstein polynomials (bernstein.h), PiecewisePolynomial::PeakSpeed() and
the verification's bounds check. */

#include <vector>

#include <Eigen/Core>

namespace clutterfly::trajectory {

/** Degree of the polynomial sum_k c[k] x^k once leading coefficients with
|c[k]| <= relative_tolerance * max|c| are dropped; 0 if c is identically zero.
@throws std::invalid_argument if c is empty. */
int EffectiveDegree(const Eigen::VectorXd& c, double relative_tolerance);

/** The `degree` complex roots of sum_{k <= degree} c[k] x^k: eigenvalues of its companion
matrix (degree >= 2), or the one root -c[0]/c[1] for degree 1.
@throws std::invalid_argument unless 1 <= degree < c.size() and c[degree] != 0. */
Eigen::VectorXcd CompanionRoots(const Eigen::VectorXd& c, int degree);

/** At most `max_steps` Newton steps on sum_{k <= degree} c[k] x^k from x; stops before a step
that is not finite or longer than `max_step`, or where the derivative vanishes. Returns the
polished x. @throws std::invalid_argument unless 0 <= degree < c.size(). */
double PolishRoot(const Eigen::VectorXd& c, int degree, double x, int max_steps, double max_step);

/** Real roots, sorted, of the polynomial sum_k c[k] x^k that lie in [lo, hi] (within 1e-12,
then clamped): leading coefficients below 1e-13 max|c| are dropped, complex roots with
|Im z| <= 1e-7 max(1, |z|) count as real, and each is polished by up to 3 Newton steps.
Empty for a constant or identically zero polynomial. */
std::vector<double> RealRootsInInterval(const Eigen::VectorXd& c, double lo, double hi);

}  // namespace clutterfly::trajectory
