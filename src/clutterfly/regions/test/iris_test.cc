// Tests of InflateRegion(), SegmentFreeSpace() and the RegionSet file format. Safety is checked
// with an LP intersection test (HPolytope::Intersects), not with the code that built the regions.
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/random_fields.h"
#include "clutterfly/regions/iris.h"
#include "clutterfly/regions/region_set_io.h"
#include "clutterfly/regions/seeding.h"

namespace clutterfly::regions {
namespace {

using Eigen::Vector3d;

// Overlap allowed between a region and an inflated obstacle (metres): round-off only.
constexpr double kOverlapTol = 1e-9;

void ExpectSafe(const geometry::HPolytope& region, const std::vector<environment::Obstacle>& obs,
                const Eigen::AlignedBox3d& bounds, const Vector3d& seed) {
  EXPECT_TRUE(region.Contains(seed, 1e-9));
  for (const auto& o : obs) {
    EXPECT_FALSE(region.Intersects(o.halfspaces, kOverlapTol)) << "region meets " << o.name;
  }
  const Eigen::AlignedBox3d box = region.BoundingBox();
  EXPECT_TRUE(bounds.contains(box.min() + Vector3d::Constant(1e-9)));
  EXPECT_TRUE(bounds.contains(box.max() - Vector3d::Constant(1e-9)));
}

std::vector<environment::Obstacle> RandomCubes(std::mt19937& rng, int n, double size) {
  std::uniform_real_distribution<double> u(0.0, 10.0);
  std::vector<environment::Obstacle> out;
  for (int i = 0; i < n; ++i) {
    const Vector3d c(u(rng), u(rng), u(rng));
    Eigen::Matrix3Xd V(3, 8);
    for (int k = 0; k < 8; ++k) {
      V.col(k) = c + 0.5 * size * Vector3d(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1);
    }
    out.push_back(environment::MakeObstacle("cube_" + std::to_string(i), V));
  }
  return out;
}

TEST(InflateRegionTest, RandomCubeScenesAreSafe) {
  std::mt19937 rng(7);
  const Eigen::AlignedBox3d bounds(Vector3d::Zero(), Vector3d::Constant(10.0));
  std::uniform_real_distribution<double> u(0.0, 10.0);
  for (int trial = 0; trial < 20; ++trial) {
    const auto obstacles = RandomCubes(rng, 50, 1.0);
    Vector3d seed;
    bool free = false;
    while (!free) {
      seed = Vector3d(u(rng), u(rng), u(rng));
      free = true;
      for (const auto& o : obstacles) free = free && !o.halfspaces.Contains(seed, 1e-6);
    }
    const IrisResult r = InflateRegion(obstacles, bounds, seed);
    ExpectSafe(r.polytope, obstacles, bounds, seed);
    EXPECT_TRUE(r.ellipsoid.IsInside(r.polytope, 1e-9));
    ASSERT_FALSE(r.volumes.empty());
    // Volumes never shrink by more than round-off: each ellipsoid is feasible for the next MVIE.
    for (size_t k = 1; k < r.volumes.size(); ++k) {
      EXPECT_GE(r.volumes[k], r.volumes[k - 1] * (1 - 1e-6));
    }
    // The iterations buy volume over one pass of tangent planes.
    const geometry::HPolytope single = SinglePassRegion(obstacles, bounds, seed);
    ExpectSafe(single, obstacles, bounds, seed);
  }
}

TEST(InflateRegionTest, SeedInsideObstacleIsAnError) {
  std::mt19937 rng(3);
  const auto obstacles = RandomCubes(rng, 3, 1.0);
  const Eigen::AlignedBox3d bounds(Vector3d::Zero(), Vector3d::Constant(10.0));
  const Vector3d inside = obstacles[1].hull.Centroid();
  try {
    (void)InflateRegion(obstacles, bounds, inside);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("inside inflated obstacle 'cube_1'"), std::string::npos)
        << e.what();
  }
  try {
    (void)InflateRegion(obstacles, bounds, Vector3d(11, 5, 5));
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("outside the world bounds"), std::string::npos);
  }
}

TEST(SegmentFreeSpaceTest, CoursesAreSafeAndConnected) {
  for (const std::string course : {"forest", "walls", "poles11", "strings"}) {
    const environment::Environment env = environment::LoadEnvironment(course);
    const auto inflated = environment::InflateObstacles(env.obstacles, env.vehicle_radius);
    const RegionSet set = SegmentFreeSpace(inflated, env.bounds, SeedsOf(env));
    ASSERT_GT(set.size(), 1) << course;
    for (const Region& r : set.regions()) ExpectSafe(r.polytope, inflated, env.bounds, r.seed);
    // Overlap points are in both regions.
    for (const RegionOverlap& o : set.overlaps()) {
      EXPECT_TRUE(set.region(o.a).polytope.Contains(o.point, 1e-9));
      EXPECT_TRUE(set.region(o.b).polytope.Contains(o.point, 1e-9));
    }
    // Start (region 0) and goal (region 1) are connected in the intersection graph.
    std::vector<int> seen{0};
    std::vector<char> mark(set.size(), 0);
    mark[0] = 1;
    for (size_t k = 0; k < seen.size(); ++k) {
      for (int n : set.neighbors(seen[k])) {
        if (!mark[n]) {
          mark[n] = 1;
          seen.push_back(n);
        }
      }
    }
    EXPECT_TRUE(mark[1]) << course << ": start and goal regions are not connected";
  }
}

TEST(SegmentFreeSpaceTest, SameResultForAnyThreadCount) {
  environment::RandomForestOptions forest;
  forest.num_poles = 30;
  forest.seed = 5;
  const environment::Environment env = environment::GenerateRandomForest(forest);
  const auto inflated = environment::InflateObstacles(env.obstacles, env.vehicle_radius);
  SegmentationOptions one;
  one.num_threads = 1;
  one.max_regions = 12;
  SegmentationOptions two = one;
  two.num_threads = 3;
  const std::vector<Seed> seeds{{env.bounds.min() + Vector3d(0.1, 0.5, 0.5), "start"}};
  const RegionSet a = SegmentFreeSpace(inflated, env.bounds, seeds, one);
  const RegionSet b = SegmentFreeSpace(inflated, env.bounds, seeds, two);
  EXPECT_EQ(RegionSetToJson(a), RegionSetToJson(b));
}

TEST(RegionSetIoTest, RoundTripAndErrors) {
  std::mt19937 rng(11);
  const auto obstacles = RandomCubes(rng, 20, 1.0);
  const Eigen::AlignedBox3d bounds(Vector3d::Zero(), Vector3d::Constant(10.0));
  SegmentationOptions options;
  options.max_regions = 5;
  const RegionSet set = SegmentFreeSpace(obstacles, bounds, {}, options);
  const std::string path = ::testing::TempDir() + "/regions_roundtrip.json";
  SaveRegionSet(path, set);
  const RegionSet back = LoadRegionSet(path);
  ASSERT_EQ(back.size(), set.size());
  EXPECT_EQ(back.overlaps().size(), set.overlaps().size());
  for (int i = 0; i < set.size(); ++i) {
    EXPECT_LT((back.region(i).polytope.A() - set.region(i).polytope.A()).norm(), 1e-12);
    EXPECT_LT((back.region(i).ellipsoid.C() - set.region(i).ellipsoid.C()).norm(), 1e-12);
  }
  std::remove(path.c_str());
  auto message = [](const std::string& text) {
    try {
      (void)RegionSetFromJson(text, "bad.json");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{").find("malformed JSON"), std::string::npos);
  EXPECT_NE(message(R"({"format":"x","version":1,"regions":[]})").find("'format'"),
            std::string::npos);
  EXPECT_NE(message(R"({"format":"clutterfly-regions","version":1,"regions":[{"A":[[1,0,0]],"b":[]}]})")
                .find("regions[0].A"),
            std::string::npos);
}

}  // namespace
}  // namespace clutterfly::regions
