#pragma once
/** @file
Approximate convex decomposition of closed triangle meshes that stays conservative: the convex
hulls of the returned pieces cover the mesh's surface and the solid it bounds, exactly (up to
floating-point rounding of the clip points, ~1e-15 relative), whatever the tolerance.

Algorithm (hierarchical splitting by planes):
 1. A part is a list of convex polygons (initially the mesh's triangles) and the cell it lives
    in (the half-spaces of the cuts that made it). Its piece is the hull of its polygons'
    vertices plus the cell's vertices that lie inside the solid (generalized winding number).
    The surface in the cell is covered because every polygon is in the hull; the solid in the
    cell is covered because its boundary is that surface plus caps on the cut planes, and each
    cap is the convex hull of its boundary, which consists of clipped polygon edges and of
    segments of the cell's edges whose ends are clip points or cell vertices inside the solid.
 2. The part's concavity is estimated as the largest distance from a point of its hull to the
    solid (0 inside the solid, else the distance to the surface), over samples on the hull's
    facets (about max_samples) and on a lattice inside it, spaced s = max(tolerance / 2,
    (bounding-box volume / max_samples)^(1/3)); distances and inside tests (ray parity) go
    through a bounding-volume hierarchy of the triangles. A part whose estimate is at most the
    tolerance, or whose bounding box is smaller than it, is final.
 3. Otherwise the part is clipped by the best of a set of candidate planes (the three axes and
    up to three dominant face normals of the part, each at up to 16 vertex positions and the
    middle): the plane that minimizes the sum of the two sides' hull volumes; among planes
    within 1 % of the best, the one that holds the largest area of the part's faces (cuts along
    the inner faces of a hollow shell, where no single cut reduces the volume), then the most
    balanced. Faces lying in the cut plane go to the side the solid is on (by the face's
    outward normal).
 4. Largest hull first, until every part is final or `max_pieces` pieces exist (then the
    remaining parts keep their hulls: still covering, only coarser; reported in the result).

The tolerance bounds how far the pieces reach beyond the solid as far as the samples see it: an
estimate, not a proof (a sliver of excess thinner than the sample spacing can pass unseen); the
covering is the proof. The winding number needs a closed surface: check CountOpenEdges() first. */

#include <vector>

#include <Eigen/Core>

namespace clutterfly::geometry {

/** Triangles over shared vertices (metres). */
struct TriangleMesh {
  Eigen::Matrix3Xd vertices;
  /** Vertex indices (columns of `vertices`), counter-clockwise seen from outside for an
  outward-oriented mesh. */
  std::vector<Eigen::Vector3i> triangles;
};

/** Number of edges (unordered vertex pairs) used by an odd number of triangles: 0 for a closed
surface. */
[[nodiscard]] int CountOpenEdges(const TriangleMesh& mesh);

/** The connected components of the mesh (triangles connected through shared vertices), each
with its own vertices, in the order of their first triangle (its index into mesh.triangles in
`first_triangle` if given). Triangles with repeated vertex indices are dropped. */
[[nodiscard]] std::vector<TriangleMesh> ConnectedComponents(
    const TriangleMesh& mesh, std::vector<int>* first_triangle = nullptr);

/** Groups closed surface components (ConnectedComponents()) into solids: a component inside an
odd number of others is a cavity of the innermost one containing it (the wall of a hollow room
is an outer and an inner surface that share no vertex); the rest each start a solid. Returns the
component indices of each solid, its outer surface first. Containment is judged by the winding
numbers of up to 16 of the component's vertices, by majority (vertices on the other surface, as
where a table touches the floor, abstain). */
[[nodiscard]] std::vector<std::vector<int>> GroupIntoSolids(
    const std::vector<TriangleMesh>& components);

/** The union of the meshes' triangles over their concatenated vertices. */
[[nodiscard]] TriangleMesh MergeMeshes(const std::vector<const TriangleMesh*>& meshes);

/** Signed volume enclosed (m^3; positive for an outward-oriented closed mesh). */
[[nodiscard]] double SignedVolume(const TriangleMesh& mesh);

/** Generalized winding number of a closed mesh at x: the sum of the triangles' signed solid
angles over 4 pi (Van Oosterom and Strackee's formula): +-1 inside (the sign of the
orientation), 0 outside, fractional on the surface. */
[[nodiscard]] double WindingNumber(const TriangleMesh& mesh, const Eigen::Vector3d& x);

/** Closest point of the triangle (a, b, c) to x (Ericson's region test). */
[[nodiscard]] Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& a,
                                                     const Eigen::Vector3d& b,
                                                     const Eigen::Vector3d& c,
                                                     const Eigen::Vector3d& x);

/** Distance from x to the mesh's surface (metres; brute force over the triangles). */
[[nodiscard]] double DistanceToSurface(const TriangleMesh& mesh, const Eigen::Vector3d& x);

struct ConvexDecompositionOptions {
  /** Largest estimated distance (metres, > 0) from a piece to the solid. */
  double tolerance{0.02};
  /** Most pieces per mesh (>= 1). */
  int max_pieces{64};
  /** Most lattice samples per concavity estimate (>= 64). */
  int max_samples{4096};
};

struct ConvexDecomposition {
  /** Each piece: its hull's extreme points (one per column, at least 4, not coplanar). */
  std::vector<Eigen::Matrix3Xd> pieces;
  /** The largest concavity estimate of the final pieces (metres); above the tolerance only when
  `capped`. */
  double max_excess{0.0};
  /** True if max_pieces stopped the splitting before every piece was within the tolerance. */
  bool capped{false};
  /** Parts whose concavity was estimated (a measure of the work). */
  int parts_evaluated{0};
};

/** Convex pieces that cover the closed mesh (surface and solid), as the file comment says.
@throws std::invalid_argument if an option is out of range, the mesh has no triangle, a vertex is
not finite, or the mesh spans fewer than three dimensions ("degenerate: ..."). */
[[nodiscard]] ConvexDecomposition DecomposeConvex(const TriangleMesh& closed_mesh,
                                                  const ConvexDecompositionOptions& options = {});

}  // namespace clutterfly::geometry
