#include "clutterfly/verification/hull_distance.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

namespace clutterfly::verification {
namespace {

// One simplex vertex of the Minkowski difference: w = a[ia] - b[ib].
struct SimplexVertex {
  Eigen::Vector3d w;
  int ia;
  int ib;
};

int SupportIndex(const Eigen::Ref<const Eigen::Matrix3Xd>& points, const Eigen::Vector3d& dir) {
  int best = 0;
  double best_value = points.col(0).dot(dir);
  for (int i = 1; i < points.cols(); ++i) {
    const double value = points.col(i).dot(dir);
    if (value > best_value) {
      best_value = value;
      best = i;
    }
  }
  return best;
}

// Weights of the projection of the origin onto the affine hull of the points w[idx[0..k-1]].
// Returns false when those points are affinely dependent (the lower faces cover that case) or
// when the projection is not in the relative interior (some weight <= 0).
bool ProjectOntoFace(const SimplexVertex* s, const int* idx, int k, double* lambda) {
  if (k == 1) {
    lambda[0] = 1.0;
    return true;
  }
  const Eigen::Vector3d& w0 = s[idx[0]].w;
  const int m = k - 1;
  Eigen::Vector3d d[3];
  for (int i = 0; i < m; ++i) d[i] = s[idx[i + 1]].w - w0;
  double mu[3] = {0.0, 0.0, 0.0};
  if (m == 1) {
    const double g = d[0].squaredNorm();
    const double scale = w0.squaredNorm() + s[idx[1]].w.squaredNorm();
    if (!(g > 1e-24 * scale) || g == 0.0) return false;
    mu[0] = -d[0].dot(w0) / g;
  } else if (m == 2) {
    const double g00 = d[0].squaredNorm(), g11 = d[1].squaredNorm(), g01 = d[0].dot(d[1]);
    const double det = g00 * g11 - g01 * g01;
    if (!(det > 1e-12 * g00 * g11)) return false;
    const double r0 = -d[0].dot(w0), r1 = -d[1].dot(w0);
    mu[0] = (r0 * g11 - r1 * g01) / det;
    mu[1] = (r1 * g00 - r0 * g01) / det;
  } else {
    Eigen::Matrix3d D;
    D << d[0], d[1], d[2];
    const double det = D.determinant();
    const double volume_scale = d[0].norm() * d[1].norm() * d[2].norm();
    if (!(std::abs(det) > 1e-9 * volume_scale)) return false;
    // Full-dimensional: solve D mu = -w0 directly (the projection is the origin itself).
    const Eigen::Vector3d sol = D.inverse() * (-w0);
    mu[0] = sol[0];
    mu[1] = sol[1];
    mu[2] = sol[2];
  }
  double sum = 0.0;
  for (int i = 0; i < m; ++i) {
    if (!(mu[i] > 0.0)) return false;
    lambda[i + 1] = mu[i];
    sum += mu[i];
  }
  lambda[0] = 1.0 - sum;
  return lambda[0] > 0.0;
}

// Replaces the simplex by the face of it that holds the point of conv(simplex) nearest the
// origin, and returns that point's weights. Enumerates every face (Johnson's sub-algorithm by
// brute force): the nearest point lies in the relative interior of exactly one face, where it is
// that face's affine projection, and every candidate is a point of the hull, so the candidate of
// least norm is the answer. Vertices are always candidates, so this never fails.
void ReduceSimplex(SimplexVertex* s, int& n, double* lambda) {
  double best_norm = std::numeric_limits<double>::infinity();
  int best_idx[4] = {0, 0, 0, 0};
  double best_lambda[4] = {1.0, 0.0, 0.0, 0.0};
  int best_k = 1;
  for (int mask = 1; mask < (1 << n); ++mask) {
    int idx[4] = {0, 0, 0, 0};
    int k = 0;
    for (int i = 0; i < n; ++i) {
      if (mask & (1 << i)) idx[k++] = i;
    }
    double lam[4];
    if (!ProjectOntoFace(s, idx, k, lam)) continue;
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int i = 0; i < k; ++i) x += lam[i] * s[idx[i]].w;
    const double norm = x.squaredNorm();
    if (norm < best_norm) {
      best_norm = norm;
      best_k = k;
      for (int i = 0; i < k; ++i) {
        best_idx[i] = idx[i];
        best_lambda[i] = lam[i];
      }
    }
  }
  SimplexVertex reduced[4];
  for (int i = 0; i < best_k; ++i) {
    reduced[i] = s[best_idx[i]];
    lambda[i] = best_lambda[i];
  }
  for (int i = 0; i < best_k; ++i) s[i] = reduced[i];
  n = best_k;
}

double MaxAbsCoefficient(const Eigen::Ref<const Eigen::Matrix3Xd>& p) {
  return p.cwiseAbs().maxCoeff();
}

void CheckPoints(const Eigen::Ref<const Eigen::Matrix3Xd>& p, const char* name) {
  if (p.cols() == 0) {
    throw std::invalid_argument(std::string("DistanceBetweenHulls: point set '") + name +
                                "' is empty; expected at least one point");
  }
  if (!p.allFinite()) {
    throw std::invalid_argument(std::string("DistanceBetweenHulls: point set '") + name +
                                "' has a non-finite coordinate; expected finite metres");
  }
}

}  // namespace

namespace internal {

HullDistance DistanceBetweenHullsUnchecked(const Eigen::Ref<const Eigen::Matrix3Xd>& a,
                                           const Eigen::Ref<const Eigen::Matrix3Xd>& b,
                                           const HullDistanceOptions& options) {
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  // Rounding allowance for the support-plane bound: every |a - b| is at most 2 sqrt(3) scale,
  // and a dot product of such vectors is off by a few ulps of that.
  const double scale = std::max(MaxAbsCoefficient(a), MaxAbsCoefficient(b));
  const double rounding = 32.0 * kEps * scale;

  HullDistance result;
  SimplexVertex s[4];
  double lambda[4] = {1.0, 0.0, 0.0, 0.0};
  s[0] = {a.col(0) - b.col(0), 0, 0};
  int n = 1;
  Eigen::Vector3d v = s[0].w;
  result.upper = v.norm();
  result.point_a = a.col(0);
  result.point_b = b.col(0);
  double lower = 0.0;

  for (int iter = 0; iter < options.max_iterations; ++iter) {
    result.iterations = iter + 1;
    const double vn = v.norm();
    if (vn <= options.absolute_tolerance || vn == 0.0) break;  // touching or overlapping
    const int ia = SupportIndex(a, -v);
    const int ib = SupportIndex(b, v);
    const Eigen::Vector3d w = a.col(ia) - b.col(ib);
    // Every z in A - B has v.z >= v.w (w minimizes v.z over the points), so |z| >= v.w / |v|.
    lower = std::max(lower, v.dot(w) / vn - rounding);
    if (lower >= options.stop_above) break;
    if (result.upper - lower <=
        options.absolute_tolerance + options.relative_tolerance * result.upper) {
      break;
    }
    bool repeated = false;
    for (int i = 0; i < n; ++i) repeated |= (s[i].ia == ia && s[i].ib == ib);
    if (repeated) break;  // no new support point: converged as far as rounding allows
    s[n++] = {w, ia, ib};
    ReduceSimplex(s, n, lambda);
    Eigen::Vector3d pa = Eigen::Vector3d::Zero();
    Eigen::Vector3d pb = Eigen::Vector3d::Zero();
    for (int i = 0; i < n; ++i) {
      pa += lambda[i] * a.col(s[i].ia);
      pb += lambda[i] * b.col(s[i].ib);
    }
    v = pa - pb;
    const double new_norm = v.norm();
    if (new_norm < result.upper) {
      result.upper = new_norm;
      result.point_a = pa;
      result.point_b = pb;
    } else {
      break;  // no strict decrease: stagnation from rounding
    }
    if (n == 4) break;  // the origin is inside the tetrahedron: the hulls overlap
  }
  result.lower = std::clamp(lower, 0.0, result.upper);
  return result;
}

}  // namespace internal

HullDistance DistanceBetweenHulls(const Eigen::Ref<const Eigen::Matrix3Xd>& a,
                                  const Eigen::Ref<const Eigen::Matrix3Xd>& b,
                                  const HullDistanceOptions& options) {
  CheckPoints(a, "a");
  CheckPoints(b, "b");
  if (!(options.absolute_tolerance >= 0.0) || !std::isfinite(options.absolute_tolerance)) {
    throw std::invalid_argument("HullDistanceOptions::absolute_tolerance = " +
                                std::to_string(options.absolute_tolerance) +
                                "; expected a finite value >= 0");
  }
  if (!(options.relative_tolerance >= 0.0) || !std::isfinite(options.relative_tolerance)) {
    throw std::invalid_argument("HullDistanceOptions::relative_tolerance = " +
                                std::to_string(options.relative_tolerance) +
                                "; expected a finite value >= 0");
  }
  if (options.max_iterations <= 0) {
    throw std::invalid_argument("HullDistanceOptions::max_iterations = " +
                                std::to_string(options.max_iterations) + "; expected > 0");
  }
  return internal::DistanceBetweenHullsUnchecked(a, b, options);
}

}  // namespace clutterfly::verification
