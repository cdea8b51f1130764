#include "clutterfly/environment/mesh_obstacles.h"

#include <stdexcept>

#include "clutterfly/environment/primitives.h"

namespace clutterfly::environment {

std::vector<Obstacle> LoadMeshObstacles(const std::string& name, const std::string& path,
                                        const Eigen::Isometry3d& pose,
                                        const Eigen::Vector3d& scale, const LoadOptions& options) {
  if (!scale.allFinite() || !(scale.array() > 0.0).all()) {
    throw std::invalid_argument("obstacle '" + name + "': mesh scale entries must be > 0");
  }
  Eigen::Matrix3Xd points;
  try {
    points = ReadStlVertices(path);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("obstacle '" + name + "': " + e.what());
  }
  for (Eigen::Index j = 0; j < points.cols(); ++j) {
    points.col(j) = pose * (options.mesh_scale * points.col(j)).cwiseProduct(scale);
  }
  try {
    return {MakeObstacle(name, points)};
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(e.what()) + " (mesh " + path + ")");
  }
}

}  // namespace clutterfly::environment
