#include "clutterfly/environment/primitives.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/environment/inflation.h"

namespace clutterfly::environment {
namespace {

using ::testing::HasSubstr;

Eigen::Vector3d RandomUnit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}

TEST(RotationFromRpy, MatchesUrdfConvention) {
  const Eigen::Vector3d rpy(0.3, -0.2, 1.1);
  const Eigen::Matrix3d R = RotationFromRpy(rpy);
  auto Rx = [](double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); };
  auto Ry = [](double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); };
  auto Rz = [](double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); };
  EXPECT_NEAR((R - Rz(1.1) * Ry(-0.2) * Rx(0.3)).norm(), 0.0, 1e-15);
}

// MakeBox builds an axis-aligned box without qhull; MakeObstacle (qhull) on the same eight
// corners is the independent answer, compared bit for bit (vertex order, face order, the signs
// of zero normal entries, offsets).
TEST(MakeBox, AxisAlignedMatchesQhull) {
  std::mt19937 rng(16);
  std::uniform_real_distribution<double> coordinate(-1e4, 1e4);
  std::uniform_real_distribution<double> log_size(-6.0, 3.0);
  auto same_bits = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  for (int trial = 0; trial < 3000; ++trial) {
    Eigen::Vector3d size;
    for (int k = 0; k < 3; ++k) size[k] = trial % 4 == 0 ? 0.1 : std::pow(10.0, log_size(rng));
    Eigen::Vector3d center;
    for (int k = 0; k < 3; ++k) {
      // Every third box has a face on a coordinate plane (zero offsets), every other a voxel
      // centre of a 0.1 m grid.
      center[k] = trial % 3 == 0   ? ((trial >> k) & 1 ? 0.5 : -0.5) * size[k]
                  : trial % 2 == 0 ? (std::round(coordinate(rng)) + 0.5) * 0.1
                                   : coordinate(rng) / std::pow(10.0, trial % 5);
    }
    const Obstacle box = MakeBox("b", center, size);
    Eigen::Matrix3Xd corners(3, 8);
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d local(i & 1 ? 0.5 : -0.5, i & 2 ? 0.5 : -0.5, i & 4 ? 0.5 : -0.5);
      corners.col(i) = center + Eigen::Matrix3d::Identity() * local.cwiseProduct(size);
    }
    const Obstacle hull = MakeObstacle("b", corners);
    ASSERT_EQ(box.hull.num_vertices(), hull.hull.num_vertices());
    ASSERT_EQ(box.halfspaces.num_faces(), hull.halfspaces.num_faces());
    for (Eigen::Index i = 0; i < hull.hull.vertices().size(); ++i) {
      ASSERT_TRUE(same_bits(box.hull.vertices().data()[i], hull.hull.vertices().data()[i]))
          << "trial " << trial;
    }
    for (Eigen::Index f = 0; f < hull.halfspaces.num_faces(); ++f) {
      for (int k = 0; k < 3; ++k) {
        ASSERT_TRUE(same_bits(box.halfspaces.A()(f, k), hull.halfspaces.A()(f, k)))
            << "trial " << trial << " face " << f << " entry " << k;
      }
      ASSERT_TRUE(same_bits(box.halfspaces.b()[f], hull.halfspaces.b()[f]))
          << "trial " << trial << " face " << f;
    }
  }
}

// A box too thin to be a solid is refused the same way with or without the shortcut.
TEST(MakeBox, AxisAlignedDegenerateIsRefused) {
  EXPECT_THROW((void)MakeBox("flat", Eigen::Vector3d(1e6, 0, 0), Eigen::Vector3d(1e-12, 1, 1)),
               std::invalid_argument);
}

TEST(MakeBox, CornersSizeAndRotation) {
  const Obstacle box = MakeBox("b", Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0.2, 0.4, 0.6),
                               Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_EQ(box.name, "b");
  EXPECT_EQ(box.hull.num_vertices(), 8);
  EXPECT_EQ(box.halfspaces.num_faces(), 6);
  EXPECT_NEAR(box.hull.Volume(), 0.2 * 0.4 * 0.6, 1e-12);
  EXPECT_TRUE(box.halfspaces.Contains(Eigen::Vector3d(1, 2, 3)));
  // The box's local x axis is the first column of R: the face centre lies on the hull.
  const Eigen::Vector3d face = Eigen::Vector3d(1, 2, 3) + RotationFromRpy(Eigen::Vector3d(0.1, 0.2, 0.3)).col(0) * 0.1;
  EXPECT_NEAR(box.halfspaces.MaxViolation(face), 0.0, 1e-12);
}

TEST(MakeCylinder, PrismContainsTrueCylinderSurface) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int sides : {3, 6, 8, 12}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Eigen::Vector3d from = RandomUnit(rng);
      Eigen::Vector3d axis = RandomUnit(rng);
      if (trial == 0) axis = Eigen::Vector3d::UnitZ();
      if (trial == 1) axis = Eigen::Vector3d::UnitX();
      const double length = 0.2 + u(rng);
      const double radius = 0.001 + 0.05 * u(rng);
      const Eigen::Vector3d to = from + length * axis;
      const Obstacle c = MakeCylinder("c", from, to, radius, sides);
      EXPECT_EQ(c.halfspaces.num_faces(), sides + 2);
      EXPECT_EQ(c.hull.num_vertices(), 2 * sides);
      // Points on the true surface: side wall and both caps.
      const Eigen::Vector3d e1 = axis.unitOrthogonal();
      const Eigen::Vector3d e2 = axis.cross(e1);
      for (int s = 0; s < 300; ++s) {
        const double angle = 2 * std::numbers::pi * u(rng);
        const Eigen::Vector3d radial = std::cos(angle) * e1 + std::sin(angle) * e2;
        const Eigen::Vector3d wall = from + u(rng) * length * axis + radius * radial;
        const Eigen::Vector3d cap = (s % 2 ? from : to) + std::sqrt(u(rng)) * radius * radial;
        EXPECT_LE(c.halfspaces.MaxViolation(wall), 1e-12);
        EXPECT_LE(c.halfspaces.MaxViolation(cap), 1e-12);
      }
      // Circumscribed: every side face is tangent to the cylinder (distance radius from axis).
      const Eigen::Vector3d mid = 0.5 * (from + to);
      for (int f = 0; f < c.halfspaces.num_faces(); ++f) {
        const Eigen::Vector3d n = c.halfspaces.A().row(f).transpose();
        const double distance = c.halfspaces.b()[f] - n.dot(mid);
        if (std::abs(n.dot(axis)) < 1e-9) {
          EXPECT_NEAR(distance, radius, 1e-12);
        } else {
          EXPECT_NEAR(distance, 0.5 * length, 1e-12);
        }
      }
      // Volume: n r^2 tan(pi / n) per unit length.
      EXPECT_NEAR(c.hull.Volume(), sides * radius * radius * std::tan(std::numbers::pi / sides) * length,
                  1e-12);
    }
  }
}

TEST(MakeCylinder, VerticalPoleFacesFaceTheAxes) {
  const Obstacle c = MakeCylinder("pole", Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 1), 0.02);
  int axis_faces = 0;
  for (int f = 0; f < c.halfspaces.num_faces(); ++f) {
    if (c.halfspaces.A().row(f).cwiseAbs().maxCoeff() > 1 - 1e-12) ++axis_faces;
  }
  EXPECT_EQ(axis_faces, 6);  // +-x, +-y and the two caps
}

TEST(MakeSphere, ContainsBallAndIsTight) {
  std::mt19937 rng(2);
  const Eigen::Vector3d centre(0.5, -0.2, 1.0);
  const double r = 0.3;
  const Obstacle s = MakeSphere("s", centre, r);
  EXPECT_EQ(s.halfspaces.num_faces(), kSphereFaces);
  for (int i = 0; i < 2000; ++i) {
    EXPECT_LE(s.halfspaces.MaxViolation(centre + r * RandomUnit(rng)), 1e-12);
  }
  for (int f = 0; f < s.halfspaces.num_faces(); ++f) {
    EXPECT_GE(s.halfspaces.b()[f] - s.halfspaces.A().row(f).dot(centre), r - 1e-12);
  }
  for (int j = 0; j < s.hull.num_vertices(); ++j) {
    EXPECT_LE((s.hull.vertices().col(j) - centre).norm(), 1.1 * r);
  }
}

std::string WriteFile(const std::string& name, const std::string& bytes) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

// A tetrahedron with corners 0, x, y, z (scaled by s) as STL triangles.
const double kTetra[4][3][3] = {{{0, 0, 0}, {0, 1, 0}, {1, 0, 0}},
                                {{0, 0, 0}, {1, 0, 0}, {0, 0, 1}},
                                {{0, 0, 0}, {0, 0, 1}, {0, 1, 0}},
                                {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};

std::string AsciiTetra() {
  std::string text = "solid tetra\n";
  for (const auto& tri : kTetra) {
    text += "  facet normal 0 0 0\n    outer loop\n";
    for (const auto& v : tri) {
      text += "      vertex " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " +
              std::to_string(v[2]) + "\n";
    }
    text += "    endloop\n  endfacet\n";
  }
  return text + "endsolid tetra\n";
}

std::string BinaryTetra() {
  std::string bytes(80, '\0');
  bytes.replace(0, 5, "solid");  // some exporters do this; the size decides
  const std::uint32_t count = 4;
  bytes.append(reinterpret_cast<const char*>(&count), 4);
  for (const auto& tri : kTetra) {
    const float normal[3] = {0, 0, 0};
    bytes.append(reinterpret_cast<const char*>(normal), 12);
    for (const auto& v : tri) {
      const float f[3] = {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
      bytes.append(reinterpret_cast<const char*>(f), 12);
    }
    bytes.append(2, '\0');
  }
  return bytes;
}

TEST(Stl, AsciiAndBinaryGiveTheSameHull) {
  const std::string ascii = WriteFile("tetra_ascii.stl", AsciiTetra());
  const std::string binary = WriteFile("tetra_binary.stl", BinaryTetra());
  EXPECT_EQ(ReadStlVertices(ascii).cols(), 12);
  EXPECT_EQ(ReadStlVertices(binary).cols(), 12);
  const Obstacle a = MakeMesh("a", ascii, Eigen::Vector3d(2, 2, 2), Eigen::Vector3d(1, 0, 0));
  const Obstacle b = MakeMesh("b", binary, Eigen::Vector3d(2, 2, 2), Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(a.hull.num_vertices(), 4);
  EXPECT_NEAR(a.hull.Volume(), 8.0 / 6.0, 1e-12);
  EXPECT_NEAR(b.hull.Volume(), 8.0 / 6.0, 1e-12);
  EXPECT_TRUE(a.halfspaces.Contains(Eigen::Vector3d(1.1, 0.1, 0.1)));
  EXPECT_FALSE(a.halfspaces.Contains(Eigen::Vector3d(0.9, 0.1, 0.1)));
}

TEST(Stl, BadFilesThrowNamingTheFile) {
  EXPECT_THAT([] { (void)ReadStlVertices("/nonexistent/x.stl"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("/nonexistent/x.stl: cannot open STL file")));
  const std::string truncated = WriteFile("truncated.stl", BinaryTetra().substr(0, 150));
  EXPECT_THAT([&] { (void)ReadStlVertices(truncated); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("truncated file?")));
  std::string broken = AsciiTetra();
  broken.replace(broken.find("vertex 0.000000 1.000000"), 24, "vertex 0.000000 oops");
  const std::string bad_ascii = WriteFile("bad_ascii.stl", broken);
  EXPECT_THAT([&] { (void)ReadStlVertices(bad_ascii); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("'vertex' must be followed by three numbers")));
  const std::string empty = WriteFile("empty.stl", "solid nothing\nendsolid nothing\n");
  EXPECT_THAT([&] { (void)ReadStlVertices(empty); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("has no triangle")));
}

TEST(Primitives, ThrowNamingTheObstacle) {
  const Eigen::Vector3d o = Eigen::Vector3d::Zero();
  EXPECT_THAT([&] { (void)MakeBox("crate", o, Eigen::Vector3d(1, 0, 1)); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("obstacle 'crate': box size entry is 0; expected a finite number > 0")));
  EXPECT_THAT([&] { (void)MakeBox("crate", Eigen::Vector3d(NAN, 0, 0), Eigen::Vector3d::Ones()); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("obstacle 'crate': box center is (nan, 0, 0)")));
  EXPECT_THAT([&] { (void)MakeCylinder("rod", o, Eigen::Vector3d::UnitZ(), -0.01); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("obstacle 'rod': cylinder radius is -0.01")));
  EXPECT_THAT([&] { (void)MakeCylinder("rod", o, o, 0.01); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("end points coincide")));
  EXPECT_THAT([&] { (void)MakeCylinder("rod", o, Eigen::Vector3d::UnitZ(), 0.01, 2); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("sides is 2")));
  EXPECT_THAT([&] { (void)MakeSphere("ball", o, 0.0); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("obstacle 'ball': sphere radius is 0")));
  Eigen::Matrix3Xd flat(3, 4);
  flat << 0, 1, 0, 1, 0, 0, 1, 1, 0.5, 0.5, 0.5, 0.5;
  EXPECT_THAT([&] { (void)MakeObstacle("plate", flat); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("obstacle 'plate': degenerate hull: the points span only 2 dimensions")));
  EXPECT_THAT([&] { (void)MakeObstacle("none", Eigen::Matrix3Xd(3, 0)); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("obstacle 'none': no points")));
  const std::string tetra = WriteFile("tetra_scale.stl", AsciiTetra());
  EXPECT_THAT([&] { (void)MakeMesh("m", tetra, Eigen::Vector3d(1, -1, 1)); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("obstacle 'm': mesh scale entry is -1")));
  EXPECT_THAT([&] { (void)MakeMesh("m", "/nonexistent/m.stl"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("obstacle 'm': /nonexistent/m.stl: cannot open STL file")));
}

TEST(InflateObstacles, UnitCubeBecomesCubeOfSideOnePlusTwoRWithFaces) {
  const Obstacle cube = MakeBox("cube", Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  for (double r : {0.0, 0.06, 0.25}) {
    const std::vector<Obstacle> inflated =
        InflateObstacles({cube}, r, InflationOptions{InflationMethod::kFaces});
    ASSERT_EQ(inflated.size(), 1u);
    EXPECT_EQ(inflated[0].name, "cube");
    EXPECT_EQ(inflated[0].hull.num_vertices(), 8);
    for (int j = 0; j < 8; ++j) {
      EXPECT_NEAR(inflated[0].hull.vertices().col(j).cwiseAbs().minCoeff(), 0.5 + r, 1e-12);
      EXPECT_NEAR(inflated[0].hull.vertices().col(j).cwiseAbs().maxCoeff(), 0.5 + r, 1e-12);
    }
    EXPECT_NEAR(inflated[0].hull.Volume(), std::pow(1 + 2 * r, 3), 1e-12);
  }
  EXPECT_THAT([&] { (void)InflateObstacles({cube}, -0.01); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("radius is -0.01")));
  EXPECT_THAT([&] { (void)InflateObstacle(cube, NAN); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("radius is nan")));
}

TEST(InflateObstacles, ContainsMinkowskiSumOfCylinder) {
  std::mt19937 rng(3);
  const Obstacle c = MakeCylinder("c", Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.3, 0.2, 1.0), 0.01);
  const double r = 0.06;
  const Obstacle inflated = InflateObstacle(c, r);
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d v = c.hull.vertices().col(static_cast<int>(rng() % c.hull.num_vertices()));
    EXPECT_LE(inflated.halfspaces.MaxViolation(v + r * RandomUnit(rng)), 1e-12);
  }
  // Vertices of the inflated hull satisfy the inflated inequalities (the two forms agree).
  for (int j = 0; j < inflated.hull.num_vertices(); ++j) {
    EXPECT_LE(inflated.halfspaces.MaxViolation(inflated.hull.vertices().col(j)), 1e-9);
  }
}

}  // namespace
}  // namespace clutterfly::environment
