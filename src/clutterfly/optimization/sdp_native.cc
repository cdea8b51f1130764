#include "clutterfly/optimization/sdp_native.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

namespace clutterfly::optimization {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct DenseBlock {
  int n{0};
  Eigen::MatrixXd C;               // constant part F0
  std::vector<int> vars;           // variables touching the block
  std::vector<Eigen::MatrixXd> F;  // their (symmetric) coefficient matrices
  std::vector<int> slots;          // m*m: value index of pair (p, q), q <= p, at p*m + q
  Eigen::MatrixXd X, S, Sinv, R;   // multiplier, slack, S^-1, residual F(x) - S
  Eigen::MatrixXd dX, dS, dXa, dSa;
};

struct ScalarRow {
  double c{0.0};
  std::vector<int> vars;
  std::vector<double> f;
  std::vector<int> slots;  // m*m as for dense blocks
  double x{1.0}, s{1.0}, R{0.0};
  double dx{0.0}, ds{0.0}, dxa{0.0}, dsa{0.0};
};

/** Largest step alpha with P + alpha D psd (P positive definite); +inf if unbounded. */
template <int N>
double MaxStepT(const Eigen::MatrixXd& Pd, const Eigen::MatrixXd& Dd) {
  using Mat = Eigen::Matrix<double, N, N>;
  const int n = static_cast<int>(Pd.rows());
  const Mat P = Eigen::Map<const Mat>(Pd.data(), n, n);
  const Mat D = Eigen::Map<const Mat>(Dd.data(), n, n);
  const Eigen::LLT<Mat> llt(P);
  if (llt.info() != Eigen::Success) return 0.0;
  const Mat L = llt.matrixL();
  Mat Y = L.template triangularView<Eigen::Lower>().solve(D);
  Y = L.template triangularView<Eigen::Lower>().solve(Y.transpose()).transpose();
  Y = 0.5 * (Y + Y.transpose());
  double lmin = 0.0;
  if constexpr (N == 2 || N == 3) {
    Eigen::SelfAdjointEigenSolver<Mat> es;
    es.computeDirect(Y, Eigen::EigenvaluesOnly);
    lmin = es.eigenvalues().minCoeff();
  } else {
    lmin = Eigen::SelfAdjointEigenSolver<Mat>(Y, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
  }
  return lmin >= 0.0 ? kInf : -1.0 / lmin;
}

/** Schur contributions of a block: M_pq += tr(F_p X F_q S^-1). */
template <int N>
void AddSchurT(const DenseBlock& b, double* values) {
  using Mat = Eigen::Matrix<double, N, N>;
  const int n = b.n;
  const size_t m = b.vars.size();
  const Mat X = Eigen::Map<const Mat>(b.X.data(), n, n);
  const Mat Si = Eigen::Map<const Mat>(b.Sinv.data(), n, n);
  for (size_t q = 0; q < m; ++q) {
    const Mat G = X * Eigen::Map<const Mat>(b.F[q].data(), n, n) * Si;
    for (size_t p = q; p < m; ++p) {
      values[b.slots[p * m + q]] +=
          (Eigen::Map<const Mat>(b.F[p].data(), n, n).array() * G.array()).sum();
    }
  }
}

/** rhs_i += <F_i, sigma_mu S^-1 - X R S^-1 - [dXa dSa S^-1]>. */
template <int N>
void AddRhsT(const DenseBlock& b, double sigma_mu, bool corrector, Eigen::VectorXd* rhs) {
  using Mat = Eigen::Matrix<double, N, N>;
  const int n = b.n;
  const Mat X = Eigen::Map<const Mat>(b.X.data(), n, n);
  const Mat Si = Eigen::Map<const Mat>(b.Sinv.data(), n, n);
  Mat W = sigma_mu * Si - X * Eigen::Map<const Mat>(b.R.data(), n, n) * Si;
  if (corrector) {
    W -= Eigen::Map<const Mat>(b.dXa.data(), n, n) * Eigen::Map<const Mat>(b.dSa.data(), n, n) * Si;
  }
  for (size_t p = 0; p < b.vars.size(); ++p) {
    (*rhs)(b.vars[p]) += (Eigen::Map<const Mat>(b.F[p].data(), n, n).array() * W.array()).sum();
  }
}

/** dS = R + sum_p dx_p F_p, dX = sym(sigma_mu S^-1 - X - X dS S^-1 - [dXa dSa S^-1]). */
template <int N>
void DirectionT(DenseBlock& b, const Eigen::VectorXd& dx, double sigma_mu, bool corrector,
                double* ap, double* ad) {
  using Mat = Eigen::Matrix<double, N, N>;
  const int n = b.n;
  Mat dS = Eigen::Map<const Mat>(b.R.data(), n, n);
  for (size_t p = 0; p < b.vars.size(); ++p) {
    dS += dx(b.vars[p]) * Eigen::Map<const Mat>(b.F[p].data(), n, n);
  }
  const Mat X = Eigen::Map<const Mat>(b.X.data(), n, n);
  const Mat Si = Eigen::Map<const Mat>(b.Sinv.data(), n, n);
  Mat dX = sigma_mu * Si - X - X * dS * Si;
  if (corrector) {
    dX -= Eigen::Map<const Mat>(b.dXa.data(), n, n) * Eigen::Map<const Mat>(b.dSa.data(), n, n) * Si;
  }
  b.dS = dS;
  b.dX = 0.5 * (dX + dX.transpose());
  *ap = std::min(*ap, MaxStepT<N>(b.X, b.dX));
  *ad = std::min(*ad, MaxStepT<N>(b.S, b.dS));
}

/** S^-1 by Cholesky; false if S is not positive definite. */
template <int N>
bool InvertT(DenseBlock& b) {
  using Mat = Eigen::Matrix<double, N, N>;
  const int n = b.n;
  const Eigen::LLT<Mat> llt(Eigen::Map<const Mat>(b.S.data(), n, n));
  if (llt.info() != Eigen::Success) return false;
  b.Sinv = llt.solve(Mat::Identity(n, n));
  return true;
}

/** Calls f with N = the block size for the sizes of Gram (2, 3) and epigraph (4, 7) blocks of
cubic and quintic chains, Eigen::Dynamic otherwise. */
template <typename F>
auto BySize(int n, F&& f) {
  switch (n) {
    case 2: return f(std::integral_constant<int, 2>());
    case 3: return f(std::integral_constant<int, 3>());
    case 4: return f(std::integral_constant<int, 4>());
    case 7: return f(std::integral_constant<int, 7>());
    default: return f(std::integral_constant<int, Eigen::Dynamic>());
  }
}

double MaxStepScalar(double p, double d) { return d >= 0.0 ? kInf : -p / d; }

double Frob(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a.array() * b.array()).sum();
}

}  // namespace

void SolveReducedNative(const ReducedSdp& reduced, const SdpOptions& options, Eigen::VectorXd* x_out,
                        SdpSolution* solution) {
  const int k = reduced.num_variables;
  const int num_psd = static_cast<int>(reduced.block_sizes.size()) - (reduced.has_lp_block ? 1 : 0);
  const int num_rows = reduced.has_lp_block ? reduced.block_sizes.back() : 0;

  // ---- Data.
  std::vector<DenseBlock> blocks(static_cast<size_t>(num_psd));
  std::vector<ScalarRow> rows(static_cast<size_t>(num_rows));
  for (int b = 0; b < num_psd; ++b) {
    blocks[b].n = reduced.block_sizes[b];
    blocks[b].C = Eigen::MatrixXd::Zero(blocks[b].n, blocks[b].n);
  }
  for (const ReducedSdp::Entry& e : reduced.constant) {
    if (e.block < num_psd) {
      blocks[e.block].C(e.row, e.col) = e.value;
      blocks[e.block].C(e.col, e.row) = e.value;
    } else {
      rows[e.row].c = e.value;
    }
  }
  for (int i = 0; i < k; ++i) {
    for (const ReducedSdp::Entry& e : reduced.coefficients[i]) {
      if (e.block < num_psd) {
        DenseBlock& blk = blocks[e.block];
        if (blk.vars.empty() || blk.vars.back() != i) {
          blk.vars.push_back(i);
          blk.F.push_back(Eigen::MatrixXd::Zero(blk.n, blk.n));
        }
        blk.F.back()(e.row, e.col) = e.value;
        blk.F.back()(e.col, e.row) = e.value;
      } else {
        ScalarRow& r = rows[e.row];
        r.vars.push_back(i);
        r.f.push_back(e.value);
      }
    }
  }
  const Eigen::VectorXd& c = reduced.objective;
  int n_total = num_rows;
  for (const DenseBlock& b : blocks) n_total += b.n;

  // ---- Schur complement pattern (lower triangle) and value slots.
  using SpMat = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;
  SpMat M(k, k);
  {
    std::vector<Eigen::Triplet<double>> trip;
    for (int i = 0; i < k; ++i) trip.emplace_back(i, i, 0.0);
    auto add_pairs = [&](const std::vector<int>& vars) {
      for (size_t p = 0; p < vars.size(); ++p) {
        for (size_t q = 0; q <= p; ++q) {
          trip.emplace_back(std::max(vars[p], vars[q]), std::min(vars[p], vars[q]), 0.0);
        }
      }
    };
    for (const DenseBlock& b : blocks) add_pairs(b.vars);
    for (const ScalarRow& r : rows) add_pairs(r.vars);
    M.setFromTriplets(trip.begin(), trip.end());
    M.makeCompressed();
  }
  auto slot_of = [&](int i, int j) {
    const int row = std::max(i, j), col = std::min(i, j);
    const int* begin = M.innerIndexPtr() + M.outerIndexPtr()[col];
    const int* end = M.innerIndexPtr() + M.outerIndexPtr()[col + 1];
    return static_cast<int>(std::lower_bound(begin, end, row) - M.innerIndexPtr());
  };
  auto make_slots = [&](const std::vector<int>& vars, std::vector<int>* slots) {
    const size_t m = vars.size();
    slots->assign(m * m, -1);
    for (size_t p = 0; p < m; ++p) {
      for (size_t q = 0; q <= p; ++q) (*slots)[p * m + q] = slot_of(vars[p], vars[q]);
    }
  };
  for (DenseBlock& b : blocks) make_slots(b.vars, &b.slots);
  for (ScalarRow& r : rows) make_slots(r.vars, &r.slots);
  std::vector<int> diag_slot(static_cast<size_t>(k));
  for (int i = 0; i < k; ++i) diag_slot[i] = slot_of(i, i);

  // ---- Starting point (CSDP's choice of scales): x = 0, X = 10 alpha I, S = 10 beta I.
  double normC2 = 0.0;
  for (const DenseBlock& b : blocks) normC2 += b.C.squaredNorm();
  for (const ScalarRow& r : rows) normC2 += r.c * r.c;
  const double normC = std::sqrt(normC2);
  const double normc = c.norm();
  std::vector<double> normF2(static_cast<size_t>(k), 0.0);
  for (const DenseBlock& b : blocks) {
    for (size_t p = 0; p < b.vars.size(); ++p) normF2[b.vars[p]] += b.F[p].squaredNorm();
  }
  for (const ScalarRow& r : rows) {
    for (size_t p = 0; p < r.vars.size(); ++p) normF2[r.vars[p]] += r.f[p] * r.f[p];
  }
  double alpha = 0.0, max_norm_f = 0.0;
  for (int i = 0; i < k; ++i) {
    const double nf = std::sqrt(normF2[i]);
    max_norm_f = std::max(max_norm_f, nf);
    alpha = std::max(alpha, (1.0 + std::abs(c(i))) / (1.0 + nf));
  }
  alpha *= n_total;
  const double beta = (1.0 + std::max(normC, max_norm_f)) / std::sqrt(static_cast<double>(n_total));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(k);
  for (DenseBlock& b : blocks) {
    b.X = 10.0 * alpha * Eigen::MatrixXd::Identity(b.n, b.n);
    b.S = 10.0 * beta * Eigen::MatrixXd::Identity(b.n, b.n);
  }
  for (ScalarRow& r : rows) {
    r.x = 10.0 * alpha;
    r.s = 10.0 * beta;
  }

  auto compute_residuals = [&]() {
    for (DenseBlock& b : blocks) {
      b.R = b.C - b.S;
      for (size_t p = 0; p < b.vars.size(); ++p) b.R += x(b.vars[p]) * b.F[p];
    }
    for (ScalarRow& r : rows) {
      double v = r.c - r.s;
      for (size_t p = 0; p < r.vars.size(); ++p) v += x(r.vars[p]) * r.f[p];
      r.R = v;
    }
  };

  Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt;
  ldlt.analyzePattern(M);
  std::vector<double> unregularized(static_cast<size_t>(M.nonZeros()));

  // Diagonal scaling D = diag(M)^-1/2 (the factorization is of D M D, as CSDP scales O).
  Eigen::VectorXd dscale = Eigen::VectorXd::Ones(k);
  // Solves M d = rhs with the current factorization of D (M + reg) D and refinement steps
  // against the unregularized M.
  auto solve_schur = [&](const Eigen::VectorXd& rhs) {
    auto base_solve = [&](const Eigen::VectorXd& r) {
      return Eigen::VectorXd(dscale.cwiseProduct(ldlt.solve(dscale.cwiseProduct(r))));
    };
    Eigen::VectorXd d = base_solve(rhs);
    Eigen::Map<const Eigen::VectorXd> vals(unregularized.data(), static_cast<Eigen::Index>(unregularized.size()));
    for (int it = 0; it < 3; ++it) {
      Eigen::VectorXd md = Eigen::VectorXd::Zero(k);
      for (int col = 0; col < k; ++col) {
        for (int s = M.outerIndexPtr()[col]; s < M.outerIndexPtr()[col + 1]; ++s) {
          const int row = M.innerIndexPtr()[s];
          md(row) += vals(s) * d(col);
          if (row != col) md(col) += vals(s) * d(row);
        }
      }
      const Eigen::VectorXd res = rhs - md;
      if (res.norm() <= 1e-15 * (1.0 + rhs.norm())) break;
      d += base_solve(res);
    }
    return d;
  };

  solution->status = SdpStatus::kIterationLimit;
  solution->message = "native: iteration limit";
  int stalled = 0;
  bool ever_feasible = false;  // sticky, as CSDP: no infeasibility claim once S(x) was feasible
  double pinf = kInf, dinf = kInf, relgap = kInf;
  double pobj = 0.0, dobj = 0.0;
  int iter = 0;
  // Best iterate by CSDP's measure max(gap / tol, pinf / tol, dinf / tol).
  double best_measure = kInf;
  double progress_reference = kInf;
  int since_progress = 0;
  Eigen::VectorXd best_x = x;
  double best_pobj = 0.0, best_dobj = 0.0, best_pinf = kInf, best_dinf = kInf, best_gap = kInf;
  compute_residuals();
  for (; iter <= options.max_iterations; ++iter) {
    // ---- Measures.
    Eigen::VectorXd ax = Eigen::VectorXd::Zero(k);
    double c_dot_x0 = 0.0, xs = 0.0, normR2 = 0.0;
    bool ok = true;
    for (DenseBlock& b : blocks) {
      if (!BySize(b.n, [&](auto N) { return InvertT<decltype(N)::value>(b); })) {
        ok = false;
        break;
      }
      for (size_t p = 0; p < b.vars.size(); ++p) ax(b.vars[p]) += Frob(b.F[p], b.X);
      c_dot_x0 += Frob(b.C, b.X);
      xs += Frob(b.X, b.S);
      normR2 += b.R.squaredNorm();
    }
    if (!ok) {
      solution->status = SdpStatus::kNumericalError;
      solution->message = "native: slack lost positive definiteness";
      break;
    }
    for (const ScalarRow& r : rows) {
      for (size_t p = 0; p < r.vars.size(); ++p) ax(r.vars[p]) += r.f[p] * r.x;
      c_dot_x0 += r.c * r.x;
      xs += r.x * r.s;
      normR2 += r.R * r.R;
    }
    pobj = c.dot(x) + reduced.objective_constant;
    dobj = -c_dot_x0 + reduced.objective_constant;
    const double mu = xs / n_total;
    pinf = std::sqrt(normR2) / (1.0 + normC);
    dinf = (c - ax).norm() / (1.0 + normc);
    relgap = xs / (1.0 + std::abs(pobj) + std::abs(dobj));
    const double measure = std::max({relgap / options.relative_gap, pinf / options.feasibility_tolerance,
                                     dinf / options.feasibility_tolerance});
    if (measure < best_measure) {
      best_measure = measure;
      best_x = x;
      best_pobj = pobj;
      best_dobj = dobj;
      best_pinf = pinf;
      best_dinf = dinf;
      best_gap = relgap;
    }
    if (pinf < options.feasibility_tolerance && dinf < options.feasibility_tolerance &&
        relgap < options.relative_gap) {
      solution->status = SdpStatus::kOptimal;
      solution->message = "solved (native)";
      break;
    }
    // Certificates: X with A(X) ~ 0 and <F0, X> < 0 proves the LMI infeasible.
    if (pinf < options.feasibility_tolerance) ever_feasible = true;
    if (!ever_feasible && -c_dot_x0 > 1e8 * std::max(ax.norm(), 1e-300)) {
      solution->status = SdpStatus::kInfeasible;
      solution->message = "native: infeasible (certificate -<F0,X>/||A(X)|| > 1e8)";
      break;
    }
    if (x.size() > 0 && x.cwiseAbs().maxCoeff() > 1e12) {
      solution->status = SdpStatus::kUnbounded;
      solution->message = "native: iterates diverge (unbounded or ill-posed)";
      break;
    }
    // No progress: the measure has not fallen by 10 % in kPatience iterations (seen: one side's
    // steps blocked at 0 with the other at 1, the dual residual stuck at 5e-8 for 80 iterations
    // until the limit). The best iterate is returned below.
    constexpr int kPatience = 8;
    if (measure < 0.9 * progress_reference) {
      progress_reference = measure;
      since_progress = 0;
    } else if (++since_progress >= kPatience) {
      solution->status = SdpStatus::kNumericalError;
      solution->message = "native: no progress in " + std::to_string(kPatience) + " iterations";
      break;
    }
    if (iter == options.max_iterations) break;

    // ---- Schur complement M_ij = sum_b tr(F_i X F_j S^-1).
    double* values = M.valuePtr();
    std::fill(values, values + M.nonZeros(), 0.0);
    for (const DenseBlock& b : blocks) {
      BySize(b.n, [&](auto N) { AddSchurT<decltype(N)::value>(b, values); });
    }
    for (const ScalarRow& r : rows) {
      const size_t m = r.vars.size();
      const double w = r.x / r.s;
      for (size_t p = 0; p < m; ++p) {
        for (size_t q = 0; q <= p; ++q) values[r.slots[p * m + q]] += r.f[p] * r.f[q] * w;
      }
    }
    std::copy(values, values + M.nonZeros(), unregularized.begin());
    for (int i = 0; i < k; ++i) {
      const double d = values[diag_slot[i]];
      dscale(i) = d > 0.0 ? 1.0 / std::sqrt(d) : 1.0;
    }
    bool factored = false;
    double reg = 1e-14;
    for (int attempt = 0; attempt < 6 && !factored; ++attempt) {
      for (int col = 0; col < k; ++col) {
        for (int s = M.outerIndexPtr()[col]; s < M.outerIndexPtr()[col + 1]; ++s) {
          const int row = M.innerIndexPtr()[s];
          values[s] = unregularized[s] * dscale(row) * dscale(col) + (row == col ? reg : 0.0);
        }
      }
      ldlt.factorize(M);
      factored = ldlt.info() == Eigen::Success && (ldlt.vectorD().array() > 0.0).all();
      reg *= 100.0;
    }
    if (!factored) {
      solution->status = SdpStatus::kNumericalError;
      solution->message = "native: Schur complement factorization failed";
      break;
    }

    // ---- Predictor (sigma = 0) and corrector.
    auto direction = [&](double sigma_mu, bool corrector) {
      Eigen::VectorXd rhs = -c;
      for (const DenseBlock& b : blocks) {
        BySize(b.n, [&](auto N) { AddRhsT<decltype(N)::value>(b, sigma_mu, corrector, &rhs); });
      }
      for (const ScalarRow& r : rows) {
        double w = sigma_mu / r.s - r.x * r.R / r.s;
        if (corrector) w -= r.dxa * r.dsa / r.s;
        for (size_t p = 0; p < r.vars.size(); ++p) rhs(r.vars[p]) += r.f[p] * w;
      }
      const Eigen::VectorXd dx = solve_schur(rhs);
      double ap = kInf, ad = kInf;
      for (DenseBlock& b : blocks) {
        BySize(b.n, [&](auto N) {
          DirectionT<decltype(N)::value>(b, dx, sigma_mu, corrector, &ap, &ad);
        });
      }
      for (ScalarRow& r : rows) {
        r.ds = r.R;
        for (size_t p = 0; p < r.vars.size(); ++p) r.ds += dx(r.vars[p]) * r.f[p];
        r.dx = sigma_mu / r.s - r.x - r.x * r.ds / r.s;
        if (corrector) r.dx -= r.dxa * r.dsa / r.s;
        ap = std::min(ap, MaxStepScalar(r.x, r.dx));
        ad = std::min(ad, MaxStepScalar(r.s, r.ds));
      }
      return std::make_tuple(dx, ap, ad);
    };
    auto [dxa, apa, ada] = direction(0.0, false);
    apa = std::min(1.0, apa);
    ada = std::min(1.0, ada);
    double xs_aff = 0.0;
    for (DenseBlock& b : blocks) {
      b.dXa = b.dX;
      b.dSa = b.dS;
      xs_aff += Frob(b.X + apa * b.dX, b.S + ada * b.dS);
    }
    for (ScalarRow& r : rows) {
      r.dxa = r.dx;
      r.dsa = r.ds;
      xs_aff += (r.x + apa * r.dx) * (r.s + ada * r.ds);
    }
    const double mu_aff = std::max(0.0, xs_aff / n_total);
    const double sigma = std::clamp(std::pow(mu_aff / mu, 3.0), 0.0, 1.0);
    auto [dx, ap, ad] = direction(sigma * mu, true);
    const double tau = iter < 3 ? 0.9 : 0.97;
    ap = std::min(1.0, tau * ap);
    ad = std::min(1.0, tau * ad);
    if (ap < 1e-8 && ad < 1e-8) {
      if (++stalled >= 3) {
        solution->status = SdpStatus::kNumericalError;
        solution->message = "native: no progress (steps below 1e-8)";
        break;
      }
    } else {
      stalled = 0;
    }
    for (DenseBlock& b : blocks) {
      b.X += ap * b.dX;
      b.S += ad * b.dS;
    }
    for (ScalarRow& r : rows) {
      r.x += ap * r.dx;
      r.s += ad * r.ds;
    }
    x += ad * dx;
    compute_residuals();
  }
  if (solution->status == SdpStatus::kIterationLimit || solution->status == SdpStatus::kNumericalError) {
    // Fall back on the best iterate seen (as CSDP does).
    x = best_x;
    pobj = best_pobj;
    dobj = best_dobj;
    if (best_pinf < 1e-6 && best_dinf < 1e-6 && best_gap < 1e-6) {
      solution->status = SdpStatus::kReducedAccuracy;
      solution->message = "native: reduced accuracy (" + solution->message + ")";
    }
  }
  solution->iterations = iter;
  solution->csdp_return_code = -1;
  solution->objective = pobj;
  solution->dual_bound = dobj;
  *x_out = x;
}

}  // namespace clutterfly::optimization
