// libFuzzer target: PCD and PLY point clouds (environment/point_cloud.h; the first byte picks the
// format), then the voxel grid and its box cover, checked cell by cell on small grids.
#include <algorithm>

#include "clutterfly/environment/occupancy.h"
#include "clutterfly/environment/point_cloud.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace clutterfly;
  if (size == 0) return 0;
  const bool ply = (data[0] & 1) != 0;
  const std::string text = fuzz::AsText(data + 1, size - 1);
  Eigen::Matrix3Xd points;
  if (!fuzz::ParsesOrRejects([&] {
        points = ply ? environment::ParsePlyPoints(text, "fuzz.ply")
                     : environment::ParsePcdPoints(text, "fuzz.pcd");
      })) {
    return 0;
  }
  fuzz::Require(points.allFinite(), "accepted points are finite");
  if (points.cols() == 0) return 0;
  // A voxel that keeps the grid small (at most 16 cells per axis).
  const double extent = (points.rowwise().maxCoeff() - points.rowwise().minCoeff()).maxCoeff();
  const double voxel = std::max(extent / 15.0, 1e-3);
  environment::OccupancyGrid grid;
  if (!fuzz::ParsesOrRejects([&] { grid = environment::VoxelizePoints("fuzz", points, voxel); })) {
    return 0;
  }
  // Up to rounding (the block's corners are computed as origin + h * cells).
  const Eigen::AlignedBox3d block = grid.Box();
  const double slack = 1e-9 * (1.0 + points.cwiseAbs().maxCoeff());
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    fuzz::Require(((points.col(i).array() >= block.min().array() - slack) &&
                   (points.col(i).array() <= block.max().array() + slack)).all(),
                  "every point lies in the grid's block");
  }
  const auto boxes = environment::MergeOccupiedCells(grid, true);
  std::vector<char> covered(grid.cells.size(), 0);
  for (const auto& b : boxes) {
    for (int k = b.lo.z(); k < b.hi.z(); ++k) {
      for (int j = b.lo.y(); j < b.hi.y(); ++j) {
        for (int i = b.lo.x(); i < b.hi.x(); ++i) {
          fuzz::Require(grid.At(i, j, k) == environment::Cell::kOccupied, "a box holds only occupied cells");
          covered[static_cast<std::size_t>(grid.Index(i, j, k))] = 1;
        }
      }
    }
  }
  for (std::size_t c = 0; c < grid.cells.size(); ++c) {
    fuzz::Require(covered[c] == (grid.cells[c] == environment::Cell::kOccupied), "exact cover");
  }
  return 0;
}
