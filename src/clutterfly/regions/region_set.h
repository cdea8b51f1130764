#pragma once
/** @file
A set of convex obstacle-free regions and their intersection graph: what IRIS produces and what
the planner consumes. */

#include <string>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/geometry/ellipsoid.h"
#include "clutterfly/geometry/hpolytope.h"

namespace clutterfly::regions {

/** One obstacle-free convex region. */
struct Region {
  /** The region {x : A x <= b} (metres), bounds faces included, no redundant faces. */
  geometry::HPolytope polytope;
  /** The maximum-volume ellipsoid inscribed in `polytope` found by the last IRIS iteration. */
  geometry::Ellipsoid ellipsoid;
  /** Where IRIS started (metres). */
  Eigen::Vector3d seed{0, 0, 0};
  /** How the seed was chosen: "start", "goal", "waypoint", "user", "auto". */
  std::string seed_kind{"auto"};
};

/** Two regions that overlap, with a point inside both (metres) and the depth of the overlap (the
Chebyshev radius of the intersection, metres, > 0). */
struct RegionOverlap {
  int a{0};
  int b{0};
  Eigen::Vector3d point{0, 0, 0};
  double depth{0.0};
};

/** Regions plus their intersection graph. */
class RegionSet {
 public:
  RegionSet() = default;

  /** Builds the set and computes the intersection graph: regions i < j overlap when their
  intersection contains a ball of radius > `min_overlap_depth` (metres). */
  explicit RegionSet(std::vector<Region> regions, double min_overlap_depth = 1e-6);

  int size() const { return static_cast<int>(regions_.size()); }
  const std::vector<Region>& regions() const { return regions_; }
  const Region& region(int i) const { return regions_.at(i); }
  /** Every overlapping pair (a < b), sorted by (a, b). */
  const std::vector<RegionOverlap>& overlaps() const { return overlaps_; }
  /** Indices of the regions that overlap region i, ascending. */
  const std::vector<int>& neighbors(int i) const { return neighbors_.at(i); }
  bool Overlap(int i, int j) const;
  /** Indices of the regions that contain x (tolerance in metres), ascending. */
  std::vector<int> RegionsContaining(const Eigen::Vector3d& x, double tol = 0.0) const;
  /** The overlap depth (metres) the graph was built with. */
  double min_overlap_depth() const { return min_overlap_depth_; }

 private:
  std::vector<Region> regions_;
  double min_overlap_depth_{1e-6};
  std::vector<RegionOverlap> overlaps_;
  std::vector<std::vector<int>> neighbors_;
};

}  // namespace clutterfly::regions
