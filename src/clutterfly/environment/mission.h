#pragma once
/** @file
What the command line may change in an environment (--start, --goal, --via, --bounds, --radius,
--seed), the checks a plannable environment must pass, and a summary for printing. */

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/environment/environment.h"
#include "clutterfly/environment/inflation.h"

namespace clutterfly::environment {

/** Values that replace what the file says (unset members leave the file's value). */
struct EnvironmentOverrides {
  std::optional<Eigen::Vector3d> start;
  std::optional<Eigen::Vector3d> goal;
  /** Replaces the waypoint list when set (an empty list removes the file's waypoints). */
  std::optional<std::vector<Eigen::Vector3d>> waypoints;
  std::optional<Eigen::AlignedBox3d> bounds;
  /** Metres. */
  std::optional<double> vehicle_radius;
  /** Appended to the file's seeds. */
  std::vector<Eigen::Vector3d> seeds;
};

/** Applies `overrides` to `environment` (no checks: call ValidateEnvironment() after). */
void ApplyOverrides(const EnvironmentOverrides& overrides, Environment* environment);

/** Parses "X,Y,Z" (metres; spaces allowed) for the flag named `what` (e.g. "--start").
@throws std::invalid_argument "--start: 'TEXT' is not X,Y,Z; expected three finite numbers". */
[[nodiscard]] Eigen::Vector3d ParseVector3(const std::string& text, const std::string& what);

/** Parses "XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX" (metres).
@throws std::invalid_argument naming `what` if there are not six finite numbers or a min is not
below its max. */
[[nodiscard]] Eigen::AlignedBox3d ParseBounds(const std::string& text, const std::string& what);

/** Checks that `environment` can be planned in. Messages start with environment.name and name
the element.
@throws std::invalid_argument if the vehicle radius is not finite and > 0; the bounds are not
finite or not of positive size; the start, goal, a waypoint or a seed is not finite or lies
outside the bounds; an obstacle is empty, has non-finite data or lies entirely outside the bounds;
two obstacles share a name; or the start, goal or a waypoint lies within the vehicle radius of an
obstacle (exact distance: inside the Minkowski sum with the ball; the message gives the obstacle
and how deep). */
void ValidateEnvironment(const Environment& environment);

/** Signed clearance (metres) of point x from an obstacle inflated by `radius` with `inflation`
(InflateObstacle()): the exact Euclidean distance to the inflated polytope when outside it,
minus the distance to its nearest face plane (<= 0) when inside. */
[[nodiscard]] double InflatedClearance(const Obstacle& obstacle, double radius,
                                       const Eigen::Vector3d& x,
                                       const InflationOptions& inflation = {});

/** What `clutterfly env show` prints. */
struct EnvironmentSummary {
  std::string name;
  int num_obstacles{0};
  /** Sums over all obstacles (true, uninflated). */
  int num_faces{0};
  int num_vertices{0};
  Eigen::AlignedBox3d bounds;
  double vehicle_radius{0.0};
  Eigen::Vector3d start{0, 0, 0};
  Eigen::Vector3d goal{0, 0, 0};
  int num_waypoints{0};
  int num_seeds{0};
  /** InflatedClearance() of start and goal from the nearest obstacle (+infinity with none). */
  double start_clearance{0.0};
  double goal_clearance{0.0};
  /** Names of those nearest obstacles (empty with none). */
  std::string start_nearest_obstacle;
  std::string goal_nearest_obstacle;
  /** Smallest and largest obstacle extent (bounding-box diagonal, metres). */
  double min_obstacle_size{0.0};
  double max_obstacle_size{0.0};
};

/** Summarizes without validating (clearances may be negative). */
[[nodiscard]] EnvironmentSummary SummarizeEnvironment(const Environment& environment);

/** LoadEnvironment() (loaders.h), then ApplyOverrides(), then ValidateEnvironment(): what every
command that takes an environment does. @throws std::invalid_argument as those. */
[[nodiscard]] Environment LoadValidEnvironment(const std::string& course_name_or_path,
                                               const EnvironmentOverrides& overrides = {},
                                               const LoadOptions& options = {});

}  // namespace clutterfly::environment
