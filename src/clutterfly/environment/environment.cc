#include "clutterfly/environment/environment.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "clutterfly/environment/inflation.h"
#include "clutterfly/geometry/convex_hull.h"
#include "clutterfly/environment/text.h"

namespace clutterfly::environment {

Obstacle MakeObstacle(std::string name, const Eigen::Matrix3Xd& points) {
  if (points.cols() == 0) {
    throw std::invalid_argument("obstacle '" + name + "': no points; expected at least 4");
  }
  if (!points.allFinite()) {
    throw std::invalid_argument("obstacle '" + name + "': point coordinates must be finite");
  }
  try {
    // One qhull run gives both forms (extreme points and facets; no facet ordering needed).
    const geometry::ConvexHullResult hull = geometry::ComputeHullVerticesAndPlanes(points);
    Eigen::Matrix3Xd extreme(3, static_cast<Eigen::Index>(hull.vertices.size()));
    for (std::size_t i = 0; i < hull.vertices.size(); ++i) {
      extreme.col(static_cast<Eigen::Index>(i)) = points.col(hull.vertices[i]);
    }
    Eigen::MatrixX3d A(static_cast<Eigen::Index>(hull.facets.size()), 3);
    Eigen::VectorXd b(static_cast<Eigen::Index>(hull.facets.size()));
    for (std::size_t f = 0; f < hull.facets.size(); ++f) {
      A.row(static_cast<Eigen::Index>(f)) = hull.facets[f].normal.transpose();
      // + 0.0: a zero offset is +0 whichever sign qhull's arithmetic left on it.
      b[static_cast<Eigen::Index>(f)] = hull.facets[f].offset + 0.0;
    }
    Obstacle obstacle;
    obstacle.hull = geometry::VPolytope(std::move(extreme));
    obstacle.halfspaces = geometry::HPolytope(std::move(A), std::move(b));
    obstacle.name = std::move(name);
    return obstacle;
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("obstacle '" + name + "': " + e.what());
  }
}

}  // namespace clutterfly::environment
