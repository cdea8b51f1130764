#include "clutterfly/environment/mission.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <utility>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "clutterfly/environment/inflation.h"
#include "clutterfly/environment/text.h"
#include "clutterfly/geometry/closest_point.h"

namespace clutterfly::environment {
namespace {

std::vector<double> ParseNumbers(const std::string& text, const std::string& what,
                                 std::size_t expected, const char* form) {
  std::vector<double> values;
  std::string item;
  std::stringstream stream(text);
  bool ok = true;
  while (std::getline(stream, item, ',')) {
    std::size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      ok = false;
      break;
    }
    if (item.find_first_not_of(" \t", used) != std::string::npos || !std::isfinite(value)) {
      ok = false;
      break;
    }
    values.push_back(value);
  }
  if (!ok || values.size() != expected || (!text.empty() && text.back() == ',')) {
    throw std::invalid_argument(what + ": '" + text + "' is not " + form + "; expected " +
                                std::to_string(expected) + " finite numbers separated by commas");
  }
  return values;
}

std::string BoxText(const Eigen::AlignedBox3d& box) {
  std::string text = "[";
  text += FormatVector(box.min());
  text += " .. ";
  text += FormatVector(box.max());
  text += "]";
  return text;
}

void CheckPoint(const Environment& env, const std::string& what, const Eigen::Vector3d& p) {
  if (!p.allFinite()) {
    throw std::invalid_argument(env.name + ": " + what + " is " + FormatVector(p) +
                                "; expected finite numbers");
  }
  if (!env.bounds.contains(p)) {
    throw std::invalid_argument(env.name + ": " + what + " " + FormatVector(p) +
                                " is outside the bounds " + BoxText(env.bounds) +
                                "; expected a point inside");
  }
}

}  // namespace

void ApplyOverrides(const EnvironmentOverrides& overrides, Environment* environment) {
  if (overrides.start) environment->start = *overrides.start;
  if (overrides.goal) environment->goal = *overrides.goal;
  if (overrides.waypoints) environment->waypoints = *overrides.waypoints;
  if (overrides.bounds) environment->bounds = *overrides.bounds;
  if (overrides.vehicle_radius) environment->vehicle_radius = *overrides.vehicle_radius;
  environment->seeds.insert(environment->seeds.end(), overrides.seeds.begin(),
                            overrides.seeds.end());
}

Eigen::Vector3d ParseVector3(const std::string& text, const std::string& what) {
  const std::vector<double> v = ParseNumbers(text, what, 3, "X,Y,Z");
  return {v[0], v[1], v[2]};
}

Eigen::AlignedBox3d ParseBounds(const std::string& text, const std::string& what) {
  const std::vector<double> v = ParseNumbers(text, what, 6, "XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX");
  const Eigen::Vector3d lo(v[0], v[1], v[2]);
  const Eigen::Vector3d hi(v[3], v[4], v[5]);
  if (!(lo.array() < hi.array()).all()) {
    throw std::invalid_argument(what + ": '" + text + "' has a minimum not below its maximum; "
                                "expected XMIN < XMAX, YMIN < YMAX, ZMIN < ZMAX");
  }
  return Eigen::AlignedBox3d(lo, hi);
}

double InflatedClearance(const Obstacle& obstacle, double radius, const Eigen::Vector3d& x,
                         const InflationOptions& inflation) {
  const geometry::HPolytope inflated = InflateObstacle(obstacle, radius, inflation).halfspaces;
  const double violation = inflated.MaxViolation(x);
  if (violation <= 0.0) return violation;
  return inflated.Distance(x);
}

void ValidateEnvironment(const Environment& env) {
  const std::string& n = env.name;
  if (!(env.vehicle_radius > 0.0) || !std::isfinite(env.vehicle_radius)) {
    throw std::invalid_argument(n + ": vehicle_radius is " + FormatNumber(env.vehicle_radius) +
                                "; expected a finite value > 0 (metres)");
  }
  if (!env.bounds.min().allFinite() || !env.bounds.max().allFinite() ||
      !(env.bounds.min().array() < env.bounds.max().array()).all()) {
    throw std::invalid_argument(n + ": bounds " + BoxText(env.bounds) +
                                " are not a finite box of positive size; expected min < max");
  }
  CheckPoint(env, "start", env.start);
  CheckPoint(env, "goal", env.goal);
  for (std::size_t i = 0; i < env.waypoints.size(); ++i) {
    CheckPoint(env, "waypoint " + std::to_string(i), env.waypoints[i]);
  }
  for (std::size_t i = 0; i < env.seeds.size(); ++i) {
    CheckPoint(env, "seed " + std::to_string(i), env.seeds[i]);
  }
  std::set<std::string> names;
  for (const Obstacle& o : env.obstacles) {
    if (!names.insert(o.name).second) {
      throw std::invalid_argument(n + ": obstacle name '" + o.name +
                                  "' is used twice; expected unique names");
    }
    if (o.hull.num_vertices() == 0 || o.halfspaces.num_faces() == 0) {
      throw std::invalid_argument(n + ": obstacle '" + o.name + "' is empty; expected a solid hull");
    }
    if (!o.hull.vertices().allFinite()) {
      throw std::invalid_argument(n + ": obstacle '" + o.name + "' has non-finite vertices");
    }
    if (!o.hull.BoundingBox().intersects(env.bounds)) {
      throw std::invalid_argument(n + ": obstacle '" + o.name + "' " +
                                  BoxText(o.hull.BoundingBox()) +
                                  " lies entirely outside the bounds " + BoxText(env.bounds) +
                                  "; expected it to reach into them");
    }
  }
  std::vector<std::pair<std::string, Eigen::Vector3d>> points = {{"start", env.start},
                                                                 {"goal", env.goal}};
  for (std::size_t i = 0; i < env.waypoints.size(); ++i) {
    points.emplace_back("waypoint " + std::to_string(i), env.waypoints[i]);
  }
  for (const auto& [what, p] : points) {
    for (const Obstacle& o : env.obstacles) {
      // The exact distance (not a face plane's): a point the vehicle sphere can occupy is valid
      // here, whichever inflation plans around it (the pipeline then checks that one).
      const double face = o.halfspaces.MaxViolation(p);
      // A face plane's distance (unit normals) is a lower bound of the distance to the hull,
      // and Wolfe's distance is that of a point of the hull: well beyond the radius, the
      // closest-point run cannot change the answer and is skipped (10^5 obstacles of a map).
      if (face > env.vehicle_radius + 1e-9 * (1.0 + p.cwiseAbs().maxCoeff())) continue;
      const double distance =
          face <= 0.0 ? face : geometry::ClosestPointInHull(o.hull.vertices(), p).distance;
      const double depth = distance - env.vehicle_radius;
      if (depth <= 0.0) {
        throw std::invalid_argument(
            n + ": " + what + " " + FormatVector(p) + " is inside obstacle '" + o.name +
            "' inflated by the vehicle radius " + FormatNumber(env.vehicle_radius) + " m (" +
            FormatNumber(-depth) + " m deep); expected a point outside every inflated obstacle");
      }
    }
  }
}

EnvironmentSummary SummarizeEnvironment(const Environment& env) {
  EnvironmentSummary s;
  s.name = env.name;
  s.num_obstacles = static_cast<int>(env.obstacles.size());
  s.bounds = env.bounds;
  s.vehicle_radius = env.vehicle_radius;
  s.start = env.start;
  s.goal = env.goal;
  s.num_waypoints = static_cast<int>(env.waypoints.size());
  s.num_seeds = static_cast<int>(env.seeds.size());
  s.start_clearance = std::numeric_limits<double>::infinity();
  s.goal_clearance = std::numeric_limits<double>::infinity();
  s.min_obstacle_size = env.obstacles.empty() ? 0.0 : std::numeric_limits<double>::infinity();
  for (const Obstacle& o : env.obstacles) {
    s.num_faces += o.halfspaces.num_faces();
    s.num_vertices += o.hull.num_vertices();
    const double size = o.hull.BoundingBox().diagonal().norm();
    s.min_obstacle_size = std::min(s.min_obstacle_size, size);
    s.max_obstacle_size = std::max(s.max_obstacle_size, size);
  }
  // The nearest inflated obstacle (the first in the list among equal clearances). Inflating
  // every obstacle (10^5 in a map) took minutes; instead the obstacles are visited by a lower
  // bound of their clearance and the visit stops where the bound passes the best clearance.
  // The bound: the inflated polytope lies in the obstacle grown by reach = radius x
  // InflationFactor, so outside it the distance is at least the obstacle's distance minus reach,
  // and inside it the distance to its nearest face plane is at most that of the grown obstacle;
  // either way the clearance is at least the obstacle's largest face-plane violation (a lower
  // bound of its distance) minus reach, less a rounding margin.
  const double reach = env.vehicle_radius * InflationFactor(InflationOptions{});
  auto nearest = [&](const Eigen::Vector3d& x, double* clearance, std::string* name) {
    const double margin = 1e-9 * (1.0 + x.cwiseAbs().maxCoeff() + reach);
    std::vector<std::pair<double, std::size_t>> order;
    order.reserve(env.obstacles.size());
    for (std::size_t i = 0; i < env.obstacles.size(); ++i) {
      order.emplace_back(env.obstacles[i].halfspaces.MaxViolation(x) - reach - margin, i);
    }
    std::sort(order.begin(), order.end());
    std::size_t best = env.obstacles.size();
    for (const auto& [bound, i] : order) {
      if (bound > *clearance) break;
      const double c = InflatedClearance(env.obstacles[i], env.vehicle_radius, x);
      if (c < *clearance || (c == *clearance && i < best)) {
        *clearance = c;
        best = i;
      }
    }
    if (best < env.obstacles.size()) *name = env.obstacles[best].name;
  };
  nearest(env.start, &s.start_clearance, &s.start_nearest_obstacle);
  nearest(env.goal, &s.goal_clearance, &s.goal_nearest_obstacle);
  return s;
}

}  // namespace clutterfly::environment
