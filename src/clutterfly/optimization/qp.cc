#include "clutterfly/optimization/qp.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>

namespace clutterfly::optimization {

std::string ToString(QpStatus status) {
  switch (status) {
    case QpStatus::kOptimal:
      return "optimal";
    case QpStatus::kPrimalInfeasible:
      return "primal infeasible";
    case QpStatus::kDualInfeasible:
      return "dual infeasible";
    case QpStatus::kMaxIterations:
      return "max iterations";
    case QpStatus::kNumericalError:
      return "numerical error";
  }
  return "unknown";
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using Vec = Eigen::VectorXd;

double InfNorm(const Vec& v) { return v.size() == 0 ? 0.0 : v.cwiseAbs().maxCoeff(); }

std::string Str(long v) { return std::to_string(v); }

void RequireFinite(const SparseMatrix& M, const std::string& name) {
  for (int k = 0; k < M.outerSize(); ++k) {
    for (SparseMatrix::InnerIterator it(M, k); it; ++it) {
      if (!std::isfinite(it.value())) {
        throw std::invalid_argument("QpProblem." + name + " has a non-finite entry at (" +
                                    Str(it.row()) + ", " + Str(it.col()) + ")");
      }
    }
  }
}

void RequireFinite(const Vec& v, const std::string& name) {
  for (int i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      throw std::invalid_argument("QpProblem." + name + "(" + Str(i) + ") is " +
                                  std::to_string(v[i]) + "; expected a finite number");
    }
  }
}

void Validate(const QpProblem& p, const QpOptions& o, const QpWarmStart& w) {
  const long n = p.q.size();
  auto shape = [](const SparseMatrix& M) {
    return Str(M.rows()) + "x" + Str(M.cols());
  };
  if (p.P.rows() != n || p.P.cols() != n) {
    throw std::invalid_argument("QpProblem.P is " + shape(p.P) + "; expected " + Str(n) + "x" +
                                Str(n) + " (the size of q)");
  }
  const bool has_a = p.A.rows() > 0 || p.b.size() > 0;
  if (has_a && p.A.cols() != n) {
    throw std::invalid_argument("QpProblem.A has " + Str(p.A.cols()) + " columns; expected " +
                                Str(n) + " (the size of q)");
  }
  if (p.A.rows() != p.b.size()) {
    throw std::invalid_argument("QpProblem.b has " + Str(p.b.size()) + " entries; expected " +
                                Str(p.A.rows()) + " (the rows of A)");
  }
  const bool has_g = p.G.rows() > 0 || p.l.size() > 0 || p.u.size() > 0;
  if (has_g && p.G.cols() != n) {
    throw std::invalid_argument("QpProblem.G has " + Str(p.G.cols()) + " columns; expected " +
                                Str(n) + " (the size of q)");
  }
  if (p.l.size() != p.G.rows()) {
    throw std::invalid_argument("QpProblem.l has " + Str(p.l.size()) + " entries; expected " +
                                Str(p.G.rows()) + " (the rows of G)");
  }
  if (p.u.size() != p.G.rows()) {
    throw std::invalid_argument("QpProblem.u has " + Str(p.u.size()) + " entries; expected " +
                                Str(p.G.rows()) + " (the rows of G)");
  }
  RequireFinite(p.P, "P");
  RequireFinite(p.A, "A");
  RequireFinite(p.G, "G");
  RequireFinite(p.q, "q");
  RequireFinite(p.b, "b");
  for (int i = 0; i < p.l.size(); ++i) {
    if (std::isnan(p.l[i]) || p.l[i] == kInf) {
      throw std::invalid_argument("QpProblem.l(" + Str(i) + ") is " + std::to_string(p.l[i]) +
                                  "; expected a finite number or -infinity");
    }
    if (std::isnan(p.u[i]) || p.u[i] == -kInf) {
      throw std::invalid_argument("QpProblem.u(" + Str(i) + ") is " + std::to_string(p.u[i]) +
                                  "; expected a finite number or +infinity");
    }
    if (p.l[i] > p.u[i]) {
      throw std::invalid_argument("QpProblem row " + Str(i) + " has l = " +
                                  std::to_string(p.l[i]) + " > u = " + std::to_string(p.u[i]) +
                                  "; expected l <= u");
    }
  }
  {
    const SparseMatrix Pt = p.P.transpose();
    const SparseMatrix diff = p.P - Pt;
    double scale = 0.0;
    for (int k = 0; k < p.P.outerSize(); ++k) {
      for (SparseMatrix::InnerIterator it(p.P, k); it; ++it) {
        scale = std::max(scale, std::abs(it.value()));
      }
    }
    for (int k = 0; k < diff.outerSize(); ++k) {
      for (SparseMatrix::InnerIterator it(diff, k); it; ++it) {
        if (std::abs(it.value()) > 1e-12 * std::max(1.0, scale)) {
          throw std::invalid_argument("QpProblem.P is not symmetric: P(" + Str(it.row()) + ", " +
                                      Str(it.col()) + ") - P(" + Str(it.col()) + ", " +
                                      Str(it.row()) + ") = " + std::to_string(it.value()) +
                                      "; store both triangles");
        }
      }
    }
  }
  if (o.max_iterations < 1) {
    throw std::invalid_argument("QpOptions.max_iterations is " + Str(o.max_iterations) +
                                "; expected >= 1");
  }
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("QpOptions.") + name + " is " +
                                  std::to_string(v) + "; expected a positive finite number");
    }
  };
  positive(o.feasibility_tolerance, "feasibility_tolerance");
  positive(o.gap_tolerance, "gap_tolerance");
  positive(o.infeasibility_tolerance, "infeasibility_tolerance");
  positive(o.regularization, "regularization");
  if (o.equilibration_iterations < 0) {
    throw std::invalid_argument("QpOptions.equilibration_iterations is " +
                                Str(o.equilibration_iterations) + "; expected >= 0");
  }
  if (o.refinement_steps < 0) {
    throw std::invalid_argument("QpOptions.refinement_steps is " + Str(o.refinement_steps) +
                                "; expected >= 0");
  }
  if (!(o.step_fraction > 0.0 && o.step_fraction < 1.0)) {
    throw std::invalid_argument("QpOptions.step_fraction is " + std::to_string(o.step_fraction) +
                                "; expected a number in (0, 1)");
  }
  auto warm = [](const Vec& v, long expected, const char* name) {
    if (v.size() != 0 && v.size() != expected) {
      throw std::invalid_argument(std::string("QpWarmStart.") + name + " has " + Str(v.size()) +
                                  " entries; expected " + Str(expected) + " or none");
    }
    for (int i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i])) {
        throw std::invalid_argument(std::string("QpWarmStart.") + name + "(" + Str(i) +
                                    ") is not finite");
      }
    }
  };
  warm(w.x, n, "x");
  warm(w.y, p.A.rows(), "y");
  warm(w.z, p.G.rows(), "z");
}

/** The problem in the solver's internal form, scaled:
  min 1/2 x'Px + q'x  s.t.  Ae x = be,  Gi x + s = h,  s >= 0.
Unscaled quantities: x_o = dx .* x, rows of Ae are ee .* rows of the original, rows of Gi are
ei .* rows of the original, and the objective is c times the original. */
struct StandardForm {
  int n{0};
  int me{0};
  int mi{0};
  SparseMatrix P;
  Vec q;
  SparseMatrix Ae;
  Vec be;
  SparseMatrix Gi;
  Vec h;
  Vec dx;
  Vec ee;
  Vec ei;
  double c{1.0};
  /** Internal equality rows past the rows of A come from rows of G with l == u. */
  std::vector<int> eq_from_g;
  /** Source row of G and sign (+1: upper bound row, -1: lower bound row). */
  std::vector<int> in_row;
  std::vector<double> in_sign;
};

StandardForm Convert(const QpProblem& p) {
  StandardForm f;
  f.n = p.num_variables();
  const int ma = static_cast<int>(p.A.rows());
  const int mg = static_cast<int>(p.G.rows());
  std::vector<int> g_eq;
  for (int i = 0; i < mg; ++i) {
    if (p.l[i] == p.u[i]) {
      g_eq.push_back(i);
      continue;
    }
    if (std::isfinite(p.u[i])) {
      f.in_row.push_back(i);
      f.in_sign.push_back(1.0);
    }
    if (std::isfinite(p.l[i])) {
      f.in_row.push_back(i);
      f.in_sign.push_back(-1.0);
    }
  }
  f.eq_from_g = g_eq;
  f.me = ma + static_cast<int>(g_eq.size());
  f.mi = static_cast<int>(f.in_row.size());

  // Row positions of each G row in the internal matrices.
  std::vector<int> eq_pos(mg, -1);
  for (size_t k = 0; k < g_eq.size(); ++k) eq_pos[g_eq[k]] = ma + static_cast<int>(k);
  std::vector<int> up_pos(mg, -1), lo_pos(mg, -1);
  for (int k = 0; k < f.mi; ++k) {
    (f.in_sign[k] > 0 ? up_pos : lo_pos)[f.in_row[k]] = k;
  }

  std::vector<Eigen::Triplet<double>> te, ti;
  te.reserve(p.A.nonZeros() + p.G.nonZeros());
  ti.reserve(2 * p.G.nonZeros());
  for (int k = 0; k < p.A.outerSize(); ++k) {
    for (SparseMatrix::InnerIterator it(p.A, k); it; ++it) {
      te.emplace_back(it.row(), it.col(), it.value());
    }
  }
  for (int k = 0; k < p.G.outerSize(); ++k) {
    for (SparseMatrix::InnerIterator it(p.G, k); it; ++it) {
      const int r = static_cast<int>(it.row());
      if (eq_pos[r] >= 0) te.emplace_back(eq_pos[r], it.col(), it.value());
      if (up_pos[r] >= 0) ti.emplace_back(up_pos[r], it.col(), it.value());
      if (lo_pos[r] >= 0) ti.emplace_back(lo_pos[r], it.col(), -it.value());
    }
  }
  f.Ae.resize(f.me, f.n);
  f.Ae.setFromTriplets(te.begin(), te.end());
  f.Gi.resize(f.mi, f.n);
  f.Gi.setFromTriplets(ti.begin(), ti.end());
  f.be.resize(f.me);
  for (int i = 0; i < ma; ++i) f.be[i] = p.b[i];
  for (size_t k = 0; k < g_eq.size(); ++k) f.be[ma + k] = p.u[g_eq[k]];
  f.h.resize(f.mi);
  for (int k = 0; k < f.mi; ++k) {
    f.h[k] = f.in_sign[k] > 0 ? p.u[f.in_row[k]] : -p.l[f.in_row[k]];
  }
  f.P = p.P;
  f.P.makeCompressed();
  f.Ae.makeCompressed();
  f.Gi.makeCompressed();
  f.q = p.q;
  f.dx = Vec::Ones(f.n);
  f.ee = Vec::Ones(f.me);
  f.ei = Vec::Ones(f.mi);
  return f;
}

/** Ruiz equilibration of [P Ae' Gi'; Ae 0 0; Gi 0 0], then a cost scaling. */
void Equilibrate(StandardForm& f, int iterations) {
  static constexpr double kMinScale = 1e-4;
  static constexpr double kMaxScale = 1e4;
  auto clamp_inv_sqrt = [](double norm) {
    if (!(norm > 1e-12)) return 1.0;
    return std::clamp(1.0 / std::sqrt(norm), kMinScale, kMaxScale);
  };
  Vec col(f.n), re(f.me), ri(f.mi);
  for (int it = 0; it < iterations; ++it) {
    col.setZero();
    re.setZero();
    ri.setZero();
    for (int k = 0; k < f.n; ++k) {
      for (SparseMatrix::InnerIterator e(f.P, k); e; ++e) {
        col[k] = std::max(col[k], std::abs(e.value()));
      }
      for (SparseMatrix::InnerIterator e(f.Ae, k); e; ++e) {
        col[k] = std::max(col[k], std::abs(e.value()));
        re[e.row()] = std::max(re[e.row()], std::abs(e.value()));
      }
      for (SparseMatrix::InnerIterator e(f.Gi, k); e; ++e) {
        col[k] = std::max(col[k], std::abs(e.value()));
        ri[e.row()] = std::max(ri[e.row()], std::abs(e.value()));
      }
    }
    for (int k = 0; k < f.n; ++k) col[k] = clamp_inv_sqrt(col[k]);
    for (int k = 0; k < f.me; ++k) re[k] = clamp_inv_sqrt(re[k]);
    for (int k = 0; k < f.mi; ++k) ri[k] = clamp_inv_sqrt(ri[k]);
    for (int k = 0; k < f.n; ++k) {
      for (SparseMatrix::InnerIterator e(f.P, k); e; ++e) e.valueRef() *= col[e.row()] * col[k];
      for (SparseMatrix::InnerIterator e(f.Ae, k); e; ++e) e.valueRef() *= re[e.row()] * col[k];
      for (SparseMatrix::InnerIterator e(f.Gi, k); e; ++e) e.valueRef() *= ri[e.row()] * col[k];
    }
    f.dx.array() *= col.array();
    f.ee.array() *= re.array();
    f.ei.array() *= ri.array();
  }
  f.q.array() *= f.dx.array();
  f.be.array() *= f.ee.array();
  f.h.array() *= f.ei.array();
  // Cost scaling: bring the typical column of P and the entries of q to about one.
  double pnorm = 0.0;
  if (f.n > 0) {
    for (int k = 0; k < f.n; ++k) {
      double m = 0.0;
      for (SparseMatrix::InnerIterator e(f.P, k); e; ++e) m = std::max(m, std::abs(e.value()));
      pnorm += m;
    }
    pnorm /= f.n;
  }
  const double scale = std::max(pnorm, InfNorm(f.q));
  f.c = scale > 1e-12 ? std::clamp(1.0 / scale, kMinScale, kMaxScale) : 1.0;
  f.P *= f.c;
  f.q *= f.c;
}

/** The reduced KKT system [P + Gi' D Gi + r I, Ae'; Ae, -r I] with a fixed sparsity pattern:
assembled from precomputed contributions, factorized by LDL' (quasi-definite, so any symmetric
ordering is stable enough; AMD limits fill), solved with iterative refinement against the
unregularized matrix. */
class ReducedKkt {
 public:
  explicit ReducedKkt(const StandardForm& f) : f_(f) {
    const int dim = f.n + f.me;
    std::vector<Eigen::Triplet<double>> pattern;
    pattern.reserve(dim + f.P.nonZeros() + f.Ae.nonZeros() + 4 * f.Gi.nonZeros());
    for (int i = 0; i < dim; ++i) pattern.emplace_back(i, i, 0.0);
    for (int k = 0; k < f.n; ++k) {
      for (SparseMatrix::InnerIterator e(f.P, k); e; ++e) {
        if (e.row() < k) pattern.emplace_back(e.row(), k, 0.0);
      }
      for (SparseMatrix::InnerIterator e(f.Ae, k); e; ++e) {
        pattern.emplace_back(k, f.n + e.row(), 0.0);
      }
    }
    gi_rows_ = Eigen::SparseMatrix<double, Eigen::RowMajor, int>(f.Gi);
    for (int r = 0; r < f.mi; ++r) {
      const int begin = gi_rows_.outerIndexPtr()[r];
      const int end = gi_rows_.outerIndexPtr()[r + 1];
      for (int a = begin; a < end; ++a) {
        for (int b = a + 1; b < end; ++b) {
          const int ca = gi_rows_.innerIndexPtr()[a];
          const int cb = gi_rows_.innerIndexPtr()[b];
          pattern.emplace_back(std::min(ca, cb), std::max(ca, cb), 0.0);
        }
      }
    }
    K_.resize(dim, dim);
    K_.setFromTriplets(pattern.begin(), pattern.end());
    K_.makeCompressed();
    base_.assign(K_.nonZeros(), 0.0);
    for (int k = 0; k < f.n; ++k) {
      for (SparseMatrix::InnerIterator e(f.P, k); e; ++e) {
        if (e.row() <= k) base_[Index(e.row(), k)] += e.value();
      }
      for (SparseMatrix::InnerIterator e(f.Ae, k); e; ++e) {
        base_[Index(k, f.n + e.row())] += e.value();
      }
    }
    diag_.resize(dim);
    for (int i = 0; i < dim; ++i) diag_[i] = Index(i, i);
    contributions_.reserve(4 * f.Gi.nonZeros());
    for (int r = 0; r < f.mi; ++r) {
      const int begin = gi_rows_.outerIndexPtr()[r];
      const int end = gi_rows_.outerIndexPtr()[r + 1];
      for (int a = begin; a < end; ++a) {
        for (int b = a; b < end; ++b) {
          const int ca = gi_rows_.innerIndexPtr()[a];
          const int cb = gi_rows_.innerIndexPtr()[b];
          const double prod = gi_rows_.valuePtr()[a] * gi_rows_.valuePtr()[b];
          contributions_.push_back({Index(std::min(ca, cb), std::max(ca, cb)), r, prod});
        }
      }
    }
    ldlt_.analyzePattern(K_);
  }

  /** Factorizes with scaling D (size mi) and regularization r. Returns false on failure (a zero
  pivot, or pivots whose signs show the matrix is not numerically quasi-definite). */
  bool Factor(const Vec& D, double r) {
    reg_ = r;
    double* values = K_.valuePtr();
    std::copy(base_.begin(), base_.end(), values);
    for (const Contribution& c : contributions_) values[c.index] += D[c.row] * c.product;
    for (int i = 0; i < f_.n; ++i) values[diag_[i]] += r;
    for (int i = 0; i < f_.me; ++i) values[diag_[f_.n + i]] -= r;
    D_ = D;
    ldlt_.factorize(K_);
    if (ldlt_.info() != Eigen::Success) return false;
    const Vec& piv = ldlt_.vectorD();
    int positive = 0;
    for (int i = 0; i < piv.size(); ++i) {
      if (!std::isfinite(piv[i])) return false;
      if (piv[i] > 0) ++positive;
    }
    return positive == f_.n;
  }

  /** Solves K [x; y] = [rx; ry] for the matrix of the last Factor() without regularization. */
  void Solve(const Vec& rx, const Vec& ry, Vec& x, Vec& y, int refinement_steps) const {
    const int dim = f_.n + f_.me;
    Vec rhs(dim);
    rhs << rx, ry;
    Vec v = ldlt_.solve(rhs);
    const double rhs_norm = InfNorm(rhs);
    for (int step = 0; step < refinement_steps; ++step) {
      const Vec res = rhs - Multiply(v);
      if (InfNorm(res) <= 1e-14 * std::max(1.0, rhs_norm)) break;
      v += ldlt_.solve(res);
    }
    x = v.head(f_.n);
    y = v.tail(f_.me);
  }

 private:
  struct Contribution {
    int index;
    int row;
    double product;
  };

  int Index(int row, int col) const {
    const int* begin = K_.innerIndexPtr() + K_.outerIndexPtr()[col];
    const int* end = K_.innerIndexPtr() + K_.outerIndexPtr()[col + 1];
    const int* it = std::lower_bound(begin, end, row);
    return static_cast<int>(it - K_.innerIndexPtr());
  }

  /** The unregularized reduced matrix times v. */
  Vec Multiply(const Vec& v) const {
    const Vec vx = v.head(f_.n);
    const Vec vy = v.tail(f_.me);
    Vec out(f_.n + f_.me);
    Vec gx = f_.Gi * vx;
    gx.array() *= D_.array();
    out.head(f_.n) = f_.P * vx + f_.Gi.transpose() * gx + f_.Ae.transpose() * vy;
    out.tail(f_.me) = f_.Ae * vx;
    return out;
  }

  const StandardForm& f_;
  Eigen::SparseMatrix<double, Eigen::RowMajor, int> gi_rows_;
  SparseMatrix K_;
  std::vector<double> base_;
  std::vector<int> diag_;
  std::vector<Contribution> contributions_;
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Upper, Eigen::AMDOrdering<int>> ldlt_;
  Vec D_;
  double reg_{0.0};
};

double MaxStep(const Vec& v, const Vec& dv) {
  double alpha = kInf;
  for (int i = 0; i < v.size(); ++i) {
    if (dv[i] < 0) alpha = std::min(alpha, -v[i] / dv[i]);
  }
  return alpha;
}

/** Moves v into the interior: if its minimum is below machine epsilon, shift it so that the
minimum becomes one (Clarabel's rule for the nonnegative orthant). */
void ShiftToCone(Vec& v) {
  if (v.size() == 0) return;
  const double m = v.minCoeff();
  if (m < std::numeric_limits<double>::epsilon()) {
    v.array() -= m;
    v.array() += 1.0;
  }
}

}  // namespace

QpResult SolveQp(const QpProblem& problem, const QpOptions& options,
                 const QpWarmStart& warm_start) {
  Validate(problem, options, warm_start);
  StandardForm f = Convert(problem);
  Equilibrate(f, options.equilibration_iterations);
  const int n = f.n, me = f.me, mi = f.mi;
  const int ma = static_cast<int>(problem.A.rows());

  ReducedKkt kkt(f);
  double reg = options.regularization;
  auto factor = [&](const Vec& D) {
    for (int attempt = 0; attempt < 4; ++attempt) {
      if (kkt.Factor(D, reg)) return true;
      reg *= 100.0;
    }
    return false;
  };

  QpResult result;
  Vec x(n), y(me), z(mi), s(mi);
  double tau = 1.0, kappa = 1.0;

  auto finish_user = [&](QpStatus status, const std::string& message) {
    result.status = status;
    result.message = message;
    const double t = status == QpStatus::kPrimalInfeasible || status == QpStatus::kDualInfeasible
                         ? 1.0
                         : tau;
    const Vec xo = f.dx.cwiseProduct(x) / t;
    const Vec yo = f.ee.cwiseProduct(y) / (f.c * t);
    const Vec zo = f.ei.cwiseProduct(z) / (f.c * t);
    Vec yu = yo.head(ma);
    Vec zu = Vec::Zero(problem.G.rows());
    for (size_t k = 0; k < f.eq_from_g.size(); ++k) zu[f.eq_from_g[k]] += yo[ma + k];
    for (int k = 0; k < mi; ++k) zu[f.in_row[k]] += f.in_sign[k] * zo[k];
    if (status == QpStatus::kPrimalInfeasible) {
      const double scale = std::max(InfNorm(yu), InfNorm(zu));
      result.infeasibility_y = yu / scale;
      result.infeasibility_z = zu / scale;
      result.x = Vec::Zero(n);
      result.y = Vec::Zero(ma);
      result.z = Vec::Zero(problem.G.rows());
    } else if (status == QpStatus::kDualInfeasible) {
      result.unbounded_direction = xo / std::max(InfNorm(xo), 1e-300);
      result.x = Vec::Zero(n);
      result.y = Vec::Zero(ma);
      result.z = Vec::Zero(problem.G.rows());
    } else {
      result.x = xo;
      result.y = yu;
      result.z = zu;
    }
    // Residuals in the user's terms, from the original data.
    const Vec& xr = result.x;
    result.objective = 0.5 * xr.dot(problem.P * xr) + problem.q.dot(xr);
    double pres = 0.0;
    if (ma > 0) pres = InfNorm(problem.A * xr - problem.b);
    if (problem.G.rows() > 0) {
      const Vec gx = problem.G * xr;
      for (int i = 0; i < gx.size(); ++i) {
        pres = std::max(pres, std::max(problem.l[i] - gx[i], gx[i] - problem.u[i]));
      }
    }
    result.primal_residual = pres;
    Vec dres = problem.P * xr + problem.q;
    if (ma > 0) dres += problem.A.transpose() * result.y;
    if (problem.G.rows() > 0) dres += problem.G.transpose() * result.z;
    result.dual_residual = InfNorm(dres);
    return result;
  };

  // Initial point.
  if (warm_start.x.size() == 0) {
    if (!factor(Vec::Ones(mi))) {
      return finish_user(QpStatus::kNumericalError, "KKT factorization failed at the initial point");
    }
    Vec rx = -f.q + f.Gi.transpose() * f.h;
    kkt.Solve(rx, f.be, x, y, options.refinement_steps);
    s = f.h - f.Gi * x;
    z = -s;
    ShiftToCone(s);
    ShiftToCone(z);
  } else {
    x = warm_start.x.cwiseQuotient(f.dx);
    y.setZero();
    if (warm_start.y.size() > 0) {
      y.head(ma) = f.c * warm_start.y.head(ma).cwiseQuotient(f.ee.head(ma));
    }
    s = f.h - f.Gi * x;
    z.setZero();
    if (warm_start.z.size() > 0) {
      for (int k = 0; k < mi; ++k) {
        z[k] = std::max(0.0, f.in_sign[k] * warm_start.z[f.in_row[k]]) * f.c / f.ei[k];
      }
      for (size_t k = 0; k < f.eq_from_g.size(); ++k) {
        y[ma + k] = f.c * warm_start.z[f.eq_from_g[k]] / f.ee[ma + k];
      }
    }
    // Keep the guess but leave the boundary: no complementarity product below a floor.
    const double floor = 1e-2;
    for (int k = 0; k < mi; ++k) {
      s[k] = std::max(s[k], floor);
      z[k] = std::max(z[k], floor);
    }
    kappa = mi > 0 ? s.dot(z) / mi : 1.0;
  }

  Vec Px, Aex, Gix, Aty, Gtz;
  Vec dx1, dy1, dx2, dy2;
  Vec dx, dy, dz, ds;
  double dtau = 0.0, dkappa = 0.0;
  int stalls = 0;
  const double qn = InfNorm(problem.q), bn = std::max(InfNorm(problem.b), [&] {
    double m = 0.0;
    for (int i = 0; i < problem.l.size(); ++i) {
      if (std::isfinite(problem.l[i])) m = std::max(m, std::abs(problem.l[i]));
      if (std::isfinite(problem.u[i])) m = std::max(m, std::abs(problem.u[i]));
    }
    return m;
  }());

  for (int iter = 0; iter <= options.max_iterations; ++iter) {
    result.iterations = iter;
    Px = f.P * x;
    Aex = f.Ae * x;
    Gix = f.Gi * x;
    Aty = f.Ae.transpose() * y;
    Gtz = f.Gi.transpose() * z;
    const Vec r_x = Px + Aty + Gtz + f.q * tau;
    const Vec r_e = Aex - f.be * tau;
    const Vec r_i = Gix + s - f.h * tau;
    const double xPx = x.dot(Px);
    const double qx = f.q.dot(x);
    const double bz = f.be.dot(y) + f.h.dot(z);
    const double r_tau = qx + bz + xPx / tau + kappa;
    const double mu = (s.dot(z) + tau * kappa) / (mi + 1);
    if (!std::isfinite(mu) || !std::isfinite(r_tau)) {
      return finish_user(QpStatus::kNumericalError, "non-finite iterate");
    }

    // Convergence, in the user's (unscaled) terms.
    {
      const double pres = std::max(InfNorm(r_e.cwiseQuotient(f.ee)),
                                   InfNorm(r_i.cwiseQuotient(f.ei))) / tau;
      const double pnorm = std::max({1.0, bn, InfNorm(Aex.cwiseQuotient(f.ee)) / tau,
                                     InfNorm(Gix.cwiseQuotient(f.ei)) / tau,
                                     InfNorm(s.cwiseQuotient(f.ei)) / tau});
      const double dres = InfNorm(r_x.cwiseQuotient(f.dx)) / (f.c * tau);
      const double dnorm = std::max({1.0, qn, InfNorm(Px.cwiseQuotient(f.dx)) / (f.c * tau),
                                     InfNorm(Aty.cwiseQuotient(f.dx)) / (f.c * tau),
                                     InfNorm(Gtz.cwiseQuotient(f.dx)) / (f.c * tau)});
      const double pobj = (0.5 * xPx / (tau * tau) + qx / tau) / f.c;
      const double dobj = (-0.5 * xPx / (tau * tau) - bz / tau) / f.c;
      const double gap = std::abs(pobj - dobj);
      result.duality_gap = gap;
      if (pres <= options.feasibility_tolerance * pnorm &&
          dres <= options.feasibility_tolerance * dnorm &&
          gap <= options.gap_tolerance * std::max(1.0, std::min(std::abs(pobj), std::abs(dobj)))) {
        finish_user(QpStatus::kOptimal, "");
        result.duality_gap = gap;
        return result;
      }
      // Infeasibility certificates (scale-free ratios on the unnormalized iterate).
      if (kappa > tau) {
        if (bz < 0) {
          const double res = InfNorm((Aty + Gtz).cwiseQuotient(f.dx));
          if (res <= options.infeasibility_tolerance * (-bz)) {
            return finish_user(QpStatus::kPrimalInfeasible, "Farkas certificate found");
          }
        }
        if (qx < 0) {
          const double lim = options.infeasibility_tolerance * (-qx / f.c);
          double viol = 0.0;
          for (int k = 0; k < mi; ++k) viol = std::max(viol, Gix[k] / f.ei[k]);
          if (InfNorm(Px.cwiseQuotient(f.dx)) / f.c <= lim &&
              InfNorm(Aex.cwiseQuotient(f.ee)) <= lim && viol <= lim) {
            return finish_user(QpStatus::kDualInfeasible, "unbounded direction found");
          }
        }
      }
    }
    if (iter == options.max_iterations) break;

    const Vec D = z.cwiseQuotient(s);
    if (!factor(D)) {
      return finish_user(QpStatus::kNumericalError, "KKT factorization failed");
    }
    // Constant part (the direction per unit change of tau).
    {
      Vec Dh = D.cwiseProduct(f.h);
      const Vec rx2 = -f.q + f.Gi.transpose() * Dh;
      kkt.Solve(rx2, f.be, dx2, dy2, options.refinement_steps);
    }
    const Vec dz2 = D.cwiseProduct(f.Gi * dx2 - f.h);
    const Vec w = f.q + 2.0 * Px / tau;
    const double denom =
        w.dot(dx2) + f.be.dot(dy2) + f.h.dot(dz2) - xPx / (tau * tau) - kappa / tau;

    auto direction = [&](double eta, const Vec& xi, double xi_tau) {
      Vec t = D.cwiseProduct(eta * r_i) - xi.cwiseQuotient(s);
      const Vec rx1 = -eta * r_x - f.Gi.transpose() * t;
      const Vec re1 = -eta * r_e;
      kkt.Solve(rx1, re1, dx1, dy1, options.refinement_steps);
      const Vec dz1 = D.cwiseProduct(f.Gi * dx1 + eta * r_i) - xi.cwiseQuotient(s);
      dtau = (-eta * r_tau + xi_tau / tau - w.dot(dx1) - f.be.dot(dy1) - f.h.dot(dz1)) / denom;
      dx = dx1 + dtau * dx2;
      dy = dy1 + dtau * dy2;
      dz = dz1 + dtau * dz2;
      ds = -(xi + s.cwiseProduct(dz)).cwiseQuotient(z);
      dkappa = -(xi_tau + kappa * dtau) / tau;
    };
    auto max_step = [&]() {
      double a = std::min(MaxStep(s, ds), MaxStep(z, dz));
      if (dtau < 0) a = std::min(a, -tau / dtau);
      if (dkappa < 0) a = std::min(a, -kappa / dkappa);
      return a;
    };

    // Predictor (affine scaling).
    direction(1.0, s.cwiseProduct(z), tau * kappa);
    const double alpha_aff = std::min(1.0, max_step());
    const double sigma = std::pow(1.0 - alpha_aff, 3);
    // Corrector with Mehrotra's second-order term.
    Vec xi = s.cwiseProduct(z) + ds.cwiseProduct(dz);
    xi.array() -= sigma * mu;
    const double xi_tau = tau * kappa + dtau * dkappa - sigma * mu;
    direction(1.0 - sigma, xi, xi_tau);
    const double alpha = std::min(1.0, options.step_fraction * max_step());
    if (!std::isfinite(alpha)) {
      return finish_user(QpStatus::kNumericalError, "non-finite step");
    }
    if (alpha < 1e-10) {
      if (++stalls >= 3) return finish_user(QpStatus::kNumericalError, "no progress");
    } else {
      stalls = 0;
    }
    x += alpha * dx;
    y += alpha * dy;
    z += alpha * dz;
    s += alpha * ds;
    tau += alpha * dtau;
    kappa += alpha * dkappa;
    // Renormalize the homogeneous iterate when tau and kappa drift (keeps numbers moderate).
    const double scale = std::max(tau, kappa);
    if (scale > 1e6 || scale < 1e-6) {
      x /= scale;
      y /= scale;
      z /= scale;
      s /= scale;
      tau /= scale;
      kappa /= scale;
    }
  }
  return finish_user(QpStatus::kMaxIterations, "iteration limit reached");
}

}  // namespace clutterfly::optimization
