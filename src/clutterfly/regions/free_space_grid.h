#pragma once
/** @file
Two voxel grids over the world bounds that answer, with proof, whether the free space around
INFLATED obstacles (environment::InflateObstacles()) joins two points: the segmentation's last
resort when its roadmap finds no path, and its proof that a route cannot be connected.

The bounds are cut into nx x ny x nz closed boxes (cells) of equal size, at most `max_cells` of
them, as cubic as the bounds allow. Per cell, tested against the obstacles whose bounding boxes
meet it (each obstacle meeting the bounds, found through the ObstacleSet's tree, marks the cells its
box meets, so the cost is linear in the obstacles in the bounds and the cells near them):
- surely free: for every obstacle some face has all 8 corners of the cell strictly outside it,
  so the closed cell and the obstacle are disjoint. The segment between the centres of two
  surely-free cells that share a face, an edge or a corner lies in their union, so a path of
  26-neighbour steps between surely-free cells is free.
- possibly free: no obstacle holds all 8 corners (so none holds the cell: obstacles are
  convex). Every free point lies in a possibly-free cell, and a free path passes from cell to
  cell through shared faces, edges or corners; so if no chain of 26-neighbour possibly-free cells
  joins the cells of two points, no free path joins the points.
Both are exact tests of the inflated polytopes' half-spaces (HPolytope rows, closed), with no
tolerance: a point on an obstacle's boundary counts as inside it, as everywhere in the planner.

Path(): A* over surely-free cells, step cost its length times 1 + kClearanceWeight (1 - c / 4)
for a clearance of c < 4 cells (multi-source breadth-first distance to the nearest cell that is
not surely free), so the path keeps off obstacles where that costs little; the end points join
the nearest surely-free cells (by cell distance) whose centres a caller-checked free segment
reaches. */

#include <functional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/regions/iris.h"

namespace clutterfly::regions {

class FreeSpaceGrid {
 public:
  /** Builds both grids. @throws std::invalid_argument if the bounds are empty or not finite or
  max_cells < 8. */
  FreeSpaceGrid(const ObstacleSet& obstacles, const Eigen::AlignedBox3d& bounds,
                int max_cells = 2000000);

  Eigen::Vector3i dims() const { return dims_; }
  /** Edge lengths of a cell (metres). */
  Eigen::Vector3d cell_size() const { return size_; }
  int num_surely_free() const;
  int num_possibly_free() const;

  /** A free polyline from p to q (p, cell centres, q), or empty if the surely-free cells do not
  join them. `segment_free(a, b)` must say whether the segment a-b misses every obstacle; it is
  asked only for the links of p and q to nearby cell centres (at most 3 cells away). */
  std::vector<Eigen::Vector3d> Path(
      const Eigen::Vector3d& p, const Eigen::Vector3d& q,
      const std::function<bool(const Eigen::Vector3d&, const Eigen::Vector3d&)>& segment_free) const;

  /** True only if no free path (vehicle centre inside the bounds, outside every obstacle) joins
  p and q: their cells are in different 26-connected components of the possibly-free cells (or
  one of them is not possibly free, or outside the bounds). False means "not proven", not "a
  path exists". */
  bool ProvablyDisconnected(const Eigen::Vector3d& p, const Eigen::Vector3d& q) const;

 private:
  int Index(int i, int j, int k) const { return (k * dims_.y() + j) * dims_.x() + i; }
  Eigen::Vector3i CellOf(const Eigen::Vector3d& x) const;
  Eigen::Vector3d Center(int index) const;

  Eigen::AlignedBox3d bounds_;
  Eigen::Vector3i dims_;
  Eigen::Vector3d size_;
  std::vector<char> surely_free_;
  std::vector<char> possibly_free_;
  /** Component label of every possibly-free cell (26-connectivity), -1 for the others. */
  std::vector<int> component_;
  /** Breadth-first cell distance of every surely-free cell to the nearest other cell. */
  std::vector<int> clearance_;
};

}  // namespace clutterfly::regions
