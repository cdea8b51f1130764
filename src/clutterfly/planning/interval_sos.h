#pragma once
/** @file
Nonnegativity of a univariate polynomial on [0, 1] by sums of squares (Landry et al. 2016,
eq. 13-15; the Markov-Lukacs theorem): q of degree d is >= 0 on [0, 1] if and only if

    d odd  (d = 2m+1):  q = s sigma1 + (1 - s) sigma2,       sigma1, sigma2 SOS of degree 2m,
    d even (d = 2m):    q = sigma1 + s (1 - s) sigma2,       sigma1 of degree 2m, sigma2 of 2m-2.

Each sigma is v(s)' G v(s) with a PSD Gram matrix G and v the Bernstein basis of half the
degree, and coefficients are matched in the Bernstein basis of degree d (well conditioned on
[0, 1]; the Bernstein coefficients of a face polynomial b - a.p(s) are simply b - a.P_i).
For d = 3 the two Gram matrices are 2x2 (rotated second-order cones), for d = 5 they are 3x3.

In the SDP the Gram matrices are parametrized as G = T^+ q + K lambda ("image" form): T maps
Gram entries to Bernstein coefficients, T^+ is its pseudo-inverse and K an orthonormal basis of
its null space, so each face costs d+1 - ... free parameters lambda (2 for d = 3, 6 for d = 5)
and no equality constraint. */

#include <vector>

#include <Eigen/Core>

#include "clutterfly/optimization/sdp.h"

namespace clutterfly::planning {

/** The linear algebra of the certificate for one degree (cheap to build; reuse per degree). */
class IntervalSosBasis {
 public:
  /** @throws std::invalid_argument if degree < 0 or degree > 20. */
  explicit IntervalSosBasis(int degree);

  int degree() const { return degree_; }
  /** Sizes of the Gram matrices of sigma1 and sigma2 (0: absent, only for degree 0). */
  int sigma1_size() const { return size1_; }
  int sigma2_size() const { return size2_; }

  /** One Gram unknown: entry (row, col), row <= col, of sigma1 (block 0) or sigma2 (block 1). */
  struct GramEntry {
    int block;
    int row;
    int col;
  };
  const std::vector<GramEntry>& entries() const { return entries_; }
  int num_entries() const { return static_cast<int>(entries_.size()); }
  /** Number of free parameters lambda per certificate (null-space dimension of T). */
  int num_free_parameters() const { return static_cast<int>(null_space_.cols()); }

  /** T: (d+1) x num_entries(); Bernstein coefficients = T * g, with g the upper-triangle Gram
  entries (an off-diagonal entry counts for both of its positions). */
  const Eigen::MatrixXd& coefficient_map() const { return coefficient_map_; }
  /** T^+ (num_entries() x (d+1)). */
  const Eigen::MatrixXd& particular_map() const { return particular_map_; }
  /** Orthonormal null-space basis K of T (num_entries() x num_free_parameters()). */
  const Eigen::MatrixXd& null_space() const { return null_space_; }

  /** Bernstein coefficients of s sigma1 + (1-s) sigma2 (odd d) or sigma1 + s(1-s) sigma2 (even d)
  for given Gram matrices. @throws std::invalid_argument on size mismatch. */
  Eigen::VectorXd Coefficients(const Eigen::MatrixXd& gram1, const Eigen::MatrixXd& gram2) const;

 private:
  int degree_;
  int size1_{0};
  int size2_{0};
  std::vector<GramEntry> entries_;
  Eigen::MatrixXd coefficient_map_;
  Eigen::MatrixXd particular_map_;
  Eigen::MatrixXd null_space_;
};

/** Where AddIntervalNonnegativity() put things. A block index of -1 means that sigma was
handled without a PSD block: absent (degree 0) or 1x1 (then it is a scalar inequality, index in
sigma1_inequality / sigma2_inequality). */
struct IntervalSosHandle {
  int sigma1_block{-1};
  int sigma2_block{-1};
  int sigma1_inequality{-1};
  int sigma2_inequality{-1};
  /** First of basis.num_free_parameters() consecutive variables lambda. */
  int first_free_parameter{-1};
};

/** Adds to `problem` the constraint that the polynomial with Bernstein coefficients
`bernstein` (size degree+1, affine in the problem's variables) is >= 0 on [0, 1], through the
certificate of the file comment (new variables lambda, one or two Gram blocks).
@throws std::invalid_argument if bernstein.size() != basis.degree() + 1. */
IntervalSosHandle AddIntervalNonnegativity(optimization::SdpProblem* problem, const IntervalSosBasis& basis,
                                           const std::vector<optimization::AffineExpr>& bernstein);

/** The Gram matrices of a handle at a solution y of the problem. */
void GramMatrices(const optimization::SdpProblem& problem, const IntervalSosHandle& handle,
                  const optimization::SdpSolution& solution, Eigen::MatrixXd* gram1, Eigen::MatrixXd* gram2);

/** Result of SosMinimumOnUnitInterval(). */
struct SosMinimumResult {
  optimization::SdpStatus status{optimization::SdpStatus::kNumericalError};
  /** Largest gamma such that q - gamma has the certificate (the minimum of q on [0, 1]). */
  double value{0.0};
  Eigen::MatrixXd gram1;
  Eigen::MatrixXd gram2;
};

/** Largest gamma such that q - gamma is certified nonnegative on [0, 1] by the SOS condition,
solved by CSDP. By the Markov-Lukacs theorem it equals the exact minimum (up to the solver's
tolerance) of trajectory::ExactMinimumOnUnitInterval(). @throws std::invalid_argument if
bernstein is empty or not finite. */
SosMinimumResult SosMinimumOnUnitInterval(const Eigen::VectorXd& bernstein,
                                          const optimization::SdpOptions& options = {});

}  // namespace clutterfly::planning
