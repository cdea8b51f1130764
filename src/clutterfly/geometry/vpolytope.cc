#include "clutterfly/geometry/vpolytope.h"

#include <stdexcept>
#include <utility>

#include "clutterfly/geometry/closest_point.h"
#include "clutterfly/geometry/convex_hull.h"
#include "clutterfly/geometry/hpolytope.h"

namespace clutterfly::geometry {

VPolytope::VPolytope(Eigen::Matrix3Xd vertices) : vertices_(std::move(vertices)) {
  if (vertices_.cols() == 0) {
    throw std::invalid_argument("VPolytope: no points; expected at least one");
  }
  if (!vertices_.allFinite()) {
    throw std::invalid_argument("VPolytope: point coordinates must be finite");
  }
}

VPolytope VPolytope::ReduceToHullVertices() const {
  const ConvexHullResult hull = ComputeConvexHull(vertices_);
  Eigen::Matrix3Xd extreme(3, static_cast<Eigen::Index>(hull.vertices.size()));
  for (std::size_t i = 0; i < hull.vertices.size(); ++i) {
    extreme.col(static_cast<Eigen::Index>(i)) = vertices_.col(hull.vertices[i]);
  }
  return VPolytope(std::move(extreme));
}

HPolytope VPolytope::ToHPolytope() const {
  const ConvexHullResult hull = ComputeConvexHull(vertices_);
  Eigen::MatrixX3d A(static_cast<Eigen::Index>(hull.facets.size()), 3);
  Eigen::VectorXd b(static_cast<Eigen::Index>(hull.facets.size()));
  for (std::size_t f = 0; f < hull.facets.size(); ++f) {
    A.row(static_cast<Eigen::Index>(f)) = hull.facets[f].normal.transpose();
    b[static_cast<Eigen::Index>(f)] = hull.facets[f].offset;
  }
  return HPolytope(std::move(A), std::move(b));
}

double VPolytope::Volume() const { return ComputeConvexHull(vertices_).volume; }

Eigen::AlignedBox3d VPolytope::BoundingBox() const {
  if (vertices_.cols() == 0) return Eigen::AlignedBox3d();
  return Eigen::AlignedBox3d(vertices_.rowwise().minCoeff(), vertices_.rowwise().maxCoeff());
}

Eigen::Vector3d VPolytope::Centroid() const {
  if (vertices_.cols() == 0) return Eigen::Vector3d::Zero();
  return vertices_.rowwise().mean();
}

VPolytope::ClosestPoint VPolytope::Closest(const Eigen::Vector3d& x) const {
  const MinimumNormPointResult r = ClosestPointInHull(vertices_, x);
  return {r.point, r.distance};
}

Eigen::Vector3d VPolytope::Support(const Eigen::Vector3d& direction) const {
  Eigen::Index best = 0;
  (vertices_.transpose() * direction).maxCoeff(&best);
  return vertices_.col(best);
}

}  // namespace clutterfly::geometry
