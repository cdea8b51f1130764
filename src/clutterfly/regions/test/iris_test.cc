// Tests of InflateRegion() and SinglePassRegion(): safety on seeded random scenes and on large
// fields (box culling), the first plane against a closed-form closest point, the pruning rule,
// monotone volumes, the seed constraint, and every documented error.
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "clutterfly/geometry/closest_point.h"
#include "clutterfly/geometry/vpolytope.h"
#include "clutterfly/regions/iris.h"
#include "clutterfly/testing/test_utils.h"
#include "test/test_scenes.h"

namespace clutterfly::regions {
namespace {

using Eigen::Vector3d;
using clutterfly::testing::ExpectThrowsWith;
using testing::Cube;
using testing::ExpectSafe;

const Eigen::AlignedBox3d kBounds(Vector3d::Zero(), Vector3d::Constant(10.0));

TEST(InflateRegionTest, RandomScenesAreSafe) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 24; ++trial) {
    const auto obstacles = testing::RandomScene(rng, 20 + 5 * trial);
    const Vector3d seed = testing::FreePoint(rng, obstacles, kBounds);
    const IrisResult r = InflateRegion(obstacles, kBounds, seed);
    const std::string what = "trial " + std::to_string(trial);
    ExpectSafe(r.polytope, obstacles, kBounds, seed, what);
    EXPECT_TRUE(r.ellipsoid.IsInside(r.polytope, 1e-12)) << what;
    ASSERT_EQ(static_cast<int>(r.volumes.size()), r.iterations) << what;
    ASSERT_GE(r.iterations, 1);
    // Each ellipsoid lies in the next polytope, so volumes never decrease (beyond the solver's
    // 1e-6 relative tolerance).
    for (size_t k = 1; k < r.volumes.size(); ++k) {
      EXPECT_GE(r.volumes[k], r.volumes[k - 1] * (1 - 1e-6)) << what;
    }
    EXPECT_NEAR(r.volumes.back(), r.ellipsoid.Volume(), 1e-9 * r.volumes.back());
    EXPECT_TRUE(r.status == IrisStatus::kConverged || r.status == IrisStatus::kSeedConstraint)
        << what << ": " << ToString(r.status);
    // Redundant faces were removed: dropping any face enlarges the region (LP per face).
    for (int i = 0; i < r.polytope.num_faces(); ++i) {
      Eigen::MatrixX3d A(r.polytope.num_faces() - 1, 3);
      Eigen::VectorXd b(r.polytope.num_faces() - 1);
      for (int j = 0, k = 0; j < r.polytope.num_faces(); ++j) {
        if (j == i) continue;
        A.row(k) = r.polytope.A().row(j);
        b(k++) = r.polytope.b()(j);
      }
      const geometry::HPolytope without(A, b);
      // Some point of `without` lies 1e-8 m beyond face i: -a.x <= -b - 1e-8.
      const geometry::HPolytope beyond(-r.polytope.A().row(i),
                                       Eigen::VectorXd::Constant(1, -r.polytope.b()(i) - 1e-8));
      EXPECT_FALSE(without.Intersection(beyond).IsEmpty()) << what << ": face " << i
                                                           << " is redundant";
    }
    // One pass of tangent planes is safe too, and its ellipsoid is no larger.
    ExpectSafe(SinglePassRegion(obstacles, kBounds, seed), obstacles, kBounds, seed,
               what + " single pass");
    IrisOptions one;
    one.max_iterations = 1;
    const IrisResult first = InflateRegion(obstacles, kBounds, seed, one);
    EXPECT_EQ(first.iterations, 1);
    EXPECT_EQ(first.status, IrisStatus::kIterationLimit);
    EXPECT_LE(first.ellipsoid.Volume(), r.ellipsoid.Volume() * (1 + 1e-6)) << what;
  }
}

TEST(InflateRegionTest, LargeFieldsUseBoxCullingAndStaySafe) {
  // 4000 small cubes: the queue is large enough for the box culls to run.
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  std::vector<environment::Obstacle> obstacles;
  for (int i = 0; i < 4000; ++i) {
    obstacles.push_back(Cube("cube_" + std::to_string(i), Vector3d(u(rng), u(rng), u(rng)), 0.1));
  }
  const ObstacleSet set(obstacles);
  for (int trial = 0; trial < 3; ++trial) {
    const Vector3d seed = testing::FreePoint(rng, obstacles, kBounds);
    const IrisResult r = InflateRegion(set, kBounds, seed);
    EXPECT_GT(r.statistics.box_culled, 0);
    EXPECT_EQ(r.statistics.relevant_obstacles, 4000);
    ExpectSafe(r.polytope, obstacles, kBounds, seed, "large field " + std::to_string(trial));
    // The same answer as from the vector overload.
    const IrisResult again = InflateRegion(obstacles, kBounds, seed);
    EXPECT_EQ(again.polytope.b(), r.polytope.b());
  }
}

TEST(InflateRegionTest, FirstPlaneIsTangentAtTheClosestPoint) {
  // One cube; from a ball at the seed the plane is tangent to the sphere through the cube's
  // closest point, which for a box is the clamp of the seed onto it.
  const Eigen::AlignedBox3d cube(Vector3d(4, 4, 4), Vector3d(6, 6, 6));
  const std::vector<environment::Obstacle> obstacles{Cube("cube", cube.center(), 2.0)};
  std::mt19937 rng(9);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector3d seed = testing::FreePoint(rng, obstacles, kBounds, 0.05);
    const Vector3d closest = seed.cwiseMax(cube.min()).cwiseMin(cube.max());
    IrisOptions one;
    one.max_iterations = 1;
    one.reduce_faces = false;
    const IrisResult r = InflateRegion(obstacles, kBounds, seed, one);
    ASSERT_EQ(r.polytope.num_faces(), 7);  // six bounds faces, then the plane
    const Vector3d a = r.polytope.A().row(6).transpose();
    EXPECT_LT((a - (closest - seed).normalized()).norm(), 1e-10);
    EXPECT_NEAR(r.polytope.b()(6), a.dot(closest), 1e-10);
    EXPECT_EQ(r.statistics.planes, 1);
    // The nearest point of a box is a vertex only if the seed is off all three face slabs.
    const int inside_slabs = ((seed.array() > cube.min().array()) &&
                              (seed.array() < cube.max().array())).count();
    EXPECT_EQ(r.statistics.vertex_shortcuts, inside_slabs == 0 ? 1 : 0);
  }
}

TEST(InflateRegionTest, AnObstacleTouchingAPlaneIsNotPrunedUnlessItLiesBeyond) {
  // The seed at the origin; cube A's face x = 1 gives the first plane x <= 1. Obstacle B has a
  // vertex on that plane and crosses it: pruning B on that touch point would leave a region
  // that contains part of B. Obstacle C touches the plane from beyond: it may be pruned.
  const Eigen::AlignedBox3d bounds(Vector3d::Constant(-3), Vector3d::Constant(3));
  Eigen::Matrix3Xd b(3, 4), c(3, 4);
  b << 1.0, 0.2, 0.2, 0.2,  //
      0.8, 1.5, 2.0, 1.5,   //
      0.0, -0.3, 0.0, 0.3;
  c << 1.0, 1.6, 1.6, 1.6,  //
      -1.0, -1.5, -0.5, -1.0,  //
      0.0, 0.0, 0.0, 0.5;
  const std::vector<environment::Obstacle> obstacles{
      Cube("A", Vector3d(1.5, 0, 0), 1.0), environment::MakeObstacle("B", b),
      environment::MakeObstacle("C", c)};
  IrisOptions one;
  one.max_iterations = 1;
  const IrisResult r = InflateRegion(obstacles, bounds, Vector3d::Zero(), one);
  ExpectSafe(r.polytope, obstacles, bounds, Vector3d::Zero(), "touching obstacles");
  const IrisResult full = InflateRegion(obstacles, bounds, Vector3d::Zero());
  ExpectSafe(full.polytope, obstacles, bounds, Vector3d::Zero(), "touching obstacles, IRIS");
  // B needed its own plane; C did not.
  EXPECT_EQ(r.statistics.planes, 2);
}

TEST(InflateRegionTest, SeedConstraintKeepsTheSeed) {
  // Seeds close to an obstacle in clutter: whenever an iteration would cut the seed off, the
  // previous region is returned; without the option the region may lose the seed.
  std::mt19937 rng(10);
  int constrained = 0, lost = 0;
  for (int trial = 0; trial < 60 && (constrained == 0 || lost == 0); ++trial) {
    const auto obstacles = testing::RandomScene(rng, 60);
    // A point 1 cm outside a random face of obstacle 0.
    const geometry::HPolytope& h = obstacles[0].halfspaces;
    std::uniform_int_distribution<int> face(0, h.num_faces() - 1);
    const int f = face(rng);
    const Vector3d on_face = obstacles[0].hull.Centroid() +
                             (h.b()(f) - h.A().row(f).dot(obstacles[0].hull.Centroid())) *
                                 h.A().row(f).transpose();
    const Vector3d seed = on_face + 0.01 * h.A().row(f).transpose();
    bool free = kBounds.contains(seed);
    for (const auto& o : obstacles) free = free && o.halfspaces.MaxViolation(seed) > 1e-6;
    if (!free) continue;
    const IrisResult keep = InflateRegion(obstacles, kBounds, seed);
    EXPECT_TRUE(keep.polytope.Contains(seed, testing::kContainTol));
    constrained += keep.status == IrisStatus::kSeedConstraint;
    IrisOptions loose;
    loose.require_seed_inside = false;
    const IrisResult free_run = InflateRegion(obstacles, kBounds, seed, loose);
    EXPECT_NE(free_run.status, IrisStatus::kSeedConstraint);
    lost += !free_run.polytope.Contains(seed, testing::kContainTol);
    ExpectSafe(keep.polytope, obstacles, kBounds, seed, "seed constraint");
  }
  EXPECT_GT(constrained, 0) << "no seed constraint was met: the test did not exercise it";
  EXPECT_GT(lost, 0) << "no seed was lost without the constraint";
}

TEST(InflateRegionTest, EmptySpaceGivesTheBoundsAndSeedsOnTheBoundaryWork) {
  // No obstacles: the region is the bounds box and the ellipsoid its inscribed one.
  const Eigen::AlignedBox3d bounds(Vector3d(0, 0, 0), Vector3d(4, 2, 1));
  const IrisResult r = InflateRegion(std::vector<environment::Obstacle>{}, bounds, Vector3d(1, 1, 0.5));
  EXPECT_EQ(r.polytope.num_faces(), 6);
  EXPECT_NEAR(r.ellipsoid.Volume(), 4.0 / 3.0 * M_PI * 2.0 * 1.0 * 0.5, 1e-3);
  EXPECT_LT((r.ellipsoid.d() - bounds.center()).norm(), 1e-3);
  EXPECT_EQ(r.status, IrisStatus::kConverged);
  // Seeds on a bounds face and at a bounds corner (the seed ball then starts outside).
  const std::vector<environment::Obstacle> obstacles{Cube("cube", Vector3d(2, 1, 0.5), 0.4)};
  for (const Vector3d& seed : {Vector3d(0, 1, 0.5), Vector3d(4, 2, 1), Vector3d(2, 0, 0)}) {
    const IrisResult b = InflateRegion(obstacles, bounds, seed);
    ExpectSafe(b.polytope, obstacles, bounds, seed, "seed on the boundary");
    EXPECT_TRUE(b.ellipsoid.IsInside(b.polytope, 1e-12));
  }
}

TEST(InflateRegionTest, ObstaclesWithoutHalfspacesGetThemFromTheirHull) {
  environment::Obstacle hull_only;
  hull_only.name = "hull only";
  hull_only.hull = geometry::VPolytope(Cube("x", Vector3d(5, 5, 5), 2.0).hull.vertices());
  const std::vector<environment::Obstacle> obstacles{hull_only};
  ExpectThrowsWith([&] { (void)InflateRegion(obstacles, kBounds, Vector3d(5, 5, 5)); },
                   "inside inflated obstacle 'hull only'");
  const IrisResult r = InflateRegion(obstacles, kBounds, Vector3d(1, 1, 1));
  EXPECT_FALSE(r.polytope.Intersects(Cube("x", Vector3d(5, 5, 5), 2.0).halfspaces,
                                     testing::kOverlapTol));
  environment::Obstacle empty;
  empty.name = "empty";
  ExpectThrowsWith([&] { (void)ObstacleSet({empty}); }, "obstacle 'empty' has no vertices");
}

TEST(InflateRegionTest, ErrorsNameTheProblem) {
  const std::vector<environment::Obstacle> obstacles{Cube("cube_0", Vector3d(2, 2, 2), 1.0),
                                                     Cube("cube_1", Vector3d(7, 7, 7), 2.0)};
  ExpectThrowsWith([&] { (void)InflateRegion(obstacles, kBounds, Vector3d(7.5, 7, 6.5)); },
                   "lies inside inflated obstacle 'cube_1'");
  // On the boundary: a vertex and a face point count as inside.
  ExpectThrowsWith([&] { (void)InflateRegion(obstacles, kBounds, Vector3d(2.5, 2.5, 2.5)); },
                   "lies inside inflated obstacle 'cube_0'");
  ExpectThrowsWith([&] { (void)InflateRegion(obstacles, kBounds, Vector3d(8, 7, 7)); },
                   "lies inside inflated obstacle 'cube_1'");
  ExpectThrowsWith([&] { (void)InflateRegion(obstacles, kBounds, Vector3d(11, 5, 5)); },
                   "lies outside the world bounds");
  ExpectThrowsWith([&] { (void)InflateRegion(obstacles, kBounds, Vector3d(NAN, 5, 5)); },
                   "is not finite");
  ExpectThrowsWith(
      [&] {
        (void)InflateRegion(obstacles, Eigen::AlignedBox3d(Vector3d::Zero(), Vector3d(1, 0, 1)),
                            Vector3d(0.5, 0, 0.5));
      },
      "are not a finite box of positive size");
  ExpectThrowsWith([&] { (void)SinglePassRegion(obstacles, kBounds, Vector3d(2, 2, 2)); },
                   "lies inside inflated obstacle 'cube_0'");
  auto with = [&](auto change, const std::string& text) {
    IrisOptions o;
    change(o);
    ExpectThrowsWith([&] { (void)InflateRegion(obstacles, kBounds, Vector3d(5, 5, 5), o); },
                     text);
  };
  with([](IrisOptions& o) { o.relative_volume_tolerance = -0.1; },
       "option relative_volume_tolerance");
  with([](IrisOptions& o) { o.max_iterations = 0; }, "option max_iterations");
  with([](IrisOptions& o) { o.initial_radius = 0.0; }, "option initial_radius");
  with([](IrisOptions& o) { o.mvie.tolerance = 0.0; }, "SolveMvie: option tolerance");
  EXPECT_STREQ(ToString(IrisStatus::kConverged), "converged");
  EXPECT_STREQ(ToString(IrisStatus::kIterationLimit), "iteration limit");
  EXPECT_STREQ(ToString(IrisStatus::kSeedConstraint), "seed constraint");
  EXPECT_STREQ(ToString(IrisStatus::kEllipsoidFailure), "ellipsoid failure");
}

}  // namespace
}  // namespace clutterfly::regions

namespace clutterfly::regions {
namespace {

using Eigen::Vector3d;

// The tree traversal must give the linear scan's region bit for bit: the same planes in the
// same order, so the same polytope, ellipsoid, iterations and status. Fields below and above
// the box-culling threshold (256 obstacles), mixed shapes, small cubes in a large volume
// (most of the tree cut off), and a lattice of equal cubes with seeds at symmetric points (exact
// ties in the nearest-first order, broken by index).
void ExpectSameRegion(const ObstacleSet& set, const Eigen::AlignedBox3d& bounds,
                      const Vector3d& seed, const std::string& what) {
  IrisOptions linear;
  linear.spatial_index = false;
  const IrisResult a = InflateRegion(set, bounds, seed, linear);
  const IrisResult b = InflateRegion(set, bounds, seed);
  ASSERT_EQ(a.polytope.A(), b.polytope.A()) << what;
  ASSERT_EQ(a.polytope.b(), b.polytope.b()) << what;
  EXPECT_EQ(a.ellipsoid.C(), b.ellipsoid.C()) << what;
  EXPECT_EQ(a.ellipsoid.d(), b.ellipsoid.d()) << what;
  EXPECT_EQ(a.iterations, b.iterations) << what;
  EXPECT_EQ(a.status, b.status) << what;
  EXPECT_EQ(a.statistics.planes, b.statistics.planes) << what;
  // (closest_points may differ: the tree's tighter bounds reach some obstacles after the plane
  // that sets them aside, and skip them without an exact distance.)
  EXPECT_EQ(a.statistics.relevant_obstacles, b.statistics.relevant_obstacles) << what;
  EXPECT_EQ(a.statistics.nodes_visited, 0) << what;
}

TEST(SpatialIndexTest, TreeAndLinearScanGiveTheSameRegion) {
  const Eigen::AlignedBox3d bounds(Vector3d::Zero(), Vector3d::Constant(10.0));
  std::mt19937 rng(21);
  for (int n : {1, 30, 200, 300, 1500}) {
    const auto obstacles = testing::RandomScene(rng, n);
    const ObstacleSet set(obstacles);
    for (int trial = 0; trial < 6; ++trial) {
      const Vector3d seed = testing::FreePoint(rng, obstacles, bounds);
      ExpectSameRegion(set, bounds, seed, "mixed n " + std::to_string(n));
    }
  }
  // 20000 small cubes over 40 x 20 x 3 m; seeds anywhere, bounds smaller than the field too.
  const Eigen::AlignedBox3d wide(Vector3d::Zero(), Vector3d(40, 20, 3));
  std::uniform_real_distribution<double> ux(0, 40), uy(0, 20), uz(0, 3), side(0.05, 0.3);
  std::vector<environment::Obstacle> cubes;
  for (int i = 0; i < 20000; ++i) {
    cubes.push_back(testing::Cube("c" + std::to_string(i), Vector3d(ux(rng), uy(rng), uz(rng)),
                                  side(rng)));
  }
  const ObstacleSet big(cubes);
  for (int trial = 0; trial < 6; ++trial) {
    const Vector3d seed = testing::FreePoint(rng, cubes, wide);
    ExpectSameRegion(big, wide, seed, "cubes " + std::to_string(trial));
    const Eigen::AlignedBox3d part(seed - Vector3d(3, 3, 1), seed + Vector3d(3, 3, 1));
    ExpectSameRegion(big, part.intersection(wide), seed, "cubes, part " + std::to_string(trial));
  }
  // A lattice of 9 x 9 x 9 unit cubes 2 m apart: seeds at the centres of lattice cells and on
  // their mirror planes.
  std::vector<environment::Obstacle> lattice;
  for (int i = 0; i < 9; ++i) {
    for (int j = 0; j < 9; ++j) {
      for (int k = 0; k < 9; ++k) {
        lattice.push_back(testing::Cube("l" + std::to_string(lattice.size()),
                                        Vector3d(2.0 * i + 1, 2.0 * j + 1, 2.0 * k + 1), 1.0));
      }
    }
  }
  const ObstacleSet grid(lattice);
  const Eigen::AlignedBox3d cube18(Vector3d::Zero(), Vector3d::Constant(18.0));
  for (const Vector3d& seed : {Vector3d(8, 8, 8), Vector3d(2, 2, 2), Vector3d(8, 9, 8),
                               Vector3d(4, 5, 0.25), Vector3d(10, 10, 1)}) {
    ExpectSameRegion(grid, cube18, seed, "lattice");
  }
}

TEST(SpatialIndexTest, TheTreeReachesOnlyTheObstaclesNearTheRegion) {
  // 20000 cubes over 70 x 70 x 4 m: the tree bounds a small fraction of what the linear scan
  // bounds (a property of the traversal, not a time).
  std::mt19937 rng(22);
  std::uniform_real_distribution<double> ux(0, 70), uz(0, 4);
  std::vector<environment::Obstacle> cubes;
  for (int i = 0; i < 20000; ++i) {
    cubes.push_back(testing::Cube("c" + std::to_string(i), Vector3d(ux(rng), ux(rng), uz(rng)), 0.2));
  }
  const ObstacleSet set(cubes);
  const Eigen::AlignedBox3d bounds(Vector3d::Zero(), Vector3d(70, 70, 4));
  const Vector3d seed = testing::FreePoint(rng, cubes, bounds);
  IrisOptions linear;
  linear.spatial_index = false;
  const IrisResult a = InflateRegion(set, bounds, seed, linear);
  const IrisResult b = InflateRegion(set, bounds, seed);
  EXPECT_EQ(a.polytope.b(), b.polytope.b());
  EXPECT_EQ(a.statistics.obstacles_bounded, 20000LL * a.iterations);
  EXPECT_LT(b.statistics.obstacles_bounded, a.statistics.obstacles_bounded / 50);
}

TEST(SpatialIndexTest, ContainmentAndClearanceAgreeWithBruteForce) {
  std::mt19937 rng(23);
  const auto obstacles = testing::RandomScene(rng, 400);
  const ObstacleSet set(obstacles);
  std::uniform_real_distribution<double> u(-1.0, 11.0);
  for (int trial = 0; trial < 3000; ++trial) {
    Vector3d p(u(rng), u(rng), u(rng));
    if (trial % 10 == 0) p = set.vertices(trial % set.size()).col(0);  // on a boundary
    int inside = -1;
    double clearance = std::numeric_limits<double>::infinity();
    double distance = std::numeric_limits<double>::infinity();  // exact (Wolfe), every 5th point
    for (int j = 0; j < set.size(); ++j) {
      const double viol = set.halfspaces(j).MaxViolation(p);
      if (inside < 0 && viol <= 1e-12) inside = j;
      clearance = std::min(clearance, std::max((p - set.center(j)).norm() - set.radius(j), viol));
      if (trial % 5 == 0) {
        distance = std::min(distance, geometry::ClosestPointInHull(set.vertices(j), p).distance);
      }
    }
    EXPECT_EQ(set.ObstacleContaining(p), inside) << trial;
    const double bound = set.ClearanceBound(p);
    if (clearance > 0.0) {
      EXPECT_EQ(bound, clearance) << trial;
    } else {
      EXPECT_LE(bound, 0.0) << trial;
    }
    // A lower bound on the exact distance to the nearest obstacle's hull.
    if (trial % 5 == 0) {
      EXPECT_LE(bound, distance + 1e-12) << trial;
    }
  }
}

}  // namespace
}  // namespace clutterfly::regions
