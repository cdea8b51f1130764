#include "clutterfly/optimization/sparse_ldl.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/OrderingMethods>

namespace clutterfly::optimization {

void QuasiDefiniteLdl::Analyze(const Eigen::SparseMatrix<double, Eigen::ColMajor, int>& K,
                               const Eigen::VectorXi& signs) {
  if (K.rows() != K.cols()) {
    throw std::invalid_argument("QuasiDefiniteLdl::Analyze: the matrix is " +
                                std::to_string(K.rows()) + "x" + std::to_string(K.cols()) +
                                "; expected a square matrix");
  }
  n_ = static_cast<int>(K.rows());
  const int n = n_;
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> amd;
  // AMD orders the pattern of K + K'. That is K's own when its pattern is symmetric (as the
  // interior point's KKT matrices are: both triangles stored), and then a copy of K (AMD
  // overwrites its input) gives the same ordering as Eigen's AMDOrdering, which forms K' + K
  // first (a transpose and a sparse sum per analysis).
  const int* Kp = K.outerIndexPtr();
  const int* Ki = K.innerIndexPtr();
  // Symmetric pattern, columns sorted: the entries (i, k) met column by column, k rising, are
  // exactly column i's entries in order (next[i] walks column i).
  bool symmetric = K.isCompressed();
  if (symmetric) {
    std::vector<int> next(Kp, Kp + n);
    for (int k = 0; k < n && symmetric; ++k) {
      for (int p = Kp[k]; p < Kp[k + 1]; ++p) {
        const int i = Ki[p];
        if (next[i] >= Kp[i + 1] || Ki[next[i]] != k) {
          symmetric = false;
          break;
        }
        ++next[i];
      }
    }
    for (int i = 0; i < n && symmetric; ++i) symmetric = next[i] == Kp[i + 1];
  }
  if (symmetric) {
    Eigen::SparseMatrix<double, Eigen::ColMajor, int> pattern = K;
    Eigen::internal::minimum_degree_ordering(pattern, amd);
  } else {
    Eigen::AMDOrdering<int> ordering;
    ordering(K, amd);
  }
  perm_.assign(amd.indices().data(), amd.indices().data() + n);
  if (signs.size() > 0) {
    if (signs.size() != n) {
      throw std::invalid_argument("QuasiDefiniteLdl::Analyze: " + std::to_string(signs.size()) +
                                  " signs for a " + std::to_string(n) + "x" + std::to_string(n) +
                                  " matrix");
    }
    // Positive rows first, each group in AMD order.
    std::stable_partition(perm_.begin(), perm_.end(), [&](int old) { return signs[old] >= 0; });
  }
  inverse_.assign(n, 0);
  for (int k = 0; k < n; ++k) inverse_[perm_[k]] = k;

  // Elimination tree and column counts of L (Davis, ldl_symbolic), on the permuted pattern's
  // upper triangle, read through the permutation.
  parent_.assign(n, -1);
  lnz_.assign(n, 0);
  flag_.assign(n, 0);
  const int* Ap = K.outerIndexPtr();
  const int* Ai = K.innerIndexPtr();
  for (int k = 0; k < n; ++k) {
    parent_[k] = -1;
    flag_[k] = k;
    const int kk = perm_[k];
    for (int p = Ap[kk]; p < Ap[kk + 1]; ++p) {
      int i = inverse_[Ai[p]];
      if (i < k) {
        for (; flag_[i] != k; i = parent_[i]) {
          if (parent_[i] == -1) parent_[i] = k;
          ++lnz_[i];
          flag_[i] = k;
        }
      }
    }
  }
  lp_.assign(n + 1, 0);
  for (int k = 0; k < n; ++k) lp_[k + 1] = lp_[k] + lnz_[k];
  li_.assign(lp_[n], 0);
  lx_.assign(lp_[n], 0.0);
  d_.assign(n, 0.0);
  y_.assign(n, 0.0);
  pattern_.assign(n, 0);
  work_.assign(2 * n, 0.0);

  // The structural half of the up-looking factorization, done once: for row k, the entries of
  // column perm_[k] of K on or above the diagonal (scatter_pos_ / scatter_row_) and the
  // nonzeros of row k of L in the topological order in which the numeric factorization visits
  // them (row_col_), with the slot each takes in its column (row_slot_). Factorize() then runs
  // the same arithmetic in the same order without walking the elimination tree.
  nnz_ = static_cast<int>(K.nonZeros());
  outer_.assign(Ap, Ap + n + 1);
  scatter_ptr_.assign(n + 1, 0);
  scatter_pos_.clear();
  scatter_row_.clear();
  diag_pos_.assign(n, -1);
  row_ptr_.assign(n + 1, 0);
  row_col_.assign(lp_[n], 0);
  row_slot_.assign(lp_[n], 0);
  std::fill(lnz_.begin(), lnz_.end(), 0);
  std::fill(flag_.begin(), flag_.end(), -1);
  int entry = 0;
  for (int k = 0; k < n; ++k) {
    int top = n;
    flag_[k] = k;
    const int kk = perm_[k];
    for (int p = Ap[kk]; p < Ap[kk + 1]; ++p) {
      int i = inverse_[Ai[p]];
      if (i == k) diag_pos_[k] = p;
      if (i <= k) {
        scatter_pos_.push_back(p);
        scatter_row_.push_back(i);
        int len = 0;
        for (; flag_[i] != k; i = parent_[i]) {
          pattern_[len++] = i;
          flag_[i] = k;
        }
        while (len > 0) pattern_[--top] = pattern_[--len];
      }
    }
    scatter_ptr_[k + 1] = static_cast<int>(scatter_pos_.size());
    for (; top < n; ++top) {
      const int i = pattern_[top];
      const int slot = lp_[i] + lnz_[i];
      li_[slot] = k;
      row_col_[entry] = i;
      row_slot_[entry] = slot;
      ++entry;
      ++lnz_[i];
    }
    row_ptr_[k + 1] = entry;
  }
}

int QuasiDefiniteLdl::Factorize(const Eigen::SparseMatrix<double, Eigen::ColMajor, int>& K,
                                const Eigen::VectorXi& signs, double epsilon, double delta) {
  if (n_ < 0) throw std::invalid_argument("QuasiDefiniteLdl::Factorize: call Analyze() first");
  if (K.rows() != n_ || K.cols() != n_ || signs.size() != n_) {
    throw std::invalid_argument("QuasiDefiniteLdl::Factorize: expected a " +
                                std::to_string(n_) + "x" + std::to_string(n_) +
                                " matrix and as many signs");
  }
  if (K.nonZeros() != nnz_ || !K.isCompressed() ||
      !std::equal(outer_.begin(), outer_.end(), K.outerIndexPtr())) {
    throw std::invalid_argument(
        "QuasiDefiniteLdl::Factorize: the matrix does not have the analyzed pattern (" +
        std::to_string(K.nonZeros()) + " nonzeros; analyzed " + std::to_string(nnz_) + ")");
  }
  const int n = n_;
  const double* Ax = K.valuePtr();
  double* y = y_.data();
  const int* li = li_.data();
  double* lx = lx_.data();
  int replaced = 0;
  for (int k = 0; k < n; ++k) {
    for (int e = scatter_ptr_[k]; e < scatter_ptr_[k + 1]; ++e) {
      y[scatter_row_[e]] += Ax[scatter_pos_[e]];
    }
    const double diag = diag_pos_[k] >= 0 ? Ax[diag_pos_[k]] : 0.0;
    double dk = y[k];
    y[k] = 0.0;
    for (int e = row_ptr_[k]; e < row_ptr_[k + 1]; ++e) {
      const int i = row_col_[e];
      const double yi = y[i];
      y[i] = 0.0;
      const int p2 = row_slot_[e];
      for (int p = lp_[i]; p < p2; ++p) y[li[p]] -= lx[p] * yi;
      const double lki = yi / d_[i];
      dk -= lki * yi;
      lx[p2] = lki;
    }
    if (!std::isfinite(dk)) return -1;  // (every row leaves y_ zero)
    const int kk = perm_[k];
    const double sign = signs[kk] >= 0 ? 1.0 : -1.0;
    const double scale = std::max(1.0, std::abs(diag));
    if (sign * dk < epsilon * scale) {
      // A pivot of the wrong sign is rounding garbage; keeping its magnitude (not replacing it
      // by a tiny number) avoids the blow-up of every later pivot that depends on it.
      dk = sign * std::max(delta * scale, std::abs(dk));
      ++replaced;
    }
    d_[k] = dk;
  }
  return replaced;
}

void QuasiDefiniteLdl::Solve(Eigen::VectorXd& b) const {
  const int n = n_;
  double* x = work_.data();
  const int* perm = perm_.data();
  const int* lp = lp_.data();
  const int* li = li_.data();
  const double* lx = lx_.data();
  for (int k = 0; k < n; ++k) x[k] = b[perm[k]];
  for (int j = 0; j < n; ++j) {
    const double xj = x[j];
    for (int p = lp[j]; p < lp[j + 1]; ++p) x[li[p]] -= lx[p] * xj;
  }
  // D \ x and L' \ x in one backward sweep: x[j] is final once every later entry is.
  for (int j = n - 1; j >= 0; --j) {
    double xj = x[j] / d_[j];
    for (int p = lp[j]; p < lp[j + 1]; ++p) xj -= lx[p] * x[li[p]];
    x[j] = xj;
  }
  for (int k = 0; k < n; ++k) b[perm[k]] = x[k];
}

void QuasiDefiniteLdl::Solve(Eigen::VectorXd& a, Eigen::VectorXd& b) const {
  const int n = n_;
  // The two right-hand sides interleaved, so that each entry of L is loaded once for both.
  double* x = work_.data();
  const int* perm = perm_.data();
  const int* lp = lp_.data();
  const int* li = li_.data();
  const double* lx = lx_.data();
  for (int k = 0; k < n; ++k) {
    x[2 * k] = a[perm[k]];
    x[2 * k + 1] = b[perm[k]];
  }
  for (int j = 0; j < n; ++j) {
    const double xa = x[2 * j], xb = x[2 * j + 1];
    for (int p = lp[j]; p < lp[j + 1]; ++p) {
      const double l = lx[p];
      const int i = 2 * li[p];
      x[i] -= l * xa;
      x[i + 1] -= l * xb;
    }
  }
  for (int j = n - 1; j >= 0; --j) {
    double xa = x[2 * j] / d_[j], xb = x[2 * j + 1] / d_[j];
    for (int p = lp[j]; p < lp[j + 1]; ++p) {
      const double l = lx[p];
      const int i = 2 * li[p];
      xa -= l * x[i];
      xb -= l * x[i + 1];
    }
    x[2 * j] = xa;
    x[2 * j + 1] = xb;
  }
  for (int k = 0; k < n; ++k) {
    a[perm[k]] = x[2 * k];
    b[perm[k]] = x[2 * k + 1];
  }
}

}  // namespace clutterfly::optimization
