#include "clutterfly/regions/iris.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

#include "clutterfly/geometry/closest_point.h"

namespace clutterfly::regions {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

std::string Vec(const Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "(%.6g, %.6g, %.6g)", v.x(), v.y(), v.z());
  return buf;
}

void CheckSeed(const std::vector<environment::Obstacle>& obstacles,
               const Eigen::AlignedBox3d& bounds, const Vector3d& seed) {
  if (!seed.allFinite()) throw std::invalid_argument("InflateRegion: seed is not finite");
  if (!bounds.contains(seed)) {
    throw std::invalid_argument("InflateRegion: seed " + Vec(seed) +
                                " lies outside the world bounds " + Vec(bounds.min()) + " - " +
                                Vec(bounds.max()));
  }
  for (const auto& obstacle : obstacles) {
    if (obstacle.halfspaces.num_faces() > 0 && obstacle.halfspaces.MaxViolation(seed) <= 1e-12) {
      throw std::invalid_argument("InflateRegion: seed " + Vec(seed) +
                                  " lies inside inflated obstacle '" + obstacle.name + "'");
    }
  }
}

// Obstacles whose hull can meet the bounds (others can never cut the region).
std::vector<int> RelevantObstacles(const std::vector<environment::Obstacle>& obstacles,
                                   const Eigen::AlignedBox3d& bounds) {
  std::vector<int> out;
  out.reserve(obstacles.size());
  for (int i = 0; i < static_cast<int>(obstacles.size()); ++i) {
    const Eigen::Matrix3Xd& V = obstacles[i].hull.vertices();
    if (V.cols() == 0) continue;
    const Eigen::AlignedBox3d box(V.rowwise().minCoeff(), V.rowwise().maxCoeff());
    if (box.intersects(bounds)) out.push_back(i);
  }
  return out;
}

struct Planes {
  std::vector<Vector3d> a;
  std::vector<double> b;
};

// One hyperplane step around the ellipsoid {C u + d}.
Planes SeparatingPlanes(const std::vector<environment::Obstacle>& obstacles,
                        const std::vector<int>& relevant, const Matrix3d& C, const Vector3d& d) {
  const Matrix3d Cinv = C.inverse();
  const int n = static_cast<int>(relevant.size());
  std::vector<double> nearest(n);
  for (int k = 0; k < n; ++k) {
    const Eigen::Matrix3Xd& V = obstacles[relevant[k]].hull.vertices();
    nearest[k] = (Cinv * (V.colwise() - d)).colwise().squaredNorm().minCoeff();
  }
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int x, int y) { return nearest[x] < nearest[y]; });
  std::vector<char> excluded(n, 0);
  Planes planes;
  for (int k : order) {
    if (excluded[k]) continue;
    const environment::Obstacle& obstacle = obstacles[relevant[k]];
    const Eigen::Matrix3Xd& V = obstacle.hull.vertices();
    const geometry::MinimumNormPointResult closest =
        geometry::MinimumNormPointInFrame(V, Cinv, d);
    if (!(closest.distance > 1e-14)) {
      throw std::invalid_argument("InflateRegion: the ellipsoid centre " + Vec(d) +
                                  " touches inflated obstacle '" + obstacle.name + "'");
    }
    // Tangent plane n.y <= |y*| in the normalized frame y = Cinv (x - d), mapped to the world.
    Vector3d a = Cinv.transpose() * (closest.point / closest.distance);
    a.normalize();
    // Touch the hull exactly: the minimum of a.x over the hull is attained at a vertex, so with
    // b at that minimum every vertex of this obstacle satisfies a.v >= b without round-off.
    const double b = (a.transpose() * V).minCoeff();
    planes.a.push_back(a);
    planes.b.push_back(b);
    excluded[k] = 1;
    // Set aside every obstacle that lies entirely beyond this one plane (never on a touch test).
    for (int m = 0; m < n; ++m) {
      if (excluded[m]) continue;
      const Eigen::Matrix3Xd& W = obstacles[relevant[m]].hull.vertices();
      if ((a.transpose() * W).minCoeff() >= b) excluded[m] = 1;
    }
  }
  return planes;
}

geometry::HPolytope Assemble(const geometry::HPolytope& box, const Planes& planes) {
  const int m0 = box.num_faces();
  const int m = m0 + static_cast<int>(planes.a.size());
  Eigen::MatrixX3d A(m, 3);
  Eigen::VectorXd b(m);
  A.topRows(m0) = box.A();
  b.head(m0) = box.b();
  for (size_t i = 0; i < planes.a.size(); ++i) {
    A.row(m0 + i) = planes.a[i].transpose();
    b[m0 + i] = planes.b[i];
  }
  return geometry::HPolytope(std::move(A), std::move(b));
}

}  // namespace

const char* ToString(IrisStatus status) {
  switch (status) {
    case IrisStatus::kConverged:
      return "converged";
    case IrisStatus::kIterationLimit:
      return "iteration limit";
    case IrisStatus::kSeedConstraint:
      return "seed constraint";
  }
  return "unknown";
}

IrisResult InflateRegion(const std::vector<environment::Obstacle>& obstacles,
                         const Eigen::AlignedBox3d& bounds, const Vector3d& seed,
                         const IrisOptions& options) {
  if (!(options.relative_volume_tolerance >= 0.0)) {
    throw std::invalid_argument("InflateRegion: relative_volume_tolerance must be >= 0, got " +
                                std::to_string(options.relative_volume_tolerance));
  }
  if (options.max_iterations <= 0) {
    throw std::invalid_argument("InflateRegion: max_iterations must be positive, got " +
                                std::to_string(options.max_iterations));
  }
  if (!(options.initial_radius > 0.0) || !std::isfinite(options.initial_radius)) {
    throw std::invalid_argument("InflateRegion: initial_radius must be positive, got " +
                                std::to_string(options.initial_radius));
  }
  CheckSeed(obstacles, bounds, seed);
  const std::vector<int> relevant = RelevantObstacles(obstacles, bounds);
  const geometry::HPolytope box = geometry::HPolytope::FromBox(bounds);

  IrisResult result;
  Matrix3d C = options.initial_radius * Matrix3d::Identity();
  Vector3d d = seed;
  geometry::HPolytope polytope;
  bool have_region = false;
  double previous_volume = 0.0;
  for (int iteration = 1; iteration <= options.max_iterations; ++iteration) {
    const geometry::HPolytope candidate =
        Assemble(box, SeparatingPlanes(obstacles, relevant, C, d));
    if (options.require_seed_inside && have_region && !candidate.Contains(seed)) {
      result.status = IrisStatus::kSeedConstraint;
      break;
    }
    const MvieResult ellipse = have_region
                                   ? SolveMvie(candidate.A(), candidate.b(), C, d, options.mvie)
                                   : SolveMvie(candidate.A(), candidate.b(), options.mvie);
    if (ellipse.status == MvieStatus::kEmpty || ellipse.status == MvieStatus::kUnbounded) {
      if (have_region) {
        result.status = IrisStatus::kSeedConstraint;
        break;
      }
      throw std::invalid_argument("InflateRegion: the free space around seed " + Vec(seed) +
                                  " has no interior (" + ToString(ellipse.status) + ")");
    }
    polytope = candidate;
    C = ellipse.C;
    d = ellipse.d;
    have_region = true;
    result.iterations = iteration;
    result.volumes.push_back(ellipse.volume);
    if (iteration > 1 &&
        ellipse.volume - previous_volume <= options.relative_volume_tolerance * previous_volume) {
      result.status = IrisStatus::kConverged;
      break;
    }
    previous_volume = ellipse.volume;
    if (iteration == options.max_iterations) result.status = IrisStatus::kIterationLimit;
  }
  result.polytope = options.reduce_faces ? polytope.ReduceRedundant() : polytope;
  result.ellipsoid = geometry::Ellipsoid(0.5 * (C + C.transpose()), d);
  return result;
}

geometry::HPolytope SinglePassRegion(const std::vector<environment::Obstacle>& obstacles,
                                     const Eigen::AlignedBox3d& bounds, const Vector3d& seed,
                                     double initial_radius) {
  CheckSeed(obstacles, bounds, seed);
  const std::vector<int> relevant = RelevantObstacles(obstacles, bounds);
  return Assemble(geometry::HPolytope::FromBox(bounds),
                  SeparatingPlanes(obstacles, relevant, initial_radius * Matrix3d::Identity(),
                                   seed))
      .ReduceRedundant();
}

}  // namespace clutterfly::regions
