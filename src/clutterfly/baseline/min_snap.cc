#include "clutterfly/baseline/min_snap.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/SparseCore>
#include <Eigen/SparseLU>

#include "clutterfly/trajectory/bernstein.h"

namespace clutterfly::baseline {
namespace {

constexpr int kDegree = 7;
constexpr int kCoeffs = kDegree + 1;

// d^r/ds^r of s^k at s (falling factorial k (k-1) ... (k-r+1) s^(k-r)).
double MonomialDerivative(int k, int r, double s) {
  if (k < r) return 0.0;
  double f = 1.0;
  for (int i = 0; i < r; ++i) f *= (k - i);
  return f * std::pow(s, k - r);
}

// Q_kl = int_0^1 (d^4/ds^4 s^k)(d^4/ds^4 s^l) ds for monomials on s in [0, 1].
Eigen::Matrix<double, kCoeffs, kCoeffs> SnapGram() {
  Eigen::Matrix<double, kCoeffs, kCoeffs> Q = Eigen::Matrix<double, kCoeffs, kCoeffs>::Zero();
  for (int k = 4; k <= kDegree; ++k) {
    for (int l = 4; l <= kDegree; ++l) {
      const double fk = MonomialDerivative(k, 4, 1.0), fl = MonomialDerivative(l, 4, 1.0);
      Q(k, l) = fk * fl / (k + l - 7);
    }
  }
  return Q;
}

}  // namespace

std::vector<double> DurationsFromNominalSpeed(const std::vector<Eigen::Vector3d>& waypoints,
                                              double speed, double min_duration) {
  if (!(speed > 0.0) || !std::isfinite(speed)) {
    throw std::invalid_argument("DurationsFromNominalSpeed: speed = " + std::to_string(speed) +
                                "; expected a finite value > 0 (m/s)");
  }
  if (!(min_duration > 0.0) || !std::isfinite(min_duration)) {
    throw std::invalid_argument("DurationsFromNominalSpeed: min_duration = " +
                                std::to_string(min_duration) + "; expected a finite value > 0 (s)");
  }
  std::vector<double> durations;
  for (size_t j = 0; j + 1 < waypoints.size(); ++j) {
    durations.push_back(std::max((waypoints[j + 1] - waypoints[j]).norm() / speed, min_duration));
  }
  return durations;
}

MinimumSnapResult MinimumSnapThroughWaypoints(const std::vector<Eigen::Vector3d>& waypoints,
                                              const std::vector<double>& durations,
                                              const MinimumSnapOptions& options) {
  if (waypoints.size() < 2) {
    throw std::invalid_argument("MinimumSnapThroughWaypoints: " + std::to_string(waypoints.size()) +
                                " waypoints; expected at least 2");
  }
  const int N = static_cast<int>(waypoints.size()) - 1;
  if (static_cast<int>(durations.size()) != N) {
    throw std::invalid_argument("MinimumSnapThroughWaypoints: " + std::to_string(durations.size()) +
                                " durations for " + std::to_string(waypoints.size()) +
                                " waypoints; expected " + std::to_string(N));
  }
  for (int j = 0; j < N; ++j) {
    if (!(durations[j] > 0.0) || !std::isfinite(durations[j])) {
      throw std::invalid_argument("MinimumSnapThroughWaypoints: durations[" + std::to_string(j) +
                                  "] = " + std::to_string(durations[j]) +
                                  "; expected a finite value > 0 (s)");
    }
  }
  for (size_t i = 0; i < waypoints.size(); ++i) {
    if (!waypoints[i].allFinite()) {
      throw std::invalid_argument("MinimumSnapThroughWaypoints: waypoint " + std::to_string(i) +
                                  " is not finite");
    }
  }
  const int R = options.continuity_order;
  if (R < 3 || R > 6) {
    throw std::invalid_argument("MinimumSnapOptions::continuity_order = " + std::to_string(R) +
                                "; expected in [3, 6]");
  }

  // Unknowns: monomial coefficients of each piece in normalized time s (8 per piece), the same
  // system for x, y and z (three right-hand sides). Cost sum_j T_j^-7 c_j' Q c_j, weights scaled
  // by their largest so the KKT matrix stays well scaled.
  const int n = kCoeffs * N;
  const int m = 2 * N + 6 + R * (N - 1);
  const auto Q = SnapGram();
  double max_weight = 0.0;
  std::vector<double> weight(N);
  for (int j = 0; j < N; ++j) {
    weight[j] = std::pow(durations[j], -7.0);
    max_weight = std::max(max_weight, weight[j]);
  }
  std::vector<Eigen::Triplet<double>> t;
  for (int j = 0; j < N; ++j) {
    for (int k = 4; k < kCoeffs; ++k) {
      for (int l = 4; l < kCoeffs; ++l) {
        t.emplace_back(kCoeffs * j + k, kCoeffs * j + l, 2.0 * weight[j] / max_weight * Q(k, l));
      }
    }
  }
  Eigen::MatrixX3d rhs = Eigen::MatrixX3d::Zero(n + m, 3);
  int row = n;
  auto add_row = [&](int piece, int r, double s, double scale) {
    for (int k = 0; k < kCoeffs; ++k) {
      const double v = scale * MonomialDerivative(k, r, s);
      if (v != 0.0) {
        t.emplace_back(row, kCoeffs * piece + k, v);
        t.emplace_back(kCoeffs * piece + k, row, v);
      }
    }
  };
  for (int j = 0; j < N; ++j) {  // positions at both ends of each piece
    add_row(j, 0, 0.0, 1.0);
    rhs.row(row++) = waypoints[j].transpose();
    add_row(j, 0, 1.0, 1.0);
    rhs.row(row++) = waypoints[j + 1].transpose();
  }
  for (int r = 1; r <= 3; ++r) {  // at rest at both ends
    add_row(0, r, 0.0, 1.0);
    ++row;
    add_row(N - 1, r, 1.0, 1.0);
    ++row;
  }
  for (int j = 0; j + 1 < N; ++j) {  // continuity of physical derivatives, scaled by T_j^r
    for (int r = 1; r <= R; ++r) {
      const double ratio = std::pow(durations[j] / durations[j + 1], r);
      for (int k = 0; k < kCoeffs; ++k) {
        const double a = MonomialDerivative(k, r, 1.0);
        const double b = -ratio * MonomialDerivative(k, r, 0.0);
        if (a != 0.0) {
          t.emplace_back(row, kCoeffs * j + k, a);
          t.emplace_back(kCoeffs * j + k, row, a);
        }
        if (b != 0.0) {
          t.emplace_back(row, kCoeffs * (j + 1) + k, b);
          t.emplace_back(kCoeffs * (j + 1) + k, row, b);
        }
      }
      ++row;
    }
  }
  Eigen::SparseMatrix<double> K(n + m, n + m);
  K.setFromTriplets(t.begin(), t.end());
  K.makeCompressed();
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(K);
  if (lu.info() != Eigen::Success) {
    // Cannot happen for distinct-or-not waypoints and positive durations (the KKT matrix is
    // nonsingular: see the header); a failure here is a broken invariant.
    throw std::logic_error("MinimumSnapThroughWaypoints: KKT factorization failed: " +
                           lu.lastErrorMessage());
  }
  const Eigen::MatrixX3d solution = lu.solve(rhs);
  const Eigen::MatrixXd to_bernstein = trajectory::MonomialToBernstein(kDegree);
  std::vector<Eigen::MatrixXd> pieces;
  pieces.reserve(N);
  for (int j = 0; j < N; ++j) {
    pieces.push_back(to_bernstein * solution.middleRows(kCoeffs * j, kCoeffs));
  }
  MinimumSnapResult result;
  result.trajectory = trajectory::PiecewisePolynomial(durations, std::move(pieces));
  result.snap_cost = IntegratedSquaredSnap(result.trajectory);
  return result;
}

double IntegratedSquaredSnap(const trajectory::PiecewisePolynomial& trajectory) {
  if (trajectory.empty()) return 0.0;
  if (trajectory.dim() < 3) {
    throw std::invalid_argument("IntegratedSquaredSnap: trajectory has " +
                                std::to_string(trajectory.dim()) + " outputs; expected at least 3");
  }
  const int d = trajectory.degree();
  if (d < 4) return 0.0;
  // Gram matrix of the Bernstein basis of degree d - 4 on [0, 1]: the snap's own basis.
  const Eigen::MatrixXd G = trajectory::BernsteinGramMatrix(d - 4);
  double cost = 0.0;
  for (int j = 0; j < trajectory.num_pieces(); ++j) {
    const Eigen::MatrixXd D4 =
        trajectory::BernsteinDerivative(trajectory.control_points(j).leftCols(3), 4);
    // d^4p/dt^4 = D4(s) / T^4 and dt = T ds: the piece contributes T^-7 int |D4(s)|^2 ds.
    cost += (D4.transpose() * G * D4).trace() * std::pow(trajectory.duration(j), -7.0);
  }
  return cost;
}

}  // namespace clutterfly::baseline
