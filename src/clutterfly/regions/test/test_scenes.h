#pragma once
// Seeded scenes and independent safety checks shared by the regions tests. Safety is checked
// with geometry's LP (HPolytope::Intersects, BoundingBox), never with the code that built the
// regions.

#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "clutterfly/environment/environment.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/geometry/vpolytope.h"

namespace clutterfly::regions::testing {

// Overlap allowed between a region and an inflated obstacle (metres): round-off only. The
// regions touch the obstacles that define their planes; Intersects(tol) asks for a ball of
// radius tol inside both, so any penetration deeper than a few nanometres is caught.
constexpr double kOverlapTol = 1e-9;
// Containment slack for seeds and bounds (metres): round-off only.
constexpr double kContainTol = 1e-9;

// An axis-aligned cube obstacle with its exact half-space form.
inline environment::Obstacle Cube(const std::string& name, const Eigen::Vector3d& center,
                                  double side) {
  Eigen::Matrix3Xd V(3, 8);
  for (int k = 0; k < 8; ++k) {
    V.col(k) = center + 0.5 * side *
                            Eigen::Vector3d(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1);
  }
  return environment::MakeObstacle(name, V);
}

// The hull of n random points in a ball of `radius` around `center` (a random convex obstacle).
inline environment::Obstacle RandomHull(std::mt19937& rng, const std::string& name,
                                        const Eigen::Vector3d& center, double radius, int n) {
  std::normal_distribution<double> normal(0, 1);
  Eigen::Matrix3Xd V(3, n);
  for (int k = 0; k < n; ++k) {
    V.col(k) = center + radius * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
  }
  return environment::MakeObstacle(name, V);
}

// A random scene in [0, 10]^3: cubes of side 0.5 to 1.5, random hulls and thin rotated slabs.
inline std::vector<environment::Obstacle> RandomScene(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(0.0, 10.0), size(0.5, 1.5);
  std::normal_distribution<double> normal(0, 1);
  std::vector<environment::Obstacle> out;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d c(u(rng), u(rng), u(rng));
    const std::string name = "obstacle_" + std::to_string(i);
    switch (i % 3) {
      case 0:
        out.push_back(Cube(name, c, size(rng)));
        break;
      case 1:
        out.push_back(RandomHull(rng, name, c, 0.5 * size(rng), 12));
        break;
      default: {
        // A thin slab (1 cm) at a random orientation.
        const Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
        const Eigen::Matrix3d R = q.normalized().toRotationMatrix();
        Eigen::Matrix3Xd V(3, 8);
        for (int k = 0; k < 8; ++k) {
          V.col(k) = c + R * Eigen::Vector3d(k & 1 ? 0.8 : -0.8, k & 2 ? 0.6 : -0.6,
                                             k & 4 ? 0.005 : -0.005);
        }
        out.push_back(environment::MakeObstacle(name, V));
      }
    }
  }
  return out;
}

// A free point of the bounds (rejection sampling; the margin keeps it off the obstacles).
inline Eigen::Vector3d FreePoint(std::mt19937& rng, const std::vector<environment::Obstacle>& obs,
                                 const Eigen::AlignedBox3d& bounds, double margin = 1e-3) {
  std::uniform_real_distribution<double> ux(bounds.min().x(), bounds.max().x());
  std::uniform_real_distribution<double> uy(bounds.min().y(), bounds.max().y());
  std::uniform_real_distribution<double> uz(bounds.min().z(), bounds.max().z());
  for (;;) {
    const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
    bool free = true;
    for (const auto& o : obs) free = free && o.halfspaces.MaxViolation(p) > margin;
    if (free) return p;
  }
}

// Every check a region must pass, each by an LP that did not build it.
inline void ExpectSafe(const geometry::HPolytope& region,
                       const std::vector<environment::Obstacle>& obstacles,
                       const Eigen::AlignedBox3d& bounds, const Eigen::Vector3d& seed,
                       const std::string& what) {
  EXPECT_TRUE(region.Contains(seed, kContainTol)) << what << ": the region lost its seed";
  for (const auto& o : obstacles) {
    EXPECT_FALSE(region.Intersects(o.halfspaces, kOverlapTol))
        << what << ": the region meets inflated obstacle " << o.name;
  }
  const Eigen::AlignedBox3d box = region.BoundingBox();
  EXPECT_TRUE((box.min().array() >= bounds.min().array() - kContainTol).all() &&
              (box.max().array() <= bounds.max().array() + kContainTol).all())
      << what << ": the region leaves the bounds";
}

}  // namespace clutterfly::regions::testing
