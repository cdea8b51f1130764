// URDF: package:// meshes (the Crazyflie description), collision before visual, joints at zero.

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
#include "clutterfly/environment/mesh_obstacles.h"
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

const std::string kPackages = CLUTTERFLY_SOURCE_DIR "/src/clutterfly/environment/test/ros_packages";
const std::string kCrazyflie = kPackages + "/crazyflie_description";

bool Contains(const Obstacle& o, const Eigen::Vector3d& p, double slack = kOnFace) {
  return o.halfspaces.Contains(p, slack);
}

bool AnyContains(const std::vector<Obstacle>& obstacles, const Eigen::Vector3d& p, double slack) {
  for (const Obstacle& o : obstacles) {
    if (Contains(o, p, slack)) return true;
  }
  return false;
}

// The fixture's geometry as make_crazyflie_description.py draws it (metres).
constexpr double kArm = 0.046;
constexpr double kProp = 0.0235;

// The must-show: the Crazyflie description's URDF with its package:// meshes loads, through
// --package-path (LoadOptions) and through ROS_PACKAGE_PATH; its collision mesh contains the
// discs the propellers sweep.
TEST(CrazyflieDescription, LoadsThroughPackagePathAndRosPackagePath) {
  const ScopedEnv unset("ROS_PACKAGE_PATH", nullptr);
  LoadOptions options;
  options.package_paths = {kPackages};
  const Environment env = LoadEnvironment(kCrazyflie + "/urdf/crazyflie2.urdf", options);
  ASSERT_EQ(env.obstacles.size(), 1u);
  const Obstacle& body = env.obstacles[0];
  EXPECT_EQ(body.name, "base_link");
  for (int motor = 0; motor < 4; ++motor) {
    const double a = std::numbers::pi / 4 + motor * std::numbers::pi / 2;
    const Eigen::Vector3d centre(kArm * std::cos(a), kArm * std::sin(a), 0.014);
    for (int k = 0; k < 72; ++k) {
      const double b = 2 * std::numbers::pi * k / 72;
      const Eigen::Vector3d tip = centre + kProp * Eigen::Vector3d(std::cos(b), std::sin(b), 0);
      EXPECT_TRUE(Contains(body, tip)) << "motor " << motor << " angle " << b;
    }
  }
  // ... and not much more: the enclosing octagon's inscribed circle is 0.07 m.
  const Eigen::AlignedBox3d box = body.hull.BoundingBox();
  EXPECT_NEAR(box.max().x(), 0.07, 1e-6);
  EXPECT_NEAR(box.min().y(), -0.07, 1e-6);
  EXPECT_NEAR(box.max().z(), 0.018, 1e-6);

  const ScopedEnv ros("ROS_PACKAGE_PATH", ("/nonexistent:" + kPackages).c_str());
  const Environment again = LoadEnvironment(kCrazyflie + "/urdf/crazyflie2.urdf");
  ASSERT_EQ(again.obstacles.size(), 1u);
  EXPECT_TRUE(again.obstacles[0].hull.BoundingBox().isApprox(box));
}

// The real crazyflie_description ships only a COLLADA visual: the link falls back to it. Until
// the mesh loader reads COLLADA (assimp), the test says so and skips.
TEST(CrazyflieDescription, VisualOnlyDescriptionFallsBackToTheColladaMesh) {
  LoadOptions options;
  options.package_paths = {kPackages};
  try {
    (void)LoadMeshObstacles("probe", kCrazyflie + "/meshes/crazyflie2.dae",
                            Eigen::Isometry3d::Identity(), Eigen::Vector3d::Ones(), options);
  } catch (const std::invalid_argument& e) {
    GTEST_SKIP() << "the mesh loader does not read COLLADA here: " << e.what();
  }
  const Environment env = LoadEnvironment(kCrazyflie + "/urdf/crazyflie2_visual_only.urdf", options);
  ASSERT_FALSE(env.obstacles.empty());
  EXPECT_EQ(env.obstacles[0].name.rfind("base_link", 0), 0u);
  // Corners of the drawing's boxes (the script's body plate and motor pods) are covered.
  constexpr double kCover = 1e-6;
  EXPECT_TRUE(AnyContains(env.obstacles, Eigen::Vector3d(0.016, 0.016, 0.004), kCover));
  EXPECT_TRUE(AnyContains(env.obstacles, Eigen::Vector3d(-0.016, 0.016, -0.004), kCover));
  const double c = kArm * std::cos(std::numbers::pi / 4);
  for (const Eigen::Vector3d& pod : {Eigen::Vector3d(c, c, 0.006), Eigen::Vector3d(-c, c, 0.006),
                                     Eigen::Vector3d(-c, -c, 0.006), Eigen::Vector3d(c, -c, 0.006)}) {
    EXPECT_TRUE(AnyContains(env.obstacles, pod + Eigen::Vector3d(0.004, 0.004, 0.008), kCover));
    EXPECT_TRUE(AnyContains(env.obstacles, pod - Eigen::Vector3d(0.004, 0.004, 0.008), kCover));
  }
}

TEST(UrdfLoader, CollisionBeforeVisualAndVisualWhenNoCollision) {
  const Environment env = ParseUrdfEnvironment(R"(<?xml version="1.0"?>
<robot name="r">
  <link name="both">
    <visual><geometry><box size="1 1 1"/></geometry></visual>
    <collision><origin xyz="0 0 2"/><geometry><sphere radius="0.1"/></geometry></collision>
  </link>
  <link name="drawn">
    <visual><origin xyz="3 0 0"/><geometry><box size="0.2 0.4 0.6"/></geometry></visual>
    <visual><origin xyz="5 0 0"/><geometry><box size="0.2 0.2 0.2"/></geometry></visual>
  </link>
  <link name="empty"/>
  <joint name="a" type="fixed"><parent link="both"/><child link="drawn"/></joint>
  <joint name="b" type="fixed"><parent link="both"/><child link="empty"/></joint>
</robot>
)", "r.urdf");
  ASSERT_EQ(env.obstacles.size(), 3u);
  EXPECT_EQ(env.obstacles[0].name, "both");
  const Eigen::AlignedBox3d sphere = env.obstacles[0].hull.BoundingBox();
  EXPECT_TRUE(sphere.contains(Eigen::Vector3d(0, 0, 2.1)));
  EXPECT_LT(sphere.max().z(), 2.0 + 0.1 * 1.1 + kOnFace);  // the sphere, not the 1 m box
  EXPECT_EQ(env.obstacles[1].name, "drawn_0");
  EXPECT_TRUE(env.obstacles[1].hull.BoundingBox().isApprox(
      Eigen::AlignedBox3d(Eigen::Vector3d(2.9, -0.2, -0.3), Eigen::Vector3d(3.1, 0.2, 0.3))));
  EXPECT_EQ(env.obstacles[2].name, "drawn_1");
}

// Every kind of moving joint contributes its <origin> (the zero configuration). The expected
// centres are composed by hand.
TEST(UrdfLoader, MovingJointsAtTheirZeroPosition) {
  const Environment env = ParseUrdfEnvironment(R"(<?xml version="1.0"?>
<robot name="r">
  <link name="world"/>
  <link name="base"/>
  <link name="arm"><collision><origin xyz="1 0 0"/><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="slider"><collision><origin xyz="0 0 0.5"/><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="wheel"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="free"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <joint name="mount" type="fixed"><origin xyz="1 0 0"/><parent link="world"/><child link="base"/></joint>
  <joint name="hinge" type="revolute"><origin xyz="0 0 1" rpy="0 0 1.5707963267948966"/>
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="0.5" upper="1" effort="1" velocity="1"/></joint>
  <joint name="rail" type="prismatic"><origin xyz="0 2 0"/><parent link="arm"/><child link="slider"/>
    <axis xyz="1 0 0"/><limit lower="0.1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="axle" type="continuous"><origin xyz="0 0 -1"/><parent link="slider"/><child link="wheel"/>
    <axis xyz="0 1 0"/></joint>
  <joint name="float" type="floating"><origin xyz="5 5 5"/><parent link="world"/><child link="free"/></joint>
</robot>
)", "moving.urdf");
  ASSERT_EQ(env.obstacles.size(), 4u);
  auto centre = [&](int i) -> Eigen::Vector3d { return env.obstacles[i].hull.BoundingBox().center(); };
  constexpr double kTol = 1e-9;
  // base at (1, 0, 0); the hinge frame at (1, 0, 1) turned 90 degrees about z; the box 1 m
  // along the hinge frame's x, which is world y.
  EXPECT_TRUE(centre(0).isApprox(Eigen::Vector3d(1, 1, 1), kTol)) << centre(0).transpose();
  // rail frame: 2 m along the hinge frame's y (world -x) -> (-1, 0, 1); box 0.5 m up.
  EXPECT_TRUE(centre(1).isApprox(Eigen::Vector3d(-1, 0, 1.5), kTol)) << centre(1).transpose();
  // axle 1 m below the rail frame.
  EXPECT_TRUE(centre(2).isApprox(Eigen::Vector3d(-1, 0, 0), kTol)) << centre(2).transpose();
  EXPECT_TRUE(centre(3).isApprox(Eigen::Vector3d(5, 5, 5), kTol)) << centre(3).transpose();
}

TEST(UrdfLoader, MeshUrisThatResolveToNothing) {
  const ScopedEnv unset("ROS_PACKAGE_PATH", nullptr);
  LoadOptions options;
  options.package_paths = {kPackages, "/nonexistent/packages"};
  EXPECT_THAT(
      [&] {
        (void)ParseUrdfEnvironment(
            "<robot name=\"r\">\n  <link name=\"m\">\n    <collision><geometry><mesh "
            "filename=\"package://ghost_description/meshes/y.stl\"/></geometry></collision>\n  </link>\n</robot>\n",
            "package.urdf", ".", options);
      },
      ThrowsMessage<std::invalid_argument>(AllOf(
          HasSubstr("package.urdf:2: link 'm' collision 0 mesh: 'package://ghost_description/meshes/y.stl': "
                    "package 'ghost_description' not found: searched " +
                    kPackages + ", /nonexistent/packages (--package-path, then ROS_PACKAGE_PATH)"))));
  EXPECT_THAT(
      [&] {
        (void)ParseUrdfEnvironment(
            "<robot name=\"r\">\n  <link name=\"v\">\n    <visual><geometry><mesh "
            "filename=\"package://crazyflie_description/meshes/nothere.dae\"/></geometry></visual>\n  </link>\n</robot>\n",
            "visual.urdf", ".", options);
      },
      ThrowsMessage<std::invalid_argument>(AllOf(
          HasSubstr("visual.urdf:2: link 'v' visual 0 mesh: 'package://crazyflie_description/meshes/nothere.dae': "
                    "package 'crazyflie_description' is " + kCrazyflie),
          HasSubstr("has no 'meshes/nothere.dae'"))));
  EXPECT_THAT(
      [&] {
        (void)ParseUrdfEnvironment(
            "<robot name=\"r\">\n  <link name=\"f\">\n    <collision><geometry><mesh "
            "filename=\"meshes/nothere.stl\"/></geometry></collision>\n  </link>\n</robot>\n",
            "relative.urdf", "/nonexistent/dir", options);
      },
      ThrowsMessage<std::invalid_argument>(HasSubstr(
          "relative.urdf:2: link 'f' collision 0 mesh: 'meshes/nothere.stl': no such file (looked at "
          "/nonexistent/dir/meshes/nothere.stl)")));
}

}  // namespace
}  // namespace clutterfly::environment
