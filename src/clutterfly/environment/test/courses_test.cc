// The built-in courses: the paper's obstacle counts, valid missions, and a proof that each is
// passable by the vehicle sphere.

#include <limits>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mission.h"
#include "clutterfly/geometry/closest_point.h"

namespace clutterfly::environment {
namespace {

// Hand-designed witness routes (test data, not product data): polylines from start to goal found
// with a clearance-aware grid search on the course definitions, simplified and rounded by hand.
const std::map<std::string, std::vector<Eigen::Vector3d>>& Witnesses() {
  static const std::map<std::string, std::vector<Eigen::Vector3d>> witnesses = {
      {"forest", {{0.1, 0.5, 0.5}, {0.4, 0.4, 0.48}, {0.72, 0.48, 0.48}, {1.0, 0.4, 0.48},
                  {1.5, 0.5, 0.5}}},
      {"walls", {{0.1, 0.5, 0.5}, {0.4, 0.52, 0.8}, {0.56, 0.52, 0.76}, {1.08, 0.52, 0.2},
                 {1.28, 0.52, 0.24}, {1.5, 0.5, 0.5}}},
      {"poles11", {{0.1, 0.5, 0.5}, {0.68, 0.64, 0.28}, {1.28, 0.6, 0.24}, {1.5, 0.5, 0.5}}},
      {"strings", {{0.1, 0.5, 0.5}, {0.24, 0.68, 0.6}, {0.84, 0.76, 0.56}, {1.12, 0.76, 0.6},
                   {1.28, 0.6, 0.6}, {1.48, 0.52, 0.52}, {1.5, 0.5, 0.5}}},
  };
  return witnesses;
}

// Required clearance beyond the vehicle radius along the witness (metres).
constexpr double kMargin = 0.02;

// Exact distance from a segment to an obstacle's hull (Wolfe on the Minkowski difference).
double SegmentClearance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Obstacle& o) {
  Eigen::Matrix3Xd segment(3, 2);
  segment << a, b;
  return geometry::HullDistance(segment, o.hull.vertices()).distance;
}

class BuiltinCourse : public ::testing::TestWithParam<std::string> {};

TEST_P(BuiltinCourse, IsValidAndPassableWithMargin) {
  const Environment env = LoadEnvironment(GetParam());
  EXPECT_NO_THROW(ValidateEnvironment(env));
  EXPECT_EQ(env.vehicle_radius, kDefaultVehicleRadius);
  // About one cubic metre of obstacles between start and goal.
  Eigen::AlignedBox3d field;
  for (const Obstacle& o : env.obstacles) field.extend(o.hull.BoundingBox().intersection(env.bounds));
  EXPECT_LE(field.sizes().maxCoeff(), 1.1);
  EXPECT_GE(field.volume(), 0.5);
  EXPECT_LT(env.start.x(), field.min().x());
  EXPECT_GT(env.goal.x(), field.max().x());

  const std::vector<Eigen::Vector3d>& route = Witnesses().at(GetParam());
  EXPECT_EQ(route.front(), env.start);
  EXPECT_EQ(route.back(), env.goal);
  double worst = std::numeric_limits<double>::infinity();
  std::string worst_name;
  for (std::size_t i = 0; i + 1 < route.size(); ++i) {
    EXPECT_TRUE(env.bounds.contains(route[i + 1]));
    for (const Obstacle& o : env.obstacles) {
      const double d = SegmentClearance(route[i], route[i + 1], o);
      if (d < worst) {
        worst = d;
        worst_name = o.name;
      }
    }
  }
  EXPECT_GT(worst, env.vehicle_radius + kMargin) << "closest: " << worst_name;

  // The straight line from start to goal is blocked, so every course asks for a real plan.
  double straight = std::numeric_limits<double>::infinity();
  for (const Obstacle& o : env.obstacles) {
    straight = std::min(straight, SegmentClearance(env.start, env.goal, o));
  }
  EXPECT_LT(straight, env.vehicle_radius);
}

INSTANTIATE_TEST_SUITE_P(Courses, BuiltinCourse,
                         ::testing::Values("forest", "walls", "poles11", "strings"));

int CountPrefix(const Environment& env, const std::string& prefix) {
  int n = 0;
  for (const Obstacle& o : env.obstacles) n += o.name.rfind(prefix, 0) == 0 ? 1 : 0;
  return n;
}

TEST(BuiltinCourses, PaperObstacleCounts) {
  const Environment forest = LoadEnvironment("forest");
  EXPECT_GE(forest.obstacles.size(), 5u);
  EXPECT_LE(forest.obstacles.size(), 8u);
  const Environment walls = LoadEnvironment("walls");
  EXPECT_EQ(CountPrefix(walls, "wall"), 2);
  EXPECT_GE(CountPrefix(walls, "pole"), 1);
  // One wall must be flown over (it stands on the floor), the other under (it hangs).
  const Eigen::AlignedBox3d low = walls.obstacles[0].hull.BoundingBox();
  const Eigen::AlignedBox3d high = walls.obstacles[1].hull.BoundingBox();
  EXPECT_LT(low.min().z(), walls.bounds.min().z());
  EXPECT_LT(low.max().z(), walls.bounds.max().z() - 2 * walls.vehicle_radius);
  EXPECT_GT(high.max().z(), walls.bounds.max().z());
  EXPECT_GT(high.min().z(), walls.bounds.min().z() + 2 * walls.vehicle_radius);
  const Environment poles11 = LoadEnvironment("poles11");
  EXPECT_EQ(poles11.obstacles.size(), 11u);
  EXPECT_GE(CountPrefix(poles11, "angled"), 1);
  const Environment strings = LoadEnvironment("strings");
  EXPECT_EQ(CountPrefix(strings, "pole"), 6);
  EXPECT_EQ(CountPrefix(strings, "string"), 20);
  // Strings are 2 to 3 mm thick: the prism's smallest width is the string's diameter.
  for (const Obstacle& o : strings.obstacles) {
    if (o.name.rfind("string", 0) != 0) continue;
    const geometry::HPolytope& H = o.halfspaces;
    double width = std::numeric_limits<double>::infinity();
    for (int f = 0; f < H.num_faces(); ++f) {
      const Eigen::Vector3d n = H.A().row(f).transpose();
      const double extent = H.b()[f] + (o.hull.vertices().transpose() * -n).maxCoeff();
      width = std::min(width, extent);
    }
    EXPECT_GE(width, 0.002 - 1e-9) << o.name;
    EXPECT_LE(width, 0.003 + 1e-9) << o.name;
  }
}

}  // namespace
}  // namespace clutterfly::environment
