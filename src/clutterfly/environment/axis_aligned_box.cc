#include "clutterfly/environment/axis_aligned_box.h"

#include <cmath>
#include <limits>

namespace clutterfly::environment {

using Eigen::Vector3d;

std::optional<Eigen::AlignedBox3d> AxisAlignedBoxOf(const Obstacle& obstacle) {
  const geometry::HPolytope& H = obstacle.halfspaces;
  if (H.num_faces() != 6 || obstacle.hull.num_vertices() != 8) return std::nullopt;
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  Vector3d lo = Vector3d::Constant(kNaN), hi = Vector3d::Constant(kNaN);
  for (int k = 0; k < 6; ++k) {
    const Vector3d a = H.A().row(k).transpose();
    int axis = -1;
    for (int i = 0; i < 3; ++i) {
      if (std::abs(std::abs(a[i]) - 1.0) <= 1e-12) axis = i;
    }
    if (axis < 0) return std::nullopt;
    for (int i = 0; i < 3; ++i) {
      if (i != axis && std::abs(a[i]) > 1e-12) return std::nullopt;
    }
    double& bound = a[axis] > 0 ? hi[axis] : lo[axis];
    if (!std::isnan(bound)) return std::nullopt;  // two faces on one side
    bound = a[axis] > 0 ? H.b()[k] : -H.b()[k];
  }
  if (!lo.allFinite() || !hi.allFinite() || !(lo.array() < hi.array()).all()) return std::nullopt;
  // The box returned contains the hull whatever the 1e-12 above allowed: its corners are the
  // hull's extremes, so the inflation of this box contains the obstacle's.
  const Eigen::Matrix3Xd& V = obstacle.hull.vertices();
  lo = lo.cwiseMin(V.rowwise().minCoeff());
  hi = hi.cwiseMax(V.rowwise().maxCoeff());
  return Eigen::AlignedBox3d(lo, hi);
}

}  // namespace clutterfly::environment
