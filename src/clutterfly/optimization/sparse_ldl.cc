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
  Eigen::AMDOrdering<int> ordering;
  ordering(K, amd);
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
  work_.assign(n, 0.0);
}

int QuasiDefiniteLdl::Factorize(const Eigen::SparseMatrix<double, Eigen::ColMajor, int>& K,
                                const Eigen::VectorXi& signs, double epsilon, double delta) {
  if (n_ < 0) throw std::invalid_argument("QuasiDefiniteLdl::Factorize: call Analyze() first");
  if (K.rows() != n_ || K.cols() != n_ || signs.size() != n_) {
    throw std::invalid_argument("QuasiDefiniteLdl::Factorize: expected a " +
                                std::to_string(n_) + "x" + std::to_string(n_) +
                                " matrix and as many signs");
  }
  const int n = n_;
  const int* Ap = K.outerIndexPtr();
  const int* Ai = K.innerIndexPtr();
  const double* Ax = K.valuePtr();
  int replaced = 0;
  for (int k = 0; k < n; ++k) {
    y_[k] = 0.0;
    int top = n;
    flag_[k] = k;
    lnz_[k] = 0;
    const int kk = perm_[k];
    double diag = 0.0;
    for (int p = Ap[kk]; p < Ap[kk + 1]; ++p) {
      int i = inverse_[Ai[p]];
      if (i == k) diag = Ax[p];
      if (i <= k) {
        y_[i] += Ax[p];
        int len = 0;
        for (; flag_[i] != k; i = parent_[i]) {
          pattern_[len++] = i;
          flag_[i] = k;
        }
        while (len > 0) pattern_[--top] = pattern_[--len];
      }
    }
    double dk = y_[k];
    y_[k] = 0.0;
    for (; top < n; ++top) {
      const int i = pattern_[top];
      const double yi = y_[i];
      y_[i] = 0.0;
      const int p2 = lp_[i] + lnz_[i];
      for (int p = lp_[i]; p < p2; ++p) y_[li_[p]] -= lx_[p] * yi;
      const double lki = yi / d_[i];
      dk -= lki * yi;
      li_[p2] = k;
      lx_[p2] = lki;
      ++lnz_[i];
    }
    if (!std::isfinite(dk)) return -1;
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
  for (int k = 0; k < n; ++k) x[k] = b[perm_[k]];
  for (int j = 0; j < n; ++j) {
    const double xj = x[j];
    for (int p = lp_[j]; p < lp_[j + 1]; ++p) x[li_[p]] -= lx_[p] * xj;
  }
  for (int j = 0; j < n; ++j) x[j] /= d_[j];
  for (int j = n - 1; j >= 0; --j) {
    double xj = x[j];
    for (int p = lp_[j]; p < lp_[j + 1]; ++p) xj -= lx_[p] * x[li_[p]];
    x[j] = xj;
  }
  for (int k = 0; k < n; ++k) b[perm_[k]] = x[k];
}

}  // namespace clutterfly::optimization
