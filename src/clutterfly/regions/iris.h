#pragma once
/** @file
IRIS: grows one convex obstacle-free region around a seed by alternating separating hyperplanes
and maximum-volume inscribed ellipsoids (Deits and Tedrake, "Computing large convex regions of
obstacle-free space through semidefinite programming", WAFR 2014, Algorithm 1).

Units are metres; every point and plane is in the world frame. Obstacles passed here are the
INFLATED obstacles (environment::InflateObstacles()): a region free of them keeps a vehicle
sphere of that radius, centred anywhere in the region, off the true obstacles. */

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/environment/environment.h"
#include "clutterfly/geometry/aabb_tree.h"
#include "clutterfly/geometry/ellipsoid.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/regions/mvie.h"

namespace clutterfly::regions {

/** Options for InflateRegion(). */
struct IrisOptions {
  /** Stop once the ellipsoid volume grows by less than this fraction (iris-distro: 2 %); >= 0. */
  double relative_volume_tolerance{2e-2};
  /** Upper bound on hyperplane/ellipsoid alternations; must be positive. 1 gives the
  single-pass tangent-plane region around the seed (plus its ellipsoid). */
  int max_iterations{100};
  /** If true, the region always contains the seed: an iteration whose hyperplanes would cut the
  seed off is discarded and the previous region returned (status kSeedConstraint). The first
  region always contains the seed (its planes are tangent to balls around it). */
  bool require_seed_inside{true};
  /** Radius (metres, > 0) of the ball at the seed that starts the iteration. A ball's normalized
  frame is the world frame scaled, so the first planes do not depend on it; it is only the
  reference volume before the first ellipsoid and the warm start of the first ellipsoid step. */
  double initial_radius{1e-2};
  /** Remove redundant faces from the final polytope: a face is kept at once if the point of it
  nearest the ellipsoid (in the ellipsoid's metric) satisfies every other face strictly,
  otherwise after one small LP. Tolerance 1e-9 m. */
  bool reduce_faces{true};
  /** Find the obstacles near the region through the ObstacleSet's tree (best-first in the
  ellipsoid's metric, subtrees cut off by the cull box and the planes) instead of a lower bound
  for every obstacle per iteration. The same region either way (the same planes in the same
  order: docs/regions.md); false is the linear scan, kept for comparison. */
  bool spatial_index{true};
  /** Options of the ellipsoid step. The default tolerance, 1e-4 in relative volume (so each
  ellipsoid is within 0.01 % of the maximum), is far below the 2 % that ends the iteration. */
  MvieOptions mvie{.tolerance = 1e-4};
};

/** Why InflateRegion() stopped. */
enum class IrisStatus {
  /** The relative volume gain fell below the tolerance. */
  kConverged,
  /** max_iterations reached. */
  kIterationLimit,
  /** The next iteration would have excluded the seed; the previous region is kept. */
  kSeedConstraint,
  /** The ellipsoid step reported an empty or unbounded polytope (never expected: each polytope
  contains the previous ellipsoid and lies in the bounds); the previous region is kept. */
  kEllipsoidFailure,
};
/** "converged", "iteration limit", "seed constraint", "ellipsoid failure". */
const char* ToString(IrisStatus status);

/** Work counters of one InflateRegion() call (over all iterations), for benchmarks. */
struct IrisStatistics {
  /** Obstacles whose bounding box meets the world bounds (the others never matter). */
  int relevant_obstacles{0};
  /** Separating planes generated. */
  int planes{0};
  /** Exact closest-point computations, and how many of them the vertex shortcut settled. */
  int closest_points{0};
  int vertex_shortcuts{0};
  /** Obstacles set aside because their bounding box misses the cull box (the bounds, or the
  bounding box of the planes found so far: a box face separates them); the tree counts every
  obstacle of a subtree it cuts off. */
  long long box_culled{0};
  /** Interior-point iterations of all ellipsoid steps. */
  int mvie_iterations{0};
  /** Obstacles given a lower bound on their distance (all that meet the bounds, each iteration,
  for the linear scan; those in the tree leaves reached, for the tree). */
  long long obstacles_bounded{0};
  /** Tree nodes taken from the heap (0 for the linear scan). */
  long long nodes_visited{0};
};

/** Result of InflateRegion(). */
struct IrisResult {
  /** The region {x : A x <= b}: bounds faces plus one separating plane per nearby obstacle
  (bounds faces first; redundant faces removed if IrisOptions::reduce_faces). */
  geometry::HPolytope polytope;
  /** The maximum-volume ellipsoid inscribed in `polytope` (from the last ellipsoid step). */
  geometry::Ellipsoid ellipsoid;
  /** Hyperplane/ellipsoid alternations whose region was kept. */
  int iterations{0};
  IrisStatus status{IrisStatus::kConverged};
  /** Ellipsoid volume (m^3) after each kept iteration (non-decreasing: each ellipsoid lies in
  the next polytope). */
  std::vector<double> volumes;
  IrisStatistics statistics;
};

/** Inflated obstacles prepared once for many InflateRegion() calls: vertices packed together,
bounding spheres and boxes precomputed, half-space forms kept for the seed check. Immutable, so
one set may be shared by threads. */
class ObstacleSet {
 public:
  ObstacleSet() = default;
  /** Copies what IRIS needs. An obstacle whose `halfspaces` has no face gets it from its hull
  (qhull).
  @throws std::invalid_argument naming the obstacle if its hull has no vertex or a vertex is not
  finite. */
  explicit ObstacleSet(const std::vector<environment::Obstacle>& obstacles);

  int size() const { return static_cast<int>(names_.size()); }
  const std::string& name(int i) const { return names_.at(i); }
  /** Vertices of obstacle i (columns). */
  Eigen::Ref<const Eigen::Matrix3Xd> vertices(int i) const {
    return vertices_.middleCols(offsets_[i], offsets_[i + 1] - offsets_[i]);
  }
  const Eigen::AlignedBox3d& box(int i) const { return boxes_[i]; }
  const Eigen::Vector3d& center(int i) const { return centers_[i]; }
  /** Radius of the sphere about center(i) holding every vertex (metres). */
  double radius(int i) const { return radii_[i]; }
  const geometry::HPolytope& halfspaces(int i) const { return halfspaces_[i]; }
  /** The lowest index of an obstacle whose (closed) half-space form contains x, or -1 (through
  the tree: the obstacles whose boxes hold x). */
  int ObstacleContaining(const Eigen::Vector3d& x) const;
  /** A lower bound on the distance from p to the nearest obstacle: the minimum over the
  obstacles of max(distance to its bounding sphere, its largest face violation at p); a value
  <= 0 (not necessarily that minimum) when p lies in or on an obstacle. Through the tree, with
  subtrees cut off by their spheres: the cost grows with the obstacles near p. */
  double ClearanceBound(const Eigen::Vector3d& p) const;
  /** How many obstacles' bounding boxes meet `bounds` (through the tree; the last answer is
  kept, since a segmentation asks for the same bounds for every region). Thread-safe. */
  int CountMeeting(const Eigen::AlignedBox3d& bounds) const;
  /** The tree over the obstacles' bounding boxes (item i is obstacle i). */
  const geometry::AabbTree& tree() const { return tree_; }

 private:
  std::vector<std::string> names_;
  Eigen::Matrix3Xd vertices_;
  std::vector<int> offsets_{0};
  std::vector<Eigen::AlignedBox3d> boxes_;
  std::vector<Eigen::Vector3d> centers_;
  std::vector<double> radii_;
  std::vector<geometry::HPolytope> halfspaces_;
  geometry::AabbTree tree_;
  /** Per tree node: radius about its box centre of a sphere holding its obstacles' spheres. */
  std::vector<double> node_radii_;
  struct CountCache {
    std::mutex mutex;
    Eigen::AlignedBox3d bounds;
    int count{-1};
  };
  std::shared_ptr<CountCache> count_cache_{std::make_shared<CountCache>()};
};

/** Grows an obstacle-free polytope around `seed`.

Hyperplane step, in the normalized frame of the current ellipsoid {C u + d} (x~ = C^-1 (x - d),
where it is the unit ball): obstacles are visited nearest first, ordered lazily by a lower bound
on their distance (bounding sphere) refined to the exact distance before an obstacle is used.
For each obstacle not yet set aside, the exact closest point of its hull to the centre (the
nearest vertex when it is optimal, else Wolfe's minimum-norm-point algorithm) gives the normal
of the plane tangent to the scaled ellipsoid there; the plane is placed at the obstacle's
support value along that normal, so every vertex of the obstacle lies on or beyond it exactly
as computed. An obstacle is set aside only when ALL its vertices lie on or beyond one such plane
(never on a touch point), or when its bounding box misses the cull box: the bounds, or with at
least 256 obstacles meeting them, the bounding box of the planes found so far and the bounds,
recomputed at 8, 16, 32, ... planes (a box face then separates it from the region). Ties of the
exact distance go to the lowest obstacle index. The world bounds are
fixed faces. Ellipsoid step: SolveMvie() warm-started from the previous ellipsoid (the seed ball
first), which lies inside the new polytope, so volumes never decrease.
With IrisOptions::spatial_index (the default) the obstacles come from the ObstacleSet's tree,
best first by a lower bound on the normalized distance of each node's box, and a subtree is cut
off when its box misses the cull box or lies beyond one plane: the time per iteration grows with
the obstacles near the region, not with all of them. Without it, each iteration bounds every
obstacle that meets the bounds (linear). Both visit the obstacles in the same exact order (ties
by index) and give the same planes.
@param obstacles the INFLATED obstacles.
@param bounds world box (metres); must be finite with positive size.
@throws std::invalid_argument if the seed is not finite, lies outside `bounds` ("seed (x, y, z)
lies outside the world bounds ..."), or lies inside or on the boundary of an obstacle ("... lies
inside inflated obstacle 'NAME'", or "... touches inflated obstacle 'NAME'" when only the hull
shows it); if the bounds are not finite or empty; or if an option is out of range (naming it).
std::logic_error only on a broken internal invariant (never expected). */
[[nodiscard]] IrisResult InflateRegion(const ObstacleSet& obstacles,
                                       const Eigen::AlignedBox3d& bounds,
                                       const Eigen::Vector3d& seed,
                                       const IrisOptions& options = {});

/** As above, preparing the ObstacleSet on the fly (use the ObstacleSet overload to grow many
regions among the same obstacles). */
[[nodiscard]] IrisResult InflateRegion(const std::vector<environment::Obstacle>& obstacles,
                                       const Eigen::AlignedBox3d& bounds,
                                       const Eigen::Vector3d& seed,
                                       const IrisOptions& options = {});

/** One pass of tangent planes around the seed (no ellipsoid iterations), redundant faces
removed: the baseline that shows what the IRIS iterations buy. `initial_radius` (> 0) is kept
for compatibility: a ball's planes do not depend on it. Same errors as InflateRegion(). */
[[nodiscard]] geometry::HPolytope SinglePassRegion(
    const std::vector<environment::Obstacle>& obstacles, const Eigen::AlignedBox3d& bounds,
    const Eigen::Vector3d& seed, double initial_radius = 1e-2);

}  // namespace clutterfly::regions
