#pragma once
/** @file
Sparse LDL' factorization of symmetric quasi-definite matrices (the KKT matrices of interior
point methods) with dynamic regularization: a pivot whose sign disagrees with the expected one,
or that is too small, is replaced by a small number of the expected sign, so the factorization
never breaks down; iterative refinement then removes the perturbation. The algorithm is the
up-looking factorization of T. Davis ("Algorithm 849: a concise sparse Cholesky factorization
package", ACM TOMS 2005), with an AMD fill-reducing ordering (Eigen's implementation).

The structural work is done once per pattern: Analyze() computes the ordering, the elimination
tree and, for every row of L, the columns it touches in the order the numeric factorization
visits them (the up-looking algorithm walks the elimination tree for this on every row); an
interior-point method factorizes one pattern some twenty times per solve, so Factorize() only
does the arithmetic, in exactly the order of the tree walk (the results are the same, bit for
bit). Solve() also takes two right-hand sides at once, loading the factor once for both. */

#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace clutterfly::optimization {

class QuasiDefiniteLdl {
 public:
  /** Symbolic analysis of the pattern of K (square, both triangles stored, column-major and
  compressed). Must precede Factorize(); later matrices must have this exact pattern. With
  `signs` (the expected pivot signs, as for Factorize()), every positive row is eliminated
  before every negative one (each group in AMD order): then the factorization is two
  Cholesky-like sweeps, free of the cancellation that eliminating a tiny negative pivot first
  causes, at the price of some fill.
  @throws std::invalid_argument if K is not square or signs has the wrong size. */
  void Analyze(const Eigen::SparseMatrix<double, Eigen::ColMajor, int>& K,
               const Eigen::VectorXi& signs = Eigen::VectorXi());

  /** Numeric factorization P K P' = L D L'. `signs[i]` (+1 or -1) is the expected sign of the
  pivot of row i of K; a pivot d with signs[i] * d < epsilon * m is replaced by
  signs[i] * max(delta * m, |d|), where m = max(1, |K_ii|) (thresholds relative to the row's own
  scale, so that rows with huge barrier terms are not perturbed by relatively tiny pivots).
  Returns the number of replaced pivots, or -1 if a pivot is not finite.
  @throws std::invalid_argument if Analyze() was not called, sizes differ or K (which must be
  compressed) does not have the analyzed number of nonzeros per column. */
  int Factorize(const Eigen::SparseMatrix<double, Eigen::ColMajor, int>& K,
                const Eigen::VectorXi& signs, double epsilon, double delta);

  /** Solves (the regularized) K x = b in place. */
  void Solve(Eigen::VectorXd& b) const;
  /** Solves K x = a and K x = b in place, in one pass over the factor; the results equal those
  of Solve(a) and Solve(b), bit for bit. */
  void Solve(Eigen::VectorXd& a, Eigen::VectorXd& b) const;

  int size() const { return n_; }
  /** Nonzeros of L (strictly below the diagonal). */
  int factor_nonzeros() const { return lp_.empty() ? 0 : lp_.back(); }

 private:
  int n_{-1};
  std::vector<int> perm_;      // perm_[new] = old
  std::vector<int> inverse_;   // inverse_[old] = new
  std::vector<int> parent_;
  std::vector<int> lp_;
  std::vector<int> li_;
  std::vector<double> lx_;
  std::vector<double> d_;
  // The analyzed pattern: nonzeros and column pointers of K, and per row k of L the entries of
  // K scattered (positions, permuted rows), the diagonal's position (-1: none) and the
  // columns of L the row updates with the slots its entries take.
  int nnz_{0};
  std::vector<int> outer_;
  std::vector<int> scatter_ptr_, scatter_pos_, scatter_row_, diag_pos_;
  std::vector<int> row_ptr_, row_col_, row_slot_;
  // Work arrays.
  std::vector<int> lnz_, flag_, pattern_;
  std::vector<double> y_;
  mutable std::vector<double> work_;
};

}  // namespace clutterfly::optimization
