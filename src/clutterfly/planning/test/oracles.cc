#include "oracles.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>

#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::planning::testing {

namespace {

double Falling(int n, int k) {
  double r = 1.0;
  for (int i = 0; i < k; ++i) r *= (n - i);
  return r;
}

/** Row over the (d+1) monomial coefficients giving p^(o)(s). */
Eigen::RowVectorXd MonomialRow(int d, int o, double s) {
  Eigen::RowVectorXd r = Eigen::RowVectorXd::Zero(d + 1);
  for (int m = o; m <= d; ++m) r(m) = Falling(m, o) * std::pow(s, m - o);
  return r;
}

Eigen::Vector3d EvalPoint(const Eigen::MatrixXd& P, double s) {
  Eigen::MatrixXd b = P;
  const int n = static_cast<int>(P.rows()) - 1;
  for (int r = 1; r <= n; ++r) {
    for (int i = 0; i <= n - r; ++i) b.row(i) = (1.0 - s) * b.row(i) + s * b.row(i + 1);
  }
  return b.row(0).transpose();
}

}  // namespace

KktResult SolveChainKkt(const ChainSpec& spec, const std::vector<PointConstraint>& points) {
  const int N = spec.num_pieces;
  const int d = spec.degree;
  const int r = spec.cost_derivative;
  const int nv = 3 * N * (d + 1);
  auto var = [&](int piece, int dim, int m) { return (piece * 3 + dim) * (d + 1) + m; };
  // Cost matrix per polynomial: Q_mn = m!/(m-r)! n!/(n-r)! / (m+n-2r+1).
  Eigen::MatrixXd Q1 = Eigen::MatrixXd::Zero(d + 1, d + 1);
  for (int m = r; m <= d; ++m) {
    for (int n = r; n <= d; ++n) Q1(m, n) = Falling(m, r) * Falling(n, r) / (m + n - 2 * r + 1);
  }
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(nv, nv);
  for (int j = 0; j < N; ++j) {
    for (int dim = 0; dim < 3; ++dim) H.block(var(j, dim, 0), var(j, dim, 0), d + 1, d + 1) = 2.0 * Q1;
  }
  std::vector<Eigen::RowVectorXd> rows;
  std::vector<double> rhs;
  auto add_row = [&](int piece, int dim, int o, double s, double value, int piece2 = -1,
                     double s2 = 0.0) {
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(nv);
    row.segment(var(piece, dim, 0), d + 1) = MonomialRow(d, o, s);
    if (piece2 >= 0) row.segment(var(piece2, dim, 0), d + 1) -= MonomialRow(d, o, s2);
    rows.push_back(row);
    rhs.push_back(value);
  };
  for (int j = 0; j + 1 < N; ++j) {
    for (int o = 0; o <= spec.continuity_order; ++o) {
      for (int dim = 0; dim < 3; ++dim) add_row(j, dim, o, 1.0, 0.0, j + 1, 0.0);
    }
  }
  for (const BreakpointConstraint& c : spec.constraints) {
    const int k = c.breakpoint;
    const int piece = k < N ? k : N - 1;
    const double s = k < N ? 0.0 : 1.0;
    const bool end = (k == 0 || k == N);
    for (int dim = 0; dim < 3; ++dim) add_row(piece, dim, 0, s, c.position(dim));
    std::optional<Eigen::Vector3d> der[2] = {c.velocity, c.acceleration};
    for (int o = 1; o <= 2; ++o) {
      std::optional<Eigen::Vector3d> v = der[o - 1];
      if (!v && end) v = Eigen::Vector3d::Zero();
      if (!v || o > d) continue;
      for (int dim = 0; dim < 3; ++dim) add_row(piece, dim, o, s, (*v)(dim));
    }
  }
  const int num_plain = static_cast<int>(rows.size());
  for (const PointConstraint& pc : points) {
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(nv);
    for (int dim = 0; dim < 3; ++dim) {
      row.segment(var(pc.piece, dim, 0), d + 1) = pc.a(dim) * MonomialRow(d, 0, pc.s);
    }
    rows.push_back(row);
    rhs.push_back(pc.rhs);
  }
  const int m = static_cast<int>(rows.size());
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(nv + m, nv + m);
  K.topLeftCorner(nv, nv) = H;
  Eigen::VectorXd f = Eigen::VectorXd::Zero(nv + m);
  for (int i = 0; i < m; ++i) {
    K.block(nv + i, 0, 1, nv) = rows[i];
    K.block(0, nv + i, nv, 1) = rows[i].transpose();
    f(nv + i) = rhs[i];
  }
  Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
  KktResult out;
  if (lu.rank() < nv + m) return out;  // redundant or inconsistent constraints
  const Eigen::VectorXd x = lu.solve(f);
  out.solved = true;
  const Eigen::MatrixXd to_bernstein = trajectory::MonomialToBernstein(d);
  for (int j = 0; j < N; ++j) {
    Eigen::MatrixXd mono(d + 1, 3);
    for (int dim = 0; dim < 3; ++dim) mono.col(dim) = x.segment(var(j, dim, 0), d + 1);
    out.control_points.push_back(to_bernstein * mono);
  }
  out.cost = 0.5 * x.head(nv).dot(H * x.head(nv));
  // Stationarity H x + E' lambda = 0 with L = cost + lambda'(E x - f): lambda >= 0 for <=.
  out.point_multipliers = x.segment(nv + num_plain, m - num_plain);
  return out;
}

double SampledSlack(const Eigen::MatrixXd& P, const Eigen::Vector3d& a, double b, int samples) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= samples; ++i) {
    best = std::min(best, b - a.dot(EvalPoint(P, double(i) / samples)));
  }
  return best;
}

std::vector<std::pair<double, double>> LowSlackPoints(const Eigen::MatrixXd& P,
                                                      const Eigen::Vector3d& a, double b,
                                                      double threshold) {
  constexpr int kGrid = 2000;
  std::vector<double> v(kGrid + 1);
  for (int i = 0; i <= kGrid; ++i) v[i] = b - a.dot(EvalPoint(P, double(i) / kGrid));
  std::vector<std::pair<double, double>> out;
  for (int i = 0; i <= kGrid; ++i) {
    const bool left = i == 0 || v[i] <= v[i - 1];
    const bool right = i == kGrid || v[i] <= v[i + 1];
    if (!left || !right || v[i] > threshold + 1e-3) continue;
    // Golden-section refinement on the neighbouring cells.
    double lo = std::max(0.0, double(i - 1) / kGrid), hi = std::min(1.0, double(i + 1) / kGrid);
    auto f = [&](double s) { return b - a.dot(EvalPoint(P, s)); };
    for (int it = 0; it < 80; ++it) {
      const double m1 = lo + (hi - lo) * 0.381966, m2 = hi - (hi - lo) * 0.381966;
      if (f(m1) < f(m2)) {
        hi = m2;
      } else {
        lo = m1;
      }
    }
    const double s = 0.5 * (lo + hi);
    if (f(s) <= threshold) out.emplace_back(s, f(s));
  }
  return out;
}

geometry::HPolytope Box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  return geometry::HPolytope::FromBox(Eigen::AlignedBox3d(lo, hi));
}

BreakpointConstraint At(int k, const Eigen::Vector3d& p) {
  BreakpointConstraint c;
  c.breakpoint = k;
  c.position = p;
  return c;
}

}  // namespace clutterfly::planning::testing
