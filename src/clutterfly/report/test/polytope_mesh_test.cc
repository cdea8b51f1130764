#include "clutterfly/report/polytope_mesh.h"

#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/geometry/vpolytope.h"

namespace clutterfly::report {
namespace {

// Volume enclosed by a closed, outward-oriented mesh (divergence theorem), independent of how
// the faces were found.
double EnclosedVolume(const TriangleMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles) {
    v += m.vertices.col(t[0]).dot(m.vertices.col(t[1]).cross(m.vertices.col(t[2]))) / 6.0;
  }
  return v;
}

double Area(const TriangleMesh& m) {
  double a = 0.0;
  for (const auto& t : m.triangles) {
    a += 0.5 * (m.vertices.col(t[1]) - m.vertices.col(t[0]))
                   .cross(m.vertices.col(t[2]) - m.vertices.col(t[0]))
                   .norm();
  }
  return a;
}

TEST(PolytopeMeshTest, UnitCubeHasTwelveOutwardTriangles) {
  const auto box = geometry::HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 2, 3)));
  const auto vertices = box.ToVPolytope().vertices();
  const TriangleMesh mesh = MeshFromPolytope(vertices, box.A(), box.b());
  EXPECT_EQ(mesh.triangles.size(), 12u);
  EXPECT_NEAR(EnclosedVolume(mesh), 6.0, 1e-12);
  EXPECT_NEAR(Area(mesh), 2 * (2 + 3 + 6), 1e-12);
  const Eigen::Vector3d center(0.5, 1, 1.5);
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices.col(t[0]), b = mesh.vertices.col(t[1]),
                          c = mesh.vertices.col(t[2]);
    EXPECT_GT((b - a).cross(c - a).dot((a + b + c) / 3 - center), 0.0) << "inward triangle";
  }
}

TEST(PolytopeMeshTest, RandomPolytopesEncloseTheirVolume) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Matrix3Xd points(3, 30);
    for (int i = 0; i < points.cols(); ++i) {
      points.col(i) = Eigen::Vector3d(normal(rng), 0.2 * normal(rng), 3 * normal(rng));
    }
    const geometry::VPolytope hull = geometry::VPolytope(points).ReduceToHullVertices();
    const geometry::HPolytope faces = hull.ToHPolytope();
    const TriangleMesh mesh = MeshFromPolytope(hull.vertices(), faces.A(), faces.b(), 1e-9);
    // qhull's volume and the mesh's enclosed volume are computed independently.
    EXPECT_NEAR(EnclosedVolume(mesh), hull.Volume(), 1e-9 * hull.Volume()) << "trial " << trial;
  }
}

TEST(PolytopeMeshTest, RejectsBadSizes) {
  Eigen::Matrix3Xd v = Eigen::Matrix3Xd::Zero(3, 3);
  EXPECT_THROW((void)MeshFromPolytope(v, Eigen::MatrixX3d::Zero(1, 3), Eigen::VectorXd::Zero(1)),
               std::invalid_argument);
  v = Eigen::Matrix3Xd::Zero(3, 4);
  try {
    (void)MeshFromPolytope(v, Eigen::MatrixX3d::Zero(2, 3), Eigen::VectorXd::Zero(1));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("A has 2 rows but b has 1 entries"));
  }
}

}  // namespace
}  // namespace clutterfly::report
