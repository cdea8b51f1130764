#pragma once
/** @file
Convex hulls of point sets in R^3 through qhull (libqhull_r, the reentrant C interface; qhull's
output is routed to /dev/null, its errors become exceptions). Coplanar facets are merged, so a
cube has 6 facets, not 12 triangles. */

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace clutterfly::geometry {

/** One facet of a hull: {x : normal.x <= offset} supports the hull along it. */
struct HullFacet {
  /** Outward unit normal. */
  Eigen::Vector3d normal{0, 0, 1};
  /** Signed distance of the facet plane from the origin (metres). */
  double offset{0.0};
  /** Column indices (into the input points) of the facet's vertices, ordered counter-clockwise
  seen from outside (so a fan from the first vertex triangulates the facet, outward facing). */
  std::vector<int> vertices;
};

/** The hull of a point set. */
struct ConvexHullResult {
  /** Column indices of the extreme points, ascending. */
  std::vector<int> vertices;
  std::vector<HullFacet> facets;
  /** Volume (m^3) and surface area (m^2) computed from the ordered facets. */
  double volume{0.0};
  double area{0.0};
};

/** Dimension (0 to 3) of the affine hull of the points, judged with distances relative to the
diameter of their bounding box: a point farther than relative_tolerance * diameter from the
affine hull of the others counts. Returns -1 with no points. */
[[nodiscard]] int AffineDimension(const Eigen::Ref<const Eigen::Matrix3Xd>& points,
                                  double relative_tolerance = 1e-9);

/** Convex hull by qhull (default merging of coplanar facets).
@throws std::invalid_argument if an entry is not finite, or if the points span fewer than 3
dimensions ("degenerate hull: the points span only k dimensions", fewer than 4 points included),
or if qhull reports an error ("qhull failed: ..."). */
[[nodiscard]] ConvexHullResult ComputeConvexHull(const Eigen::Ref<const Eigen::Matrix3Xd>& points);

/** The facet planes of the hull only: the same qhull run as ComputeConvexHull() (same checks, same
planes in the same order, bit for bit), without the vertex lists, the facet ordering (an atan2 per
facet vertex) and the area and volume. For callers that need only the planes, as
HPolytope::ToVPolytope() (each plane of the dual hull is a vertex of the primal polytope).
@throws as ComputeConvexHull(). */
[[nodiscard]] std::vector<HullFacet> ComputeHullPlanes(
    const Eigen::Ref<const Eigen::Matrix3Xd>& points);

/** The extreme points and the facet planes: ComputeConvexHull()'s `vertices` and its facets'
normals and offsets (bit for bit, same order), with each facet's vertex list left empty and the
volume and area 0 (no ordering, no atan2). For callers that build both forms of a polytope, as
environment::MakeObstacle(). @throws as ComputeConvexHull(). */
[[nodiscard]] ConvexHullResult ComputeHullVerticesAndPlanes(
    const Eigen::Ref<const Eigen::Matrix3Xd>& points);

}  // namespace clutterfly::geometry
