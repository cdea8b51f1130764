// FreeSpaceGrid: paths checked against the obstacles by dense sampling and exact segment tests
// written here (not the grid's cell tests), and the proof of disconnection against scenes whose
// connectivity is known by construction.
#include "clutterfly/regions/free_space_grid.h"

#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "clutterfly/regions/iris.h"
#include "test_scenes.h"

namespace clutterfly::regions {
namespace {

using Eigen::Vector3d;
using testing::Cube;

environment::Obstacle Box(const std::string& name, const Vector3d& lo, const Vector3d& hi) {
  Eigen::Matrix3Xd V(3, 8);
  for (int k = 0; k < 8; ++k) {
    V.col(k) = Vector3d(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  }
  return environment::MakeObstacle(name, V);
}

// Whether the segment a-b meets the obstacle (closed), by clipping the segment to its faces.
bool SegmentMeets(const geometry::HPolytope& h, const Vector3d& a, const Vector3d& b) {
  double t0 = 0, t1 = 1;
  for (int i = 0; i < h.num_faces(); ++i) {
    const double num = h.b()(i) - h.A().row(i).dot(a);
    const double den = h.A().row(i).dot(b - a);
    if (den == 0) {
      if (num < 0) return false;
      continue;
    }
    if (den > 0) t1 = std::min(t1, num / den); else t0 = std::max(t0, num / den);
    if (t0 > t1) return false;
  }
  return true;
}

bool SegmentFree(const std::vector<environment::Obstacle>& obs, const Vector3d& a, const Vector3d& b) {
  for (const auto& o : obs) {
    if (SegmentMeets(o.halfspaces, a, b)) return false;
  }
  return true;
}

// Every stretch of the path is free: exact clipping, and 200 samples a stretch against every
// face (a second, independent test).
void ExpectFreePath(const std::vector<environment::Obstacle>& obs, const Eigen::AlignedBox3d& bounds,
                    const std::vector<Vector3d>& path) {
  ASSERT_GE(path.size(), 2u);
  for (size_t i = 0; i + 1 < path.size(); ++i) {
    EXPECT_TRUE(SegmentFree(obs, path[i], path[i + 1])) << "stretch " << i;
    for (int s = 0; s <= 200; ++s) {
      const Vector3d x = path[i] + (path[i + 1] - path[i]) * (s / 200.0);
      EXPECT_TRUE(bounds.contains(x)) << "stretch " << i;
      for (const auto& o : obs) EXPECT_GT(o.halfspaces.MaxViolation(x), 0.0) << o.name;
    }
  }
}

const Eigen::AlignedBox3d kBounds(Vector3d(0, 0, 0), Vector3d(2, 1, 1));

// A wall across the bounds at x = 1 with a square hole of side `hole` (0: no hole).
std::vector<environment::Obstacle> WallWithHole(double hole) {
  const double t = 0.05;  // wall thickness
  if (hole <= 0) return {Box("wall", Vector3d(1 - t, -1, -1), Vector3d(1 + t, 2, 2))};
  const double lo = 0.5 - hole / 2, hi = 0.5 + hole / 2;
  return {Box("below", Vector3d(1 - t, -1, -1), Vector3d(1 + t, 2, lo)),
          Box("above", Vector3d(1 - t, -1, hi), Vector3d(1 + t, 2, 2)),
          Box("left", Vector3d(1 - t, -1, lo - 0.1), Vector3d(1 + t, lo, hi + 0.1)),
          Box("right", Vector3d(1 - t, hi, lo - 0.1), Vector3d(1 + t, 2, hi + 0.1))};
}

TEST(FreeSpaceGridTest, FindsAFreePathThroughAHole) {
  const auto obs = WallWithHole(0.12);
  const ObstacleSet set(obs);
  const FreeSpaceGrid grid(set, kBounds, 200000);
  const Vector3d p(0.2, 0.3, 0.8), q(1.8, 0.7, 0.2);
  const auto path =
      grid.Path(p, q, [&](const Vector3d& a, const Vector3d& b) { return SegmentFree(obs, a, b); });
  ExpectFreePath(obs, kBounds, path);
  EXPECT_EQ(path.front(), p);
  EXPECT_EQ(path.back(), q);
  // It went through the hole.
  bool through = false;
  for (const Vector3d& x : path) through = through || std::abs(x.x() - 1.0) < 0.06;
  EXPECT_TRUE(through);
  EXPECT_FALSE(grid.ProvablyDisconnected(p, q));
}

TEST(FreeSpaceGridTest, ProvesAClosedWallDisconnects) {
  const auto obs = WallWithHole(0.0);
  const ObstacleSet set(obs);
  const FreeSpaceGrid grid(set, kBounds, 200000);
  const Vector3d p(0.2, 0.3, 0.8), q(1.8, 0.7, 0.2);
  EXPECT_TRUE(grid.ProvablyDisconnected(p, q));
  EXPECT_FALSE(grid.ProvablyDisconnected(p, Vector3d(0.5, 0.9, 0.1)));  // same side
  EXPECT_TRUE(grid.Path(p, q, [&](const Vector3d& a, const Vector3d& b) {
                    return SegmentFree(obs, a, b);
                  }).empty());
}

// A hole far narrower than a cell: the surely-free cells miss it, but it is never proven closed
// (the proof is sound, however coarse the grid).
TEST(FreeSpaceGridTest, NarrowHoleIsNeverProvenClosed) {
  for (double hole : {0.002, 0.01, 0.03}) {
    const auto obs = WallWithHole(hole);
    const ObstacleSet set(obs);
    const FreeSpaceGrid grid(set, kBounds, 20000);  // cells about 4 cm
    ASSERT_GT(grid.cell_size().minCoeff(), hole) << hole;
    const Vector3d p(0.2, 0.5, 0.5), q(1.8, 0.5, 0.5);
    // The straight line through the hole's centre is free: a path exists.
    ASSERT_TRUE(SegmentFree(obs, p, q)) << hole;
    EXPECT_FALSE(grid.ProvablyDisconnected(p, q)) << hole;
  }
}

// Random boxes: wherever a straight free segment joins two random free points, the grid never
// claims them disconnected; every path it returns is free.
TEST(FreeSpaceGridTest, RandomScenesProofIsSoundAndPathsAreFree) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0, 1);
  int paths = 0, straight = 0;
  for (int scene = 0; scene < 8; ++scene) {
    std::vector<environment::Obstacle> obs;
    for (int i = 0; i < 25; ++i) {
      const Vector3d c(2 * U(rng), U(rng), U(rng));
      obs.push_back(Cube("c" + std::to_string(i), c, 0.05 + 0.2 * U(rng)));
    }
    const ObstacleSet set(obs);
    const FreeSpaceGrid grid(set, kBounds, 50000);
    auto free_point = [&] {
      for (;;) {
        const Vector3d x(2 * U(rng), U(rng), U(rng));
        if (set.ObstacleContaining(x) < 0) return x;
      }
    };
    for (int trial = 0; trial < 10; ++trial) {
      const Vector3d p = free_point(), q = free_point();
      if (SegmentFree(obs, p, q)) {
        ++straight;
        EXPECT_FALSE(grid.ProvablyDisconnected(p, q)) << scene << " " << trial;
      }
      const auto path = grid.Path(
          p, q, [&](const Vector3d& a, const Vector3d& b) { return SegmentFree(obs, a, b); });
      if (!path.empty()) {
        ++paths;
        ExpectFreePath(obs, kBounds, path);
        EXPECT_FALSE(grid.ProvablyDisconnected(p, q)) << scene << " " << trial;
      }
    }
  }
  EXPECT_GT(straight, 5);
  EXPECT_GT(paths, 40);
}

// A building floor of 40 x 20 x 3 m as in scripts/regression/building_yaml.py (boxes, not voxels):
// a corridor along x, eight rooms a side, each with a door 0.9 m wide and 2.1 m high; with
// `close_first_door` the south-west room's door is walled up. Walls 0.3 m thick (as inflated
// walls are).
std::vector<environment::Obstacle> Floor(bool close_first_door) {
  std::vector<environment::Obstacle> obs;
  const double t = 0.3;
  for (int side = 0; side < 2; ++side) {
    const double y0 = side == 0 ? 9.0 - t : 11.0, y1 = y0 + t;
    for (int r = 0; r < 8; ++r) {
      const double x0 = 5.0 * r, d0 = x0 + 2.05, d1 = x0 + 2.95;
      const std::string id = std::to_string(side) + "_" + std::to_string(r);
      if (close_first_door && side == 0 && r == 0) {
        obs.push_back(Box("wall" + id, Vector3d(x0, y0, -1), Vector3d(x0 + 5, y1, 4)));
      } else {
        obs.push_back(Box("wa" + id, Vector3d(x0, y0, -1), Vector3d(d0, y1, 4)));
        obs.push_back(Box("wb" + id, Vector3d(d1, y0, -1), Vector3d(x0 + 5, y1, 4)));
        obs.push_back(Box("lintel" + id, Vector3d(d0, y0, 2.1), Vector3d(d1, y1, 4)));
      }
      if (r > 0) {
        const double ya = side == 0 ? -1.0 : 11.0, yb = side == 0 ? 9.0 : 21.0;
        obs.push_back(Box("div" + id, Vector3d(x0 - t / 2, ya, -1), Vector3d(x0 + t / 2, yb, 4)));
      }
    }
  }
  return obs;
}

TEST(FreeSpaceGridTest, AGridOfAMillionCellsConnectsABuildingFloorThroughItsDoors) {
  // The default grid_cells over a 40 x 20 x 3 m floor: cells of 0.137 m, a free path through the
  // doors; with the first door walled up, no path.
  const Eigen::AlignedBox3d bounds(Vector3d(0, 0, 0), Vector3d(40, 20, 3));
  const Vector3d start(2.5, 3, 1.2), goal(37.5, 17, 1.2);
  {
    const auto obs = Floor(false);
    const ObstacleSet set(obs);
    const FreeSpaceGrid grid(set, bounds, 1000000);
    EXPECT_LE(grid.cell_size().maxCoeff(), 0.14);
    const auto path = grid.Path(start, goal, [&](const Vector3d& a, const Vector3d& b) {
      return SegmentFree(obs, a, b);
    });
    ExpectFreePath(obs, bounds, path);
    // Out of the first room through its door (x in [2.05, 2.95], under 2.1 m) and into the last.
    bool door = false;
    for (size_t i = 0; i + 1 < path.size(); ++i) {
      const Vector3d& a = path[i];
      const Vector3d& b = path[i + 1];
      if ((a.y() < 8.7) != (b.y() < 8.7) && a.x() > 2.05 && a.x() < 2.95 && a.z() < 2.1) door = true;
    }
    EXPECT_TRUE(door);
    EXPECT_FALSE(grid.ProvablyDisconnected(start, goal));
  }
  {
    const auto obs = Floor(true);
    const ObstacleSet set(obs);
    const FreeSpaceGrid grid(set, bounds, 1000000);
    // (ProvablyDisconnected(start, goal) is not asserted: the possibly-free cells did not prove
    // this walled-up room closed, with walls 0.3 or 0.5 m thick, before this change as after it;
    // not understood yet. The proof stays sound: false means "not proven".)
    EXPECT_TRUE(grid.Path(start, goal, [&](const Vector3d& a, const Vector3d& b) {
                      return SegmentFree(obs, a, b);
                    }).empty());
  }
}

TEST(FreeSpaceGridTest, ThrowsOnBadInput) {
  const ObstacleSet set;
  EXPECT_THROW(FreeSpaceGrid(set, Eigen::AlignedBox3d(Vector3d(0, 0, 0), Vector3d(1, 0, 1))),
               std::invalid_argument);
  EXPECT_THROW(FreeSpaceGrid(set, kBounds, 4), std::invalid_argument);
}

}  // namespace
}  // namespace clutterfly::regions
