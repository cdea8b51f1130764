#pragma once
/** @file
Occupancy grids and their exact cover by axis-aligned boxes: how point clouds (point_cloud.h)
and OctoMap maps (octomap_map.h) become obstacles.

A grid is a dense block of cubic voxels of one edge length, each free, occupied or unknown.
MergeOccupiedCells() covers the occupied voxels (and the unknown ones, when they count as
occupied) with axis-aligned boxes of whole voxels, greedily: the cells are visited in x-fastest
order; at the first target cell not yet covered a box starts, grows along +x over target cells
(covered ones included), then along +y while the whole x-run of the next row is target, then
along +z while the whole x-y rectangle of the next layer is target. Boxes may overlap (growing
over covered cells makes fewer, larger boxes: a cross is 2 boxes, not 3). The cover is exact by
construction: a box holds only target cells, and every target cell is either a box's first
cell or was covered before the scan reached it.

Boxes become obstacles without qhull (8 corners and 6 faces are known), so 10^6 boxes load in
about a second. */

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/environment/environment.h"
#include "clutterfly/environment/load_options.h"

namespace clutterfly::environment {

/** State of one voxel. */
enum class Cell : std::uint8_t { kFree = 0, kOccupied = 1, kUnknown = 2 };

/** Largest number of cells a grid may have (about 0.5 GB of cells; the merge needs as much
again). */
inline constexpr std::int64_t kMaxGridCells = std::int64_t{1} << 29;

/** A dense block of cubic voxels: cell (i, j, k) is the box origin + voxel_size * [i, i+1] x
[j, j+1] x [k, k+1] (metres), stored at i + size.x * (j + size.y * k). */
struct OccupancyGrid {
  double voxel_size{0.1};
  Eigen::Vector3d origin{Eigen::Vector3d::Zero()};
  Eigen::Vector3i size{Eigen::Vector3i::Zero()};
  std::vector<Cell> cells;

  std::int64_t Index(int i, int j, int k) const {
    return i + static_cast<std::int64_t>(size.x()) * (j + static_cast<std::int64_t>(size.y()) * k);
  }
  Cell At(int i, int j, int k) const { return cells[static_cast<std::size_t>(Index(i, j, k))]; }
  /** The whole block in metres. */
  Eigen::AlignedBox3d Box() const {
    return Eigen::AlignedBox3d(origin, origin + voxel_size * size.cast<double>());
  }
};

/** A grid of `size` cells, all `fill`.
@throws std::invalid_argument naming `what` if a size entry is < 1 or the grid would exceed
kMaxGridCells ("... cells at VOXEL m; more than ...: crop the map, or for a point cloud use a larger --voxel"). */
[[nodiscard]] OccupancyGrid MakeGrid(const std::string& what, double voxel_size,
                                     const Eigen::Vector3d& origin, const Eigen::Vector3i& size,
                                     Cell fill);

/** Cells [lo, hi) (half-open, in cell indices). */
struct CellBox {
  Eigen::Vector3i lo;
  Eigen::Vector3i hi;
};

/** Boxes covering exactly the occupied cells, and the unknown ones too when
`unknown_is_occupied` (see the file comment for the greedy order). Deterministic. */
[[nodiscard]] std::vector<CellBox> MergeOccupiedCells(const OccupancyGrid& grid,
                                                      bool unknown_is_occupied);

/** Counts of a grid's cells by state. */
struct CellCounts {
  std::int64_t free{0};
  std::int64_t occupied{0};
  std::int64_t unknown{0};
};
[[nodiscard]] CellCounts CountCells(const OccupancyGrid& grid);

/** The axis-aligned box [lo, hi] (lo < hi entrywise, finite) as an obstacle: 8 corners and the
6 faces of HPolytope::FromBox(), no qhull. */
[[nodiscard]] Obstacle MakeAxisAlignedBox(std::string name, const Eigen::Vector3d& lo,
                                          const Eigen::Vector3d& hi);

/** The environment of an occupancy grid: one obstacle "box_<k>" per merged box
(MergeOccupiedCells() with unknown cells occupied iff options.unknown is kOccupied), bounds =
the grid's block, start/goal/radius defaults as FillMissionDefaults(); `name` becomes the
environment's name and `options` its load_options. */
[[nodiscard]] Environment OccupancyEnvironment(const std::string& name, const OccupancyGrid& grid,
                                               const LoadOptions& options);

}  // namespace clutterfly::environment
