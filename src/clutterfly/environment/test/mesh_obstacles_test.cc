// Mesh files through assimp (environment/mesh_obstacles.h): formats, units, up axes, node
// transforms, the decomposition of a mesh environment, bad input.
#include "clutterfly/environment/mesh_obstacles.h"

#include <algorithm>
#include <fstream>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/primitives.h"
#include "clutterfly/testing/test_utils.h"

namespace clutterfly::environment {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

const std::string kMeshes = std::string(CLUTTERFLY_DATA_DIR) + "/meshes/";

std::string Write(const testing::TempDirectory& dir, const std::string& name,
                  const std::string& text) {
  const std::string path = dir.File(name);
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

/** The vertex positions, rounded to 1e-6 m, as a set. */
std::set<std::array<long long, 3>> VertexSet(const Eigen::Matrix3Xd& v) {
  std::set<std::array<long long, 3>> s;
  for (Eigen::Index j = 0; j < v.cols(); ++j) {
    s.insert({std::llround(v(0, j) * 1e6), std::llround(v(1, j) * 1e6), std::llround(v(2, j) * 1e6)});
  }
  return s;
}

/** The L-shaped block of data/meshes/ell.*, as the generator defines it: x in [0, 0.4],
y in [0, 0.2], z in [0, 0.3], the notch x > 0.1, z > 0.1 empty. Every grid point of xs x ys x zs
outside the notch's open interior and not inside the solid is a vertex. */
std::set<std::array<long long, 3>> EllVertices() {
  std::set<std::array<long long, 3>> s;
  for (double x : {0.0, 0.1, 0.4}) {
    for (double y : {0.0, 0.2}) {
      for (double z : {0.0, 0.1, 0.3}) {
        if (x > 0.15 && z > 0.15) continue;  // in the notch
        s.insert({std::llround(x * 1e6), std::llround(y * 1e6), std::llround(z * 1e6)});
      }
    }
  }
  return s;
}

TEST(MeshFiles, EveryFormatReadsToTheSameSolidInMetresZUp) {
  // OBJ, STL, PLY in metres as they are; the DAE in centimetres, Z_UP, under a translated node;
  // the GLB y up under a translated node; the 3MF in millimetres.
  for (const char* ext : {"obj", "stl", "ply", "dae", "glb", "3mf"}) {
    SCOPED_TRACE(ext);
    const MeshFile file = ReadMeshFile(kMeshes + "ell." + ext, 1.0);
    EXPECT_EQ(VertexSet(file.mesh.vertices), EllVertices());
    EXPECT_EQ(file.mesh.vertices.cols(), 16);
    EXPECT_EQ(file.mesh.triangles.size(), 28u);
    EXPECT_EQ(geometry::CountOpenEdges(file.mesh), 0);
    // Outward oriented in every format, and the notch where it belongs (an axis turned the wrong
    // way would move it or flip the volume's sign).
    EXPECT_NEAR(geometry::SignedVolume(file.mesh), 0.4 * 0.2 * 0.1 + 0.1 * 0.2 * 0.2, 1e-7);
    EXPECT_NEAR(geometry::WindingNumber(file.mesh, Eigen::Vector3d(0.3, 0.1, 0.2)), 0.0, 1e-9);
    EXPECT_NEAR(geometry::WindingNumber(file.mesh, Eigen::Vector3d(0.05, 0.1, 0.25)), 1.0, 1e-9);
    EXPECT_NEAR(geometry::WindingNumber(file.mesh, Eigen::Vector3d(0.3, 0.1, 0.05)), 1.0, 1e-9);
  }
}

TEST(MeshFiles, AssimpAgreesWithTheHandWrittenStlReader) {
  const Eigen::Matrix3Xd own = ReadStlVertices(kMeshes + "ell.stl");
  EXPECT_EQ(VertexSet(ReadMeshFile(kMeshes + "ell.stl", 1.0).mesh.vertices), VertexSet(own));
}

TEST(MeshFiles, MeshScaleOnlyForFormatsWithoutUnits) {
  for (const char* ext : {"obj", "stl", "ply"}) {
    const MeshFile file = ReadMeshFile(kMeshes + "ell." + ext, 2.5);
    EXPECT_NEAR(file.mesh.vertices.row(0).maxCoeff(), 1.0, 1e-12) << ext;
  }
  for (const char* ext : {"dae", "glb", "3mf"}) {
    const MeshFile file = ReadMeshFile(kMeshes + "ell." + ext, 2.5);
    EXPECT_NEAR(file.mesh.vertices.row(0).maxCoeff(), 0.4, 1e-6) << ext;
  }
}

TEST(MeshFiles, ConvexComponentStaysOneObstacleAndLoadMeshObstaclesPlacesIt) {
  // The ell is not convex: its pieces cover it, and the notch stays free.
  LoadOptions options;
  const Eigen::Isometry3d pose =
      Eigen::Translation3d(1, 2, 3) * Eigen::Isometry3d(RotationFromRpy(Eigen::Vector3d(0, 0, 0)));
  const std::vector<Obstacle> pieces =
      LoadMeshObstacles("ell", kMeshes + "ell.obj", pose, Eigen::Vector3d(1, 1, 1), options);
  ASSERT_EQ(pieces.size(), 2u);
  EXPECT_EQ(pieces[0].name, "ell_0");
  double volume = 0.0;
  for (const Obstacle& o : pieces) {
    volume += o.hull.Volume();
    EXPECT_GT(o.halfspaces.A().rows(), 0);
    const Eigen::Vector3d notch(1.3, 2.1, 3.2);
    EXPECT_GT((o.halfspaces.A() * notch - o.halfspaces.b()).maxCoeff(), 0.0);
  }
  EXPECT_NEAR(volume, 0.4 * 0.2 * 0.1 + 0.1 * 0.2 * 0.2, 1e-7);
  // A box (convex) is one obstacle with its own name.
  testing::TempDirectory dir;
  const std::string cube = Write(dir, "cube.obj",
                                 "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                                 "f 1 4 3\nf 1 3 2\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n"
                                 "f 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n");
  const std::vector<Obstacle> one =
      LoadMeshObstacles("box", cube, Eigen::Isometry3d::Identity(), Eigen::Vector3d(2, 1, 1), options);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].name, "box");
  EXPECT_NEAR(one[0].hull.Volume(), 2.0, 1e-6);
}

TEST(MeshEnvironment, RoomAndTableAsMeshes) {
  const Environment env = LoadEnvironment(kMeshes + "room.obj");
  std::size_t room = 0;
  std::size_t table = 0;
  for (const Obstacle& o : env.obstacles) {
    room += o.name.rfind("room_", 0) == 0 ? 1 : 0;
    table += o.name.rfind("table_", 0) == 0 ? 1 : 0;
  }
  EXPECT_EQ(room + table, env.obstacles.size());
  EXPECT_GE(room, 7u);   // floor, ceiling, 4 walls, the divider in at least one piece
  EXPECT_GE(table, 5u);  // a top and four legs, at least
  // Bounds around the meshes (x in [-0.1, 3.1], ...) grown by the default margin.
  EXPECT_NEAR(env.bounds.min().x(), -0.1 - kDefaultBoundsMargin, 1e-12);
  EXPECT_NEAR(env.bounds.max().z(), 1.3 + kDefaultBoundsMargin, 1e-12);
  // The door, the rooms and the space under the table are outside every piece.
  for (const Eigen::Vector3d& x :
       {Eigen::Vector3d(1.45, 0.8, 0.45), Eigen::Vector3d(0.7, 0.8, 0.6),
        Eigen::Vector3d(2.4, 0.8, 0.25), Eigen::Vector3d(2.4, 0.8, 0.45)}) {
    for (const Obstacle& o : env.obstacles) {
      EXPECT_GT((o.halfspaces.A() * x - o.halfspaces.b()).maxCoeff(), 0.0) << o.name << " at " << x.transpose();
    }
  }
  // A coarser tolerance never gives more pieces here, and is recorded.
  LoadOptions coarse;
  coarse.decomposition_tolerance = 0.2;
  const Environment c = LoadEnvironment(kMeshes + "room.obj", coarse);
  EXPECT_LE(c.obstacles.size(), env.obstacles.size());
  EXPECT_EQ(c.load_options.decomposition_tolerance, 0.2);
}

TEST(MeshBadInput, ClearErrorsNamingTheFile) {
  testing::TempDirectory dir;
  EXPECT_THAT([&] { (void)LoadEnvironment(kMeshes + "open_box.obj"); },
              ::testing::ThrowsMessage<std::invalid_argument>(AllOf(
                  HasSubstr("open_box.obj: mesh 'open_box' is not closed: 4 open edges"),
                  HasSubstr("expected closed surfaces"))));
  // A face-less PLY named as a mesh is refused; as the environment it is a point cloud.
  EXPECT_THAT([&] {
    (void)LoadMeshObstacles("cloud", kMeshes + "no_faces.ply", Eigen::Isometry3d::Identity(),
                            Eigen::Vector3d::Ones(), LoadOptions{});
  },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("no_faces.ply: has no faces; point clouds: see --voxel")));
  EXPECT_FALSE(LoadEnvironment(kMeshes + "no_faces.ply").obstacles.empty());
  EXPECT_THAT([&] { (void)LoadEnvironment(dir.File("missing.obj")); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("missing.obj: no such file")));
  const std::string empty = Write(dir, "empty.stl", "");
  EXPECT_THAT([&] { (void)LoadEnvironment(empty); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("empty.stl: ")));
  const std::string junk = Write(dir, "junk.glb", "this is not a glTF file at all");
  EXPECT_THAT([&] { (void)LoadEnvironment(junk); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("junk.glb: cannot read the mesh: ")));
  const std::string nan = Write(dir, "nan.obj",
                                "v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n");
  EXPECT_THAT([&] { (void)LoadEnvironment(nan); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  AllOf(HasSubstr("nan.obj: "), HasSubstr("not finite"))));
  const std::string lines = Write(dir, "lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\n");
  EXPECT_THAT([&] { (void)LoadEnvironment(lines); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("lines.obj: ")));
  // Found by fuzz_mesh: assimp 5.2.5 never returns on a PLY header without end_header.
  const std::string hang = Write(dir, "hang.ply",
                                 "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                 "propertyblendery\nproperty float z\nend_head0.3\n0 0 0.3\n");
  EXPECT_THAT([&] { (void)LoadEnvironment(hang); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("hang.ply: PLY header has no end_header line")));
  // Found by fuzz_mesh: vertices near 1e22 m broke inflation and region growth (exit 1).
  const std::string far = Write(dir, "far.obj",
                                "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1e30\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n");
  EXPECT_THAT([&] { (void)LoadEnvironment(far); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  AllOf(HasSubstr("far.obj: triangle "), HasSubstr("farther than 1e+07 m"))));
  EXPECT_EQ(ReadMeshFile(Write(dir, "near.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 9e6\nf 1 3 2\n"
                                                "f 1 2 4\nf 2 3 4\nf 3 1 4\n"), 1.0)
                .mesh.triangles.size(),
            4u);
  LoadOptions bad;
  bad.mesh_scale = -1.0;
  EXPECT_THAT([&] { (void)ReadMeshFile(kMeshes + "ell.obj", bad.mesh_scale); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("mesh scale")));
}

// A tetrahedron in COLLADA, its float_array count and the rest given by the caller.
std::string TetraDae(const std::string& array_count, const std::string& triangles = "count=\"4\"",
                     const std::string& extra = "", const std::string& indices = "0 2 1 0 1 3 0 3 2 1 2 3") {
  return "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
         "<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" version=\"1.4.1\">\n"
         "<!-- <float_array count=\"99999999999\"> in a comment is not read -->\n"
         "<library_geometries><geometry id=\"g\" name=\"tetra\"><mesh>\n"
         "<source id=\"p\"><float_array id=\"pa\" count=\"" + array_count +
         "\">0 0 0 1 0 0 0 1 0 0 0 1</float_array>\n"
         "<technique_common><accessor source=\"#pa\" count=\"4\" stride=\"3\"><param name=\"X\" "
         "type=\"float\"/><param name=\"Y\" type=\"float\"/><param name=\"Z\" type=\"float\"/>"
         "</accessor></technique_common></source>\n"
         "<vertices id=\"v\"><input semantic=\"POSITION\" source=\"#p\"/></vertices>\n"
         "<triangles " + triangles + "><input semantic=\"VERTEX\" source=\"#v\" offset=\"0\"/>"
         "<p>" + indices + "</p></triangles>\n"
         "</mesh></geometry></library_geometries>\n" + extra +
         "<library_visual_scenes><visual_scene id=\"s\"><node id=\"n\" name=\"n\">"
         "<instance_geometry url=\"#g\"/></node></visual_scene></library_visual_scenes>\n"
         "<scene><instance_visual_scene url=\"#s\"/></scene>\n</COLLADA>\n";
}

// assimp 5.2.5 reserves what a COLLADA file declares before reading it (found by fuzz_mesh: a
// float_array count of 4e9 asks for 16 GB): such counts are refused against the file's size.
TEST(MeshBadInput, ColladaDeclaredCountsAreBoundedByTheFileSize) {
  testing::TempDirectory dir;
  // The honest file loads (the count in the comment is skipped).
  const MeshFile ok = ReadMeshFile(Write(dir, "ok.dae", TetraDae("12")), 1.0);
  EXPECT_EQ(ok.mesh.triangles.size(), 4u);
  const std::string huge = Write(dir, "huge.dae", TetraDae("4000000000"));
  EXPECT_THAT([&] { (void)LoadEnvironment(huge); },
              ::testing::ThrowsMessage<std::invalid_argument>(AllOf(
                  HasSubstr("huge.dae: COLLADA line 5: <float_array> count declares 4000000000"),
                  HasSubstr("bytes can hold"))));
  // A primitive's count times its inputs, a vertex_weights count, a vcount's sum, a count
  // written so that XML decodes it, and the same bytes under another extension or in a buffer.
  const std::vector<std::pair<std::string, std::string>> bad = {
      {TetraDae("12", "count=\"400\""), "<triangles> (its count times its inputs) declares"},
      {TetraDae("12", "count=\"4\"",
                "<library_controllers><controller id=\"c\"><skin source=\"#g\"><vertex_weights "
                "count=\"1500000000\"><vcount>1</vcount><v>0 0</v></vertex_weights></skin>"
                "</controller></library_controllers>\n"),
       "<vertex_weights> count declares 1500000000"},
      {TetraDae("12", "count=\"4\"",
                "<library_controllers><controller id=\"c\"><skin source=\"#g\"><vertex_weights "
                "count=\"1\"><vcount>4000000000</vcount><v>0 0</v></vertex_weights></skin>"
                "</controller></library_controllers>\n"),
       "<vcount> (the sum of its values) declares 4000000000"},
      {TetraDae("&#52;000000000"), "is not a count (plain decimal digits)"},
      // Bytes in an index list that assimp's number reader runs past (fuzz_mesh: 11 GB).
      {TetraDae("12", "count=\"4\"", "", "0 2 1 0 1 3 0 3\xf5\xff\xff\xff2 1 2 3"),
       "<p> holds a byte that is not a digit or white space (0xf5)"},
      {TetraDae("12", "count=\"4\"", "", "0 2 1 0 1 3 0 3 -2 1 2 3"),
       "<p> holds a byte that is not a digit or white space (0x2d)"},
  };
  for (const auto& [text, message] : bad) {
    EXPECT_THAT([&] { (void)ReadMeshFile(Write(dir, "bad.dae", text), 1.0); },
                ::testing::ThrowsMessage<std::invalid_argument>(
                    AllOf(HasSubstr("bad.dae: COLLADA line "), HasSubstr(message))));
    EXPECT_THAT([&] { (void)ReadMeshFile(Write(dir, "bad.obj", text), 1.0); },
                ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr(message)));
    EXPECT_THAT([&] {
      (void)ReadMeshBuffer(reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), "dae",
                           "buffer.dae", 1.0);
    },
                ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr(message)));
  }
}

TEST(MeshBadInput, BuffersAsTheFuzzerFeedsThem) {
  const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n";
  const MeshFile file = ReadMeshBuffer(reinterpret_cast<const std::uint8_t*>(obj.data()),
                                       obj.size(), "obj", "buffer.obj", 1.0);
  EXPECT_EQ(file.mesh.triangles.size(), 4u);
  EXPECT_NEAR(geometry::SignedVolume(file.mesh), 1.0 / 6.0, 1e-12);
  EXPECT_THAT([] { (void)ReadMeshBuffer(nullptr, 0, "obj", "empty.obj", 1.0); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("empty.obj: is empty")));
}

}  // namespace
}  // namespace clutterfly::environment
