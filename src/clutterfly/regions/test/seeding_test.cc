// Tests of SegmentFreeSpace(): safety and connectivity on the four built-in courses and random
// forests, the route-connection stage, the coverage estimate against an independent sample,
// thread-count invariance, the progress callback, the region cap and every documented error.
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/random_fields.h"
#include "clutterfly/regions/region_set_io.h"
#include "clutterfly/regions/seeding.h"
#include "clutterfly/testing/test_utils.h"
#include "test/test_scenes.h"

namespace clutterfly::regions {
namespace {

using Eigen::Vector3d;
using clutterfly::testing::ExpectThrowsWith;

// Breadth-first search over RegionSet::neighbors(): the regions reachable from `from`.
std::vector<char> Reachable(const RegionSet& set, int from) {
  std::vector<char> mark(set.size(), 0);
  std::vector<int> queue{from};
  mark[from] = 1;
  for (size_t k = 0; k < queue.size(); ++k) {
    for (int n : set.neighbors(queue[k])) {
      if (!mark[n]) {
        mark[n] = 1;
        queue.push_back(n);
      }
    }
  }
  return mark;
}

void ExpectSegmentationValid(const SegmentationResult& r,
                             const std::vector<environment::Obstacle>& inflated,
                             const Eigen::AlignedBox3d& bounds, const std::string& what) {
  const RegionSet& set = r.regions;
  for (int i = 0; i < set.size(); ++i) {
    testing::ExpectSafe(set.region(i).polytope, inflated, bounds, set.region(i).seed,
                        what + " region " + std::to_string(i));
    EXPECT_TRUE(set.region(i).ellipsoid.IsInside(set.region(i).polytope, 1e-12));
  }
  // Overlap points lie in both regions with the recorded depth (a ball of that radius).
  for (const RegionOverlap& o : set.overlaps()) {
    EXPECT_LT(o.a, o.b);
    EXPECT_GT(o.depth, set.min_overlap_depth());
    EXPECT_LE(set.region(o.a).polytope.MaxViolation(o.point), -o.depth + 1e-9) << what;
    EXPECT_LE(set.region(o.b).polytope.MaxViolation(o.point), -o.depth + 1e-9) << what;
  }
  EXPECT_EQ(set.size(), r.explicit_regions + r.repair_regions + r.heuristic_regions);
  // No grown region (past the explicit seeds' own) lies inside another: it would only add
  // binaries to the planner. Checked on the vertices of each.
  for (int i = r.explicit_regions; i < set.size(); ++i) {
    const Eigen::Matrix3Xd v = set.region(i).polytope.ToVPolytope().vertices();
    for (int j = 0; j < set.size(); ++j) {
      if (j == i) continue;
      double worst = -1e9;
      for (Eigen::Index k = 0; k < v.cols(); ++k) {
        worst = std::max(worst, set.region(j).polytope.MaxViolation(v.col(k)));
      }
      EXPECT_GT(worst, 1e-6) << what << ": region " << i << " lies inside region " << j;
    }
  }
}

TEST(SegmentFreeSpaceTest, CoursesAreSafeConnectedAndCovered) {
  int contained = 0;
  for (const std::string course : {"forest", "walls", "poles11", "strings"}) {
    const environment::Environment env = environment::LoadEnvironment(course);
    const auto inflated = environment::InflateObstacles(env.obstacles, env.vehicle_radius);
    const SegmentationOptions options;
    const SegmentationResult r = SegmentFreeSpaceWithReport(env, options);
    ExpectSegmentationValid(r, inflated, env.bounds, course);
    EXPECT_TRUE(r.route_connected) << course;
    // Start is region 0 and goal region 1 (SeedsOf order); the graph links them.
    ASSERT_GE(r.regions.size(), 2);
    EXPECT_EQ(r.regions.region(0).seed_kind, "start");
    EXPECT_EQ(r.regions.region(1).seed_kind, "goal");
    EXPECT_TRUE(Reachable(r.regions, 0)[1]) << course;
    EXPECT_TRUE(r.coverage >= options.coverage_target || r.regions.size() == options.max_regions)
        << course << ": coverage " << r.coverage;
    contained += r.contained_regions;
  }
  // The forest's poles span the whole height: seeds of one batch stacked in z grow the same
  // prism, and the copies are left out.
  EXPECT_GE(contained, 1);
}

TEST(SegmentFreeSpaceTest, RouteConnectionStageJoinsStartAndGoal) {
  // A coverage target this low leaves the route to the connection stage (and one waypoint splits it).
  int repaired = 0;
  for (const std::string course : {"forest", "walls", "poles11", "strings"}) {
    environment::Environment env = environment::LoadEnvironment(course);
    env.waypoints = {0.5 * (env.start + env.goal) + Vector3d(0, 0.0, 0.2)};
    const auto inflated = environment::InflateObstacles(env.obstacles, env.vehicle_radius);
    if (inflated.empty()) continue;
    bool waypoint_free = true;
    for (const auto& o : inflated) waypoint_free &= o.halfspaces.MaxViolation(env.waypoints[0]) > 0;
    if (!waypoint_free) env.waypoints.clear();
    SegmentationOptions options;
    options.coverage_target = 0.01;
    const SegmentationResult r = SegmentFreeSpaceWithReport(env, options);
    ExpectSegmentationValid(r, inflated, env.bounds, course + " (route stage)");
    repaired += r.repair_regions > 0;
    EXPECT_TRUE(r.route_connected) << course;
    const std::vector<char> from_start = Reachable(r.regions, 0);
    EXPECT_TRUE(from_start[1]) << course;
    for (int i = 2; i < 2 + static_cast<int>(env.waypoints.size()); ++i) {
      EXPECT_TRUE(from_start[i]) << course << ": waypoint region not connected";
    }
    // Without the connection stage no repair region is grown.
    options.connect_route = false;
    const SegmentationResult broken = SegmentFreeSpaceWithReport(env, options);
    EXPECT_EQ(broken.repair_regions, 0);
    if (r.repair_regions > 0) {
      EXPECT_FALSE(broken.route_connected) << course << ": repaired although connected";
    }
  }
  EXPECT_GE(repaired, 2) << "the connection stage ran on fewer than two courses";
}

TEST(SegmentFreeSpaceTest, RandomForestsAreSafe) {
  for (unsigned seed = 1; seed <= 3; ++seed) {
    environment::RandomForestOptions forest;
    forest.num_poles = 40;
    forest.seed = seed;
    const environment::Environment env = environment::GenerateRandomForest(forest);
    const auto inflated = environment::InflateObstacles(env.obstacles, env.vehicle_radius);
    SegmentationOptions options;
    options.max_regions = 16;
    options.max_route_regions = 0;  // the cap is kept
    const SegmentationResult r = SegmentFreeSpaceWithReport(env, options);
    ExpectSegmentationValid(r, inflated, env.bounds, "forest " + std::to_string(seed));
    EXPECT_LE(r.regions.size(), options.max_regions);
  }
}

TEST(SegmentFreeSpaceTest, RouteConnectionCrossesALongForest) {
  // 500 poles in 7.07 x 7.07 x 1 m (the scaling study's isotropic forest): a 7.7 m route past
  // about 7 gaps between poles per metre. A coverage target this low leaves the whole route to
  // the connection stage. Its walk used to stop with most of its budget left (seeds 1 and 3: 23
  // and 20 of 80 repair seeds, not connected): a seed whose region missed its own point by the
  // overlap margin, or did not reach back across its step, blocked that stretch for good.
  for (unsigned seed : {1u, 3u}) {
    environment::RandomForestOptions forest;
    forest.num_poles = 500;
    forest.region = Eigen::AlignedBox3d(Vector3d::Zero(), Vector3d(std::sqrt(50.0), std::sqrt(50.0), 1.0));
    forest.seed = seed;
    const environment::Environment env = environment::GenerateRandomForest(forest);
    const auto inflated = environment::InflateObstacles(env.obstacles, env.vehicle_radius);
    SegmentationOptions options;
    options.coverage_target = 0.01;
    options.max_regions = 80;
    options.max_repair_regions = 80;
    options.samples = 5425;  // 100 per m^3 of the bounds
    options.random_seed = seed;
    const SegmentationResult r = SegmentFreeSpaceWithReport(env, options);
    const std::string what = "500-pole forest " + std::to_string(seed);
    ExpectSegmentationValid(r, inflated, env.bounds, what);
    EXPECT_TRUE(r.route_connected) << what;
    ASSERT_GE(r.regions.size(), 2);
    EXPECT_TRUE(Reachable(r.regions, 0)[1]) << what << ": goal not reachable from start";
    EXPECT_GT(r.repair_regions, 0) << what << ": the connection stage did not run";
    EXPECT_LT(r.regions.size(), options.max_regions) << what << ": needed the whole budget";
  }
}

TEST(SegmentFreeSpaceTest, CoverageMatchesAnIndependentSample) {
  const environment::Environment env = environment::LoadEnvironment("poles11");
  const auto inflated = environment::InflateObstacles(env.obstacles, env.vehicle_radius);
  const SegmentationResult r = SegmentFreeSpaceWithReport(env);
  // 20000 fresh samples with another generator seed: free ones inside some region.
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> ux(env.bounds.min().x(), env.bounds.max().x());
  std::uniform_real_distribution<double> uy(env.bounds.min().y(), env.bounds.max().y());
  std::uniform_real_distribution<double> uz(env.bounds.min().z(), env.bounds.max().z());
  int free = 0, covered = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vector3d p(ux(rng), uy(rng), uz(rng));
    bool is_free = true;
    for (const auto& o : inflated) is_free = is_free && !o.halfspaces.Contains(p);
    if (!is_free) continue;
    ++free;
    covered += !r.regions.RegionsContaining(p).empty();
  }
  ASSERT_GT(free, 1000);
  // Two independent estimates of the same fraction: standard error ~ sqrt(p(1-p)/n) ~ 0.007
  // for the 4000-sample estimate; 0.04 is more than five of them.
  EXPECT_NEAR(static_cast<double>(covered) / free, r.coverage, 0.04);
}

TEST(SegmentFreeSpaceTest, SameResultForAnyThreadCount) {
  environment::RandomForestOptions forest;
  forest.num_poles = 30;
  forest.seed = 5;
  const environment::Environment env = environment::GenerateRandomForest(forest);
  std::string reference;
  for (int threads : {1, 2, 3, 8}) {
    SegmentationOptions options;
    options.num_threads = threads;
    options.max_regions = 12;
    options.seeds_per_round = 3;
    const std::string json = RegionSetToJson(SegmentFreeSpaceWithReport(env, options).regions);
    if (reference.empty()) {
      reference = json;
    } else {
      EXPECT_EQ(json, reference) << threads << " threads";
    }
  }
  const environment::Environment strings = environment::LoadEnvironment("strings");
  SegmentationOptions one, two;
  one.num_threads = 1;
  two.num_threads = 2;
  EXPECT_EQ(RegionSetToJson(SegmentFreeSpaceWithReport(strings, one).regions),
            RegionSetToJson(SegmentFreeSpaceWithReport(strings, two).regions));
}

// With a cap too small for the route, stage 3 goes past it along the free path it found (up to
// max_route_regions), and the route connects; with max_route_regions 0 it stops at the cap, the
// route broken but not proven disconnected (a free path exists).
TEST(SegmentFreeSpaceTest, RouteGoesPastTheCapAlongAFreePath) {
  const environment::Environment env = environment::LoadEnvironment("strings");
  const auto inflated = environment::InflateObstacles(env.obstacles, env.vehicle_radius);
  SegmentationOptions options;
  options.max_regions = 3;
  options.max_repair_regions = 1;
  const SegmentationResult past = SegmentFreeSpaceWithReport(env, options);
  ExpectSegmentationValid(past, inflated, env.bounds, "strings past the cap");
  EXPECT_TRUE(past.route_connected);
  EXPECT_GT(past.regions.size(), 3u);
  EXPECT_LE(past.regions.size(), static_cast<size_t>(options.max_route_regions));
  EXPECT_FALSE(past.route_proven_disconnected);
  options.max_route_regions = 0;
  const SegmentationResult capped = SegmentFreeSpaceWithReport(env, options);
  EXPECT_LE(capped.regions.size(), 3u);
  EXPECT_FALSE(capped.route_connected);
  EXPECT_FALSE(capped.route_proven_disconnected);
}

// A goal walled in (a closed box around it, the start outside) is proven disconnected.
TEST(SegmentFreeSpaceTest, WalledInGoalIsProvenDisconnected) {
  environment::Environment env;
  env.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2, 1, 1));
  env.vehicle_radius = 0.02;
  env.start = Eigen::Vector3d(0.2, 0.5, 0.5);
  env.goal = Eigen::Vector3d(1.5, 0.5, 0.5);
  // Six slabs around the goal: a hollow box from 1.2 to 1.8 in x, 0.2 to 0.8 in y and z.
  auto slab = [](const std::string& name, Eigen::Vector3d lo, Eigen::Vector3d hi) {
    Eigen::Matrix3Xd V(3, 8);
    for (int k = 0; k < 8; ++k) {
      V.col(k) = Eigen::Vector3d(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(),
                                 k & 4 ? hi.z() : lo.z());
    }
    return environment::MakeObstacle(name, V);
  };
  const double t = 0.03;
  env.obstacles = {slab("x0", {1.2 - t, 0.2 - t, 0.2 - t}, {1.2, 0.8 + t, 0.8 + t}),
                   slab("x1", {1.8, 0.2 - t, 0.2 - t}, {1.8 + t, 0.8 + t, 0.8 + t}),
                   slab("y0", {1.2 - t, 0.2 - t, 0.2 - t}, {1.8 + t, 0.2, 0.8 + t}),
                   slab("y1", {1.2 - t, 0.8, 0.2 - t}, {1.8 + t, 0.8 + t, 0.8 + t}),
                   slab("z0", {1.2 - t, 0.2 - t, 0.2 - t}, {1.8 + t, 0.8 + t, 0.2}),
                   slab("z1", {1.2 - t, 0.2 - t, 0.8}, {1.8 + t, 0.8 + t, 0.8 + t})};
  const SegmentationResult r = SegmentFreeSpaceWithReport(env, {});
  EXPECT_FALSE(r.route_connected);
  EXPECT_TRUE(r.route_proven_disconnected);
  EXPECT_EQ(r.disconnected_leg, 0);
}

TEST(SegmentFreeSpaceTest, ProgressAndRegionCap) {
  const environment::Environment env = environment::LoadEnvironment("strings");
  std::vector<SegmentationProgress> seen;
  SegmentationOptions options;
  options.max_regions = 5;
  options.max_route_regions = 0;  // the cap is kept although the route is broken
  options.coverage_target = 1.0;
  options.progress = [&](const SegmentationProgress& p) { seen.push_back(p); };
  const SegmentationResult r = SegmentFreeSpaceWithReport(env, options);
  EXPECT_EQ(r.regions.size(), 5);
  ASSERT_GE(seen.size(), 2u);
  EXPECT_EQ(seen.front().stage, SegmentationStage::kExplicitSeeds);
  EXPECT_EQ(seen.front().regions, 2);
  EXPECT_EQ(seen.back().stage, SegmentationStage::kDone);
  EXPECT_EQ(seen.back().regions, 5);
  EXPECT_DOUBLE_EQ(seen.back().coverage, r.coverage);
  for (size_t k = 1; k < seen.size(); ++k) {
    EXPECT_GE(seen[k].regions, seen[k - 1].regions);
    EXPECT_GE(seen[k].coverage, seen[k - 1].coverage);
    EXPECT_EQ(seen[k].max_regions, 5);
  }
  EXPECT_STREQ(ToString(SegmentationStage::kExplicitSeeds), "explicit seeds");
  EXPECT_STREQ(ToString(SegmentationStage::kConnectingRoute), "connecting route");
  EXPECT_STREQ(ToString(SegmentationStage::kCoverage), "coverage");
  EXPECT_STREQ(ToString(SegmentationStage::kDone), "done");
}

TEST(SegmentFreeSpaceTest, SeedsOfListsStartGoalWaypointsThenUserSeeds) {
  environment::Environment env;
  env.start = Vector3d(0.1, 0.1, 0.1);
  env.goal = Vector3d(0.9, 0.9, 0.9);
  env.waypoints = {Vector3d(0.5, 0.5, 0.5)};
  env.seeds = {Vector3d(0.2, 0.8, 0.5)};
  const std::vector<Seed> s = SeedsOf(env);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[0].kind, "start");
  EXPECT_EQ(s[1].kind, "goal");
  EXPECT_EQ(s[2].kind, "waypoint");
  EXPECT_EQ(s[3].kind, "user");
  EXPECT_EQ(s[3].point, env.seeds[0]);
}

TEST(SegmentFreeSpaceTest, ErrorsNameTheProblem) {
  const std::vector<environment::Obstacle> obstacles{
      testing::Cube("block", Vector3d(0.5, 0.5, 0.5), 0.2)};
  const Eigen::AlignedBox3d bounds(Vector3d::Zero(), Vector3d::Ones());
  const std::vector<Seed> inside{{Vector3d(0.1, 0.1, 0.1), "start"},
                                 {Vector3d(0.5, 0.5, 0.55), "goal"}};
  ExpectThrowsWith([&] { (void)SegmentFreeSpace(obstacles, bounds, inside); },
                   "goal seed 1 at (0.5, 0.5, 0.55) lies inside inflated obstacle 'block'");
  const std::vector<Seed> outside{{Vector3d(0.1, 0.1, 1.5), "waypoint"}};
  ExpectThrowsWith([&] { (void)SegmentFreeSpace(obstacles, bounds, outside); },
                   "waypoint seed 0 at (0.1, 0.1, 1.5) lies outside the world bounds");
  const std::vector<Seed> nan{{Vector3d(NAN, 0.1, 0.1), "user"}};
  ExpectThrowsWith([&] { (void)SegmentFreeSpace(obstacles, bounds, nan); }, "is not finite");
  ExpectThrowsWith(
      [&] {
        (void)SegmentFreeSpace(obstacles, Eigen::AlignedBox3d(Vector3d::Ones(), Vector3d::Zero()),
                               {});
      },
      "are not a finite box of positive size");
  auto with = [&](auto change, const std::string& text) {
    SegmentationOptions o;
    change(o);
    ExpectThrowsWith([&] { (void)SegmentFreeSpace(obstacles, bounds, {}, o); }, text);
  };
  with([](SegmentationOptions& o) { o.coverage_target = 0.0; }, "option coverage_target");
  with([](SegmentationOptions& o) { o.coverage_target = 1.5; }, "option coverage_target");
  with([](SegmentationOptions& o) { o.max_regions = 0; }, "option max_regions");
  with([](SegmentationOptions& o) { o.seeds_per_round = 0; }, "option seeds_per_round");
  with([](SegmentationOptions& o) { o.num_threads = -1; }, "option num_threads");
  with([](SegmentationOptions& o) { o.samples = 0; }, "option samples");
  with([](SegmentationOptions& o) { o.min_overlap_depth = -1; }, "option min_overlap_depth");
  with([](SegmentationOptions& o) { o.max_repair_regions = -1; }, "option max_repair_regions");
  SegmentationOptions too_few;
  too_few.max_regions = 1;
  ExpectThrowsWith([&] { (void)SegmentFreeSpace(obstacles, bounds, inside, too_few); },
                   "option max_regions = 1, expected >= 1 and >= the number of explicit seeds (2)");
  environment::Environment env;
  env.vehicle_radius = -1;
  ExpectThrowsWith([&] { (void)SegmentFreeSpaceWithReport(env); }, "radius");
}

}  // namespace
}  // namespace clutterfly::regions

namespace clutterfly::regions {
namespace {

// A big map (80 x 80 x 3 m bounds) with the route blocked by a wall except for a window 0.3 m
// square: the whole-bounds grid's cells (about 0.29 m) are too coarse to pass it and the
// roadmap's samples (4000 in 19200 m^3) miss it; the local grid around the route finds it.
TEST(SegmentationTest, ALocalGridConnectsARouteThroughANarrowWindowInABigMap) {
  auto box = [](const std::string& name, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    Eigen::Matrix3Xd V(3, 8);
    for (int k = 0; k < 8; ++k) {
      V.col(k) = Eigen::Vector3d(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(),
                                 k & 4 ? hi.z() : lo.z());
    }
    return environment::MakeObstacle(name, V);
  };
  // The wall at x in [40, 40.1] across the whole map, a window y in [40, 40.3], z in [1.3, 1.6].
  const std::vector<environment::Obstacle> obstacles{
      box("south", {40, -1, -1}, {40.1, 40, 4}), box("north", {40, 40.3, -1}, {40.1, 81, 4}),
      box("below", {40, 39, -1}, {40.1, 41, 1.3}), box("above", {40, 39, 1.6}, {40.1, 41, 4})};
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(80, 80, 3));
  const std::vector<Seed> seeds{{{37.5, 37, 0.7}, "start"}, {{42.5, 43, 2.3}, "goal"}};
  SegmentationOptions options;
  options.num_threads = 1;
  options.max_regions = 6;
  const SegmentationResult r = SegmentFreeSpaceWithReport(obstacles, bounds, seeds, options);
  EXPECT_TRUE(r.route_connected);
  EXPECT_FALSE(r.route_proven_disconnected);
  // Every region is free of the wall (LP intersection test, not the code that built them).
  for (int i = 0; i < r.regions.size(); ++i) {
    for (const auto& o : obstacles) {
      EXPECT_FALSE(r.regions.region(i).polytope.Intersects(o.halfspaces, 1e-9)) << i << " " << o.name;
    }
  }
}

}  // namespace
}  // namespace clutterfly::regions
