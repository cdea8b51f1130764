#pragma once
/** @file
Hand-made worlds of overlapping boxes for the planning tests (no IRIS involved). */

#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/planning/region_graph.h"

namespace clutterfly::planning::testing {

struct BoxWorld {
  std::vector<Eigen::AlignedBox3d> boxes;
  std::vector<geometry::HPolytope> regions;
  RegionGraph graph;
  Eigen::Vector3d start{0, 0, 0};
  Eigen::Vector3d goal{0, 0, 0};
};

/** Boxes overlap when their intersection has a ball of radius > depth inside. */
inline RegionGraph BoxGraph(const std::vector<Eigen::AlignedBox3d>& boxes, double depth = 1e-6) {
  RegionGraph g;
  g.neighbors.resize(boxes.size());
  for (size_t i = 0; i < boxes.size(); ++i) {
    for (size_t j = 0; j < boxes.size(); ++j) {
      if (i == j) continue;
      const Eigen::AlignedBox3d x = boxes[i].intersection(boxes[j]);
      if (x.isEmpty()) continue;
      if ((x.sizes().array() > 2 * depth).all()) g.neighbors[i].push_back(static_cast<int>(j));
    }
  }
  return g;
}

inline BoxWorld MakeBoxWorld(std::vector<Eigen::AlignedBox3d> boxes, const Eigen::Vector3d& start,
                             const Eigen::Vector3d& goal) {
  BoxWorld w;
  w.boxes = std::move(boxes);
  for (const auto& b : w.boxes) w.regions.push_back(geometry::HPolytope::FromBox(b));
  w.graph = BoxGraph(w.boxes);
  w.start = start;
  w.goal = goal;
  return w;
}

/** A planar maze: cells of a rows x cols grid (cell size 1 m, height 1 m), each cell's box grown
by `overlap` on every side, a random subset of cells removed (keeping a path from cell (0, 0)
to cell (rows-1, cols-1)); start and goal at those cells' centres. */
inline BoxWorld RandomMaze(std::mt19937& rng, int rows, int cols, double keep_probability,
                           double overlap = 0.25) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (;;) {
    std::vector<Eigen::AlignedBox3d> boxes;
    std::vector<std::pair<int, int>> cells;
    for (int i = 0; i < rows; ++i) {
      for (int j = 0; j < cols; ++j) {
        const bool corner = (i == 0 && j == 0) || (i == rows - 1 && j == cols - 1);
        if (!corner && U(rng) > keep_probability) continue;
        boxes.emplace_back(Eigen::Vector3d(i - overlap, j - overlap, 0.0),
                           Eigen::Vector3d(i + 1 + overlap, j + 1 + overlap, 1.0));
        cells.emplace_back(i, j);
      }
    }
    BoxWorld w = MakeBoxWorld(boxes, Eigen::Vector3d(0.5, 0.5, 0.5),
                              Eigen::Vector3d(rows - 0.5, cols - 0.5, 0.5));
    const std::vector<int> d = HopDistances(w.graph, {0});
    if (d.back() >= 0) return w;
  }
}

}  // namespace clutterfly::planning::testing
