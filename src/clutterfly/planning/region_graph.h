#pragma once
/** @file
Graph algorithms on the region intersection graph that the planner needs before any
optimization: which regions contain the start, goal and waypoints, connectivity (to report an
unreachable goal as infeasible rather than as a time-out), the number of pieces, and the
time-expanded pruning of the regions each piece may use. */

#include <string>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/geometry/hpolytope.h"

namespace clutterfly::planning {

/** Undirected graph on regions: neighbors[i] lists the regions that overlap region i (sorted,
without i itself). */
struct RegionGraph {
  std::vector<std::vector<int>> neighbors;
  int size() const { return static_cast<int>(neighbors.size()); }
  /** True if i == j or i and j overlap. */
  bool Adjacent(int i, int j) const;
};

/** Regions whose polytope contains x with at least `margin` metres to every face (rows of
HPolytope are unit normals, so this is A x <= b - margin), ascending. */
std::vector<int> RegionsContainingPoint(const std::vector<geometry::HPolytope>& regions,
                                        const Eigen::Vector3d& x, double margin);

/** Breadth-first hop counts from any of `sources` (-1 where unreachable). */
std::vector<int> HopDistances(const RegionGraph& graph, const std::vector<int>& sources);

/** Connected-component label of every region (labels 0, 1, ... in order of first region). */
std::vector<int> ConnectedComponents(const RegionGraph& graph);

/** Time-expanded pruning: candidates[j] lists the regions piece j may use; the result keeps a
region for piece j only if some chain r_0, ..., r_{N-1} with r_k in candidates[k] and
consecutive regions equal or adjacent passes through it. An empty entry means no such chain. */
std::vector<std::vector<int>> PruneCandidates(const RegionGraph& graph,
                                              std::vector<std::vector<int>> candidates);

/** Why a problem has no chain of regions at all. */
enum class Disconnection {
  kNone,
  kStartOutsideRegions,     ///< the start is in no region (with the margin)
  kGoalOutsideRegions,      ///< the goal is in no region
  kWaypointOutsideRegions,  ///< a waypoint is in no region (`waypoint` says which)
  kDisconnected,            ///< two consecutive mission points lie in different components
  kTooFewPieces,            ///< connected, but not within the given number of pieces
};
std::string ToString(Disconnection d);

/** Diagnosis and layout of the pieces along the mission start -> waypoints -> goal. */
struct PieceLayout {
  Disconnection disconnection{Disconnection::kNone};
  /** For kWaypointOutsideRegions: the waypoint index. For kDisconnected: the leg index (leg 0
  runs from the start to waypoint 0, or to the goal without waypoints). -1 otherwise. */
  int index{-1};
  /** Human-readable reason (empty if connected). */
  std::string message;
  /** Regions containing each mission point (start, waypoints..., goal). */
  std::vector<std::vector<int>> point_regions;
  /** Fewest pieces each leg needs (hops + 1). */
  std::vector<int> leg_min_pieces;
  /** Pieces per leg as laid out, and the breakpoint of each waypoint. */
  std::vector<int> leg_pieces;
  std::vector<int> waypoint_breakpoints;
  int num_pieces{0};
  /** Regions each piece may use after time-expanded pruning. */
  std::vector<std::vector<int>> candidates;
};

/** Lays out the pieces. `num_pieces` > 0 fixes the total (the pieces are shared among the legs
in proportion to their minimum counts, each leg getting at least its minimum); 0 chooses
leg_min + extra_pieces_per_leg pieces for every leg.
@throws std::invalid_argument if extra_pieces_per_leg < 0 or num_pieces < 0. */
PieceLayout LayOutPieces(const std::vector<geometry::HPolytope>& regions, const RegionGraph& graph,
                         const Eigen::Vector3d& start, const std::vector<Eigen::Vector3d>& waypoints,
                         const Eigen::Vector3d& goal, double margin, int num_pieces,
                         int extra_pieces_per_leg);

}  // namespace clutterfly::planning
