#include "clutterfly/environment/loaders.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/environment/mission.h"
#include "clutterfly/environment/primitives.h"

namespace clutterfly::environment {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

const char* kTetraStl =
    "solid t\n"
    "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 0\nendloop\nendfacet\n"
    "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 1\nendloop\nendfacet\n"
    "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 1\nvertex 0 1 0\nendloop\nendfacet\n"
    "facet normal 0 0 0\nouter loop\nvertex 1 0 0\nvertex 0 1 0\nvertex 0 0 1\nendloop\nendfacet\n"
    "endsolid t\n";

// Same obstacles up to vertex order: equal names, face counts and vertex sets.
void ExpectSameObstacles(const std::vector<Obstacle>& a, const std::vector<Obstacle>& b,
                         double tol) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].name, b[i].name);
    EXPECT_EQ(a[i].halfspaces.num_faces(), b[i].halfspaces.num_faces()) << a[i].name;
    ASSERT_EQ(a[i].hull.num_vertices(), b[i].hull.num_vertices()) << a[i].name;
    for (int j = 0; j < a[i].hull.num_vertices(); ++j) {
      const Eigen::Vector3d v = a[i].hull.vertices().col(j);
      const double nearest = (b[i].hull.vertices().colwise() - v).colwise().norm().minCoeff();
      EXPECT_LT(nearest, tol) << a[i].name << " vertex " << j;
    }
  }
}

TEST(YamlLoader, EveryFeature) {
  WriteFile("tetra.stl", kTetraStl);
  const std::string yaml = R"(description: every feature
vehicle_radius: 0.05
bounds: {min: [-1, -1, 0], max: [3, 2, 2]}
start: [-0.5, 0.5, 1]
goal: [2.5, 0.5, 1]
waypoints: [[1, 1.5, 1]]
seeds: [[0.5, 0.5, 1.5], [1.5, 0.2, 0.2]]
obstacles:
  - {name: crate, type: box, center: [0.5, 0.5, 0.5], size: [0.2, 0.4, 0.6], rpy: [0, 0, 0.3]}
  - name: pole
    type: cylinder
    from: [1, 0, 0]
    to: [1, 0, 2]
    radius: 0.02
    sides: 12
  - {name: ball, type: sphere, center: [2, 1, 1], radius: 0.1}
  - {name: rock, type: hull, points: [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1], [0.02, 0.02, 0.02]]}
  - {name: statue, type: mesh, file: tetra.stl, scale: 0.5, position: [1.5, 1.5, 0], rpy: [0, 0, 1.5707963267948966]}
)";
  const Environment env = ParseYamlEnvironment(yaml, "every.yaml", ::testing::TempDir());
  EXPECT_EQ(env.name, "every.yaml");
  EXPECT_EQ(env.vehicle_radius, 0.05);
  EXPECT_EQ(env.bounds.min(), Eigen::Vector3d(-1, -1, 0));
  EXPECT_EQ(env.start, Eigen::Vector3d(-0.5, 0.5, 1));
  ASSERT_EQ(env.waypoints.size(), 1u);
  ASSERT_EQ(env.seeds.size(), 2u);
  ASSERT_EQ(env.obstacles.size(), 5u);
  EXPECT_NEAR(env.obstacles[0].hull.Volume(), 0.2 * 0.4 * 0.6, 1e-12);
  EXPECT_EQ(env.obstacles[1].halfspaces.num_faces(), 14);
  EXPECT_EQ(env.obstacles[2].halfspaces.num_faces(), kSphereFaces);
  EXPECT_EQ(env.obstacles[3].hull.num_vertices(), 4);  // the interior point is dropped
  EXPECT_NEAR(env.obstacles[4].hull.Volume(), 0.125 / 6.0, 1e-12);
  // The mesh was scaled by 0.5, turned a quarter about z and moved to (1.5, 1.5, 0): the corner
  // (1, 0, 0) lands at (1.5, 2.0, 0).
  EXPECT_LT((env.obstacles[4].hull.vertices().colwise() - Eigen::Vector3d(1.5, 2.0, 0))
                .colwise().norm().minCoeff(), 1e-12);
  EXPECT_NO_THROW(ValidateEnvironment(env));
}

// The plain reader (one flow map a line) against yaml-cpp: the same text with a quote in a
// trailing comment goes to yaml-cpp whole, and must give the same environment bit for bit.
bool SameBits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

void ExpectIdentical(const Environment& a, const Environment& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_TRUE(SameBits(a.bounds.min(), b.bounds.min()));
  EXPECT_TRUE(SameBits(a.bounds.max(), b.bounds.max()));
  EXPECT_EQ(a.vehicle_radius, b.vehicle_radius);
  EXPECT_TRUE(SameBits(a.start, b.start));
  EXPECT_TRUE(SameBits(a.goal, b.goal));
  ASSERT_EQ(a.waypoints.size(), b.waypoints.size());
  ASSERT_EQ(a.seeds.size(), b.seeds.size());
  ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    EXPECT_EQ(a.obstacles[i].name, b.obstacles[i].name);
    EXPECT_TRUE(SameBits(a.obstacles[i].hull.vertices(), b.obstacles[i].hull.vertices())) << i;
    EXPECT_TRUE(SameBits(a.obstacles[i].halfspaces.A(), b.obstacles[i].halfspaces.A())) << i;
    EXPECT_TRUE(SameBits(a.obstacles[i].halfspaces.b(), b.obstacles[i].halfspaces.b())) << i;
  }
}

const char* kPlainYaml = R"(description: "a plain map, 3 boxes and friends"
vehicle_radius: 0.05
bounds:
  min: [-1, -1, 0]
  max: [4, 3, 3.0]
start: [-0.5, 0.5, 1]
obstacles:
  # voxels
  - {name: v0, type: box, center: [0.0500, 0.0500, 0.0500], size: [0.1000, 0.1000, 0.1000]}
  - {name: v1, type: box, center: [0.1500, -0.0500, 007], size: [1e-1, 2E+0, 0.3]}

  - {name: crate, type: box, center: [0.5, 0.5, 0.5], size: [0.2, 0.4, 0.6], rpy: [0, 0, 0.3]}
  - {name: flat, type: box, center: [1, 2, 0.5], size: [1, 1, 1], rpy: [0, 0, 0]}
  - {name: pole, type: cylinder, from: [1, 0, 0], to: [1, 0, 2], radius: 0.02, sides: 12}
  - {name: ball, type: sphere, center: [2, 1, 1], radius: 0.1}
  - {name: rock, type: hull, points: [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]}
goal: [3.5, 2.5, 1]
waypoints: [[1.5, 1.5, 2.5]]
)";

TEST(YamlLoader, PlainReaderMatchesYamlCpp) {
  const std::string plain = kPlainYaml;
  const std::string forced = plain + "# a comment's quotes do not count\nseeds: [[1, 1, 1]] # \"\n";
  const std::optional<Environment> fast = ParsePlainYamlEnvironment(plain, "p.yaml");
  ASSERT_TRUE(fast.has_value());
  EXPECT_FALSE(ParsePlainYamlEnvironment(forced, "p.yaml").has_value());
  const Environment full = ParseYamlEnvironment(forced, "p.yaml");
  ASSERT_EQ(full.obstacles.size(), 7u);
  ASSERT_EQ(full.seeds.size(), 1u);
  ASSERT_TRUE(ParsePlainYamlEnvironment(plain + "# a comment's quotes do not count\n", "p.yaml"));
  EXPECT_EQ(full.obstacles[1].hull.vertices().col(7), Eigen::Vector3d(0.2, 0.95, 7.15));
  const std::string with_seed = plain + "seeds: [[1, 1, 1]]\n";
  ExpectIdentical(*ParsePlainYamlEnvironment(with_seed, "p.yaml"), full);
  ExpectIdentical(ParseYamlEnvironment(with_seed, "p.yaml"), full);
  EXPECT_EQ(fast->obstacles.size(), full.obstacles.size());
  // The built-in courses (quoted descriptions, cylinders) take the plain reader too.
  for (const CourseInfo& course : ListCourses()) {
    const std::string& text = BuiltinCourseYaml(course.name);
    const std::optional<Environment> course_fast = ParsePlainYamlEnvironment(text, course.name);
    ASSERT_TRUE(course_fast.has_value()) << course.name;
    ExpectIdentical(*course_fast, ParseYamlEnvironment(text + "# \"\n", course.name));
  }
}

// A document with a problem is read again by yaml-cpp: the same message, with its line.
TEST(YamlLoader, PlainReaderLeavesProblemsToYamlCpp) {
  const std::string head = "obstacles:\n  - {name: a, type: box, center: [0, 0, 0], size: [1, 1, 1]}\n";
  const std::vector<std::string> bad = {
      "  - {name: a, type: box, center: [2, 0, 0], size: [1, 1, 1]}\n",   // duplicate name
      "  - {name: b, type: box, center: [2, 0, 0], size: [1, 0, 1]}\n",   // zero size
      "  - {name: b, type: box, center: [2, 0, 0], size: [1, 1, 1], colour: red}\n",
      "  - {name: b, type: boxy, center: [2, 0, 0], size: [1, 1, 1]}\n",
      "  - {name: b, type: box, center: [2, x, 0], size: [1, 1, 1]}\n",
      "  - {name: b, type: box, center: [2, 0], size: [1, 1, 1]}\n",
      "  - {name: b, type: box, center: [2, 0, 0], size: [1, 1, 1e999]}\n",
  };
  for (const std::string& line : bad) {
    const std::string text = head + line;
    EXPECT_FALSE(ParsePlainYamlEnvironment(text, "bad.yaml").has_value()) << line;
    std::string fast_message;
    std::string full_message;
    try {
      (void)ParseYamlEnvironment(text, "bad.yaml");
    } catch (const std::invalid_argument& e) {
      fast_message = e.what();
    }
    try {
      (void)ParseYamlEnvironment(text + "# \"\n", "bad.yaml");
    } catch (const std::invalid_argument& e) {
      full_message = e.what();
    }
    EXPECT_THAT(fast_message, HasSubstr("bad.yaml:3:")) << line;
    EXPECT_EQ(fast_message, full_message) << line;
  }
  const std::string unclosed = head + "  - {name: b, type: box, center: [2, 0, 0], size: [1, 1, 1]\n";
  EXPECT_FALSE(ParsePlainYamlEnvironment(unclosed, "bad.yaml").has_value());
  EXPECT_THROW((void)ParseYamlEnvironment(unclosed, "bad.yaml"), std::invalid_argument);
}

TEST(YamlLoader, MissionDefaults) {
  const Environment env = ParseYamlEnvironment(
      "obstacles:\n  - {name: b, type: box, center: [1, 1, 1], size: [0.5, 0.5, 0.5]}\n", "d.yaml");
  EXPECT_EQ(env.vehicle_radius, kDefaultVehicleRadius);
  EXPECT_NEAR((env.bounds.min() - Eigen::Vector3d::Constant(0.75 - kDefaultBoundsMargin)).norm(), 0, 1e-12);
  EXPECT_NEAR((env.bounds.max() - Eigen::Vector3d::Constant(1.25 + kDefaultBoundsMargin)).norm(), 0, 1e-12);
  EXPECT_NEAR((env.start - Eigen::Vector3d(0.5 + 0.125, 1, 1)).norm(), 0, 1e-12);
  EXPECT_NEAR((env.goal - Eigen::Vector3d(1.5 - 0.125, 1, 1)).norm(), 0, 1e-12);
  EXPECT_NO_THROW(ValidateEnvironment(env));
}

TEST(UrdfLoader, EveryGeometryAndFixedJointChain) {
  WriteFile("tetra_urdf.stl", kTetraStl);
  const std::string urdf = R"(<?xml version="1.0"?>
<robot name="r">
  <link name="world"/>
  <link name="base"/>
  <joint name="j0" type="fixed">
    <parent link="world"/><child link="base"/>
    <origin xyz="1 0 0" rpy="0 0 1.5707963267948966"/>
  </joint>
  <link name="crate">
    <collision><origin xyz="0 0 0.5" rpy="0 0 0"/><geometry><box size="0.2 0.4 0.6"/></geometry></collision>
  </link>
  <joint name="j1" type="fixed">
    <parent link="base"/><child link="crate"/><origin xyz="1 0 0"/>
  </joint>
  <link name="posts">
    <collision><origin xyz="0 0 0.5"/><geometry><cylinder radius="0.02" length="1"/></geometry></collision>
    <collision><origin xyz="0.5 0 0.5" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.01" length="0.4"/></geometry></collision>
    <collision><origin xyz="0 0 2"/><geometry><sphere radius="0.1"/></geometry></collision>
    <collision><origin xyz="0 0 3"/><geometry><mesh filename="tetra_urdf.stl" scale="0.5 0.5 0.5"/></geometry></collision>
  </link>
  <joint name="j2" type="fixed">
    <parent link="crate"/><child link="posts"/><origin xyz="0 1 0"/>
  </joint>
</robot>
)";
  const Environment env = ParseUrdfEnvironment(urdf, "r.urdf", ::testing::TempDir());
  ASSERT_EQ(env.obstacles.size(), 5u);
  EXPECT_EQ(env.obstacles[0].name, "crate");
  EXPECT_EQ(env.obstacles[1].name, "posts_0");
  EXPECT_EQ(env.obstacles[4].name, "posts_3");
  // crate: base frame at (1, 0, 0) turned +90 deg about z; crate at base-x 1 -> world (1, 1, 0.5);
  // its 0.2 (local x) side now runs along world y.
  const Eigen::AlignedBox3d box = env.obstacles[0].hull.BoundingBox();
  EXPECT_NEAR((box.min() - Eigen::Vector3d(0.8, 0.9, 0.2)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((box.max() - Eigen::Vector3d(1.2, 1.1, 0.8)).norm(), 0.0, 1e-12);
  // posts: crate frame + base-y 1 -> world (0, 1, 0); the vertical post is that cylinder.
  const Obstacle expected_post = MakeCylinder("posts_0", Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 1, 1), 0.02);
  ExpectSameObstacles({env.obstacles[1]}, {expected_post}, 1e-12);
  // The bar: link origin (0.5, 0, 0.5) -> world (0, 1.5, 0.5); rolling 90 deg about link x turns
  // local z to link -y, which the base's quarter turn makes world +x.
  const Obstacle expected_bar = MakeCylinder("posts_1", Eigen::Vector3d(0.2, 1.5, 0.5),
                                             Eigen::Vector3d(-0.2, 1.5, 0.5), 0.01);
  ExpectSameObstacles({env.obstacles[2]}, {expected_bar}, 1e-12);
  EXPECT_EQ(env.obstacles[3].halfspaces.num_faces(), kSphereFaces);
  EXPECT_TRUE(env.obstacles[3].halfspaces.Contains(Eigen::Vector3d(0, 1, 2)));
  EXPECT_NEAR(env.obstacles[4].hull.Volume(), 0.125 / 6.0, 1e-12);
  // URDF mission defaults.
  EXPECT_EQ(env.vehicle_radius, kDefaultVehicleRadius);
}

class CourseTest : public ::testing::TestWithParam<std::string> {};

TEST_P(CourseTest, YamlAndUrdfGiveTheSameObstacles) {
  const std::string dir = std::string(CLUTTERFLY_DATA_DIR) + "/courses/";
  const Environment yaml = LoadEnvironment(dir + GetParam() + ".yaml");
  const Environment urdf = LoadEnvironment(dir + GetParam() + ".urdf");
  // Coordinates in the files carry 12 significant digits.
  ExpectSameObstacles(yaml.obstacles, urdf.obstacles, 1e-9);
  // The built-in course is the YAML file.
  const Environment builtin = LoadEnvironment(GetParam());
  EXPECT_EQ(builtin.name, GetParam());
  ExpectSameObstacles(builtin.obstacles, yaml.obstacles, 1e-15);
  EXPECT_EQ(builtin.start, yaml.start);
  EXPECT_EQ(builtin.bounds.max(), yaml.bounds.max());
}

INSTANTIATE_TEST_SUITE_P(Courses, CourseTest,
                         ::testing::Values("forest", "walls", "poles11", "strings"));

TEST(Courses, ListAndLookup) {
  const std::vector<CourseInfo> courses = ListCourses();
  ASSERT_EQ(courses.size(), 4u);
  EXPECT_EQ(courses[0].name, "forest");
  EXPECT_EQ(courses[1].name, "walls");
  EXPECT_EQ(courses[2].name, "poles11");
  EXPECT_EQ(courses[3].name, "strings");
  for (const CourseInfo& c : courses) EXPECT_FALSE(c.description.empty());
  EXPECT_THAT([] { (void)BuiltinCourseYaml("jungle"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("unknown course 'jungle'; expected one of forest, walls, poles11, strings")));
  EXPECT_THAT([] { (void)LoadEnvironment("jungle"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("'jungle' is neither a built-in course (forest, walls, poles11, strings) "
                            "nor a .yaml, .yml, .urdf, .sdf or .world file, a point cloud or "
                            "occupancy map (.pcd, .ply without faces, .bt, .ot) nor a mesh (.obj, "
                            ".dae, .ply, .gltf, .glb, .stl, .3mf, .off, .fbx)")));
  EXPECT_THAT([] { (void)LoadEnvironment("/nonexistent/course.yaml"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("/nonexistent/course.yaml: cannot open file")));
  EXPECT_THAT([] { (void)LoadEnvironment("/nonexistent/course.URDF"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("/nonexistent/course.URDF: cannot open file")));
}

// ---- Bad input: one test per error case of issue 2, item 5. ----

Environment LoadYamlText(const std::string& file, const std::string& text) {
  return LoadEnvironment(WriteFile(file, text));
}

TEST(BadInput, MalformedYaml) {
  EXPECT_THAT(
      [] { (void)LoadYamlText("malformed.yaml", "obstacles:\n  - {name: a, type: box\nstart: [0, 0]\n"); },
      ::testing::ThrowsMessage<std::invalid_argument>(
          AllOf(HasSubstr("malformed.yaml:"), HasSubstr("YAML syntax"))));
  // Valid YAML, wrong shape: a list where a map is expected, with the line.
  EXPECT_THAT([] { (void)LoadYamlText("shape.yaml", "obstacles:\n  - [1, 2, 3]\n"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("shape.yaml:2:5: obstacles[0]: expected a map with 'name' and 'type'")));
  EXPECT_THAT([] { (void)LoadYamlText("typo.yaml", "obstacles: []\nstrat: [0, 0, 0]\n"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("typo.yaml:2:1: document: unknown key 'strat'; expected one of")));
  EXPECT_THAT([] { (void)LoadYamlText("missing.yaml", "start: [0, 0, 0]\n"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("missing.yaml:1:1: document: missing key 'obstacles'")));
  EXPECT_THAT([] { (void)LoadYamlText("vector.yaml", "obstacles: []\nstart: [0, 0]\n"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("vector.yaml:2:8: start: expected [x, y, z] (three numbers), got a list of 2")));
  EXPECT_THAT([] { (void)LoadYamlText("word.yaml", "obstacles: []\nvehicle_radius: big\n"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("word.yaml:2:17: vehicle_radius: 'big' is not a number")));
}

TEST(BadInput, MalformedUrdf) {
  EXPECT_THAT(
      [] {
        (void)LoadEnvironment(WriteFile(
            "malformed.urdf", "<?xml version=\"1.0\"?>\n<robot name=\"r\">\n  <link name=\"a\">\n</robot>\n"));
      },
      ::testing::ThrowsMessage<std::invalid_argument>(
          AllOf(HasSubstr("malformed.urdf:"), HasSubstr("malformed XML"))));
  // Well-formed XML that urdfdom rejects (a joint to a link that does not exist): its message.
  EXPECT_THAT(
      [] {
        (void)LoadEnvironment(WriteFile(
            "dangling.urdf",
            "<robot name=\"r\">\n  <link name=\"a\"/>\n  <joint name=\"j\" type=\"fixed\">\n"
            "    <parent link=\"a\"/><child link=\"ghost\"/>\n  </joint>\n</robot>\n"));
      },
      ::testing::ThrowsMessage<std::invalid_argument>(
          AllOf(HasSubstr("dangling.urdf:1: robot: invalid URDF: "), HasSubstr("ghost"))));
  EXPECT_THAT([] { (void)LoadEnvironment(WriteFile("norobot.urdf", "<world/>\n")); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("norobot.urdf:1: document: no <robot> element")));
  // Moving joints (read at position 0) and package:// meshes: urdf_loader_test.cc.
}

TEST(BadInput, UnknownGeometry) {
  EXPECT_THAT(
      [] {
        (void)LoadYamlText("cone.yaml",
                           "obstacles:\n  - name: hat\n    type: cone\n    radius: 0.1\n");
      },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr(
          "cone.yaml:3:11: obstacles[0] ('hat').type: unknown geometry type 'cone'; expected one "
          "of box, cylinder, sphere, hull, mesh")));
  EXPECT_THAT(
      [] {
        (void)LoadEnvironment(WriteFile(
            "capsule.urdf",
            "<robot name=\"r\">\n  <link name=\"c\">\n    <collision><geometry><capsule radius=\"0.1\" "
            "length=\"1\"/></geometry></collision>\n  </link>\n</robot>\n"));
      },
      ::testing::ThrowsMessage<std::invalid_argument>(
          AllOf(HasSubstr("capsule.urdf:2: link 'c': invalid URDF: "), HasSubstr("capsule"))));
}

TEST(BadInput, NaN) {
  EXPECT_THAT(
      [] {
        (void)LoadYamlText("nan.yaml",
                           "obstacles:\n  - {name: p, type: cylinder, from: [0, 0, 0], to: [0, 0, 1], "
                           "radius: .nan}\n");
      },
      ::testing::ThrowsMessage<std::invalid_argument>(
          HasSubstr("nan.yaml:2:71: obstacles[0] ('p').radius: is nan; expected a finite number")));
  EXPECT_THAT([] { (void)LoadYamlText("nanstart.yaml", "obstacles: []\nstart: [0, .nan, 0]\n"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("nanstart.yaml:2:12: start[1]: is nan; expected a finite number")));
  EXPECT_THAT(
      [] {
        (void)LoadEnvironment(WriteFile(
            "nan.urdf",
            "<robot name=\"r\">\n  <link name=\"s\">\n    <collision><geometry><sphere "
            "radius=\"nan\"/></geometry></collision>\n  </link>\n</robot>\n"));
      },
      ::testing::ThrowsMessage<std::invalid_argument>(
          HasSubstr("nan.urdf:2: link 's': invalid URDF: radius [nan] is not a valid float")));
}

TEST(BadInput, ZeroOrNegativeSizesAndRadius) {
  EXPECT_THAT(
      [] {
        (void)LoadYamlText("zero.yaml",
                           "obstacles:\n  - {name: slab, type: box, center: [0, 0, 0], size: [1, 0, 1]}\n");
      },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr(
          "zero.yaml:2:54: obstacles[0] ('slab').size: entry 1 is 0; expected sizes > 0 (metres)")));
  EXPECT_THAT(
      [] {
        (void)LoadYamlText("negative.yaml",
                           "obstacles:\n  - {name: ball, type: sphere, center: [0, 0, 0], radius: -0.1}\n");
      },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr(
          "negative.yaml:2:59: obstacles[0] ('ball').radius: is -0.1; expected a number > 0")));
  EXPECT_THAT([] { (void)LoadYamlText("vehicle.yaml", "vehicle_radius: 0\nobstacles: []\n"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("vehicle.yaml:1:17: vehicle_radius: is 0; expected a number > 0")));
  EXPECT_THAT(
      [] {
        (void)LoadEnvironment(WriteFile(
            "zero.urdf",
            "<robot name=\"r\">\n\n  <link name=\"slab\">\n    <collision><geometry>"
            "<box size=\"1 0 1\"/></geometry></collision>\n  </link>\n</robot>\n"));
      },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr(
          "zero.urdf:3: link 'slab' collision 0: box size is (1, 0, 1); expected sizes > 0")));
  EXPECT_THAT(
      [] {
        (void)LoadEnvironment(WriteFile(
            "negative.urdf",
            "<robot name=\"r\">\n  <link name=\"rod\">\n    <collision><geometry><cylinder "
            "radius=\"-0.01\" length=\"1\"/></geometry></collision>\n  </link>\n</robot>\n"));
      },
      ::testing::ThrowsMessage<std::invalid_argument>(AllOf(HasSubstr("negative.urdf:"),
                                                            HasSubstr("radius"))));
}

TEST(BadInput, DegenerateHull) {
  EXPECT_THAT(
      [] {
        (void)LoadYamlText("flat.yaml",
                           "obstacles:\n  - name: plate\n    type: hull\n    points: [[0, 0, 0], [1, 0, 0], "
                           "[0, 1, 0], [1, 1, 0]]\n");
      },
      ::testing::ThrowsMessage<std::invalid_argument>(
          HasSubstr("flat.yaml:2:5: obstacles[0] ('plate'): degenerate hull: the points span only 2 "
                    "dimensions (4 points); expected at least 4 points not all in one plane")));
  WriteFile("flat.stl",
            "solid f\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
            "endloop\nendfacet\nendsolid f\n");
  EXPECT_THAT(
      [] {
        (void)LoadYamlText("flatmesh.yaml",
                           "obstacles:\n  - {name: sheet, type: mesh, file: flat.stl}\n");
      },
      ::testing::ThrowsMessage<std::invalid_argument>(
          AllOf(HasSubstr("flatmesh.yaml:2:5: obstacles[0] ('sheet'): "),
                HasSubstr("flat.stl: mesh 'sheet' is not closed: 3 open edges"))));
}

TEST(BadInput, ObstacleEntirelyOutsideBounds) {
  const Environment env = LoadYamlText(
      "outside.yaml",
      "bounds: {min: [0, 0, 0], max: [1, 1, 1]}\nstart: [0.1, 0.5, 0.5]\ngoal: [0.9, 0.5, 0.5]\n"
      "obstacles:\n  - {name: far, type: box, center: [3, 0.5, 0.5], size: [0.2, 0.2, 0.2]}\n");
  EXPECT_THAT([&] { ValidateEnvironment(env); },
              ::testing::ThrowsMessage<std::invalid_argument>(AllOf(
                  HasSubstr("outside.yaml: obstacle 'far'"),
                  HasSubstr("lies entirely outside the bounds [(0, 0, 0) .. (1, 1, 1)]"))));
  EXPECT_THAT([&] { (void)LoadValidEnvironment(::testing::TempDir() + "outside.yaml"); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("obstacle 'far'")));
}

TEST(BadInput, StartOrGoalInsideInflatedObstacle) {
  const std::string body =
      "bounds: {min: [0, 0, 0], max: [1, 1, 1]}\n"
      "obstacles:\n  - {name: block, type: box, center: [0.5, 0.5, 0.5], size: [0.2, 0.2, 0.2]}\n";
  // 0.65 is 0.05 m from the +x face: inside the block inflated by 0.06.
  const Environment start = LoadYamlText("start_in.yaml", "start: [0.65, 0.5, 0.5]\ngoal: [0.9, 0.9, 0.9]\n" + body);
  EXPECT_THAT([&] { ValidateEnvironment(start); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr(
                  "start_in.yaml: start (0.65, 0.5, 0.5) is inside obstacle 'block' inflated by the "
                  "vehicle radius 0.06 m")));
  const Environment goal = LoadYamlText("goal_in.yaml", "start: [0.1, 0.1, 0.1]\ngoal: [0.5, 0.5, 0.5]\n" + body);
  EXPECT_THAT([&] { ValidateEnvironment(goal); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("goal_in.yaml: goal (0.5, 0.5, 0.5) is inside obstacle 'block'")));
  Environment waypoint = start;
  waypoint.start = Eigen::Vector3d(0.1, 0.1, 0.1);
  waypoint.waypoints = {Eigen::Vector3d(0.9, 0.1, 0.1), Eigen::Vector3d(0.5, 0.5, 0.35)};
  EXPECT_THAT([&] { ValidateEnvironment(waypoint); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("waypoint 1 (0.5, 0.5, 0.35) is inside obstacle 'block'")));
}

TEST(BadInput, StartOrGoalOutsideBounds) {
  const std::string body = "bounds: {min: [0, 0, 0], max: [1, 1, 1]}\nobstacles: []\n";
  const Environment start = LoadYamlText("start_out.yaml", "start: [-0.1, 0.5, 0.5]\ngoal: [0.9, 0.5, 0.5]\n" + body);
  EXPECT_THAT([&] { ValidateEnvironment(start); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr(
                  "start_out.yaml: start (-0.1, 0.5, 0.5) is outside the bounds [(0, 0, 0) .. (1, 1, "
                  "1)]; expected a point inside")));
  const Environment goal = LoadYamlText("goal_out.yaml", "start: [0.1, 0.5, 0.5]\ngoal: [0.9, 0.5, 1.5]\n" + body);
  EXPECT_THAT([&] { ValidateEnvironment(goal); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("goal_out.yaml: goal (0.9, 0.5, 1.5) is outside the bounds")));
}

TEST(BadInput, OtherYamlMistakes) {
  EXPECT_THAT(
      [] {
        (void)LoadYamlText("dup.yaml",
                           "obstacles:\n  - {name: a, type: sphere, center: [0, 0, 0], radius: 1}\n"
                           "  - {name: a, type: sphere, center: [3, 0, 0], radius: 1}\n");
      },
      ::testing::ThrowsMessage<std::invalid_argument>(
          HasSubstr("dup.yaml:3:5: obstacles[1]: name 'a' is used twice")));
  EXPECT_THAT(
      [] {
        (void)LoadYamlText("badkey.yaml",
                           "obstacles:\n  - {name: a, type: sphere, center: [0, 0, 0], radius: 1, size: 2}\n");
      },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr(
          "badkey.yaml:2:59: obstacles[0] ('a'): unknown key 'size'; expected one of name, type, "
          "center, radius")));
  EXPECT_THAT(
      [] {
        (void)LoadYamlText("sides.yaml",
                           "obstacles:\n  - {name: c, type: cylinder, from: [0, 0, 0], to: [0, 0, 1], "
                           "radius: 0.1, sides: 2}\n");
      },
      ::testing::ThrowsMessage<std::invalid_argument>(
          HasSubstr("obstacles[0] ('c').sides: is 2; expected an integer >= 3")));
  EXPECT_THAT(
      [] {
        (void)LoadYamlText("bounds.yaml", "bounds: {min: [0, 0, 0], max: [1, 0, 1]}\nobstacles: []\n");
      },
      ::testing::ThrowsMessage<std::invalid_argument>(
          HasSubstr("bounds.yaml:1:9: bounds: min (0, 0, 0) is not below max (1, 0, 1)")));
  EXPECT_THAT(
      [] {
        (void)LoadYamlText("nomesh.yaml", "obstacles:\n  - {name: m, type: mesh, file: nothere.stl}\n");
      },
      ::testing::ThrowsMessage<std::invalid_argument>(
          AllOf(HasSubstr("nomesh.yaml:2:5: obstacles[0] ('m'): "), HasSubstr("nothere.stl: no such file"))));
}

}  // namespace
}  // namespace clutterfly::environment
