#include "clutterfly/geometry/convex_decomposition.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <tuple>
#include <vector>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/geometry/convex_hull.h"

namespace clutterfly::geometry {
namespace {

using ::testing::HasSubstr;

/** A solid made of cells of a rectilinear grid: its surface as a mesh (the faces between filled
and empty cells, outward) and, as the independent oracle, its boxes. */
struct CellSolid {
  TriangleMesh mesh;
  std::vector<Eigen::AlignedBox3d> boxes;

  bool Contains(const Eigen::Vector3d& x) const {
    return std::any_of(boxes.begin(), boxes.end(),
                       [&](const Eigen::AlignedBox3d& b) { return b.contains(x); });
  }
  /** Exact distance to the solid (0 inside): the least distance to one of its boxes. */
  double Distance(const Eigen::Vector3d& x) const {
    double best = 1e300;
    for (const Eigen::AlignedBox3d& b : boxes) best = std::min(best, b.exteriorDistance(x));
    return best;
  }
};

CellSolid MakeCellSolid(const std::vector<double>& xs, const std::vector<double>& ys,
                        const std::vector<double>& zs, const std::set<std::array<int, 3>>& filled) {
  CellSolid s;
  std::map<std::array<int, 3>, int> index;
  std::vector<Eigen::Vector3d> verts;
  const std::array<const std::vector<double>*, 3> grid = {&xs, &ys, &zs};
  auto vid = [&](const std::array<int, 3>& g) {
    auto [it, fresh] = index.emplace(g, static_cast<int>(verts.size()));
    if (fresh) verts.emplace_back(xs[g[0]], ys[g[1]], zs[g[2]]);
    return it->second;
  };
  for (const std::array<int, 3>& c : filled) {
    s.boxes.emplace_back(Eigen::Vector3d(xs[c[0]], ys[c[1]], zs[c[2]]),
                         Eigen::Vector3d(xs[c[0] + 1], ys[c[1] + 1], zs[c[2] + 1]));
    for (int axis = 0; axis < 3; ++axis) {
      for (int side = 0; side < 2; ++side) {
        std::array<int, 3> n = c;
        n[axis] += side ? 1 : -1;
        if (filled.count(n)) continue;
        std::array<int, 3> base = c;
        base[axis] += side;
        const int u = (axis + 1) % 3;
        const int w = (axis + 2) % 3;
        std::array<int, 4> q;
        const int du[4] = {0, 1, 1, 0};
        const int dw[4] = {0, 0, 1, 1};
        for (int k = 0; k < 4; ++k) {
          std::array<int, 3> g = base;
          g[u] += du[k];
          g[w] += dw[k];
          q[k] = vid(g);
        }
        if (!side) std::reverse(q.begin(), q.end());
        s.mesh.triangles.emplace_back(q[0], q[1], q[2]);
        s.mesh.triangles.emplace_back(q[0], q[2], q[3]);
      }
    }
  }
  (void)grid;
  s.mesh.vertices.resize(3, static_cast<Eigen::Index>(verts.size()));
  for (std::size_t i = 0; i < verts.size(); ++i) s.mesh.vertices.col(static_cast<Eigen::Index>(i)) = verts[i];
  return s;
}

/** The table of data/meshes/room.obj: top z in [0.5, 0.56], four 6 cm legs. */
CellSolid Table() {
  std::set<std::array<int, 3>> filled;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      filled.insert({i, j, 1});
      if (i != 1 && j != 1) filled.insert({i, j, 0});
    }
  }
  return MakeCellSolid({2.0, 2.06, 2.74, 2.8}, {0.3, 0.36, 1.24, 1.3}, {0.0, 0.5, 0.56}, filled);
}

/** The room of data/meshes/room.obj: a hollow shell (floor, ceiling, four walls) with a dividing
wall x in [1.4, 1.5] whose door is y in [0.55, 1.05], z in [0, 0.9]. */
CellSolid Room() {
  std::set<std::array<int, 3>> filled;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      for (int k = 0; k < 4; ++k) {
        const bool shell = i == 0 || i == 4 || j == 0 || j == 4 || k == 0 || k == 3;
        const bool divider = i == 2 && !(j == 2 && k == 1);
        if (shell || divider) filled.insert({i, j, k});
      }
    }
  }
  return MakeCellSolid({-0.1, 0.0, 1.4, 1.5, 3.0, 3.1}, {-0.1, 0.0, 0.55, 1.05, 1.6, 1.7},
                       {-0.1, 0.0, 0.9, 1.2, 1.3}, filled);
}

struct Piece {
  ConvexHullResult hull;
  bool Contains(const Eigen::Vector3d& x, double tol) const {
    return std::all_of(hull.facets.begin(), hull.facets.end(),
                       [&](const HullFacet& f) { return f.normal.dot(x) <= f.offset + tol; });
  }
};

std::vector<Piece> Hulls(const ConvexDecomposition& d) {
  std::vector<Piece> pieces;
  for (const Eigen::Matrix3Xd& p : d.pieces) pieces.push_back({ComputeConvexHull(p)});
  return pieces;
}

bool InSome(const std::vector<Piece>& pieces, const Eigen::Vector3d& x, double tol) {
  return std::any_of(pieces.begin(), pieces.end(),
                     [&](const Piece& p) { return p.Contains(x, tol); });
}

/** Every triangle of the mesh inside the union of the pieces: its corners, 20 points along each
edge and a barycentric grid of 231 points inside. */
void ExpectSurfaceCovered(const TriangleMesh& mesh, const std::vector<Piece>& pieces) {
  int missed = 0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices.col(t[0]);
    const Eigen::Vector3d b = mesh.vertices.col(t[1]);
    const Eigen::Vector3d c = mesh.vertices.col(t[2]);
    const int n = 20;
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        const Eigen::Vector3d x = a + (double(i) / n) * (b - a) + (double(j) / n) * (c - a);
        if (!InSome(pieces, x, 1e-9)) ++missed;
      }
    }
  }
  EXPECT_EQ(missed, 0);
}

/** Random points of the solid (rejection sampling against its boxes) inside some piece. */
void ExpectSolidCovered(const CellSolid& solid, const std::vector<Piece>& pieces, int samples) {
  Eigen::AlignedBox3d box;
  for (const Eigen::AlignedBox3d& b : solid.boxes) box.extend(b);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int inside = 0;
  int missed = 0;
  for (int i = 0; i < 50 * samples && inside < samples; ++i) {
    const Eigen::Vector3d x =
        box.min() + box.sizes().cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    if (!solid.Contains(x)) continue;
    ++inside;
    if (!InSome(pieces, x, 1e-9)) ++missed;
  }
  EXPECT_EQ(inside, samples);
  EXPECT_EQ(missed, 0);
}

/** Largest distance to the solid of the pieces' vertices and of random points inside them. */
double MaxReach(const CellSolid& solid, const ConvexDecomposition& d) {
  std::mt19937 rng(11);
  std::gamma_distribution<double> g(1.0, 1.0);
  double worst = 0.0;
  for (const Eigen::Matrix3Xd& p : d.pieces) {
    for (Eigen::Index j = 0; j < p.cols(); ++j) worst = std::max(worst, solid.Distance(p.col(j)));
    for (int s = 0; s < 2000; ++s) {
      Eigen::VectorXd w(p.cols());
      for (Eigen::Index j = 0; j < p.cols(); ++j) w[j] = g(rng);
      worst = std::max(worst, solid.Distance(p * (w / w.sum())));
    }
  }
  return worst;
}

TEST(ConvexDecomposition, MeshHelpersAgainstTheBoxes) {
  const CellSolid table = Table();
  EXPECT_EQ(CountOpenEdges(table.mesh), 0);
  double volume = 0.0;
  for (const Eigen::AlignedBox3d& b : table.boxes) volume += b.volume();
  EXPECT_NEAR(SignedVolume(table.mesh), volume, 1e-12);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.2, 1.5);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d x(1.8 + 0.8 * u(rng), 0.2 + 0.9 * u(rng), 0.4 * u(rng));
    const double w = WindingNumber(table.mesh, x);
    EXPECT_NEAR(w, table.Contains(x) ? 1.0 : 0.0, 1e-9) << x.transpose();
    if (!table.Contains(x)) {
      EXPECT_NEAR(DistanceToSurface(table.mesh, x), table.Distance(x), 1e-12);
    }
  }
  // A mesh without one triangle has the two open edges of... the missing triangle's three.
  TriangleMesh open = table.mesh;
  open.triangles.pop_back();
  EXPECT_EQ(CountOpenEdges(open), 3);
  // Two solids far apart: two components.
  TriangleMesh two = table.mesh;
  const Eigen::Index nv = two.vertices.cols();
  two.vertices.conservativeResize(3, 2 * nv);
  two.vertices.rightCols(nv) = table.mesh.vertices.colwise() + Eigen::Vector3d(5, 0, 0);
  for (const Eigen::Vector3i& t : table.mesh.triangles) {
    two.triangles.push_back(t + Eigen::Vector3i::Constant(static_cast<int>(nv)));
  }
  std::vector<int> first;
  const std::vector<TriangleMesh> parts = ConnectedComponents(two, &first);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(first, (std::vector<int>{0, static_cast<int>(table.mesh.triangles.size())}));
  EXPECT_EQ(parts[1].triangles.size(), table.mesh.triangles.size());
}

TEST(ConvexDecomposition, HollowRoomIsTwoSurfacesOfOneSolid) {
  // The room's outer surface and its cavity (both rooms, joined through the door) share no
  // vertex; the cavity lies inside the outer surface, so both belong to one solid. A table
  // placed inside the cavity is a solid of its own (inside two surfaces).
  const CellSolid room = Room();
  const CellSolid table = Table();
  std::vector<TriangleMesh> components = ConnectedComponents(room.mesh);
  ASSERT_EQ(components.size(), 2u);
  components.push_back(table.mesh);
  const std::vector<std::vector<int>> solids = GroupIntoSolids(components);
  ASSERT_EQ(solids.size(), 2u);
  EXPECT_EQ(solids[0].size(), 2u);
  EXPECT_EQ(solids[1], std::vector<int>{2});
  const TriangleMesh merged = MergeMeshes({&components[0], &components[1]});
  double volume = 0.0;
  for (const Eigen::AlignedBox3d& b : room.boxes) volume += b.volume();
  EXPECT_NEAR(SignedVolume(merged), volume, 1e-9);
  EXPECT_NEAR(WindingNumber(merged, Eigen::Vector3d(0.7, 0.8, 0.6)), 0.0, 1e-9);
  EXPECT_NEAR(WindingNumber(merged, Eigen::Vector3d(1.45, 0.2, 0.6)), 1.0, 1e-9);
}

TEST(ConvexDecomposition, ConvexComponentStaysOneHull) {
  // A box of 2 x 2 x 2 cells (24 squares, 48 triangles) is convex: one piece, the box itself.
  std::set<std::array<int, 3>> filled;
  for (int i = 0; i < 8; ++i) filled.insert({i & 1, (i >> 1) & 1, (i >> 2) & 1});
  const CellSolid box = MakeCellSolid({0, 0.3, 1}, {0, 0.5, 0.7}, {0, 0.1, 0.4}, filled);
  const ConvexDecomposition d = DecomposeConvex(box.mesh, {});
  ASSERT_EQ(d.pieces.size(), 1u);
  EXPECT_NEAR(ComputeConvexHull(d.pieces[0]).volume, 1.0 * 0.7 * 0.4, 1e-12);
  EXPECT_FALSE(d.capped);
}

TEST(ConvexDecomposition, TableCoveredAndFreeUnderneath) {
  const CellSolid table = Table();
  ConvexDecompositionOptions options;
  options.tolerance = 0.02;
  const ConvexDecomposition d = DecomposeConvex(table.mesh, options);
  EXPECT_FALSE(d.capped);
  EXPECT_GE(d.pieces.size(), 5u);
  EXPECT_LE(d.pieces.size(), 16u);
  const std::vector<Piece> pieces = Hulls(d);
  ExpectSurfaceCovered(table.mesh, pieces);
  ExpectSolidCovered(table, pieces, 2000);
  EXPECT_LE(MaxReach(table, d), options.tolerance);
  // Under the top and between the legs: every point farther than the tolerance from the table
  // is outside every piece.
  int blocked = 0;
  for (int i = 0; i <= 20; ++i) {
    for (int j = 0; j <= 20; ++j) {
      for (int k = 0; k <= 10; ++k) {
        const Eigen::Vector3d x(2.0 + 0.8 * i / 20, 0.3 + 1.0 * j / 20, 0.5 * k / 10);
        if (table.Distance(x) > options.tolerance && InSome(pieces, x, 0.0)) ++blocked;
      }
    }
  }
  EXPECT_EQ(blocked, 0);
}

TEST(ConvexDecomposition, HollowRoomWithDoorCoveredAndDoorOpen) {
  const CellSolid room = Room();
  ConvexDecompositionOptions options;
  options.tolerance = 0.02;
  const ConvexDecomposition d = DecomposeConvex(room.mesh, options);
  EXPECT_FALSE(d.capped);
  EXPECT_LE(d.pieces.size(), 24u);
  const std::vector<Piece> pieces = Hulls(d);
  ExpectSurfaceCovered(room.mesh, pieces);
  ExpectSolidCovered(room, pieces, 3000);
  EXPECT_LE(MaxReach(room, d), options.tolerance);
  // The door opening and the middle of both rooms are free.
  for (const Eigen::Vector3d& x :
       {Eigen::Vector3d(1.45, 0.8, 0.45), Eigen::Vector3d(1.45, 0.6, 0.05),
        Eigen::Vector3d(1.45, 1.0, 0.85), Eigen::Vector3d(0.7, 0.8, 0.6),
        Eigen::Vector3d(2.2, 0.8, 0.6)}) {
    EXPECT_FALSE(InSome(pieces, x, 0.0)) << x.transpose();
  }
}

TEST(ConvexDecomposition, RotatedTableStaysCovered) {
  CellSolid table = Table();
  const Eigen::Matrix3d r =
      (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  table.mesh.vertices = r * table.mesh.vertices;
  const ConvexDecomposition d = DecomposeConvex(table.mesh, {});
  const std::vector<Piece> pieces = Hulls(d);
  ExpectSurfaceCovered(table.mesh, pieces);
  // The middle of the space under the top stays free.
  EXPECT_FALSE(InSome(pieces, r * Eigen::Vector3d(2.4, 0.8, 0.25), 0.0));
  // Random points of the rotated solid (mapped from the upright one) are covered.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int missed = 0;
  for (const Eigen::AlignedBox3d& b : table.boxes) {
    for (int s = 0; s < 200; ++s) {
      const Eigen::Vector3d x = b.min() + b.sizes().cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
      if (!InSome(pieces, r * x, 1e-9)) ++missed;
    }
  }
  EXPECT_EQ(missed, 0);
}

TEST(ConvexDecomposition, PieceCapKeepsTheCovering) {
  const CellSolid room = Room();
  ConvexDecompositionOptions options;
  options.max_pieces = 3;
  const ConvexDecomposition d = DecomposeConvex(room.mesh, options);
  EXPECT_TRUE(d.capped);
  EXPECT_LE(d.pieces.size(), 3u);
  EXPECT_GT(d.max_excess, options.tolerance);
  ExpectSurfaceCovered(room.mesh, Hulls(d));
}

TEST(ConvexDecomposition, RandomlyRotatedRoomsAndTablesCoveredWithinTolerance) {
  // Property run: random rotations and tolerances; the covering is checked on the surface and
  // in the solid (points of the upright boxes, rotated), the reach against the exact distance
  // to the rotated boxes.
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 6; ++trial) {
    const CellSolid upright = trial % 2 ? Table() : Room();
    const Eigen::Matrix3d r = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    TriangleMesh mesh = upright.mesh;
    mesh.vertices = r * mesh.vertices;
    ConvexDecompositionOptions options;
    options.tolerance = 0.01 + 0.05 * u(rng);
    const ConvexDecomposition d = DecomposeConvex(mesh, options);
    SCOPED_TRACE("trial " + std::to_string(trial));
    EXPECT_FALSE(d.capped);
    const std::vector<Piece> pieces = Hulls(d);
    ExpectSurfaceCovered(mesh, pieces);
    int missed = 0;
    for (const Eigen::AlignedBox3d& b : upright.boxes) {
      for (int s = 0; s < 100; ++s) {
        const Eigen::Vector3d x =
            b.min() + b.sizes().cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
        if (!InSome(pieces, r * x, 1e-9)) ++missed;
      }
    }
    EXPECT_EQ(missed, 0);
    ConvexDecomposition back = d;
    for (Eigen::Matrix3Xd& p : back.pieces) p = r.transpose() * p;
    EXPECT_LE(MaxReach(upright, back), options.tolerance);
  }
}

TEST(ConvexDecomposition, BadInput) {
  EXPECT_THAT([] { (void)DecomposeConvex(TriangleMesh{}, {}); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("no triangle")));
  ConvexDecompositionOptions bad;
  bad.tolerance = 0.0;
  EXPECT_THAT([&] { (void)DecomposeConvex(Table().mesh, bad); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("tolerance")));
  TriangleMesh flat;
  flat.vertices = Eigen::Matrix3Xd::Zero(3, 4);
  flat.vertices.col(1) = Eigen::Vector3d(1, 0, 0);
  flat.vertices.col(2) = Eigen::Vector3d(0, 1, 0);
  flat.vertices.col(3) = Eigen::Vector3d(1, 1, 0);
  flat.triangles = {{0, 1, 2}, {1, 3, 2}, {0, 2, 1}, {1, 2, 3}};
  EXPECT_THAT([&] { (void)DecomposeConvex(flat, {}); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("degenerate")));
}

}  // namespace
}  // namespace clutterfly::geometry
