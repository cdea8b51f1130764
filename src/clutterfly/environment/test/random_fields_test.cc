#include "clutterfly/environment/random_fields.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/environment/mission.h"

namespace clutterfly::environment {
namespace {

using ::testing::HasSubstr;

bool SameVertices(const Environment& a, const Environment& b) {
  if (a.obstacles.size() != b.obstacles.size()) return false;
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    if (a.obstacles[i].hull.vertices() != b.obstacles[i].hull.vertices()) return false;
  }
  return true;
}

TEST(RandomForest, DeterministicPerSeedAndInsideRegion) {
  RandomForestOptions o;
  o.num_poles = 50;
  o.seed = 7;
  const Environment a = GenerateRandomForest(o);
  const Environment b = GenerateRandomForest(o);
  EXPECT_TRUE(SameVertices(a, b));
  o.seed = 8;
  EXPECT_FALSE(SameVertices(a, GenerateRandomForest(o)));
  ASSERT_EQ(a.obstacles.size(), 50u);
  const Eigen::AlignedBox3d grown(o.region.min().array() - 1e-12, o.region.max().array() + 1e-12);
  for (const Obstacle& pole : a.obstacles) {
    EXPECT_TRUE(grown.contains(pole.hull.BoundingBox()));
    // Vertical: the bounding box spans the region's height.
    EXPECT_NEAR(pole.hull.BoundingBox().sizes().z(), 1.0, 1e-12);
    EXPECT_LE(pole.hull.BoundingBox().sizes().x(), 2 * o.max_radius / std::cos(M_PI / 8) + 1e-12);
  }
  EXPECT_EQ(a.obstacles[3].name, "pole_3");
  // Start and goal are clear and the environment is valid.
  EXPECT_NO_THROW(ValidateEnvironment(a));
}

TEST(RandomStringField, StringsSpanTheRegion) {
  RandomStringFieldOptions o;
  o.num_strings = 200;
  o.seed = 3;
  const Environment env = GenerateRandomStringField(o);
  ASSERT_EQ(env.obstacles.size(), 200u);
  EXPECT_TRUE(SameVertices(env, GenerateRandomStringField(o)));
  for (const Obstacle& s : env.obstacles) {
    // Both end caps touch the region's boundary: the bounding box reaches two faces.
    const Eigen::AlignedBox3d box = s.hull.BoundingBox();
    int touching = 0;
    for (int k = 0; k < 3; ++k) {
      touching += box.min()[k] <= o.region.min()[k] + 0.002 ? 1 : 0;
      touching += box.max()[k] >= o.region.max()[k] - 0.002 ? 1 : 0;
    }
    EXPECT_GE(touching, 2) << s.name;
    EXPECT_EQ(s.halfspaces.num_faces(), o.sides + 2);
  }
  EXPECT_NO_THROW(ValidateEnvironment(env));
}

TEST(RandomFields, ThrowOnBadOptions) {
  RandomForestOptions f;
  f.num_poles = -1;
  EXPECT_THAT([&] { (void)GenerateRandomForest(f); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("GenerateRandomForest: options.num_poles is -1; expected >= 0")));
  f = {};
  f.max_radius = 0.001;
  EXPECT_THAT([&] { (void)GenerateRandomForest(f); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("options.max_radius is 0.001")));
  RandomStringFieldOptions s;
  s.region = Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 1));
  EXPECT_THAT([&] { (void)GenerateRandomStringField(s); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("options.region is")));
  s = {};
  s.sides = 2;
  EXPECT_THAT([&] { (void)GenerateRandomStringField(s); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("options.sides is 2")));
  s = {};
  s.min_radius = 0;
  EXPECT_THAT([&] { (void)GenerateRandomStringField(s); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("options.min_radius is 0")));
}

}  // namespace
}  // namespace clutterfly::environment
