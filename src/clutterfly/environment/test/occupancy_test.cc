#include "clutterfly/environment/occupancy.h"

#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/testing/test_utils.h"

namespace clutterfly::environment {
namespace {

OccupancyGrid RandomGrid(std::mt19937* rng, const Eigen::Vector3i& size, double p_occupied,
                         double p_unknown) {
  OccupancyGrid grid = MakeGrid("random", 0.25, Eigen::Vector3d(-1.0, 0.5, 2.0), size, Cell::kFree);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (Cell& c : grid.cells) {
    const double r = u(*rng);
    c = r < p_occupied ? Cell::kOccupied : r < p_occupied + p_unknown ? Cell::kUnknown : Cell::kFree;
  }
  return grid;
}

// Brute force: for every cell, the number of boxes that hold it.
std::vector<int> CoverCounts(const OccupancyGrid& grid, const std::vector<CellBox>& boxes) {
  std::vector<int> count(grid.cells.size(), 0);
  for (const CellBox& b : boxes) {
    for (int k = 0; k < grid.size.z(); ++k) {
      for (int j = 0; j < grid.size.y(); ++j) {
        for (int i = 0; i < grid.size.x(); ++i) {
          if (i >= b.lo.x() && i < b.hi.x() && j >= b.lo.y() && j < b.hi.y() && k >= b.lo.z() &&
              k < b.hi.z()) {
            ++count[static_cast<std::size_t>(grid.Index(i, j, k))];
          }
        }
      }
    }
  }
  return count;
}

TEST(MergeOccupiedCells, ExactCoverOfRandomGrids) {
  std::mt19937 rng(16);
  std::uniform_int_distribution<int> side(1, 9);
  std::int64_t voxels = 0;
  std::int64_t boxes_total = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3i size(side(rng), side(rng), side(rng));
    const double density = (trial % 5) * 0.2 + 0.1;
    const OccupancyGrid grid = RandomGrid(&rng, size, density, trial % 3 == 0 ? 0.0 : 0.15);
    for (const bool with_unknown : {false, true}) {
      const std::vector<CellBox> boxes = MergeOccupiedCells(grid, with_unknown);
      for (const CellBox& b : boxes) {
        ASSERT_TRUE((b.lo.array() >= 0).all() && (b.hi.array() <= size.array()).all() &&
                    (b.lo.array() < b.hi.array()).all());
      }
      const std::vector<int> count = CoverCounts(grid, boxes);
      for (std::size_t c = 0; c < grid.cells.size(); ++c) {
        const bool target = grid.cells[c] == Cell::kOccupied ||
                            (with_unknown && grid.cells[c] == Cell::kUnknown);
        ASSERT_EQ(target, count[c] > 0) << "trial " << trial << " cell " << c;
        voxels += target ? 1 : 0;
      }
      boxes_total += static_cast<std::int64_t>(boxes.size());
    }
  }
  EXPECT_LT(boxes_total, voxels);  // merging happened
}

TEST(MergeOccupiedCells, SolidBlockIsOneBoxAndCrossIsTwo) {
  OccupancyGrid block = MakeGrid("block", 0.1, Eigen::Vector3d::Zero(), Eigen::Vector3i(7, 5, 3),
                                 Cell::kOccupied);
  EXPECT_EQ(MergeOccupiedCells(block, false).size(), 1u);
  // A plus sign in the x-y plane: column x = 2, row y = 2 in a 5 x 5 x 1 grid.
  OccupancyGrid cross = MakeGrid("cross", 0.1, Eigen::Vector3d::Zero(), Eigen::Vector3i(5, 5, 1),
                                 Cell::kFree);
  for (int t = 0; t < 5; ++t) {
    cross.cells[static_cast<std::size_t>(cross.Index(2, t, 0))] = Cell::kOccupied;
    cross.cells[static_cast<std::size_t>(cross.Index(t, 2, 0))] = Cell::kOccupied;
  }
  EXPECT_EQ(MergeOccupiedCells(cross, false).size(), 2u);
  // Unknown cells join only when asked.
  OccupancyGrid mixed = MakeGrid("mixed", 0.1, Eigen::Vector3d::Zero(), Eigen::Vector3i(4, 1, 1),
                                 Cell::kUnknown);
  mixed.cells[0] = Cell::kOccupied;
  EXPECT_EQ(MergeOccupiedCells(mixed, false).size(), 1u);
  EXPECT_EQ(MergeOccupiedCells(mixed, true).size(), 1u);
  EXPECT_EQ(MergeOccupiedCells(mixed, true)[0].hi.x(), 4);
}

TEST(MakeGrid, RefusesTooManyCells) {
  EXPECT_THAT(testing::ThrowMessage([] {
                (void)MakeGrid("huge.bt", 0.01, Eigen::Vector3d::Zero(),
                               Eigen::Vector3i(10000, 10000, 100), Cell::kFree);
              }),
              ::testing::AllOf(::testing::HasSubstr("huge.bt"), ::testing::HasSubstr("--voxel")));
}

TEST(MakeAxisAlignedBox, SameSetAsTheQhullBox) {
  const Eigen::Vector3d lo(-0.3, 0.1, 2.0);
  const Eigen::Vector3d hi(0.4, 0.15, 2.5);
  const Obstacle fast = MakeAxisAlignedBox("b", lo, hi);
  const Obstacle hull = MakeObstacle("b", testing::BoxPoints(lo, hi));
  EXPECT_EQ(fast.hull.num_vertices(), hull.hull.num_vertices());
  EXPECT_EQ(fast.halfspaces.num_faces(), hull.halfspaces.num_faces());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 3.0);
  for (int s = 0; s < 2000; ++s) {
    const Eigen::Vector3d x(u(rng), u(rng) * 0.2, u(rng));
    EXPECT_EQ(fast.halfspaces.Contains(x), hull.halfspaces.Contains(x, 1e-12));
  }
  EXPECT_NEAR(fast.hull.ToHPolytope().Volume(), 0.7 * 0.05 * 0.5, 1e-12);
}

TEST(OccupancyEnvironment, ObstaclesHoldExactlyTheOccupiedCellCentres) {
  std::mt19937 rng(7);
  for (const UnknownSpace unknown : {UnknownSpace::kOccupied, UnknownSpace::kFree}) {
    const OccupancyGrid grid = RandomGrid(&rng, Eigen::Vector3i(6, 5, 4), 0.3, 0.2);
    LoadOptions options;
    options.unknown = unknown;
    const Environment env = OccupancyEnvironment("grid", grid, options);
    EXPECT_EQ(env.load_options.unknown, unknown);
    EXPECT_TRUE(env.bounds.isApprox(grid.Box()));
    for (int k = 0; k < grid.size.z(); ++k) {
      for (int j = 0; j < grid.size.y(); ++j) {
        for (int i = 0; i < grid.size.x(); ++i) {
          const Eigen::Vector3d centre =
              grid.origin + grid.voxel_size * (Eigen::Vector3d(i, j, k).array() + 0.5).matrix();
          bool inside = false;
          for (const Obstacle& o : env.obstacles) inside = inside || o.halfspaces.Contains(centre);
          const Cell c = grid.At(i, j, k);
          const bool solid =
              c == Cell::kOccupied || (c == Cell::kUnknown && unknown == UnknownSpace::kOccupied);
          EXPECT_EQ(inside, solid) << i << " " << j << " " << k;
        }
      }
    }
  }
}

}  // namespace
}  // namespace clutterfly::environment
