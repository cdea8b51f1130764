#include "clutterfly/planning/dense_cone_qp.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/QR>

namespace clutterfly::planning {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/** A row (or cone block) of G Z below this times the norm of its row of G is taken as constant:
the equalities fix it, and what is left is rounding (rest-to-rest ends: the velocity's end control
points), which scaled to unit norm would blow up. */
constexpr double kConstant = 1e-10;

using Eigen::MatrixXd;
using Eigen::VectorXd;

/** The cone K = R+^num_linear x Q^(sizes[0]) x ...: rows [0, num_linear) then each cone's rows. */
struct ConeProduct {
  int num_linear{0};
  std::vector<int> offset;  // first row of each second-order cone
  std::vector<int> size;
  int rows() const { return num_linear + (size.empty() ? 0 : offset.back() + size.back() - num_linear); }
  /** Degree: the number of ones in the identity's norm (orthant rows + cones). */
  int degree() const { return num_linear + static_cast<int>(size.size()); }

  /** Smallest "eigenvalue" of v: min over rows of the orthant, v0 - |v1| over the cones. */
  double MinEigen(const VectorXd& v) const {
    double m = kInf;
    for (int i = 0; i < num_linear; ++i) m = std::min(m, v(i));
    for (size_t k = 0; k < size.size(); ++k) {
      const auto b = v.segment(offset[k], size[k]);
      m = std::min(m, b(0) - b.tail(size[k] - 1).norm());
    }
    return m;
  }
  void AddIdentity(VectorXd* v, double c) const {
    for (int i = 0; i < num_linear; ++i) (*v)(i) += c;
    for (size_t k = 0; k < size.size(); ++k) (*v)(offset[k]) += c;
  }
  /** Largest alpha with v + alpha dv in K (v in its interior); infinity when the ray stays in. */
  double MaxStep(const VectorXd& v, const VectorXd& dv) const {
    double alpha = kInf;
    for (int i = 0; i < num_linear; ++i) {
      if (dv(i) < 0.0) alpha = std::min(alpha, -v(i) / dv(i));
    }
    for (size_t k = 0; k < size.size(); ++k) {
      const int o = offset[k];
      const int p = size[k];
      const double x0 = v(o);
      const double d0 = dv(o);
      const auto x1 = v.segment(o + 1, p - 1);
      const auto d1 = dv.segment(o + 1, p - 1);
      // (x0 + a d0)^2 - |x1 + a d1|^2 = A a^2 + 2 B a + c, c > 0; the ray leaves the cone once,
      // at the smallest positive root, c / (-B + sqrt(B^2 - A c)) (the stable form).
      const double d1n = d1.norm();
      if (d0 >= d1n) continue;
      const double A = d0 * d0 - d1n * d1n;
      const double B = x0 * d0 - x1.dot(d1);
      const double c = std::max(x0 * x0 - x1.squaredNorm(), 0.0);
      // The ray does leave (d is not in Q), so the discriminant is >= 0 up to rounding.
      const double disc = std::max(B * B - A * c, 0.0);
      const double den = -B + std::sqrt(disc);
      if (den > 0.0) alpha = std::min(alpha, c / den);
      if (d0 < 0.0) alpha = std::min(alpha, -x0 / d0);
    }
    return alpha;
  }
  /** Jordan product u o v. */
  VectorXd Product(const VectorXd& u, const VectorXd& v) const {
    VectorXd out(u.size());
    for (int i = 0; i < num_linear; ++i) out(i) = u(i) * v(i);
    for (size_t k = 0; k < size.size(); ++k) {
      const int o = offset[k];
      const int p = size[k];
      out(o) = u.segment(o, p).dot(v.segment(o, p));
      out.segment(o + 1, p - 1) = u(o) * v.segment(o + 1, p - 1) + v(o) * u.segment(o + 1, p - 1);
    }
    return out;
  }
  /** u with lambda o u = r (lambda in the interior). */
  VectorXd Divide(const VectorXd& lambda, const VectorXd& r) const {
    VectorXd out(r.size());
    for (int i = 0; i < num_linear; ++i) out(i) = r(i) / lambda(i);
    for (size_t k = 0; k < size.size(); ++k) {
      const int o = offset[k];
      const int p = size[k];
      const double l0 = lambda(o);
      const auto l1 = lambda.segment(o + 1, p - 1);
      const double det = l0 * l0 - l1.squaredNorm();
      const double u0 = (l0 * r(o) - l1.dot(r.segment(o + 1, p - 1))) / det;
      out(o) = u0;
      out.segment(o + 1, p - 1) = (r.segment(o + 1, p - 1) - u0 * l1) / l0;
    }
    return out;
  }
};

/** Nesterov-Todd scaling W (symmetric) with W z = W^-1 s = lambda, per block: the orthant's
diag(sqrt(s / z)); a cone's eta (2 v v' - J), a hyperbolic reflection (Vandenberghe 2010, the
CVXOPT notes on Nesterov-Todd scaling). */
struct Scaling {
  VectorXd d;                  // orthant: W = diag(d)
  std::vector<double> eta;     // cones
  std::vector<VectorXd> w;     // cones: v with v'Jv = 1
  VectorXd lambda;

  /** False when s or z has left the interior (numerically). */
  bool Compute(const ConeProduct& K, const VectorXd& s, const VectorXd& z) {
    d.resize(K.num_linear);
    lambda.resize(s.size());
    for (int i = 0; i < K.num_linear; ++i) {
      if (!(s(i) > 0.0) || !(z(i) > 0.0)) return false;
      d(i) = std::sqrt(s(i) / z(i));
      lambda(i) = std::sqrt(s(i) * z(i));
    }
    eta.resize(K.size.size());
    w.resize(K.size.size());
    for (size_t k = 0; k < K.size.size(); ++k) {
      const int o = K.offset[k];
      const int p = K.size[k];
      const auto sk = s.segment(o, p);
      const auto zk = z.segment(o, p);
      const double sj = sk(0) * sk(0) - sk.tail(p - 1).squaredNorm();
      const double zj = zk(0) * zk(0) - zk.tail(p - 1).squaredNorm();
      if (!(sj > 0.0) || !(zj > 0.0) || !(sk(0) > 0.0) || !(zk(0) > 0.0)) return false;
      const VectorXd sb = sk / std::sqrt(sj);
      const VectorXd zb = zk / std::sqrt(zj);
      const double gamma = std::sqrt((1.0 + sb.dot(zb)) / 2.0);
      VectorXd wk(p);
      wk(0) = (sb(0) + zb(0)) / (2 * gamma);
      wk.tail(p - 1) = (sb.tail(p - 1) - zb.tail(p - 1)) / (2 * gamma);
      eta[k] = std::pow(sj / zj, 0.25);
      // W = eta (2 v v' - J) with v = (w + e) / sqrt(2 (w_0 + 1)) (then W^2 = eta^2 (2 w w' - J)).
      wk(0) += 1.0;
      w[k] = wk / std::sqrt(2.0 * wk(0));
    }
    lambda = Apply(K, z, false);
    return true;
  }
  /** W v (inverse false) or W^-1 v (inverse true), v a vector of K's rows. */
  VectorXd Apply(const ConeProduct& K, const VectorXd& v, bool inverse) const {
    VectorXd out(v.size());
    for (int i = 0; i < K.num_linear; ++i) out(i) = inverse ? v(i) / d(i) : v(i) * d(i);
    for (size_t k = 0; k < K.size.size(); ++k) {
      const int o = K.offset[k];
      const int p = K.size[k];
      // W = eta (2 v v' - J); W^-1 = (2 (Jv)(Jv)' - J) / eta: with u = v or Jv,
      // (2 u u' - J) x = (2 (u'x) u_0 - x_0, 2 (u'x) u_i + x_i).
      const double* wk = w[k].data();
      const double* x = v.data() + o;
      double* y = out.data() + o;
      const double sign = inverse ? -1.0 : 1.0;
      double dot = wk[0] * x[0];
      for (int i = 1; i < p; ++i) dot += sign * wk[i] * x[i];
      const double f = inverse ? 1.0 / eta[k] : eta[k];
      y[0] = f * (2.0 * dot * wk[0] - x[0]);
      for (int i = 1; i < p; ++i) y[i] = f * (2.0 * dot * sign * wk[i] + x[i]);
    }
    return out;
  }
  /** W^-1 M into *out (M.rows() x M.cols(), preallocated), row blocks as in Apply. */
  void ApplyInverseRows(const ConeProduct& K, const MatrixXd& M, MatrixXd* out) const {
    for (int i = 0; i < K.num_linear; ++i) out->row(i) = M.row(i) / d(i);
    Eigen::RowVectorXd c(M.cols());
    for (size_t k = 0; k < K.size.size(); ++k) {
      const int o = K.offset[k];
      const int p = K.size[k];
      const VectorXd& wk = w[k];
      // u = J v: c = 2 u'M_k; rows (c u_0 - M_0, c u_i + M_i) / eta.
      c.noalias() = wk(0) * M.row(o);
      for (int i = 1; i < p; ++i) c.noalias() -= wk(i) * M.row(o + i);
      c *= 2.0;
      const double f = 1.0 / eta[k];
      out->row(o).noalias() = f * (wk(0) * c - M.row(o));
      for (int i = 1; i < p; ++i) out->row(o + i).noalias() = f * (M.row(o + i) - wk(i) * c);
    }
  }
};

double InfNorm(const VectorXd& v) { return v.size() == 0 ? 0.0 : v.cwiseAbs().maxCoeff(); }

}  // namespace

optimization::QpResult SolveDenseConeQp(const optimization::QpProblem& problem, const DenseConeQpOptions& options) {
  using optimization::QpStatus;
  const int n = problem.num_variables();
  auto size_error = [](const std::string& field, long got, long expected) {
    throw std::invalid_argument("SolveDenseConeQp: " + field + " has " + std::to_string(got) + "; expected " +
                                std::to_string(expected));
  };
  if (problem.P.rows() != n || problem.P.cols() != n) size_error("QpProblem.P rows", problem.P.rows(), n);
  if (problem.A.rows() > 0 && problem.A.cols() != n) size_error("QpProblem.A columns", problem.A.cols(), n);
  if (problem.A.rows() != problem.b.size()) size_error("QpProblem.b entries", problem.b.size(), problem.A.rows());
  if (problem.G.rows() > 0 && problem.G.cols() != n) size_error("QpProblem.G columns", problem.G.cols(), n);
  if (problem.G.rows() != problem.l.size()) size_error("QpProblem.l entries", problem.l.size(), problem.G.rows());
  if (problem.G.rows() != problem.u.size()) size_error("QpProblem.u entries", problem.u.size(), problem.G.rows());
  for (const optimization::SecondOrderCone& c : problem.cones) {
    if (c.C.cols() != n) size_error("a cone's C columns", c.C.cols(), n);
    if (c.C.rows() != c.d.size() || c.C.rows() < 1) size_error("a cone's d entries", c.d.size(), c.C.rows());
  }
  if (options.max_iterations < 1 || !(options.tolerance > 0.0) || !(options.gap_tolerance > 0.0) || !(options.inaccurate_tolerance > 0.0) || !(options.step_fraction > 0.0) ||
      !(options.step_fraction < 1.0)) {
    throw std::invalid_argument("SolveDenseConeQp: options out of range");
  }
  optimization::QpResult result;
  result.status = QpStatus::kNumericalError;

  // The equalities: A's rows and G's rows with l == u.
  const MatrixXd Gd = problem.G.rows() > 0 ? MatrixXd(problem.G) : MatrixXd(0, n);
  std::vector<int> eq_rows;
  for (Eigen::Index i = 0; i < Gd.rows(); ++i) {
    if (problem.l(i) == problem.u(i)) eq_rows.push_back(static_cast<int>(i));
  }
  const int m_eq = static_cast<int>(problem.A.rows()) + static_cast<int>(eq_rows.size());
  MatrixXd Aeq(m_eq, n);
  VectorXd beq(m_eq);
  if (problem.A.rows() > 0) {
    Aeq.topRows(problem.A.rows()) = MatrixXd(problem.A);
    beq.head(problem.A.rows()) = problem.b;
  }
  for (size_t r = 0; r < eq_rows.size(); ++r) {
    Aeq.row(problem.A.rows() + static_cast<Eigen::Index>(r)) = Gd.row(eq_rows[r]);
    beq(problem.A.rows() + static_cast<Eigen::Index>(r)) = problem.l(eq_rows[r]);
  }
  VectorXd x0 = VectorXd::Zero(n);
  MatrixXd Z = MatrixXd::Identity(n, n);
  if (m_eq > 0) {
    Eigen::ColPivHouseholderQR<MatrixXd> qr(Aeq.transpose());
    const int rank = static_cast<int>(qr.rank());
    const MatrixXd Q = qr.householderQ() * MatrixXd::Identity(n, n);
    Z = Q.rightCols(n - rank);
    // Least-norm solution within the range of A': x0 = Q1 c with A Q1 c = b (least squares).
    const MatrixXd AQ1 = Aeq * Q.leftCols(rank);
    const VectorXd c = AQ1.colPivHouseholderQr().solve(beq);
    x0 = Q.leftCols(rank) * c;
    if (InfNorm(Aeq * x0 - beq) > 1e-9 * (1.0 + InfNorm(beq))) {
      result.message = "inconsistent equalities";
      result.x = x0;
      return result;
    }
  }
  const int nf = static_cast<int>(Z.cols());

  // The inequalities as h - Gt y in K: orthant rows first (u - g x >= 0, g x - l >= 0), then the cones.
  ConeProduct K;
  std::vector<std::pair<int, double>> linear;  // (row of G, sign): sign +1 for the upper bound
  for (Eigen::Index i = 0; i < Gd.rows(); ++i) {
    if (problem.l(i) == problem.u(i)) continue;
    if (std::isfinite(problem.u(i))) linear.emplace_back(static_cast<int>(i), 1.0);
    if (std::isfinite(problem.l(i))) linear.emplace_back(static_cast<int>(i), -1.0);
  }
  K.num_linear = static_cast<int>(linear.size());
  int rows = K.num_linear;
  for (const optimization::SecondOrderCone& c : problem.cones) {
    K.offset.push_back(rows);
    K.size.push_back(static_cast<int>(c.C.rows()));
    rows += static_cast<int>(c.C.rows());
  }
  MatrixXd Gt(rows, nf);
  VectorXd h(rows);
  {
    const MatrixXd GZ = Gd * Z;
    const VectorXd Gx0 = Gd * x0;
    for (int r = 0; r < K.num_linear; ++r) {
      const auto [i, sign] = linear[static_cast<size_t>(r)];
      // sign * (bound - g x) >= 0 with bound u (sign +1) or l (sign -1).
      const double bound = sign > 0 ? problem.u(i) : problem.l(i);
      Gt.row(r) = sign * GZ.row(i);
      h(r) = sign * (bound - Gx0(i));
      const double norm = Gt.row(r).norm();
      if (norm <= kConstant * Gd.row(i).norm()) {
        Gt.row(r).setZero();  // constant on the equalities' solutions (up to rounding)
      } else {
        Gt.row(r) /= norm;
        h(r) /= norm;
      }
    }
    for (size_t k = 0; k < problem.cones.size(); ++k) {
      const optimization::SecondOrderCone& c = problem.cones[k];
      const MatrixXd C(c.C);
      const int o = K.offset[k];
      const int p = K.size[k];
      // C x + d = (C x0 + d) + C Z y = h - Gt y.
      Gt.middleRows(o, p) = -(C * Z);
      h.segment(o, p) = C * x0 + c.d;
      const double norm = Gt.middleRows(o, p).norm();
      if (norm <= kConstant * C.norm()) {
        Gt.middleRows(o, p).setZero();
      } else {
        Gt.middleRows(o, p) /= norm;
        h.segment(o, p) /= norm;
      }
    }
  }
  // The reduced objective, scaled to unit size.
  const MatrixXd P(problem.P);
  MatrixXd Pt = Z.transpose() * P * Z;
  VectorXd qt = Z.transpose() * (P * x0 + problem.q);
  const double objective_scale = std::max({1e-300, Pt.size() > 0 ? Pt.cwiseAbs().maxCoeff() : 0.0, InfNorm(qt)});
  Pt /= objective_scale;
  qt /= objective_scale;
  auto finish = [&](const VectorXd& y, QpStatus status, int iterations) {
    result.status = status;
    result.iterations = iterations;
    result.x = x0 + Z * y;
    result.objective = 0.5 * result.x.dot(P * result.x) + problem.q.dot(result.x);
    return result;
  };
  if (nf == 0) {
    // The equalities fix the point: feasible or not.
    const bool inside = rows == 0 || K.MinEigen(h) >= -options.tolerance * std::max(1.0, InfNorm(h));
    return finish(VectorXd(0), inside ? QpStatus::kOptimal : QpStatus::kPrimalInfeasible, 0);
  }
  if (rows == 0) {
    // An equality-constrained QP: one solve.
    Eigen::LDLT<MatrixXd> ldlt(Pt);
    const VectorXd y = nf > 0 ? VectorXd(ldlt.solve(-qt)) : VectorXd(0);
    if (nf > 0 && (ldlt.info() != Eigen::Success || InfNorm(Pt * y + qt) > 1e-9 * (1 + InfNorm(qt)))) {
      return finish(y, QpStatus::kNumericalError, 1);
    }
    return finish(y, QpStatus::kOptimal, 1);
  }

  // The normal matrix P~ + G~' W^-2 G~ = P~ + S'S with S = W^-1 G~, factorized by Cholesky
  // (regularized by a small multiple of its diagonal when that fails).
  Eigen::LLT<MatrixXd> llt;
  MatrixXd normal;
  auto factor = [&](const MatrixXd& S) {
    normal = Pt;
    normal.selfadjointView<Eigen::Lower>().rankUpdate(S.transpose());
    normal.triangularView<Eigen::StrictlyUpper>() = normal.transpose();
    const MatrixXd& M = normal;
    const double diag = std::max(M.diagonal().cwiseAbs().maxCoeff(), 1e-300);
    for (double reg : {0.0, 1e-13, 1e-10, 1e-7}) {
      MatrixXd R = M;
      R.diagonal().array() += reg * diag;
      llt.compute(R);
      if (llt.info() == Eigen::Success) return true;
    }
    return false;
  };

  // Start (CVXOPT's coneqp): the least-squares point with W = I, s and z shifted into K.
  VectorXd y;
  VectorXd s;
  VectorXd z;
  {
    if (!factor(Gt)) return finish(VectorXd::Zero(nf), QpStatus::kNumericalError, 0);
    y = llt.solve(-qt + Gt.transpose() * h);
    z = Gt * y - h;
    s = -z;
    const double as = -K.MinEigen(s);
    if (as >= -1e-8 * std::max(1.0, s.norm())) K.AddIdentity(&s, 1.0 + as);
    const double az = -K.MinEigen(z);
    if (az >= -1e-8 * std::max(1.0, z.norm())) K.AddIdentity(&z, 1.0 + az);
  }
  const double h_scale = std::max(1.0, InfNorm(h));
  const double q_scale = std::max(1.0, InfNorm(qt));
  // Stopped short (the iteration limit, or numerics near the end): kOptimalInaccurate when the
  // iterate meets the reduced tolerance, else `status`.
  auto stop = [&](QpStatus status, int iterations) {
    const VectorXd rx = Pt * y + qt + Gt.transpose() * z;
    const VectorXd rz = Gt * y + s - h;
    const double pobj = 0.5 * y.dot(Pt * y) + qt.dot(y);
    const double tol = options.inaccurate_tolerance;
    const bool close = y.allFinite() && K.MinEigen(s) >= -options.tolerance * h_scale && K.MinEigen(z) >= 0.0 &&
                       InfNorm(rz) <= tol * h_scale && InfNorm(rx) <= tol * q_scale &&
                       s.dot(z) <= tol * std::max(1.0, std::abs(pobj));
    return finish(y, close ? QpStatus::kOptimalInaccurate : status, iterations);
  };
  Scaling W;
  MatrixXd S(rows, nf);
  for (int it = 0; it < options.max_iterations; ++it) {
    const VectorXd rx = Pt * y + qt + Gt.transpose() * z;
    const VectorXd rz = Gt * y + s - h;
    const double gap = s.dot(z);
    const double pobj = 0.5 * y.dot(Pt * y) + qt.dot(y);
    if (InfNorm(rz) <= options.tolerance * h_scale && InfNorm(rx) <= options.tolerance * q_scale &&
        gap <= options.gap_tolerance * std::max(1.0, std::abs(pobj))) {
      return finish(y, QpStatus::kOptimal, it);
    }
    if (!W.Compute(K, s, z)) return stop(QpStatus::kNumericalError, it);
    W.ApplyInverseRows(K, Gt, &S);
    if (!factor(S)) return stop(QpStatus::kNumericalError, it);
    const double mu = gap / K.degree();
    // The Newton system for a complementarity right-hand side rc (lambda o (W dz + W^-1 ds) = rc):
    // with t = lambda \ rc, dz = W^-2 (G dy + rz + W t), M dy = -rx - G' W^-2 (rz + W t),
    // ds = W (t - W dz).
    auto direction = [&](const VectorXd& rc, VectorXd* dy, VectorXd* ds, VectorXd* dz) {
      const VectorXd t = K.Divide(W.lambda, rc);
      const VectorXd v = W.Apply(K, W.Apply(K, rz + W.Apply(K, t, false), true), true);  // W^-2 (rz + W t)
      const VectorXd rhs = -rx - Gt.transpose() * v;
      *dy = llt.solve(rhs);
      *dy += llt.solve(rhs - normal * *dy);  // one step of iterative refinement
      *dz = W.Apply(K, W.Apply(K, Gt * *dy, true), true) + v;
      // ds from the primal equation itself (so that r_z falls by exactly 1 - alpha), not from
      // W (t - W dz), which agrees with it up to the normal equations' rounding.
      *ds = -rz - Gt * *dy;
    };
    VectorXd dy, ds, dz;
    const VectorXd ll = K.Product(W.lambda, W.lambda);
    direction(-ll, &dy, &ds, &dz);
    const double a_aff = std::min(1.0, std::min(K.MaxStep(s, ds), K.MaxStep(z, dz)));
    const double sigma = std::pow(std::max(0.0, 1.0 - a_aff), 3);
    // Mehrotra's correction: the affine step's second-order term, in the scaled variables.
    VectorXd rc = -ll - K.Product(W.Apply(K, ds, true), W.Apply(K, dz, false));
    K.AddIdentity(&rc, sigma * mu);
    direction(rc, &dy, &ds, &dz);
    const double alpha =
        std::min(1.0, options.step_fraction * std::min(K.MaxStep(s, ds), K.MaxStep(z, dz)));
    if (!(alpha > 1e-12) || !dy.allFinite()) return stop(QpStatus::kNumericalError, it);
    y += alpha * dy;
    s += alpha * ds;
    z += alpha * dz;
    // A diverging dual (or primal) iterate: infeasible or unbounded, never optimal.
    if (InfNorm(z) > 1e12 * q_scale || InfNorm(s) > 1e12 * h_scale) {
      return finish(y, QpStatus::kNumericalError, it + 1);
    }
  }
  return stop(QpStatus::kMaxIterations, options.max_iterations);
}

}  // namespace clutterfly::planning
