#include "clutterfly/geometry/closest_point.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

namespace clutterfly::geometry {
namespace {

// Weights below this (relative) count as zero when deciding whether the affine minimizer of a
// corral lies in its relative interior.
constexpr double kWeightTolerance = 1e-12;
constexpr int kMaxMajorIterations = 1000;

// One corral point: its coordinates and an identifier (two indices, for Minkowski differences).
struct CorralPoint {
  Eigen::Vector3d p;
  int id_a;
  int id_b;
};

// Affine minimum-norm point of corral points q_0..q_{k-1}: weights v (sum 1) minimizing
// |sum v_i q_i|. Returns false if the points are affinely dependent (numerically).
bool AffineMinimizer(const std::array<CorralPoint, 4>& corral, int k, std::array<double, 4>* v) {
  if (k == 1) {
    (*v)[0] = 1.0;
    return true;
  }
  const Eigen::Vector3d& q0 = corral[0].p;
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 3> E(3, k - 1);
  for (int i = 1; i < k; ++i) E.col(i - 1) = corral[i].p - q0;
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3> G = E.transpose() * E;
  const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1> rhs = -E.transpose() * q0;
  const Eigen::LDLT<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3>> ldlt(G);
  // Affinely dependent corral: a pivot of G vanishes relative to its diagonal.
  const double diag = G.diagonal().maxCoeff();
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().cwiseAbs().minCoeff() > 1e-14 * diag)) {
    return false;
  }
  const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1> u = ldlt.solve(rhs);
  double sum = 0.0;
  for (int i = 1; i < k; ++i) {
    (*v)[i] = u[i - 1];
    sum += u[i - 1];
  }
  (*v)[0] = 1.0 - sum;
  return u.allFinite();
}

struct WolfeOutcome {
  std::array<CorralPoint, 4> corral;
  std::array<double, 4> weights{};
  int size{0};
  Eigen::Vector3d x{0, 0, 0};
  int iterations{0};
};

// Wolfe's algorithm. `support(x, &point)` must return the point minimizing point.x over the set
// (with its identifiers) and `start` is any point of the set.
template <typename Support>
WolfeOutcome RunWolfe(const CorralPoint& start, Support&& support) {
  WolfeOutcome out;
  out.corral[0] = start;
  out.weights[0] = 1.0;
  out.size = 1;
  out.x = start.p;
  double scale = start.p.squaredNorm();
  while (out.iterations < kMaxMajorIterations) {
    CorralPoint candidate = support(out.x);
    scale = std::max(scale, candidate.p.squaredNorm());
    const double xx = out.x.squaredNorm();
    // Optimality: no point lies strictly below the plane through x orthogonal to x.
    if (xx - out.x.dot(candidate.p) <= kWolfeTolerance * std::max(scale, 1e-300)) break;
    if (xx <= kWolfeTolerance * kWolfeTolerance * scale) break;  // x is the origin
    bool already = false;
    for (int i = 0; i < out.size; ++i) {
      if (out.corral[i].id_a == candidate.id_a && out.corral[i].id_b == candidate.id_b) {
        already = true;
      }
    }
    if (already || out.size == 4) break;  // only round-off can lead here
    ++out.iterations;
    out.corral[out.size] = candidate;
    out.weights[out.size] = 0.0;
    ++out.size;
    const int added = out.size - 1;
    bool added_removed = false;
    // Minor cycle: move towards the affine minimizer until it is inside the corral.
    for (int minor = 0; minor < 8; ++minor) {
      std::array<double, 4> v{};
      if (!AffineMinimizer(out.corral, out.size, &v)) {
        // The new point is affinely dependent on the corral: drop it and stop.
        --out.size;
        added_removed = true;
        break;
      }
      bool interior = true;
      for (int i = 0; i < out.size; ++i) interior = interior && v[i] > kWeightTolerance;
      if (interior) {
        out.weights = v;
        break;
      }
      double theta = 1.0;
      for (int i = 0; i < out.size; ++i) {
        if (v[i] <= kWeightTolerance) {
          const double denom = out.weights[i] - v[i];
          if (denom > 0) theta = std::min(theta, out.weights[i] / denom);
        }
      }
      theta = std::clamp(theta, 0.0, 1.0);
      for (int i = 0; i < out.size; ++i) {
        out.weights[i] = (1.0 - theta) * out.weights[i] + theta * v[i];
      }
      // Remove points whose weight reached zero, keeping the order of the others.
      int kept = 0;
      double total = 0.0;
      for (int i = 0; i < out.size; ++i) {
        if (out.weights[i] > kWeightTolerance) {
          out.corral[kept] = out.corral[i];
          out.weights[kept] = out.weights[i];
          total += out.weights[i];
          ++kept;
        } else if (i == added) {
          added_removed = true;
        }
      }
      if (kept == 0) {  // cannot happen in exact arithmetic; keep the best single point
        kept = 1;
        out.weights[0] = 1.0;
        total = 1.0;
      }
      for (int i = 0; i < kept; ++i) out.weights[i] /= total;
      out.size = kept;
    }
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int i = 0; i < out.size; ++i) x += out.weights[i] * out.corral[i].p;
    out.x = x;
    if (added_removed) break;  // no progress possible: the candidate was rejected
  }
  return out;
}

void CheckPoints(const Eigen::Ref<const Eigen::Matrix3Xd>& points, const char* what) {
  if (points.cols() == 0) {
    throw std::invalid_argument(std::string(what) + ": no points; expected at least one");
  }
  if (!points.allFinite()) {
    throw std::invalid_argument(std::string(what) + ": points must be finite");
  }
}

MinimumNormPointResult Finish(const WolfeOutcome& w, const Eigen::Vector3d& offset) {
  MinimumNormPointResult r;
  r.point = w.x + offset;
  r.distance = w.x.norm();
  r.support_size = w.size;
  for (int i = 0; i < w.size; ++i) {
    r.support[i] = w.corral[i].id_a;
    r.weights[i] = w.weights[i];
  }
  r.iterations = w.iterations;
  return r;
}

MinimumNormPointResult ClosestImpl(const Eigen::Ref<const Eigen::Matrix3Xd>& points,
                                   const Eigen::Vector3d& query) {
  const Eigen::Index n = points.cols();
  // Start at the point nearest the query.
  int best = 0;
  double best_norm = (points.col(0) - query).squaredNorm();
  for (Eigen::Index j = 1; j < n; ++j) {
    const double d = (points.col(j) - query).squaredNorm();
    if (d < best_norm) {
      best_norm = d;
      best = static_cast<int>(j);
    }
  }
  const CorralPoint start{points.col(best) - query, best, 0};
  const WolfeOutcome w = RunWolfe(start, [&](const Eigen::Vector3d& x) {
    int arg = 0;
    double lowest = points.col(0).dot(x);
    for (Eigen::Index j = 1; j < n; ++j) {
      const double value = points.col(j).dot(x);
      if (value < lowest) {
        lowest = value;
        arg = static_cast<int>(j);
      }
    }
    return CorralPoint{points.col(arg) - query, arg, 0};
  });
  return Finish(w, query);
}

MinimumNormPointResult InFrameImpl(const Eigen::Ref<const Eigen::Matrix3Xd>& points,
                                   const Eigen::Matrix3d& M, const Eigen::Vector3d& c) {
  const Eigen::Index n = points.cols();
  int best = 0;
  double best_norm = (M * (points.col(0) - c)).squaredNorm();
  for (Eigen::Index j = 1; j < n; ++j) {
    const double d = (M * (points.col(j) - c)).squaredNorm();
    if (d < best_norm) {
      best_norm = d;
      best = static_cast<int>(j);
    }
  }
  const CorralPoint start{M * (points.col(best) - c), best, 0};
  const WolfeOutcome w = RunWolfe(start, [&](const Eigen::Vector3d& x) {
    // argmin_j (M (p_j - c)).x = argmin_j p_j.(M^T x).
    const Eigen::Vector3d y = M.transpose() * x;
    int arg = 0;
    double lowest = points.col(0).dot(y);
    for (Eigen::Index j = 1; j < n; ++j) {
      const double value = points.col(j).dot(y);
      if (value < lowest) {
        lowest = value;
        arg = static_cast<int>(j);
      }
    }
    return CorralPoint{M * (points.col(arg) - c), arg, 0};
  });
  return Finish(w, Eigen::Vector3d::Zero());
}

}  // namespace

MinimumNormPointResult MinimumNormPointInFrame(const Eigen::Ref<const Eigen::Matrix3Xd>& points,
                                               const Eigen::Matrix3d& M,
                                               const Eigen::Vector3d& c) {
  CheckPoints(points, "MinimumNormPointInFrame");
  if (!M.allFinite() || !c.allFinite()) {
    throw std::invalid_argument("MinimumNormPointInFrame: M and c must be finite");
  }
  return InFrameImpl(points, M, c);
}

MinimumNormPointResult MinimumNormPoint(const Eigen::Ref<const Eigen::Matrix3Xd>& points) {
  CheckPoints(points, "MinimumNormPoint");
  return ClosestImpl(points, Eigen::Vector3d::Zero());
}

MinimumNormPointResult ClosestPointInHull(const Eigen::Ref<const Eigen::Matrix3Xd>& points,
                                          const Eigen::Vector3d& query) {
  CheckPoints(points, "ClosestPointInHull");
  if (!query.allFinite()) {
    throw std::invalid_argument("ClosestPointInHull: query must be finite");
  }
  return ClosestImpl(points, query);
}

HullDistanceResult HullDistance(const Eigen::Ref<const Eigen::Matrix3Xd>& P,
                                const Eigen::Ref<const Eigen::Matrix3Xd>& Q) {
  CheckPoints(P, "HullDistance (P)");
  CheckPoints(Q, "HullDistance (Q)");
  const Eigen::Index np = P.cols();
  const Eigen::Index nq = Q.cols();
  auto support = [&](const Eigen::Vector3d& x) {
    // argmin over p - q of (p - q).x = argmin_p p.x and argmax_q q.x.
    int ip = 0;
    double low = P.col(0).dot(x);
    for (Eigen::Index j = 1; j < np; ++j) {
      const double value = P.col(j).dot(x);
      if (value < low) {
        low = value;
        ip = static_cast<int>(j);
      }
    }
    int iq = 0;
    double high = Q.col(0).dot(x);
    for (Eigen::Index j = 1; j < nq; ++j) {
      const double value = Q.col(j).dot(x);
      if (value > high) {
        high = value;
        iq = static_cast<int>(j);
      }
    }
    return CorralPoint{P.col(ip) - Q.col(iq), ip, iq};
  };
  // Start with the difference of the centroids' nearest support pair.
  const Eigen::Vector3d direction = P.rowwise().mean() - Q.rowwise().mean();
  const WolfeOutcome w = RunWolfe(support(direction), support);
  HullDistanceResult r;
  r.distance = w.x.norm();
  for (int i = 0; i < w.size; ++i) {
    r.point_p += w.weights[i] * P.col(w.corral[i].id_a);
    r.point_q += w.weights[i] * Q.col(w.corral[i].id_b);
  }
  r.iterations = w.iterations;
  return r;
}

}  // namespace clutterfly::geometry
