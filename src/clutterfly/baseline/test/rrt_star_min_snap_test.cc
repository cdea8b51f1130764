#include "clutterfly/baseline/rrt_star_min_snap.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/geometry/vpolytope.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/testing/test_utils.h"

namespace clutterfly::baseline {
namespace {

using ::testing::HasSubstr;

environment::Obstacle Box(const std::string& name, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const geometry::VPolytope v(clutterfly::testing::BoxPoints(lo, hi));
  return environment::Obstacle{name, v, v.ToHPolytope()};
}

// Three poles across the direct line, in a 1 m cube; radius 5 cm.
environment::Environment Poles() {
  environment::Environment env;
  env.name = "poles";
  env.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1));
  env.vehicle_radius = 0.05;
  env.start = Eigen::Vector3d(0.1, 0.5, 0.5);
  env.goal = Eigen::Vector3d(0.9, 0.5, 0.5);
  env.obstacles.push_back(Box("pole0", {0.3, 0.35, 0.0}, {0.35, 0.6, 1.0}));
  env.obstacles.push_back(Box("pole1", {0.5, 0.45, 0.0}, {0.55, 0.75, 1.0}));
  env.obstacles.push_back(Box("pole2", {0.7, 0.25, 0.0}, {0.75, 0.55, 1.0}));
  return env;
}

RrtStarMinSnapOptions Quick(unsigned seed) {
  RrtStarMinSnapOptions o;
  o.seed = seed;
  o.max_iterations = 1500;
  o.time_limit = 30.0;  // the iteration cap binds: deterministic
  return o;
}

TEST(RrtStarMinSnapTest, FreeSpaceGivesAStraightClearTrajectory) {
  environment::Environment env = Poles();
  env.obstacles.clear();
  const RrtStarMinSnapResult r = PlanRrtStarMinSnap(env, Quick(1));
  ASSERT_EQ(r.status, RrtStarMinSnapStatus::kSuccess);
  ASSERT_EQ(r.waypoints.size(), 2u);  // pruned to the straight line
  EXPECT_GE(r.rrt_path_length, 0.8 - 1e-12);  // RRT* converges towards the straight line
  EXPECT_LE(r.rrt_path_length, 0.8 * 1.05);
  EXPECT_EQ(r.exact.verdict, verification::ClearanceVerdict::kClear);
  EXPECT_TRUE(r.bounds.inside);
  EXPECT_TRUE(r.trajectory.Position(0).isApprox(env.start, 1e-9));
  EXPECT_TRUE(r.trajectory.Position(r.trajectory.total_duration()).isApprox(env.goal, 1e-9));
}

TEST(RrtStarMinSnapTest, SampledChecksBoundThePenetrationDepth) {
  // Every sample is outside the inflated obstacles, so at least the radius from the true ones;
  // any curve point is within half a sample spacing of a sample, and distance is 1-Lipschitz.
  const environment::Environment env = Poles();
  const double spacing = 0.01 * std::sqrt(3.0);
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const RrtStarMinSnapResult r = PlanRrtStarMinSnap(env, Quick(seed));
    ASSERT_EQ(r.status, RrtStarMinSnapStatus::kSuccess) << seed;
    EXPECT_GE(r.exact_polyline.min_distance_lower, env.vehicle_radius - spacing / 2 - 1e-9) << seed;
    EXPECT_GE(r.exact.min_distance_lower, env.vehicle_radius - spacing / 2 - 1e-9) << seed;
    EXPECT_EQ(r.colliding_samples, 0);
    EXPECT_GT(r.rrt_vertices, 10);
    EXPECT_GE(r.rrt_path_length, 0.8);
    EXPECT_GT(r.snap_cost, 0.0);
    EXPECT_NEAR(r.snap_cost, IntegratedSquaredSnap(r.trajectory), 1e-9 * r.snap_cost);
    EXPECT_GE(r.planning_seconds, r.rrt_seconds);
    // The polynomial passes through its waypoints in order.
    double t = 0.0;
    for (int j = 0; j < r.trajectory.num_pieces(); ++j) {
      EXPECT_TRUE(r.trajectory.Position(t).isApprox(r.waypoints[j], 1e-8));
      t += r.trajectory.duration(j);
    }
  }
}

TEST(RrtStarMinSnapTest, SameSeedSameResultOtherSeedOtherPath) {
  const environment::Environment env = Poles();
  const RrtStarMinSnapResult a = PlanRrtStarMinSnap(env, Quick(7));
  const RrtStarMinSnapResult b = PlanRrtStarMinSnap(env, Quick(7));
  const RrtStarMinSnapResult c = PlanRrtStarMinSnap(env, Quick(8));
  ASSERT_EQ(a.rrt_path.size(), b.rrt_path.size());
  for (size_t i = 0; i < a.rrt_path.size(); ++i) EXPECT_EQ(a.rrt_path[i], b.rrt_path[i]);
  EXPECT_EQ(a.snap_cost, b.snap_cost);
  bool differs = a.rrt_path.size() != c.rrt_path.size();
  for (size_t i = 0; !differs && i < a.rrt_path.size(); ++i) differs = a.rrt_path[i] != c.rrt_path[i];
  EXPECT_TRUE(differs);
}

TEST(RrtStarMinSnapTest, WaypointsAreVisitedInOrder) {
  environment::Environment env = Poles();
  env.waypoints = {Eigen::Vector3d(0.5, 0.9, 0.5), Eigen::Vector3d(0.6, 0.1, 0.3)};
  const RrtStarMinSnapResult r = PlanRrtStarMinSnap(env, Quick(3));
  ASSERT_EQ(r.status, RrtStarMinSnapStatus::kSuccess);
  size_t next = 0;
  for (const auto& w : r.waypoints) {
    if (next < env.waypoints.size() && w == env.waypoints[next]) ++next;
  }
  EXPECT_EQ(next, env.waypoints.size());
}

TEST(RrtStarMinSnapTest, UnreachableGoalIsNoPath) {
  environment::Environment env = Poles();
  env.obstacles.push_back(Box("wall", {0.6, -0.1, -0.1}, {0.62, 1.1, 1.1}));  // splits the box
  RrtStarMinSnapOptions o = Quick(1);
  o.max_iterations = 300;
  const RrtStarMinSnapResult r = PlanRrtStarMinSnap(env, o);
  EXPECT_EQ(r.status, RrtStarMinSnapStatus::kNoPath);
  EXPECT_EQ(r.failed_leg, 0);
  EXPECT_TRUE(r.trajectory.empty());
  EXPECT_EQ(ToString(r.status), "no_path");
}

TEST(RrtStarMinSnapTest, ThrowsOnBadInput) {
  using Msg = std::invalid_argument;
  environment::Environment env = Poles();
  env.start = Eigen::Vector3d(0.32, 0.4, 0.5);
  EXPECT_THAT([&] { (void)PlanRrtStarMinSnap(env); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("start (0.320000, 0.400000, 0.500000) is inside inflated obstacle 0")));
  env = Poles();
  env.goal = Eigen::Vector3d(1.5, 0.5, 0.5);
  EXPECT_THAT([&] { (void)PlanRrtStarMinSnap(env); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("goal (1.500000, 0.500000, 0.500000) is outside the bounds")));
  env = Poles();
  env.waypoints = {Eigen::Vector3d(0.52, 0.5, 0.5)};
  EXPECT_THAT([&] { (void)PlanRrtStarMinSnap(env); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("waypoint 0")));
  env = Poles();
  env.vehicle_radius = 0.0;
  EXPECT_THAT([&] { (void)PlanRrtStarMinSnap(env); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("vehicle_radius = 0")));
  env = Poles();
  env.obstacles[1].halfspaces = geometry::HPolytope();
  EXPECT_THAT([&] { (void)PlanRrtStarMinSnap(env); },
              ::testing::ThrowsMessage<Msg>(HasSubstr("obstacle 1 ('pole1') has no half-space form")));
  env = Poles();
  auto expect_option = [&](auto mutate, const std::string& field) {
    RrtStarMinSnapOptions o;
    mutate(o);
    EXPECT_THAT([&] { (void)PlanRrtStarMinSnap(env, o); },
                ::testing::ThrowsMessage<Msg>(HasSubstr("RrtStarMinSnapOptions::" + field)));
  };
  expect_option([](auto& o) { o.time_limit = 0; }, "time_limit");
  expect_option([](auto& o) { o.max_iterations = -1; }, "max_iterations");
  expect_option([](auto& o) { o.range = -1; }, "range");
  expect_option([](auto& o) { o.goal_bias = 1.5; }, "goal_bias");
  expect_option([](auto& o) { o.rewire_factor = 0; }, "rewire_factor");
  expect_option([](auto& o) { o.collision_resolution = 0; }, "collision_resolution");
  expect_option([](auto& o) { o.nominal_speed = -2; }, "nominal_speed");
  expect_option([](auto& o) { o.max_refinements = -1; }, "max_refinements");
}

}  // namespace
}  // namespace clutterfly::baseline
