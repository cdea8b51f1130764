#include "clutterfly/environment/occupancy.h"

#include <sstream>
#include <stdexcept>
#include <utility>

#include "clutterfly/environment/loaders.h"

namespace clutterfly::environment {

OccupancyGrid MakeGrid(const std::string& what, double voxel_size, const Eigen::Vector3d& origin,
                       const Eigen::Vector3i& size, Cell fill) {
  if (size.minCoeff() < 1) {
    throw std::invalid_argument(what + ": an empty grid (no cell)");
  }
  const std::int64_t cells = static_cast<std::int64_t>(size.x()) * size.y() * size.z();
  if (cells > kMaxGridCells) {
    std::ostringstream message;
    message << what << ": the map's block is " << size.x() << " x " << size.y() << " x "
            << size.z() << " = " << cells << " cells at " << voxel_size << " m; more than "
            << kMaxGridCells << ": crop the map, or for a point cloud use a larger --voxel";
    throw std::invalid_argument(message.str());
  }
  OccupancyGrid grid;
  grid.voxel_size = voxel_size;
  grid.origin = origin;
  grid.size = size;
  grid.cells.assign(static_cast<std::size_t>(cells), fill);
  return grid;
}

std::vector<CellBox> MergeOccupiedCells(const OccupancyGrid& grid, bool unknown_is_occupied) {
  const int nx = grid.size.x();
  const int ny = grid.size.y();
  const int nz = grid.size.z();
  // Per cell: bit 0 target (to be covered), bit 1 covered.
  std::vector<std::uint8_t> state(grid.cells.size());
  for (std::size_t c = 0; c < grid.cells.size(); ++c) {
    const Cell cell = grid.cells[c];
    state[c] = (cell == Cell::kOccupied || (unknown_is_occupied && cell == Cell::kUnknown)) ? 1 : 0;
  }
  const std::int64_t sy = nx;
  const std::int64_t sz = static_cast<std::int64_t>(nx) * ny;
  auto target = [&](std::int64_t c) { return (state[static_cast<std::size_t>(c)] & 1) != 0; };
  std::vector<CellBox> boxes;
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const std::int64_t start = i + sy * j + sz * k;
        if (state[static_cast<std::size_t>(start)] != 1) continue;  // not target, or covered
        int i1 = i + 1;
        while (i1 < nx && target(start + (i1 - i))) ++i1;
        int j1 = j + 1;
        while (j1 < ny) {
          const std::int64_t row = i + sy * j1 + sz * k;
          bool all = true;
          for (int a = 0; a < i1 - i && all; ++a) all = target(row + a);
          if (!all) break;
          ++j1;
        }
        int k1 = k + 1;
        while (k1 < nz) {
          bool all = true;
          for (int b = j; b < j1 && all; ++b) {
            const std::int64_t row = i + sy * b + sz * k1;
            for (int a = 0; a < i1 - i && all; ++a) all = target(row + a);
          }
          if (!all) break;
          ++k1;
        }
        for (int c = k; c < k1; ++c) {
          for (int b = j; b < j1; ++b) {
            const std::int64_t row = i + sy * b + sz * c;
            for (int a = 0; a < i1 - i; ++a) state[static_cast<std::size_t>(row + a)] |= 2;
          }
        }
        boxes.push_back(CellBox{Eigen::Vector3i(i, j, k), Eigen::Vector3i(i1, j1, k1)});
      }
    }
  }
  return boxes;
}

CellCounts CountCells(const OccupancyGrid& grid) {
  CellCounts counts;
  for (const Cell c : grid.cells) {
    if (c == Cell::kFree) ++counts.free;
    else if (c == Cell::kOccupied) ++counts.occupied;
    else ++counts.unknown;
  }
  return counts;
}

Obstacle MakeAxisAlignedBox(std::string name, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Eigen::Matrix3Xd corners(3, 8);
  for (int c = 0; c < 8; ++c) {
    corners.col(c) << ((c & 1) ? hi.x() : lo.x()), ((c & 2) ? hi.y() : lo.y()),
        ((c & 4) ? hi.z() : lo.z());
  }
  Obstacle obstacle;
  obstacle.name = std::move(name);
  obstacle.halfspaces = geometry::HPolytope::FromBox(Eigen::AlignedBox3d(lo, hi));
  obstacle.hull = geometry::VPolytope(std::move(corners));
  return obstacle;
}

Environment OccupancyEnvironment(const std::string& name, const OccupancyGrid& grid,
                                 const LoadOptions& options) {
  Environment env;
  env.name = name;
  env.load_options = options;
  const std::vector<CellBox> boxes =
      MergeOccupiedCells(grid, options.unknown == UnknownSpace::kOccupied);
  env.obstacles.reserve(boxes.size());
  const double h = grid.voxel_size;
  for (std::size_t b = 0; b < boxes.size(); ++b) {
    const Eigen::Vector3d lo = grid.origin + h * boxes[b].lo.cast<double>();
    const Eigen::Vector3d hi = grid.origin + h * boxes[b].hi.cast<double>();
    env.obstacles.push_back(MakeAxisAlignedBox("box_" + std::to_string(b), lo, hi));
  }
  env.bounds = grid.Box();
  FillMissionDefaults(&env, /*has_bounds=*/true, false, false, false);
  return env;
}

}  // namespace clutterfly::environment
