#include "clutterfly/optimization/qp.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "clutterfly/optimization/sparse_ldl.h"

namespace clutterfly::optimization {

std::string ToString(QpStatus status) {
  switch (status) {
    case QpStatus::kOptimal:
      return "optimal";
    case QpStatus::kOptimalInaccurate:
      return "optimal (inaccurate)";
    case QpStatus::kPrimalInfeasible:
      return "primal infeasible";
    case QpStatus::kDualInfeasible:
      return "dual infeasible";
    case QpStatus::kCutoff:
      return "cutoff";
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

/** max_i |v_i| (0 if empty) of a vector or an expression (evaluated without a temporary). */
template <typename Derived>
double InfNorm(const Eigen::MatrixBase<Derived>& v) {
  return v.size() == 0 ? 0.0 : v.cwiseAbs().maxCoeff();
}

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
    double scale = 0.0;
    for (int k = 0; k < p.P.outerSize(); ++k) {
      for (SparseMatrix::InnerIterator it(p.P, k); it; ++it) {
        scale = std::max(scale, std::abs(it.value()));
      }
    }
    // Each stored P(i, k) against P(k, i) (a binary search in column i; 0 if not stored): an
    // entry stored on one side only is compared with 0 where it is stored.
    for (int k = 0; k < p.P.outerSize(); ++k) {
      for (SparseMatrix::InnerIterator it(p.P, k); it; ++it) {
        const double diff = it.value() - p.P.coeff(k, it.row());
        if (std::abs(diff) > 1e-12 * std::max(1.0, scale)) {
          throw std::invalid_argument("QpProblem.P is not symmetric: P(" + Str(it.row()) + ", " +
                                      Str(it.col()) + ") - P(" + Str(it.col()) + ", " +
                                      Str(it.row()) + ") = " + std::to_string(diff) +
                                      "; store both triangles");
        }
      }
    }
  }
  for (size_t k = 0; k < p.cones.size(); ++k) {
    const SecondOrderCone& c = p.cones[k];
    const std::string name = "QpProblem.cones[" + Str(static_cast<long>(k)) + "]";
    if (c.C.rows() < 1) throw std::invalid_argument(name + ".C has no rows; expected at least 1");
    if (c.C.cols() != n) {
      throw std::invalid_argument(name + ".C has " + Str(c.C.cols()) + " columns; expected " +
                                  Str(n) + " (the size of q)");
    }
    if (c.d.size() != c.C.rows()) {
      throw std::invalid_argument(name + ".d has " + Str(c.d.size()) + " entries; expected " +
                                  Str(c.C.rows()) + " (the rows of C)");
    }
    RequireFinite(c.C, "cones[" + Str(static_cast<long>(k)) + "].C");
    RequireFinite(c.d, "cones[" + Str(static_cast<long>(k)) + "].d");
  }
  if (!(p.x_bound > 0.0)) {
    throw std::invalid_argument("QpProblem.x_bound is " + std::to_string(p.x_bound) +
                                "; expected a positive number or +infinity");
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
  positive(o.inaccurate_tolerance, "inaccurate_tolerance");
  positive(o.regularization, "regularization");
  positive(o.refinement_tolerance, "refinement_tolerance");
  if (o.equilibration_iterations < 0) {
    throw std::invalid_argument("QpOptions.equilibration_iterations is " +
                                Str(o.equilibration_iterations) + "; expected >= 0");
  }
  if (o.refinement_steps < 0) {
    throw std::invalid_argument("QpOptions.refinement_steps is " + Str(o.refinement_steps) +
                                "; expected >= 0");
  }
  if (std::isnan(o.cutoff)) {
    throw std::invalid_argument("QpOptions.cutoff is NaN; expected a number or +-infinity");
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

/** Rounding-error bounds of the certificates below (Higham's gamma_k, doubled to cover
computing the magnitudes themselves; kTiny covers underflow per term). */
constexpr double kUnit = std::numeric_limits<double>::epsilon() / 2;
constexpr double kTiny = std::numeric_limits<double>::denorm_min();
double Gamma(double k) { return 2.0 * k * kUnit / (1.0 - k * kUnit); }

/** w in the second-order cone with room for the rounding of its norm. */
bool InConeWithRoom(const Vec& w) {
  return w[0] - w.tail(w.size() - 1).norm() >
         Gamma(static_cast<double>(w.size()) + 2) * std::abs(w[0]) + kTiny;
}

/** acc += sign M'v, with the magnitudes |M_ik v_i| summed into mag and the terms counted (the
rounding-error bounds of CheckFarkas() and ProvenLowerBound()). */
void AddTransposedProduct(const SparseMatrix& M, const Vec& v, double sign, Vec* acc, Vec* mag,
                          std::vector<int>* terms) {
  for (int k = 0; k < M.outerSize(); ++k) {
    for (SparseMatrix::InnerIterator it(M, k); it; ++it) {
      const double t = it.value() * v[it.row()];
      (*acc)[k] += sign * t;
      (*mag)[k] += std::abs(t);
      ++(*terms)[k];
    }
  }
}

/** What a Farkas certificate (y, z, w) proves about the problem, from the problem's own data:
r = A'y + G'z - sum C_k'w_k and beta = b'y + sum_i (z_i > 0 ? u_i : l_i) z_i + sum d_k'w_k,
each computed in floating point with the bound gamma_K * (the same sum of absolute values) on
its rounding error (Higham, "Accuracy and stability of numerical algorithms", 2002, section 3.1:
a sum of K products is off by at most gamma_K = K u / (1 - K u) times the sum of their
magnitudes; doubled here to cover computing the magnitudes themselves). Every feasible x has
y'(Ax - b) = 0, z_i (Gx)_i <= z_i u_i or z_i l_i (whichever bound the sign of z_i selects),
w_k'(C_k x + d_k) >= 0 (Q is self-dual), hence r'x <= beta. With the errors e (of r) and e_beta
(of beta) against the certificate: if beta + e_beta < 0, no feasible point has
max_i |x_i| <= -(beta + e_beta) / (||r||_1 + sum e) (the radius) nor ||x||_1 <= -(beta + e_beta) /
(||r||_inf + max e) (radius_l1); both are rounded down. A z_i selecting an infinite bound, or a
w_k outside Q, proves nothing (radii 0). */
struct FarkasCheck {
  double radius{0.0};
  double radius_l1{0.0};
};

FarkasCheck CheckFarkas(const QpProblem& p, const Vec& y, const Vec& z,
                        const std::vector<Vec>& w) {
  const int n = p.num_variables();
  FarkasCheck out;
  Vec r = Vec::Zero(n), mag = Vec::Zero(n);
  std::vector<int> terms(n, 0);
  auto add = [&](const SparseMatrix& M, const Vec& v, double sign) {
    AddTransposedProduct(M, v, sign, &r, &mag, &terms);
  };
  double beta = 0.0, beta_mag = 0.0;
  long beta_terms = 0;
  auto add_beta = [&](double t) {
    beta += t;
    beta_mag += std::abs(t);
    ++beta_terms;
  };
  if (p.A.rows() > 0) add(p.A, y, 1.0);
  if (p.G.rows() > 0) add(p.G, z, 1.0);
  for (size_t k = 0; k < p.cones.size(); ++k) {
    const Vec& wk = w[k];
    if (!InConeWithRoom(wk)) return out;
    add(p.cones[k].C, wk, -1.0);
    for (int i = 0; i < wk.size(); ++i) add_beta(p.cones[k].d[i] * wk[i]);
  }
  for (int i = 0; i < y.size(); ++i) add_beta(p.b[i] * y[i]);
  for (int i = 0; i < z.size(); ++i) {
    if (z[i] == 0.0) continue;
    const double bound = z[i] > 0 ? p.u[i] : p.l[i];
    if (!std::isfinite(bound)) return out;
    add_beta(bound * z[i]);
  }
  const double e_beta =
      Gamma(static_cast<double>(beta_terms) + 1) * beta_mag + (beta_terms + 1.0) * kTiny;
  const double margin = -(beta + e_beta);
  if (!(margin > 0.0)) return out;
  double r1 = 0.0, rinf = 0.0;
  for (int i = 0; i < n; ++i) {
    const double e = Gamma(terms[i] + 1.0) * mag[i] + (terms[i] + 1.0) * kTiny;
    r1 += std::abs(r[i]) + e;
    rinf = std::max(rinf, std::abs(r[i]) + e);
  }
  // The sum r1 (2n terms, all nonnegative) and the divisions, rounded against the claim.
  r1 *= 1.0 + Gamma(2.0 * n + 2);
  const double down = 1.0 - Gamma(4);
  out.radius = r1 > 0.0 ? margin / r1 * down : std::numeric_limits<double>::infinity();
  out.radius_l1 = rinf > 0.0 ? margin / rinf * down : std::numeric_limits<double>::infinity();
  return out;
}

/** A lower bound on 1/2 x'Px + q'x over the feasible points with max_i |x_i| <= bound, from a
point x (any) and multipliers (y, z, w) (w_k in Q, else -infinity): with g = Px + q + A'y + G'z -
sum C_k'w_k (the Lagrangian's gradient at x) and D = -1/2 x'Px - b'y - sum_i (z_i > 0 ? u_i :
l_i) z_i - sum d_k'w_k, every feasible point v has f(v) >= L(v) >= L(x) + g'(v - x) = D + g'v >=
D - ||g||_1 bound. Computed with rounding-error bounds as CheckFarkas() does (each sum's
gamma_K times its magnitudes), rounded down. -infinity if z selects an infinite bound. */
double ProvenLowerBound(const QpProblem& p, const Vec& x, const Vec& y, const Vec& z,
                        const std::vector<Vec>& w, double bound) {
  const int n = p.num_variables();
  Vec g = p.q, mag = p.q.cwiseAbs();
  std::vector<int> terms(n, 1);
  double d = 0.0, d_mag = 0.0;
  long d_terms = 0;
  auto add_d = [&](double t) {
    d += t;
    d_mag += std::abs(t);
    ++d_terms;
  };
  auto add = [&](const SparseMatrix& M, const Vec& v, double sign) {
    AddTransposedProduct(M, v, sign, &g, &mag, &terms);
  };
  // P x (P symmetric): column k of P against x gives (P x)_k; its terms also make x'Px.
  for (int k = 0; k < p.P.outerSize(); ++k) {
    for (SparseMatrix::InnerIterator it(p.P, k); it; ++it) {
      const double t = it.value() * x[it.row()];
      g[k] += t;
      mag[k] += std::abs(t);
      ++terms[k];
      add_d(-0.5 * t * x[k]);
    }
  }
  if (p.A.rows() > 0) add(p.A, y, 1.0);
  if (p.G.rows() > 0) add(p.G, z, 1.0);
  for (size_t k = 0; k < p.cones.size(); ++k) {
    const Vec& wk = w[k];
    if (!InConeWithRoom(wk)) return -kInf;
    add(p.cones[k].C, wk, -1.0);
    for (int i = 0; i < wk.size(); ++i) add_d(-p.cones[k].d[i] * wk[i]);
  }
  for (int i = 0; i < y.size(); ++i) add_d(-p.b[i] * y[i]);
  for (int i = 0; i < z.size(); ++i) {
    if (z[i] == 0.0) continue;
    const double b = z[i] > 0 ? p.u[i] : p.l[i];
    if (!std::isfinite(b)) return -kInf;
    add_d(-b * z[i]);
  }
  // x'Px's terms are products of three factors: one more rounding each (Gamma(d_terms + 2)).
  const double e_d = Gamma(static_cast<double>(d_terms) + 2) * d_mag + (d_terms + 1.0) * kTiny;
  double g1 = 0.0;
  for (int i = 0; i < n; ++i) {
    g1 += std::abs(g[i]) + Gamma(terms[i] + 1.0) * mag[i] + (terms[i] + 1.0) * kTiny;
  }
  g1 *= 1.0 + Gamma(2.0 * n + 2);
  const double penalty = g1 * bound * (1.0 + Gamma(2));
  const double lb = d - e_d - penalty;
  // The two subtractions, rounded down (each within u of its magnitude).
  return lb - Gamma(4) * (std::abs(d) + e_d + penalty);
}

/** The problem in the solver's internal form, scaled:
  min 1/2 x'Px + q'x  s.t.  Ae x = be,  Gi x + s = h,  s in K,
where K is the nonnegative orthant on the first `mo` rows of Gi followed by second-order cones
(rows soc_start[k] .. soc_start[k] + soc_dim[k] - 1, the first of them the cone's t).
Unscaled quantities: x_o = dx .* x, rows of Ae are ee .* rows of the original, rows of Gi are
ei .* rows of the original (ei constant on each cone), and the objective is c times the
original. */
struct StandardForm {
  int n{0};
  int me{0};
  int mi{0};
  int mo{0};
  std::vector<int> soc_start;
  std::vector<int> soc_dim;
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
  /** Source row of G and sign (+1: upper bound row, -1: lower bound row) of orthant rows. */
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
  f.mo = static_cast<int>(f.in_row.size());
  f.mi = f.mo;
  for (const SecondOrderCone& c : p.cones) {
    f.soc_start.push_back(f.mi);
    f.soc_dim.push_back(static_cast<int>(c.C.rows()));
    f.mi += static_cast<int>(c.C.rows());
  }

  std::vector<int> eq_pos(mg, -1);
  for (size_t k = 0; k < g_eq.size(); ++k) eq_pos[g_eq[k]] = ma + static_cast<int>(k);
  std::vector<int> up_pos(mg, -1), lo_pos(mg, -1);
  for (int k = 0; k < f.mo; ++k) (f.in_sign[k] > 0 ? up_pos : lo_pos)[f.in_row[k]] = k;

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
  f.h.resize(f.mi);
  for (int k = 0; k < f.mo; ++k) {
    f.h[k] = f.in_sign[k] > 0 ? p.u[f.in_row[k]] : -p.l[f.in_row[k]];
  }
  for (size_t c = 0; c < p.cones.size(); ++c) {
    const SecondOrderCone& cone = p.cones[c];
    const int first = f.soc_start[c];
    for (int k = 0; k < cone.C.outerSize(); ++k) {
      for (SparseMatrix::InnerIterator it(cone.C, k); it; ++it) {
        ti.emplace_back(first + it.row(), it.col(), -it.value());
      }
    }
    f.h.segment(first, cone.d.size()) = cone.d;
  }
  f.Ae.resize(f.me, f.n);
  f.Ae.setFromTriplets(te.begin(), te.end());
  f.Gi.resize(f.mi, f.n);
  f.Gi.setFromTriplets(ti.begin(), ti.end());
  f.be.resize(f.me);
  for (int i = 0; i < ma; ++i) f.be[i] = p.b[i];
  for (size_t k = 0; k < g_eq.size(); ++k) f.be[ma + k] = p.u[g_eq[k]];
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

/** Ruiz equilibration of [P Ae' Gi'; Ae 0 0; Gi 0 0] (one scale per cone, which keeps the cones
invariant), then a cost scaling. */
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
    for (size_t c = 0; c < f.soc_start.size(); ++c) {
      const double m = ri.segment(f.soc_start[c], f.soc_dim[c]).maxCoeff();
      ri.segment(f.soc_start[c], f.soc_dim[c]).setConstant(m);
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

/** The product cone (orthant, then second-order cones) and its Nesterov-Todd scaling W, with
W z = W^{-1} s = lambda. For the orthant W = diag(sqrt(s/z)); for a second-order cone W = eta
H(w), J = diag(1, -1, ..., -1), w'Jw = 1, W^2 = eta^2 (2 w w' - J) (Vandenberghe 2010, section
4; the factored form as in ECOS, Domahidi et al. 2013). */
class ProductCone {
 public:
  ProductCone(int mo, std::vector<int> start, std::vector<int> dim)
      : mo_(mo), start_(std::move(start)), dim_(std::move(dim)) {
    m_ = mo_;
    for (int d : dim_) m_ += d;
    w_.resize(dim_.size());
    eta_.assign(dim_.size(), 1.0);
    h_.resize(dim_.size());
    for (size_t k = 0; k < dim_.size(); ++k) {
      w_[k] = Vec::Zero(dim_[k]);
      w_[k][0] = 1.0;
      h_[k] = Eigen::MatrixXd::Identity(dim_[k], dim_[k]);
    }
    d_ = Vec::Ones(mo_);
  }

  /** Barrier degree: one per orthant row and per second-order cone. */
  int degree() const { return mo_ + static_cast<int>(dim_.size()); }
  int num_socs() const { return static_cast<int>(dim_.size()); }
  int soc_start(int k) const { return start_[k]; }
  int soc_dim(int k) const { return dim_[k]; }

  /** v0 - ||v1|| of a cone block (positive inside). */
  static double Margin(const Eigen::Ref<const Vec>& v) {
    return v[0] - v.tail(v.size() - 1).norm();
  }
  /** (v0 - ||v1||)(v0 + ||v1||) = v'Jv, computed without cancellation. */
  static double JNorm2(const Eigen::Ref<const Vec>& v) {
    const double n1 = v.tail(v.size() - 1).norm();
    return (v[0] - n1) * (v[0] + n1);
  }

  /** Moves v into the interior: any block whose margin is below machine epsilon is shifted
  along the identity so that its margin becomes one (Clarabel's rule). */
  void ShiftToInterior(Vec& v) const {
    constexpr double kEps = std::numeric_limits<double>::epsilon();
    if (mo_ > 0) {
      const double m = v.head(mo_).minCoeff();
      if (m < kEps) v.head(mo_).array() += 1.0 - m;
    }
    for (int k = 0; k < num_socs(); ++k) {
      auto b = v.segment(start_[k], dim_[k]);
      const double m = Margin(b);
      if (m < kEps) b[0] += 1.0 - m;
    }
  }

  /** Keeps every block at least `floor` inside (used for warm starts). */
  void Floor(Vec& v, double floor) const {
    for (int i = 0; i < mo_; ++i) v[i] = std::max(v[i], floor);
    for (int k = 0; k < num_socs(); ++k) {
      auto b = v.segment(start_[k], dim_[k]);
      b[0] = std::max(b[0], b.tail(b.size() - 1).norm() + floor);
    }
  }

  /** Computes the scaling at (s, z), both interior. Returns false if they are not. */
  bool Update(const Vec& s, const Vec& z) {
    for (int i = 0; i < mo_; ++i) {
      if (!(s[i] > 0 && z[i] > 0)) return false;
    }
    d_ = z.head(mo_).cwiseQuotient(s.head(mo_));
    lambda_.resize(m_);
    lambda_.head(mo_) = (s.head(mo_).cwiseProduct(z.head(mo_))).cwiseSqrt();
    for (int k = 0; k < num_socs(); ++k) {
      const auto sk = s.segment(start_[k], dim_[k]);
      const auto zk = z.segment(start_[k], dim_[k]);
      const double ss = JNorm2(sk), zz = JNorm2(zk);
      if (!(ss > 0 && zz > 0 && sk[0] > 0 && zk[0] > 0)) return false;
      const Vec sb = sk / std::sqrt(ss), zb = zk / std::sqrt(zz);
      const double gamma = std::sqrt(std::max(0.5 * (1.0 + sb.dot(zb)), 1e-300));
      Vec& w = w_[k];
      w.resize(dim_[k]);
      w[0] = (sb[0] + zb[0]) / (2.0 * gamma);
      w.tail(dim_[k] - 1) = (sb.tail(dim_[k] - 1) - zb.tail(dim_[k] - 1)) / (2.0 * gamma);
      eta_[k] = std::pow(ss / zz, 0.25);
      Vec lk;
      ApplyWBlock(k, zk, lk);
      lambda_.segment(start_[k], dim_[k]) = lk;
      // W^2 = eta^2 (2 w w' - J) as a dense block.
      Eigen::MatrixXd& H = h_[k];
      H = 2.0 * w * w.transpose();
      H(0, 0) -= 1.0;
      for (int i = 1; i < dim_[k]; ++i) H(i, i) += 1.0;
      H *= eta_[k] * eta_[k];
    }
    return true;
  }

  const Vec& lambda() const { return lambda_; }
  const Vec& orthant_scaling() const { return d_; }  // z/s
  /** The dense block W^2 of second-order cone k. */
  const Eigen::MatrixXd& soc_h(int k) const { return h_[k]; }

  /** out = W v. */
  void ApplyW(const Vec& v, Vec& out) const {
    out.resize(m_);
    out.head(mo_) = v.head(mo_).cwiseQuotient(d_.cwiseSqrt());
    Vec t;
    for (int k = 0; k < num_socs(); ++k) {
      ApplyWBlock(k, v.segment(start_[k], dim_[k]), t);
      out.segment(start_[k], dim_[k]) = t;
    }
  }
  /** out = W^{-1} v. */
  void ApplyWinv(const Vec& v, Vec& out) const {
    out.resize(m_);
    out.head(mo_) = v.head(mo_).cwiseProduct(d_.cwiseSqrt());
    Vec t;
    for (int k = 0; k < num_socs(); ++k) {
      ApplyWinvBlock(k, v.segment(start_[k], dim_[k]), t);
      out.segment(start_[k], dim_[k]) = t;
    }
  }
  /** out = W^2 v (= (s/z) .* v on the orthant). */
  void ApplyH(const Vec& v, Vec& out) const {
    out.resize(m_);
    out.head(mo_) = v.head(mo_).cwiseQuotient(d_);
    for (int k = 0; k < num_socs(); ++k) {
      out.segment(start_[k], dim_[k]) = h_[k] * v.segment(start_[k], dim_[k]);
    }
  }
  /** Jordan product u o v. */
  void Product(const Vec& u, const Vec& v, Vec& out) const {
    out.resize(m_);
    out.head(mo_) = u.head(mo_).cwiseProduct(v.head(mo_));
    for (int k = 0; k < num_socs(); ++k) {
      const auto a = u.segment(start_[k], dim_[k]);
      const auto b = v.segment(start_[k], dim_[k]);
      auto o = out.segment(start_[k], dim_[k]);
      o[0] = a.dot(b);
      o.tail(dim_[k] - 1) = a[0] * b.tail(dim_[k] - 1) + b[0] * a.tail(dim_[k] - 1);
    }
  }
  /** out = l \ r: the solution of l o out = r. */
  void Divide(const Vec& l, const Vec& r, Vec& out) const {
    out.resize(m_);
    out.head(mo_) = r.head(mo_).cwiseQuotient(l.head(mo_));
    for (int k = 0; k < num_socs(); ++k) {
      const auto a = l.segment(start_[k], dim_[k]);
      const auto b = r.segment(start_[k], dim_[k]);
      auto o = out.segment(start_[k], dim_[k]);
      const int t = dim_[k] - 1;
      const double det = JNorm2(a);
      o[0] = (a[0] * b[0] - a.tail(t).dot(b.tail(t))) / det;
      o.tail(t) = (b.tail(t) - o[0] * a.tail(t)) / a[0];
    }
  }
  /** v += alpha e (e the identity: ones on the orthant, (1, 0, ..., 0) per cone). */
  void AddIdentity(Vec& v, double alpha) const {
    v.head(mo_).array() += alpha;
    for (int k = 0; k < num_socs(); ++k) v[start_[k]] += alpha;
  }

  /** True if every second-order block of v has a margin of at least `relative` times its
  first entry (the orthant is kept interior by the step rule alone). */
  bool SafelyInterior(const Vec& v, double relative) const {
    for (int k = 0; k < num_socs(); ++k) {
      const auto b = v.segment(start_[k], dim_[k]);
      if (!(Margin(b) > relative * b[0])) return false;
    }
    return true;
  }

  /** Largest alpha (possibly infinity) with v + alpha dv in the cone. */
  double MaxStep(const Vec& v, const Vec& dv) const {
    double alpha = kInf;
    for (int i = 0; i < mo_; ++i) {
      if (dv[i] < 0) alpha = std::min(alpha, -v[i] / dv[i]);
    }
    for (int k = 0; k < num_socs(); ++k) {
      alpha = std::min(alpha, SocStep(v.segment(start_[k], dim_[k]), dv.segment(start_[k], dim_[k])));
    }
    return alpha;
  }

 private:
  // W = eta H(w), W^{-1} = H(Jw) / eta with the hyperbolic rotation (w'Jw = 1)
  // H(w) = [w0, w1'; w1, I + w1 w1' / (1 + w0)], whose square is 2ww' - J.
  void ApplyWBlock(int k, const Eigen::Ref<const Vec>& v, Vec& out) const {
    const Vec& w = w_[k];
    const int t = dim_[k] - 1;
    const double w1v1 = w.tail(t).dot(v.tail(t));
    out.resize(dim_[k]);
    out[0] = eta_[k] * (w[0] * v[0] + w1v1);
    out.tail(t) = eta_[k] * (v.tail(t) + (v[0] + w1v1 / (1.0 + w[0])) * w.tail(t));
  }
  void ApplyWinvBlock(int k, const Eigen::Ref<const Vec>& v, Vec& out) const {
    const Vec& w = w_[k];
    const int t = dim_[k] - 1;
    const double w1v1 = w.tail(t).dot(v.tail(t));
    out.resize(dim_[k]);
    out[0] = (w[0] * v[0] - w1v1) / eta_[k];
    out.tail(t) = (v.tail(t) + (-v[0] + w1v1 / (1.0 + w[0])) * w.tail(t)) / eta_[k];
  }
  static double SocStep(const Eigen::Ref<const Vec>& v, const Eigen::Ref<const Vec>& dv) {
    const int t = static_cast<int>(v.size()) - 1;
    const double c = JNorm2(v);
    const double b = v[0] * dv[0] - v.tail(t).dot(dv.tail(t));
    const double a = dv[0] * dv[0] - dv.tail(t).squaredNorm();
    double alpha = kInf;
    if (dv[0] < 0) alpha = -v[0] / dv[0];
    // phi(alpha) = c + 2 b alpha + a alpha^2, phi(0) = c > 0: first positive root.
    const double scale = std::max({std::abs(a), std::abs(b), std::abs(c), 1e-300});
    if (std::abs(a) <= 1e-14 * scale) {
      if (b < 0) alpha = std::min(alpha, -c / (2.0 * b));
      return alpha;
    }
    const double disc = b * b - a * c;
    if (disc < 0) return alpha;
    const double r = std::sqrt(disc);
    const double qq = -(b + (b >= 0 ? r : -r));
    const double r1 = qq / a;
    const double r2 = qq != 0.0 ? c / qq : kInf;
    for (double root : {r1, r2}) {
      if (root > 0) alpha = std::min(alpha, root);
    }
    return alpha;
  }

  int mo_;
  int m_;
  std::vector<int> start_, dim_;
  Vec d_;
  Vec lambda_;
  std::vector<Vec> w_;
  std::vector<double> eta_;
  std::vector<Eigen::MatrixXd> h_;
};

/** The augmented KKT system
    [P + r I   Ae'     Gi'        ]
    [Ae        -r I    0          ]
    [Gi        0       -(W^2 + r I)]
with a fixed sparsity pattern (both triangles stored; W^2 is diagonal on the orthant and a dense
block per second-order cone). It is quasi-definite, so our sparse LDL' with AMD ordering and
dynamic regularization factorizes it in any order; unlike the reduced (normal equations) form
P + Gi' W^{-2} Gi it never squares the barrier's condition number. Solves use iterative
refinement against the unregularized matrix. */
class AugmentedKkt {
 public:
  AugmentedKkt(const StandardForm& f, const ProductCone& cone) : f_(f), cone_(cone) {
    // K assembled column by column in compressed form, each column's rows in increasing order
    // (the pattern and values setFromTriplets would give: the diagonal always present, P's,
    // Ae's and Gi's entries in both triangles, a dense block per cone), recording the
    // positions of the diagonal and of the cone blocks as they are written.
    const int dim = f.n + f.me + f.mi;
    const int zoff = f.n + f.me;
    const SparseMatrix AeT = f.Ae.transpose();
    const SparseMatrix GiT = f.Gi.transpose();
    std::vector<int> cone_of(f.mi, -1);
    for (int c = 0; c < cone.num_socs(); ++c) {
      for (int a = 0; a < cone.soc_dim(c); ++a) cone_of[cone.soc_start(c) + a] = c;
    }
    long nnz = dim + f.P.nonZeros() + 2 * (f.Ae.nonZeros() + f.Gi.nonZeros());
    for (int c = 0; c < cone.num_socs(); ++c) {
      nnz += static_cast<long>(cone.soc_dim(c)) * cone.soc_dim(c) - cone.soc_dim(c);
    }
    K_.resize(dim, dim);
    K_.resizeNonZeros(static_cast<Eigen::Index>(nnz));
    int* outer = K_.outerIndexPtr();
    int* inner = K_.innerIndexPtr();
    double* values = K_.valuePtr();
    diag_.assign(dim, -1);
    soc_index_.resize(cone.num_socs());
    for (int c = 0; c < cone.num_socs(); ++c) {
      soc_index_[c].assign(cone.soc_dim(c) * cone.soc_dim(c), -1);
    }
    int pos = 0;
    auto put = [&](int row, double value) {
      inner[pos] = row;
      values[pos] = value;
      return pos++;
    };
    for (int k = 0; k < f.n; ++k) {
      outer[k] = pos;
      bool diagonal = false;
      for (SparseMatrix::InnerIterator e(f.P, k); e; ++e) {
        const int row = static_cast<int>(e.row());
        if (!diagonal && row > k) {
          diag_[k] = put(k, 0.0);
          diagonal = true;
        }
        const int at = put(row, 0.0 + e.value());  // 0.0 + v: as the old summation into 0
        if (row == k) {
          diag_[k] = at;
          diagonal = true;
        }
      }
      if (!diagonal) diag_[k] = put(k, 0.0);
      for (SparseMatrix::InnerIterator e(f.Ae, k); e; ++e) {
        put(f.n + static_cast<int>(e.row()), 0.0 + e.value());
      }
      for (SparseMatrix::InnerIterator e(f.Gi, k); e; ++e) {
        put(zoff + static_cast<int>(e.row()), 0.0 + e.value());
      }
    }
    for (int i = 0; i < f.me; ++i) {
      outer[f.n + i] = pos;
      for (SparseMatrix::InnerIterator e(AeT, i); e; ++e) {
        put(static_cast<int>(e.row()), 0.0 + e.value());
      }
      diag_[f.n + i] = put(f.n + i, 0.0);
    }
    for (int i = 0; i < f.mi; ++i) {
      outer[zoff + i] = pos;
      for (SparseMatrix::InnerIterator e(GiT, i); e; ++e) {
        put(static_cast<int>(e.row()), 0.0 + e.value());
      }
      const int c = cone_of[i];
      if (c < 0) {
        diag_[zoff + i] = put(zoff + i, 0.0);
        continue;
      }
      const int r0 = cone.soc_start(c), m = cone.soc_dim(c), b = i - r0;
      for (int a = 0; a < m; ++a) {
        const int at = put(zoff + r0 + a, 0.0);
        soc_index_[c][a * m + b] = at;
        if (a == b) diag_[zoff + i] = at;
      }
    }
    outer[dim] = pos;
    base_.assign(values, values + pos);
    signs_ = Eigen::VectorXi::Ones(dim);
    signs_.tail(f.me + f.mi).setConstant(-1);
    ldl_.Analyze(K_);
  }

  /** Factorizes with the cone's current scaling and static regularization r. Returns false if a
  pivot is not finite. */
  bool Factor(double r) {
    double* values = K_.valuePtr();
    std::copy(base_.begin(), base_.end(), values);
    const int zoff = f_.n + f_.me;
    const Vec& D = cone_.orthant_scaling();  // z/s
    for (int i = 0; i < f_.mo; ++i) values[diag_[zoff + i]] -= 1.0 / D[i];
    for (int c = 0; c < cone_.num_socs(); ++c) {
      const Eigen::MatrixXd& W2 = cone_.soc_h(c);
      const int m = cone_.soc_dim(c);
      for (int a = 0; a < m; ++a)
        for (int b = 0; b < m; ++b) values[soc_index_[c][a * m + b]] -= W2(a, b);
    }
    for (int i = 0; i < f_.n; ++i) values[diag_[i]] += r;
    for (int i = f_.n; i < zoff + f_.mi; ++i) values[diag_[i]] -= r;
    reg_ = r;
    return ldl_.Factorize(K_, signs_, kDynamicEpsilon, kDynamicDelta) >= 0;
  }

  /** Solves the unregularized system for [x; y; z] given [rx; ry; rz]. */
  void Solve(const Vec& rx, const Vec& ry, const Vec& rz, Vec& x, Vec& y, Vec& z,
             int refinement_steps, double refinement_tolerance) const {
    const int n = f_.n, me = f_.me, mi = f_.mi;
    Stack(rx, ry, rz, rhs_[0]);
    v_[0] = rhs_[0];
    ldl_.Solve(v_[0]);
    const double rhs_norm = InfNorm(rhs_[0]);
    for (int step = 0; step < refinement_steps; ++step) {
      Residual(0);
      if (InfNorm(res_[0]) <= refinement_tolerance * std::max(1.0, rhs_norm)) break;
      ldl_.Solve(res_[0]);
      v_[0] += res_[0];
    }
    x = v_[0].head(n);
    y = v_[0].segment(n, me);
    z = v_[0].tail(mi);
  }

  /** Two independent systems: the results equal those of two calls of Solve(), bit for bit
  (the same operations on each), but each pass over the factor and over K serves both. */
  void SolveTwo(const Vec& rx1, const Vec& ry1, const Vec& rz1, Vec& x1, Vec& y1, Vec& z1,
                const Vec& rx2, const Vec& ry2, const Vec& rz2, Vec& x2, Vec& y2, Vec& z2,
                int refinement_steps, double refinement_tolerance) const {
    const int n = f_.n, me = f_.me, mi = f_.mi;
    Stack(rx1, ry1, rz1, rhs_[0]);
    Stack(rx2, ry2, rz2, rhs_[1]);
    v_[0] = rhs_[0];
    v_[1] = rhs_[1];
    ldl_.Solve(v_[0], v_[1]);
    const double norm[2] = {InfNorm(rhs_[0]), InfNorm(rhs_[1])};
    bool active[2] = {true, true};
    for (int step = 0; step < refinement_steps && (active[0] || active[1]); ++step) {
      if (active[0] && active[1]) {
        ResidualTwo();
      } else {
        Residual(active[0] ? 0 : 1);
      }
      for (int c = 0; c < 2; ++c) {
        if (active[c] && InfNorm(res_[c]) <= refinement_tolerance * std::max(1.0, norm[c])) {
          active[c] = false;
        }
      }
      if (active[0] && active[1]) {
        ldl_.Solve(res_[0], res_[1]);
      } else if (active[0] || active[1]) {
        ldl_.Solve(res_[active[0] ? 0 : 1]);
      }
      for (int c = 0; c < 2; ++c) {
        if (active[c]) v_[c] += res_[c];
      }
    }
    x1 = v_[0].head(n);
    y1 = v_[0].segment(n, me);
    z1 = v_[0].tail(mi);
    x2 = v_[1].head(n);
    y2 = v_[1].segment(n, me);
    z2 = v_[1].tail(mi);
  }

 private:
  static constexpr double kDynamicEpsilon = 1e-13;
  static constexpr double kDynamicDelta = 2e-7;

  void Stack(const Vec& rx, const Vec& ry, const Vec& rz, Vec& out) const {
    const int n = f_.n, me = f_.me, mi = f_.mi;
    out.resize(n + me + mi);
    out.head(n) = rx;
    out.segment(n, me) = ry;
    out.tail(mi) = rz;
  }

  /** res_[c] = rhs_[c] - K0 v_[c], with K0 the unregularized matrix: the assembled K_
  (symmetric, both triangles stored) less its static regularization. One pass over K_'s
  columns, read as rows (K_ is symmetric): each entry of the residual is accumulated in a
  register, in the same order as a column-by-column scatter would. (Exactly so when P is exactly
  symmetric; Validate() allows 1e-12 of asymmetry, and then this is the residual of K_', the
  same matrix up to that rounding.) */
  void Residual(int c) const {
    const int dim = static_cast<int>(v_[c].size());
    res_[c].resize(dim);
    const int* outer = K_.outerIndexPtr();
    const int* inner = K_.innerIndexPtr();
    const double* values = K_.valuePtr();
    const double* v = v_[c].data();
    const double* b = rhs_[c].data();
    double* r = res_[c].data();
    for (int i = 0; i < dim; ++i) {
      double ri = b[i];
      for (int p = outer[i]; p < outer[i + 1]; ++p) ri -= values[p] * v[inner[p]];
      r[i] = ri;
    }
    for (int i = 0; i < f_.n; ++i) r[i] += reg_ * v[i];
    for (int i = f_.n; i < dim; ++i) r[i] -= reg_ * v[i];
  }

  /** Residual(0) and Residual(1) in one pass over K_ (the same operations on each). */
  void ResidualTwo() const {
    const int dim = static_cast<int>(v_[0].size());
    res_[0].resize(dim);
    res_[1].resize(dim);
    const int* outer = K_.outerIndexPtr();
    const int* inner = K_.innerIndexPtr();
    const double* values = K_.valuePtr();
    const double* v0 = v_[0].data();
    const double* v1 = v_[1].data();
    const double* b0 = rhs_[0].data();
    const double* b1 = rhs_[1].data();
    double* r0 = res_[0].data();
    double* r1 = res_[1].data();
    for (int i = 0; i < dim; ++i) {
      double a = b0[i], b = b1[i];
      for (int p = outer[i]; p < outer[i + 1]; ++p) {
        const double k = values[p];
        const int j = inner[p];
        a -= k * v0[j];
        b -= k * v1[j];
      }
      r0[i] = a;
      r1[i] = b;
    }
    for (int i = 0; i < f_.n; ++i) {
      r0[i] += reg_ * v0[i];
      r1[i] += reg_ * v1[i];
    }
    for (int i = f_.n; i < dim; ++i) {
      r0[i] -= reg_ * v0[i];
      r1[i] -= reg_ * v1[i];
    }
  }

  const StandardForm& f_;
  const ProductCone& cone_;
  SparseMatrix K_;
  std::vector<double> base_;
  std::vector<int> diag_;
  std::vector<std::vector<int>> soc_index_;
  Eigen::VectorXi signs_;
  QuasiDefiniteLdl ldl_;
  double reg_{0.0};
  mutable Vec rhs_[2], v_[2], res_[2];
};

}  // namespace

QpResult SolveQp(const QpProblem& problem, const QpOptions& options,
                 const QpWarmStart& warm_start) {
  Validate(problem, options, warm_start);
  StandardForm f = Convert(problem);
  Equilibrate(f, options.equilibration_iterations);
  const int n = f.n, me = f.me, mi = f.mi, mo = f.mo;
  const int ma = static_cast<int>(problem.A.rows());
  const int mg = static_cast<int>(problem.G.rows());
  const int num_cones = static_cast<int>(problem.cones.size());

  ProductCone cone(mo, f.soc_start, f.soc_dim);
  AugmentedKkt kkt(f, cone);
  const double reg = options.regularization;

  QpResult result;
  Vec x(n), y(me), z(mi), s(mi);
  double tau = 1.0, kappa = 1.0;

  // The multipliers in the user's terms (divided by t), and the Farkas certificate they give
  // (normalized to a largest entry of 1).
  auto user_duals = [&](double t, Vec& yu, Vec& zu, std::vector<Vec>& wu) {
    const Vec yo = f.ee.cwiseProduct(y) / (f.c * t);
    const Vec zo = f.ei.cwiseProduct(z) / (f.c * t);
    yu = yo.head(ma);
    zu = Vec::Zero(mg);
    for (size_t k = 0; k < f.eq_from_g.size(); ++k) zu[f.eq_from_g[k]] += yo[ma + k];
    for (int k = 0; k < mo; ++k) zu[f.in_row[k]] += f.in_sign[k] * zo[k];
    wu.assign(num_cones, Vec());
    for (int k = 0; k < num_cones; ++k) wu[k] = zo.segment(f.soc_start[k], f.soc_dim[k]);
  };
  auto farkas = [&](Vec& yu, Vec& zu, std::vector<Vec>& wu) {
    user_duals(1.0, yu, zu, wu);
    double scale = std::max(InfNorm(yu), InfNorm(zu));
    for (const Vec& w : wu) scale = std::max(scale, InfNorm(w));
    if (scale > 0.0) {
      yu /= scale;
      zu /= scale;
      for (Vec& w : wu) w /= scale;
    }
    return CheckFarkas(problem, yu, zu, wu);
  };
  auto finish_user = [&](QpStatus status, const std::string& message) {
    result.status = status;
    result.message = message;
    const bool certificate =
        status == QpStatus::kPrimalInfeasible || status == QpStatus::kDualInfeasible;
    const double t = certificate ? 1.0 : tau;
    const Vec xo = f.dx.cwiseProduct(x) / t;
    Vec yu, zu;
    std::vector<Vec> wu;
    user_duals(t, yu, zu, wu);
    if (status == QpStatus::kPrimalInfeasible) {
      const FarkasCheck check = farkas(yu, zu, wu);
      result.infeasibility_y = yu;
      result.infeasibility_z = zu;
      result.infeasibility_cone = wu;
      result.infeasibility_radius = check.radius;
      result.infeasibility_radius_l1 = check.radius_l1;
    } else if (status == QpStatus::kDualInfeasible) {
      result.unbounded_direction = xo / std::max(InfNorm(xo), 1e-300);
    }
    if (certificate) {
      result.x = Vec::Zero(n);
      result.y = Vec::Zero(ma);
      result.z = Vec::Zero(mg);
      result.cone_duals.assign(num_cones, Vec());
      for (int k = 0; k < num_cones; ++k) result.cone_duals[k] = Vec::Zero(f.soc_dim[k]);
    } else {
      result.x = xo;
      result.y = yu;
      result.z = zu;
      result.cone_duals = wu;
    }
    // Residuals in the user's terms, from the original data.
    const Vec& xr = result.x;
    result.objective = 0.5 * xr.dot(problem.P * xr) + problem.q.dot(xr);
    double pres = 0.0;
    if (ma > 0) pres = InfNorm(problem.A * xr - problem.b);
    if (mg > 0) {
      const Vec gx = problem.G * xr;
      for (int i = 0; i < gx.size(); ++i) {
        pres = std::max(pres, std::max(problem.l[i] - gx[i], gx[i] - problem.u[i]));
      }
    }
    Vec dres = problem.P * xr + problem.q;
    if (ma > 0) dres += problem.A.transpose() * result.y;
    if (mg > 0) dres += problem.G.transpose() * result.z;
    for (int k = 0; k < num_cones; ++k) {
      const Vec v = problem.cones[k].C * xr + problem.cones[k].d;
      pres = std::max(pres, -ProductCone::Margin(v));
      dres -= problem.cones[k].C.transpose() * result.cone_duals[k];
    }
    result.primal_residual = pres;
    result.dual_residual = InfNorm(dres);
    return result;
  };

  // Initial point.
  if (warm_start.x.size() == 0) {
    Vec e = Vec::Zero(mi);
    cone.AddIdentity(e, 1.0);
    cone.Update(e, e);  // W = I
    if (!kkt.Factor(reg)) {
      return finish_user(QpStatus::kNumericalError, "KKT factorization failed at the initial point");
    }
    // [P Ae' Gi'; Ae 0 0; Gi 0 -I] [x; y; z] = [-q; be; h]: then s = h - Gi x = -z.
    kkt.Solve(-f.q, f.be, f.h, x, y, z, options.refinement_steps,
              options.refinement_tolerance);
    s = -z;
    cone.ShiftToInterior(s);
    cone.ShiftToInterior(z);
  } else {
    x = warm_start.x.cwiseQuotient(f.dx);
    y.setZero();
    if (warm_start.y.size() > 0) {
      y.head(ma) = f.c * warm_start.y.head(ma).cwiseQuotient(f.ee.head(ma));
    }
    s = f.h - f.Gi * x;
    z.setZero();
    if (warm_start.z.size() > 0) {
      for (int k = 0; k < mo; ++k) {
        z[k] = std::max(0.0, f.in_sign[k] * warm_start.z[f.in_row[k]]) * f.c / f.ei[k];
      }
      for (size_t k = 0; k < f.eq_from_g.size(); ++k) {
        y[ma + k] = f.c * warm_start.z[f.eq_from_g[k]] / f.ee[ma + k];
      }
    }
    // Keep the guess but leave the boundary.
    constexpr double kFloor = 1e-2;
    cone.Floor(s, kFloor);
    cone.Floor(z, kFloor);
    kappa = mi > 0 ? s.dot(z) / cone.degree() : 1.0;
  }

  Vec Px, Aex, Gix, Aty, Gtz;
  Vec dx1, dy1, dx2, dy2;
  Vec dx, dy, dz, ds;
  Vec qc;
  double dtau = 0.0, dkappa = 0.0;
  int stalls = 0;
  bool reduced_ok = false;
  // Stops early: the current iterate is returned as inaccurately optimal if it meets the
  // reduced tolerances, else with the given status.
  auto stop = [&](QpStatus status, const std::string& why) {
    if (reduced_ok) return finish_user(QpStatus::kOptimalInaccurate, why);
    return finish_user(status, why);
  };
  const double qn = InfNorm(problem.q);
  double bn = InfNorm(problem.b);
  for (int i = 0; i < problem.l.size(); ++i) {
    if (std::isfinite(problem.l[i])) bn = std::max(bn, std::abs(problem.l[i]));
    if (std::isfinite(problem.u[i])) bn = std::max(bn, std::abs(problem.u[i]));
  }
  for (const SecondOrderCone& c : problem.cones) bn = std::max(bn, InfNorm(c.d));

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
    const double mu = (s.dot(z) + tau * kappa) / (cone.degree() + 1);
    if (!std::isfinite(mu) || !std::isfinite(r_tau)) {
      return finish_user(QpStatus::kNumericalError, "non-finite iterate");
    }
    reduced_ok = false;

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
      result.dual_objective = dobj;
      const double gnorm = std::max(1.0, std::min(std::abs(pobj), std::abs(dobj)));
      reduced_ok = pres <= options.inaccurate_tolerance * pnorm &&
                   dres <= options.inaccurate_tolerance * dnorm &&
                   gap <= options.inaccurate_tolerance * gnorm;
      if (pres <= options.feasibility_tolerance * pnorm &&
          dres <= options.feasibility_tolerance * dnorm && gap <= options.gap_tolerance * gnorm) {
        finish_user(QpStatus::kOptimal, "");
        result.duality_gap = gap;
        return result;
      }
      // Cutoff: a cheap estimate of the proven bound first (the dual value less the 1-norm of
      // the dual residual, in the user's terms, times x_bound), then ProvenLowerBound().
      if (std::isfinite(problem.x_bound) && options.cutoff < kInf && tau > 0.0) {
        const double estimate =
            dobj - r_x.cwiseQuotient(f.dx).lpNorm<1>() / (f.c * tau) * problem.x_bound;
        if (estimate >= options.cutoff) {
          Vec yu, zu;
          std::vector<Vec> wu;
          user_duals(tau, yu, zu, wu);
          const Vec xu = f.dx.cwiseProduct(x) / tau;
          const double lb = ProvenLowerBound(problem, xu, yu, zu, wu, problem.x_bound);
          if (lb >= options.cutoff) {
            finish_user(QpStatus::kCutoff, "the optimum is proven above the cutoff");
            result.dual_objective = lb;
            result.duality_gap = gap;
            return result;
          }
        }
      }
      // Infeasibility certificates (scale-free ratios on the unnormalized iterate).
      if (kappa > tau) {
        if (bz < 0) {
          // (Aty + Gtz) ./ dx and bz are the certificate's r and beta times the cost scale c: a
          // cheap test first, then the check on the user's data (CheckFarkas), which decides.
          const Vec rt = (Aty + Gtz).cwiseQuotient(f.dx);
          const bool bounded = std::isfinite(problem.x_bound);
          const bool candidate =
              bounded ? problem.x_bound * rt.lpNorm<1>() <= -bz
                      : InfNorm(rt) <= options.infeasibility_tolerance * (-bz);
          if (candidate) {
            Vec yu, zu;
            std::vector<Vec> wu;
            const FarkasCheck check = farkas(yu, zu, wu);
            const bool proven =
                bounded ? check.radius >= problem.x_bound
                        : check.radius_l1 >= 0.5 / options.infeasibility_tolerance;
            if (proven) return finish_user(QpStatus::kPrimalInfeasible, "Farkas certificate found");
          }
        }
        if (qx < 0) {
          const double lim = options.infeasibility_tolerance * (-qx / f.c);
          double viol = 0.0;
          for (int k = 0; k < mo; ++k) viol = std::max(viol, Gix[k] / f.ei[k]);
          for (int k = 0; k < cone.num_socs(); ++k) {
            const Vec v = -Gix.segment(f.soc_start[k], f.soc_dim[k]) / f.ei[f.soc_start[k]];
            viol = std::max(viol, -ProductCone::Margin(v));
          }
          if (InfNorm(Px.cwiseQuotient(f.dx)) / f.c <= lim &&
              InfNorm(Aex.cwiseQuotient(f.ee)) <= lim && viol <= lim) {
            return finish_user(QpStatus::kDualInfeasible, "unbounded direction found");
          }
        }
      }
    }
    if (iter == options.max_iterations) break;

    if (!cone.Update(s, z)) return stop(QpStatus::kNumericalError, "iterate left the cone");
    if (!kkt.Factor(reg)) return stop(QpStatus::kNumericalError, "KKT factorization failed");
    const Vec& lambda = cone.lambda();
    // The constant part (dx2, dy2, dz2: the direction per unit change of tau) is solved with
    // the predictor, sharing the passes over the factor (SolveTwo).
    Vec dz2;
    Vec w;
    double denom = 0.0;

    auto direction = [&](double eta, const Vec& xi, double xi_tau, bool predictor) {
      // Complementarity row: lambda o (W dz + W^{-1} ds) = -xi, i.e. ds = -W q - W^2 dz with
      // q = lambda \ xi; hence Gi dx - W^2 dz = -eta r_i + W q (+ h dtau).
      cone.Divide(lambda, xi, qc);
      Vec wq;
      cone.ApplyW(qc, wq);
      Vec dz1;
      if (predictor) {
        kkt.SolveTwo(-f.q, f.be, f.h, dx2, dy2, dz2, -eta * r_x, -eta * r_e, -eta * r_i + wq,
                     dx1, dy1, dz1, options.refinement_steps, options.refinement_tolerance);
        w = f.q + 2.0 * Px / tau;
        denom = w.dot(dx2) + f.be.dot(dy2) + f.h.dot(dz2) - xPx / (tau * tau) - kappa / tau;
      } else {
        kkt.Solve(-eta * r_x, -eta * r_e, -eta * r_i + wq, dx1, dy1, dz1,
                  options.refinement_steps, options.refinement_tolerance);
      }
      dtau = (-eta * r_tau + xi_tau / tau - w.dot(dx1) - f.be.dot(dy1) - f.h.dot(dz1)) / denom;
      dx = dx1 + dtau * dx2;
      dy = dy1 + dtau * dy2;
      dz = dz1 + dtau * dz2;
      // ds from the linearized cone-row equation Gi dx + ds - h dtau = -eta r_i (equal to
      // -W q - W^2 dz in exact arithmetic, without its cancellation when W is extreme).
      ds = -eta * r_i - f.Gi * dx + f.h * dtau;
      // On orthant rows with s_i < z_i (active bounds) that form carries the absolute error
      // of Gi dx, which is large against a tiny s_i: it can point s_i out of the orthant while
      // the complementarity row asks it to grow, and then every step stalls at the boundary
      // (seen on 100-obstacle string fields: s_i = 2e-8, ds_i = -5e-8 from the row against
      // +5e-7 from complementarity; the step shrank 100-fold per iteration to "no progress").
      // There the complementarity row z_i ds_i + s_i dz_i = -xi_i is accurate: dz's error is
      // damped by s_i / z_i < 1. Inactive rows (s_i >= z_i) keep the cone-row form.
      for (int i = 0; i < mo; ++i) {
        if (s[i] < z[i]) ds[i] = -(xi[i] + s[i] * dz[i]) / z[i];
      }
      dkappa = -(xi_tau + kappa * dtau) / tau;
    };
    auto max_step = [&]() {
      double a = std::min(cone.MaxStep(s, ds), cone.MaxStep(z, dz));
      if (dtau < 0) a = std::min(a, -tau / dtau);
      if (dkappa < 0) a = std::min(a, -kappa / dkappa);
      return a;
    };

    // Predictor (affine scaling).
    Vec xi;
    cone.Product(lambda, lambda, xi);
    direction(1.0, xi, tau * kappa, true);
    const double alpha_aff = std::min(1.0, max_step());
    const double sigma = std::pow(1.0 - alpha_aff, 3);
    // Corrector with Mehrotra's second-order term (W^{-1} ds) o (W dz).
    Vec a1, a2, corr;
    cone.ApplyWinv(ds, a1);
    cone.ApplyW(dz, a2);
    cone.Product(a1, a2, corr);
    xi += corr;
    cone.AddIdentity(xi, -sigma * mu);
    const double xi_tau = tau * kappa + dtau * dkappa - sigma * mu;
    direction(1.0 - sigma, xi, xi_tau, false);
    double alpha = std::min(1.0, options.step_fraction * max_step());
    // Second-order blocks: back off if rounding would put an iterate on the boundary.
    for (int back = 0; back < 30 && cone.num_socs() > 0; ++back) {
      if (cone.SafelyInterior(s + alpha * ds, 1e-13) && cone.SafelyInterior(z + alpha * dz, 1e-13)) {
        break;
      }
      alpha *= 0.5;
    }
    if (!std::isfinite(alpha) || !std::isfinite(dtau) || !std::isfinite(dkappa) ||
        !dx.allFinite() || !dy.allFinite() || !dz.allFinite() || !ds.allFinite()) {
      return stop(QpStatus::kNumericalError, "non-finite search direction");
    }
    if (alpha < 1e-10) {
      if (++stalls >= 3) return stop(QpStatus::kNumericalError, "no progress");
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
  return stop(QpStatus::kMaxIterations, "iteration limit reached");
}

}  // namespace clutterfly::optimization
