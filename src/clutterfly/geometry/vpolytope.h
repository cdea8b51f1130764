#pragma once
/** @file
Convex polytopes as the convex hull of points in R^3. */

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace clutterfly::geometry {

class HPolytope;

/** conv{v_0, ..., v_{n-1}} in R^3 (metres). The stored points may include interior ones until
ReduceToHullVertices() is called; constructors from files call it. */
class VPolytope {
 public:
  VPolytope() = default;

  /** @throws std::invalid_argument if there is no point or an entry is not finite. */
  explicit VPolytope(Eigen::Matrix3Xd vertices);

  /** Points, one per column. */
  const Eigen::Matrix3Xd& vertices() const { return vertices_; }
  int num_vertices() const { return static_cast<int>(vertices_.cols()); }

  /** Only the extreme points (qhull).
  @throws std::invalid_argument if the points are fewer than 4 or coplanar ("degenerate hull:
  the points span only k dimensions"). */
  VPolytope ReduceToHullVertices() const;

  /** Facets by qhull, rows normalized, no redundant faces.
  @throws std::invalid_argument as ReduceToHullVertices(). */
  HPolytope ToHPolytope() const;

  /** Volume in m^3 (qhull). @throws as ReduceToHullVertices(). */
  double Volume() const;

  Eigen::AlignedBox3d BoundingBox() const;

  /** Mean of the stored points (inside the hull). */
  Eigen::Vector3d Centroid() const;

  /** Point of the hull closest to x (exact: Wolfe's minimum-norm-point algorithm) and its
  distance (metres, 0 if x is inside). */
  struct ClosestPoint {
    Eigen::Vector3d point;
    double distance;
  };
  ClosestPoint Closest(const Eigen::Vector3d& x) const;

  /** Support point: argmax over vertices of direction . v. */
  Eigen::Vector3d Support(const Eigen::Vector3d& direction) const;

 private:
  Eigen::Matrix3Xd vertices_;
};

}  // namespace clutterfly::geometry
