// SDFormat worlds and models: includes through model://, nested models and frames, every
// geometry, planes, and the errors.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mission.h"
#include "clutterfly/environment/test/scoped_env.h"
#include "clutterfly/testing/test_utils.h"

namespace clutterfly::environment {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

// Slack for a point on a face (qhull's normalized rows, metres).
constexpr double kOnFace = 1e-9;
constexpr double kTol = 1e-9;
const double kHalfPi = std::numbers::pi / 2;

const char* kTetraStl =
    "solid t\n"
    "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 0\nendloop\nendfacet\n"
    "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 1\nendloop\nendfacet\n"
    "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 1\nvertex 0 1 0\nendloop\nendfacet\n"
    "facet normal 0 0 0\nouter loop\nvertex 1 0 0\nvertex 0 1 0\nvertex 0 0 1\nendloop\nendfacet\n"
    "endsolid t\n";

void Write(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

const Obstacle& Named(const Environment& env, const std::string& name) {
  for (const Obstacle& o : env.obstacles) {
    if (o.name == name) return o;
  }
  throw std::runtime_error("no obstacle " + name);
}

// A Gazebo model folder models/crate (model.config, model.sdf with a relative mesh URI and a
// scale) and a world that includes it, nests models, poses one relative to a frame, and uses
// every geometry SDFormat has.
class SdfWorld : public ::testing::Test {
 protected:
  void SetUp() override {
    const fs::path crate = fs::path(dir_.path()) / "models" / "crate";
    Write(crate / "model.config",
          "<?xml version=\"1.0\"?>\n<model><name>crate</name><version>1.0</version>"
          "<sdf version=\"1.8\">model.sdf</sdf></model>\n");
    Write(crate / "model.sdf", R"(<?xml version="1.0"?>
<sdf version="1.8">
  <model name="crate">
    <static>true</static>
    <link name="body">
      <collision name="shell">
        <geometry><mesh><uri>meshes/tetra.stl</uri><scale>2 2 2</scale></mesh></geometry>
      </collision>
    </link>
  </model>
</sdf>
)");
    Write(crate / "meshes" / "tetra.stl", kTetraStl);
    models_ = (fs::path(dir_.path()) / "models").string();
    world_ = (fs::path(dir_.path()) / "world" / "room.world").string();
    Write(world_, R"(<?xml version="1.0"?>
<sdf version="1.8">
  <world name="room">
    <frame name="f"><pose>10 0 0 0 0 0</pose></frame>
    <include>
      <uri>model://crate</uri>
      <name>crate_a</name>
      <pose>0 0 1 0 0 0</pose>
    </include>
    <model name="outer">
      <static>true</static>
      <pose relative_to="f">1 0 0 0 0 1.5707963267948966</pose>
      <link name="l">
        <pose>0 0 1 0 0 0</pose>
        <collision name="box">
          <pose>1 0 0 0 0 0</pose>
          <geometry><box><size>0.2 0.4 0.6</size></box></geometry>
        </collision>
        <collision name="cyl">
          <pose>0 0 0 1.5707963267948966 0 0</pose>
          <geometry><cylinder><radius>0.1</radius><length>1</length></cylinder></geometry>
        </collision>
      </link>
      <model name="inner">
        <pose>0 2 0 0 0 0</pose>
        <link name="m">
          <collision name="ball">
            <pose>1 0 0 0 0 0</pose>
            <geometry><sphere><radius>0.5</radius></sphere></geometry>
          </collision>
        </link>
      </model>
    </model>
    <model name="moving">
      <pose>0 -3 2 0 0 0</pose>
      <link name="link">
        <collision name="capsule">
          <geometry><capsule><radius>0.1</radius><length>0.4</length></capsule></geometry>
        </collision>
        <collision name="ellipsoid">
          <pose>0 -2 0 0 0 0</pose>
          <geometry><ellipsoid><radii>0.3 0.2 0.1</radii></ellipsoid></geometry>
        </collision>
        <visual name="drawn_only"><geometry><box><size>5 5 5</size></box></geometry></visual>
      </link>
    </model>
    <model name="ground">
      <static>true</static>
      <link name="link">
        <collision name="collision">
          <geometry><plane><normal>0 0 1</normal><size>100 100</size></plane></geometry>
        </collision>
      </link>
    </model>
  </world>
</sdf>
)");
  }

  testing::TempDirectory dir_{"clutterfly-sdf"};
  std::string models_;
  std::string world_;
  ScopedEnv gazebo_{"GAZEBO_MODEL_PATH", nullptr};
  ScopedEnv sdf_{"SDF_PATH", nullptr};
  ScopedEnv ign_{"IGN_GAZEBO_RESOURCE_PATH", nullptr};
  ScopedEnv gz_{"GZ_SIM_RESOURCE_PATH", nullptr};
};

// Positions composed by hand from the poses in the file.
TEST_F(SdfWorld, EveryModelPosedInTheWorld) {
  LoadOptions options;
  options.package_paths = {models_};
  const Environment env = LoadEnvironment(world_, options);
  ASSERT_EQ(env.obstacles.size(), 7u);
  EXPECT_EQ(env.name, world_);

  // The included crate: the tetrahedron scaled by 2, 1 m up.
  const Obstacle& crate = Named(env, "crate_a::body::shell");
  ASSERT_EQ(crate.hull.num_vertices(), 4);
  for (const Eigen::Vector3d& v : {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(2, 0, 1),
                                   Eigen::Vector3d(0, 2, 1), Eigen::Vector3d(0, 0, 3)}) {
    EXPECT_LT((crate.hull.vertices().colwise() - v).colwise().norm().minCoeff(), kTol) << v.transpose();
  }
  // outer: frame f (10, 0, 0) then (1, 0, 0) turned 90 degrees about z; link 1 m up; the box
  // 1 m along the link's x (world y), its 0.2 edge along world y and 0.4 along world x.
  EXPECT_TRUE(Named(env, "outer::l::box").hull.BoundingBox().isApprox(
      Eigen::AlignedBox3d(Eigen::Vector3d(10.8, 0.9, 0.7), Eigen::Vector3d(11.2, 1.1, 1.3)), kTol));
  // The cylinder rolled 90 degrees in the link: its axis along the link's -y, world +x.
  const Eigen::AlignedBox3d cyl = Named(env, "outer::l::cyl").hull.BoundingBox();
  EXPECT_NEAR(cyl.min().x(), 10.5, kTol);
  EXPECT_NEAR(cyl.max().x(), 11.5, kTol);
  EXPECT_NEAR(cyl.center().y(), 0.0, kTol);
  EXPECT_NEAR(cyl.center().z(), 1.0, kTol);
  // inner: 2 m along outer's y (world -x) -> (9, 0, 0); the ball 1 m along world y.
  EXPECT_TRUE(Named(env, "outer::inner::m::ball").hull.BoundingBox().center().isApprox(
      Eigen::Vector3d(9, 1, 0), kTol));

  // A non-static model is read as posed; capsule and ellipsoid contain their true surfaces.
  const Obstacle& capsule = Named(env, "moving::link::capsule");
  const Obstacle& ellipsoid = Named(env, "moving::link::ellipsoid");
  for (int i = 0; i <= 12; ++i) {
    const double theta = std::numbers::pi * i / 12;
    for (int j = 0; j < 24; ++j) {
      const double phi = 2 * std::numbers::pi * j / 24;
      const Eigen::Vector3d u(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                              std::cos(theta));
      const Eigen::Vector3d end(0, -3, 2 + (u.z() >= 0 ? 0.2 : -0.2));
      EXPECT_TRUE(capsule.halfspaces.Contains(end + 0.1 * u, kOnFace)) << u.transpose();
      EXPECT_TRUE(ellipsoid.halfspaces.Contains(
          Eigen::Vector3d(0, -5, 2) + u.cwiseProduct(Eigen::Vector3d(0.3, 0.2, 0.1)), kOnFace))
          << u.transpose();
    }
  }
  // ... and within the containing polyhedron's 1.1 radius.
  const Eigen::AlignedBox3d cap = capsule.hull.BoundingBox();
  EXPECT_LT(cap.max().z(), 2.2 + 0.11 + kTol);
  EXPECT_GT(cap.min().z(), 1.8 - 0.11 - kTol);
  EXPECT_LT(ellipsoid.hull.BoundingBox().max().x(), 0.33 + kTol);

  // The ground plane: a slab whose top face is z = 0 under the whole of the bounds.
  const Eigen::AlignedBox3d ground = Named(env, "ground::link::collision").hull.BoundingBox();
  EXPECT_NEAR(ground.max().z(), 0.0, kTol);
  EXPECT_NEAR(ground.min().z(), -kPlaneSlabThickness, kTol);
  EXPECT_LT(ground.min().x(), env.bounds.min().x() - kPlaneSlabMargin + kTol);
  EXPECT_GT(ground.max().y(), env.bounds.max().y() + kPlaneSlabMargin - kTol);
  EXPECT_TRUE(Named(env, "ground::link::collision").halfspaces.Contains(Eigen::Vector3d(3, 4, -1e-3)));
  EXPECT_FALSE(Named(env, "ground::link::collision").halfspaces.Contains(Eigen::Vector3d(3, 4, 1e-3)));
  // The default bounds come from the other obstacles (the crate's top at z = 3, the ball's
  // bottom below the floor), the mission defaults from them.
  EXPECT_NEAR(env.bounds.max().z(), 3.0 + kDefaultBoundsMargin, kTol);
  EXPECT_NEAR(env.start.x(), env.bounds.min().x() + 0.5 * kDefaultBoundsMargin, kTol);
  EXPECT_NEAR(env.vehicle_radius, kDefaultVehicleRadius, kTol);
}

TEST_F(SdfWorld, ModelsFoundThroughGazeboModelPath) {
  const ScopedEnv gazebo("GAZEBO_MODEL_PATH", ("/nonexistent:" + models_).c_str());
  const Environment env = LoadSdfEnvironment(world_);
  EXPECT_EQ(env.obstacles.size(), 7u);
}

// A plane below floating obstacles: the bounds reach down to it, so it is not outside them.
TEST_F(SdfWorld, PlaneBelowTheObstaclesExtendsTheBounds) {
  const Environment env = ParseSdfEnvironment(R"(<?xml version="1.0"?>
<sdf version="1.8"><world name="w">
  <model name="box"><static>true</static><pose>0 0 2 0 0 0</pose>
    <link name="l"><collision name="c"><geometry><box><size>1 1 1</size></box></geometry></collision></link></model>
  <model name="ground"><static>true</static>
    <link name="l"><collision name="c"><geometry><plane><normal>0 0 1</normal></plane></geometry></collision></link></model>
</world></sdf>
)", "floating.sdf");
  EXPECT_NEAR(env.bounds.min().z(), -kDefaultBoundsMargin, kTol);
  EXPECT_NEAR(env.bounds.max().z(), 2.5 + kDefaultBoundsMargin, kTol);
  EXPECT_NO_THROW(ValidateEnvironment(env));
  EXPECT_NEAR(env.start.z(), env.bounds.center().z(), kTol);
}

TEST_F(SdfWorld, AModelFileOnItsOwn) {
  const Environment env = LoadEnvironment(models_ + "/crate/model.sdf");
  ASSERT_EQ(env.obstacles.size(), 1u);
  EXPECT_EQ(env.obstacles[0].name, "crate::body::shell");
  EXPECT_TRUE(env.obstacles[0].hull.BoundingBox().isApprox(
      Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2, 2, 2)), kTol));
}

TEST_F(SdfWorld, BadInput) {
  LoadOptions options;
  options.package_paths = {models_, "/nonexistent/models"};
  // A model no folder holds: the include's file and line, then where the resolver looked.
  const std::string ghost = (fs::path(dir_.path()) / "ghost.sdf").string();
  Write(ghost, "<?xml version=\"1.0\"?>\n<sdf version=\"1.8\">\n  <world name=\"w\">\n"
               "    <include><uri>model://ghost</uri></include>\n  </world>\n</sdf>\n");
  EXPECT_THAT([&] { (void)LoadEnvironment(ghost, options); },
              ThrowsMessage<std::invalid_argument>(AllOf(
                  HasSubstr(ghost + ":4: "), HasSubstr("model://ghost"),
                  HasSubstr("model 'ghost' not found: searched " + models_ +
                            ", /nonexistent/models (--package-path, then GAZEBO_MODEL_PATH"))));
  // Malformed XML.
  const std::string broken = (fs::path(dir_.path()) / "broken.world").string();
  Write(broken, "<?xml version=\"1.0\"?>\n<sdf version=\"1.8\">\n  <world name=\"w\">\n");
  EXPECT_THAT([&] { (void)LoadEnvironment(broken); },
              ThrowsMessage<std::invalid_argument>(AllOf(HasSubstr(broken + ":"), HasSubstr("malformed XML"))));
  // Schema errors: a box without a size value that parses.
  EXPECT_THAT([&] {
    (void)ParseSdfEnvironment("<sdf version=\"1.8\"><world name=\"w\"><model name=\"m\"><link name=\"l\">"
                              "<collision name=\"c\"><geometry><box><size>1 x 1</size></box></geometry>"
                              "</collision></link></model></world></sdf>", "schema.sdf");
  }, ThrowsMessage<std::invalid_argument>(AllOf(HasSubstr("schema.sdf:1: "), HasSubstr("<size>"))));
  // A mesh URI into a model that has no such file.
  EXPECT_THAT([&] {
    (void)ParseSdfEnvironment("<sdf version=\"1.8\"><world name=\"w\"><model name=\"m\"><link name=\"l\">"
                              "<collision name=\"c\"><geometry><mesh><uri>model://crate/meshes/nothere.stl"
                              "</uri></mesh></geometry></collision></link></model></world></sdf>",
                              "mesh.sdf", ".", options);
  }, ThrowsMessage<std::invalid_argument>(AllOf(
         HasSubstr("mesh.sdf: collision 'm::l::c' mesh: 'model://crate/meshes/nothere.stl': model 'crate' is "),
         HasSubstr("has no 'meshes/nothere.stl'"))));
  // Heightmaps are refused, by name.
  EXPECT_THAT([&] {
    (void)ParseSdfEnvironment("<sdf version=\"1.8\"><world name=\"w\"><model name=\"m\"><link name=\"l\">"
                              "<collision name=\"c\"><geometry><heightmap><uri>h.png</uri></heightmap></geometry>"
                              "</collision></link></model></world></sdf>", "terrain.sdf");
  }, ThrowsMessage<std::invalid_argument>(HasSubstr(
         "terrain.sdf: collision 'm::l::c': heightmap geometry is not supported")));
  // Non-positive sizes.
  EXPECT_THAT([&] {
    (void)ParseSdfEnvironment("<sdf version=\"1.8\"><world name=\"w\"><model name=\"m\"><link name=\"l\">"
                              "<collision name=\"c\"><geometry><sphere><radius>-1</radius></sphere></geometry>"
                              "</collision></link></model></world></sdf>", "negative.sdf");
  }, ThrowsMessage<std::invalid_argument>(HasSubstr(
         "negative.sdf: collision 'm::l::c': sphere radius is -1; expected > 0")));
  // Neither world nor model.
  EXPECT_THAT([&] {
    (void)ParseSdfEnvironment("<sdf version=\"1.8\"><light name=\"sun\" type=\"directional\"/></sdf>",
                              "light.sdf");
  }, ThrowsMessage<std::invalid_argument>(HasSubstr("light.sdf: document: no <world> and no <model>")));
  EXPECT_THAT([&] { (void)LoadEnvironment("/nonexistent/w.sdf"); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("/nonexistent/w.sdf: cannot open file")));
}

}  // namespace
}  // namespace clutterfly::environment
