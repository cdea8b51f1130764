#include "clutterfly/environment/environment.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "clutterfly/environment/inflation.h"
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
    Obstacle obstacle;
    obstacle.hull = geometry::VPolytope(points).ReduceToHullVertices();
    obstacle.halfspaces = obstacle.hull.ToHPolytope();
    obstacle.name = std::move(name);
    return obstacle;
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("obstacle '" + name + "': " + e.what());
  }
}

Obstacle InflateObstacle(const Obstacle& obstacle, double radius) {
  if (!(radius >= 0.0) || !std::isfinite(radius)) {
    throw std::invalid_argument("InflateObstacles: radius is " + FormatNumber(radius) +
                                "; expected a finite value >= 0");
  }
  Obstacle inflated;
  inflated.name = obstacle.name;
  inflated.halfspaces = obstacle.halfspaces.Inflated(radius);
  inflated.hull = radius == 0.0 ? obstacle.hull : inflated.halfspaces.ToVPolytope();
  return inflated;
}

std::vector<Obstacle> InflateObstacles(const std::vector<Obstacle>& obstacles, double radius) {
  std::vector<Obstacle> inflated;
  inflated.reserve(obstacles.size());
  if (!(radius >= 0.0) || !std::isfinite(radius)) {
    throw std::invalid_argument("InflateObstacles: radius is " + FormatNumber(radius) +
                                "; expected a finite value >= 0");
  }
  for (const Obstacle& obstacle : obstacles) inflated.push_back(InflateObstacle(obstacle, radius));
  return inflated;
}

}  // namespace clutterfly::environment
