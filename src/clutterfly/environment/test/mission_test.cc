#include "clutterfly/environment/mission.h"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/primitives.h"
#include "clutterfly/geometry/closest_point.h"

namespace clutterfly::environment {
namespace {

using ::testing::HasSubstr;

Environment OneBlock() {
  Environment env;
  env.name = "block.yaml";
  env.bounds = Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  env.start = Eigen::Vector3d(0.1, 0.5, 0.5);
  env.goal = Eigen::Vector3d(0.9, 0.5, 0.5);
  env.obstacles.push_back(MakeBox("block", Eigen::Vector3d(0.5, 0.5, 0.5), Eigen::Vector3d(0.2, 0.2, 0.2)));
  return env;
}

TEST(ApplyOverrides, ReplacesOnlyWhatIsSet) {
  Environment env = OneBlock();
  env.waypoints = {Eigen::Vector3d(0.5, 0.1, 0.1)};
  env.seeds = {Eigen::Vector3d(0.2, 0.2, 0.2)};
  EnvironmentOverrides o;
  o.goal = Eigen::Vector3d(0.8, 0.8, 0.8);
  o.vehicle_radius = 0.03;
  o.seeds = {Eigen::Vector3d(0.3, 0.3, 0.3)};
  ApplyOverrides(o, &env);
  EXPECT_EQ(env.start, Eigen::Vector3d(0.1, 0.5, 0.5));
  EXPECT_EQ(env.goal, Eigen::Vector3d(0.8, 0.8, 0.8));
  EXPECT_EQ(env.vehicle_radius, 0.03);
  EXPECT_EQ(env.waypoints.size(), 1u);
  EXPECT_EQ(env.seeds.size(), 2u);
  o = {};
  o.waypoints = std::vector<Eigen::Vector3d>{};
  o.bounds = Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(2));
  o.start = Eigen::Vector3d(-0.5, 0, 0);
  ApplyOverrides(o, &env);
  EXPECT_TRUE(env.waypoints.empty());
  EXPECT_EQ(env.bounds.min(), Eigen::Vector3d::Constant(-1));
  EXPECT_EQ(env.start, Eigen::Vector3d(-0.5, 0, 0));
}

TEST(ApplyOverrides, UrdfCoursePlusFlags) {
  EnvironmentOverrides o;
  o.start = ParseVector3("0.1,0.5,0.5", "--start");
  o.goal = ParseVector3(" 1.5, 0.5 ,0.5", "--goal");
  o.bounds = ParseBounds("0,0,0,1.6,1,1", "--bounds");
  o.vehicle_radius = 0.05;
  const Environment env =
      LoadValidEnvironment(std::string(CLUTTERFLY_DATA_DIR) + "/courses/strings.urdf", o);
  EXPECT_EQ(env.goal, Eigen::Vector3d(1.5, 0.5, 0.5));
  EXPECT_EQ(env.vehicle_radius, 0.05);
  EXPECT_EQ(env.obstacles.size(), 26u);
}

TEST(ParseFlags, Errors) {
  EXPECT_EQ(ParseVector3("1,2,3", "--via"), Eigen::Vector3d(1, 2, 3));
  for (const char* bad : {"1,2", "1,2,3,4", "1,,3", "a,b,c", "1,2,3,", "1,2,nan", "1,2,3x"}) {
    EXPECT_THAT([&] { (void)ParseVector3(bad, "--start"); },
                ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr(
                    std::string("--start: '") + bad + "' is not X,Y,Z; expected 3 finite numbers")))
        << bad;
  }
  EXPECT_THAT([] { (void)ParseBounds("0,0,0,1,1", "--bounds"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("--bounds: '0,0,0,1,1' is not XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX")));
  EXPECT_THAT([] { (void)ParseBounds("0,0,0,1,-1,1", "--bounds"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("has a minimum not below its maximum")));
}

TEST(ValidateEnvironment, AcceptsAValidEnvironment) { EXPECT_NO_THROW(ValidateEnvironment(OneBlock())); }

TEST(ValidateEnvironment, Throws) {
  Environment env = OneBlock();
  env.vehicle_radius = -0.1;
  EXPECT_THAT([&] { ValidateEnvironment(env); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("block.yaml: vehicle_radius is -0.1; expected a finite value > 0")));
  env.vehicle_radius = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT([&] { ValidateEnvironment(env); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("vehicle_radius is nan")));
  env = OneBlock();
  env.bounds = Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 1));
  EXPECT_THAT([&] { ValidateEnvironment(env); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("are not a finite box of positive size")));
  env = OneBlock();
  env.start.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT([&] { ValidateEnvironment(env); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("block.yaml: start is (nan, 0.5, 0.5); expected finite numbers")));
  env = OneBlock();
  env.seeds = {Eigen::Vector3d(2, 2, 2)};
  EXPECT_THAT([&] { ValidateEnvironment(env); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("seed 0 (2, 2, 2) is outside")));
  env = OneBlock();
  env.obstacles.push_back(env.obstacles[0]);
  EXPECT_THAT([&] { ValidateEnvironment(env); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("obstacle name 'block' is used twice")));
  env = OneBlock();
  env.obstacles.push_back(Obstacle{"hollow", {}, {}});
  EXPECT_THAT([&] { ValidateEnvironment(env); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("obstacle 'hollow' is empty")));
}

TEST(SummarizeEnvironment, CountsAndClearances) {
  Environment env = OneBlock();
  env.obstacles.push_back(MakeCylinder("pole", Eigen::Vector3d(0.9, 0.9, 0), Eigen::Vector3d(0.9, 0.9, 1), 0.02));
  const EnvironmentSummary s = SummarizeEnvironment(env);
  EXPECT_EQ(s.name, "block.yaml");
  EXPECT_EQ(s.num_obstacles, 2);
  EXPECT_EQ(s.num_faces, 6 + 10);
  EXPECT_EQ(s.num_vertices, 8 + 16);
  // Start faces the block's -x face (x = 0.4) squarely: 0.3 m away, minus the radius.
  EXPECT_NEAR(s.start_clearance, 0.3 - 0.06, 1e-12);
  EXPECT_EQ(s.start_nearest_obstacle, "block");
  // Independent check for the goal: exact distance to the true obstacles minus the radius is a
  // lower bound on the clearance from the (larger) inflated polytopes... and equal for a face.
  const double to_block = geometry::ClosestPointInHull(env.obstacles[0].hull.vertices(), env.goal).distance;
  EXPECT_NEAR(s.goal_clearance, std::min(to_block - 0.06, s.goal_clearance), 1e-12);
  EXPECT_LE(s.goal_clearance, to_block - 0.06 + 1e-12);
  EXPECT_NEAR(s.max_obstacle_size, std::sqrt(0.04 * 0.04 * 2 * 1.0 / std::pow(std::cos(M_PI / 8), 2) + 1.0),
              0.01);
  // Inside an inflated obstacle: negative clearance.
  EXPECT_LT(InflatedClearance(env.obstacles[0], 0.06, Eigen::Vector3d(0.65, 0.5, 0.5)), 0.0);
  EXPECT_NEAR(InflatedClearance(env.obstacles[0], 0.06, Eigen::Vector3d(0.65, 0.5, 0.5)), -0.01, 1e-12);
}

// The nearest inflated obstacle against the plain loop over every obstacle (the first among
// equal clearances), on a field of rotated boxes and spheres with a duplicate pair (a tie), with
// the start and goal at several places, inside inflated obstacles too.
TEST(SummarizeEnvironment, NearestObstacleAsTheFullLoop) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Environment env;
  env.bounds = Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d(4, 4, 2));
  env.vehicle_radius = 0.07;
  for (int i = 0; i < 60; ++i) {
    const Eigen::Vector3d c(4 * u(rng), 4 * u(rng), 2 * u(rng));
    if (i % 5 == 0) {
      env.obstacles.push_back(MakeSphere("s" + std::to_string(i), c, 0.05 + 0.1 * u(rng)));
    } else {
      const Eigen::Vector3d rpy = i % 2 ? Eigen::Vector3d(u(rng), u(rng), u(rng)) : Eigen::Vector3d::Zero();
      env.obstacles.push_back(MakeBox("b" + std::to_string(i), c,
                                      Eigen::Vector3d(0.05 + 0.3 * u(rng), 0.05 + 0.3 * u(rng), 0.1), rpy));
    }
  }
  // A tie: the same box twice; the first name must be reported.
  env.obstacles.push_back(MakeBox("twin_a", Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(0.2, 0.2, 0.2)));
  env.obstacles.push_back(MakeBox("twin_b", Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(0.2, 0.2, 0.2)));
  std::vector<Eigen::Vector3d> points = {{1.0, 1.0, 1.2}, {1.0, 1.0, 1.05}, {1, 1, 1}};
  for (int i = 0; i < 6; ++i) points.emplace_back(4 * u(rng), 4 * u(rng), 2 * u(rng));
  for (std::size_t p = 0; p + 1 < points.size(); ++p) {
    env.start = points[p];
    env.goal = points[p + 1];
    const EnvironmentSummary s = SummarizeEnvironment(env);
    for (int which = 0; which < 2; ++which) {
      const Eigen::Vector3d x = which == 0 ? env.start : env.goal;
      double best = std::numeric_limits<double>::infinity();
      std::string name;
      for (const Obstacle& o : env.obstacles) {
        const double c = InflatedClearance(o, env.vehicle_radius, x);
        if (c < best) {
          best = c;
          name = o.name;
        }
      }
      EXPECT_EQ(which == 0 ? s.start_clearance : s.goal_clearance, best) << p;
      EXPECT_EQ(which == 0 ? s.start_nearest_obstacle : s.goal_nearest_obstacle, name) << p;
    }
  }
  Environment twins = env;
  twins.obstacles.erase(twins.obstacles.begin(), twins.obstacles.end() - 2);
  twins.obstacles.insert(twins.obstacles.begin(),
                         MakeBox("far", Eigen::Vector3d(3, 3, 1), Eigen::Vector3d(0.2, 0.2, 0.2)));
  twins.start = Eigen::Vector3d(1.0, 1.0, 1.3);
  const EnvironmentSummary t = SummarizeEnvironment(twins);
  EXPECT_EQ(t.start_nearest_obstacle, "twin_a");
  EXPECT_NEAR(t.start_clearance, 0.2 - 0.07, 1e-12);
}

TEST(SummarizeEnvironment, StringsCourse) {
  const EnvironmentSummary s = SummarizeEnvironment(LoadEnvironment("strings"));
  EXPECT_EQ(s.num_obstacles, 26);
  EXPECT_EQ(s.num_faces, 26 * 10);
  EXPECT_GT(s.start_clearance, 0.0);
  EXPECT_GT(s.goal_clearance, 0.0);
}

}  // namespace
}  // namespace clutterfly::environment
