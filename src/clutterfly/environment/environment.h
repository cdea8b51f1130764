#pragma once
/** @file
The environment a plan is made in: named convex obstacles, world bounds, the vehicle radius and
the mission (start, goal, waypoints). Units are metres and radians; world z points up. */

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/geometry/vpolytope.h"
#include "clutterfly/environment/load_options.h"

namespace clutterfly::environment {

/** One convex obstacle: the hull of `hull`, also held in half-space form. */
struct Obstacle {
  /** Unique within an environment (YAML `name`, or URDF link name with an index suffix). */
  std::string name;
  /** Extreme points only. */
  geometry::VPolytope hull;
  /** The same set as `hull`, faces normalized, no redundant faces. */
  geometry::HPolytope halfspaces;
};

/** Builds an Obstacle from points (qhull).
@throws std::invalid_argument naming `name` if the points are degenerate (coplanar, fewer than 4)
or not finite. */
Obstacle MakeObstacle(std::string name, const Eigen::Matrix3Xd& points);

/** A planning environment. */
struct Environment {
  /** Course or file name, for reports. */
  std::string name;
  /** True (uninflated) obstacles. */
  std::vector<Obstacle> obstacles;
  /** Box the vehicle centre must stay in (metres). */
  Eigen::AlignedBox3d bounds{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1)};
  /** Radius of the sphere that contains the vehicle (metres, > 0). */
  double vehicle_radius{0.06};
  /** Start and goal positions of the vehicle centre (metres). */
  Eigen::Vector3d start{0, 0, 0};
  Eigen::Vector3d goal{1, 1, 1};
  /** Intermediate positions to pass through, in order (metres). */
  std::vector<Eigen::Vector3d> waypoints;
  /** Extra IRIS seeds given by the user (metres). */
  std::vector<Eigen::Vector3d> seeds;
  /** How the file was read (LoadEnvironment()'s options), so that it can be read again the
  same way. */
  LoadOptions load_options;
};

/** Every obstacle inflated by `radius` (metres) the default way (environment/inflation.h:
bevel planes at edges and vertices, within radius * 1.15 of the exact offset): each result
contains the Minkowski sum of the obstacle with the ball of that radius. Names are kept.
@throws std::invalid_argument if radius is negative or not finite. */
std::vector<Obstacle> InflateObstacles(const std::vector<Obstacle>& obstacles, double radius);

}  // namespace clutterfly::environment
