#include "clutterfly/baseline/rrt_star_min_snap.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include <ompl/base/PlannerData.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "clutterfly/geometry/hpolytope.h"

namespace clutterfly::baseline {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// OMPL prints progress through a process-wide handler; library code must not print.
class SilenceOmpl {
 public:
  SilenceOmpl() { ompl::msg::noOutputHandler(); }
  ~SilenceOmpl() { ompl::msg::restorePreviousOutputHandler(); }
  SilenceOmpl(const SilenceOmpl&) = delete;
  SilenceOmpl& operator=(const SilenceOmpl&) = delete;
};

// Uniform sampler with its own seed, so runs in one process do not depend on each other.
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, unsigned seed) : ob::RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};

// RRT* whose own random choices (goal bias) are seeded too.
class SeededRrtStar : public og::RRTstar {
 public:
  SeededRrtStar(const ob::SpaceInformationPtr& si, unsigned seed) : og::RRTstar(si) {
    rng_.setLocalSeed(seed);
  }
};

// Free space of the paper's inflated obstacles (every face moved out by the radius) inside
// the bounds. A point on an inflated face counts as free, as in the planner's regions.
class InflatedFreeSpace {
 public:
  explicit InflatedFreeSpace(const environment::Environment& env) : bounds_(env.bounds) {
    for (size_t k = 0; k < env.obstacles.size(); ++k) {
      const auto& h = env.obstacles[k].halfspaces;
      if (h.num_faces() == 0) {
        throw std::invalid_argument("PlanRrtStarMinSnap: obstacle " + std::to_string(k) + " ('" +
                                    env.obstacles[k].name +
                                    "') has no half-space form; expected its faces");
      }
      const geometry::HPolytope inflated = h.Inflated(env.vehicle_radius);
      A_.push_back(inflated.A());
      b_.push_back(inflated.b());
      boxes_.push_back(inflated.BoundingBox());
    }
  }

  // Index of an inflated obstacle whose interior holds x, -1 if none.
  int InsideObstacle(const Eigen::Vector3d& x) const {
    for (size_t k = 0; k < A_.size(); ++k) {
      if (!boxes_[k].contains(x)) continue;
      if ((A_[k] * x - b_[k]).maxCoeff() < 0.0) return static_cast<int>(k);
    }
    return -1;
  }
  bool InBounds(const Eigen::Vector3d& x) const { return bounds_.contains(x); }
  bool Free(const Eigen::Vector3d& x) const { return InBounds(x) && InsideObstacle(x) < 0; }

 private:
  Eigen::AlignedBox3d bounds_;
  std::vector<Eigen::MatrixX3d> A_;
  std::vector<Eigen::VectorXd> b_;
  std::vector<Eigen::AlignedBox3d> boxes_;
};

void CheckOptions(const RrtStarMinSnapOptions& o) {
  auto fail = [](const std::string& field, double value, const std::string& expected) {
    throw std::invalid_argument("RrtStarMinSnapOptions::" + field + " = " + std::to_string(value) +
                                "; expected " + expected);
  };
  if (!(o.time_limit > 0.0) || !std::isfinite(o.time_limit)) fail("time_limit", o.time_limit, "> 0 (s)");
  if (o.max_iterations < 0) fail("max_iterations", o.max_iterations, ">= 0");
  if (!(o.range >= 0.0) || !std::isfinite(o.range)) fail("range", o.range, ">= 0 (m)");
  if (!(o.goal_bias >= 0.0 && o.goal_bias <= 1.0)) fail("goal_bias", o.goal_bias, "in [0, 1]");
  if (!(o.rewire_factor > 0.0) || !std::isfinite(o.rewire_factor)) {
    fail("rewire_factor", o.rewire_factor, "> 0");
  }
  if (!(o.collision_resolution > 0.0 && o.collision_resolution < 1.0)) {
    fail("collision_resolution", o.collision_resolution, "in (0, 1)");
  }
  if (!(o.nominal_speed > 0.0) || !std::isfinite(o.nominal_speed)) {
    fail("nominal_speed", o.nominal_speed, "> 0 (m/s)");
  }
  if (o.max_refinements < 0) fail("max_refinements", o.max_refinements, ">= 0");
}

void CheckPoint(const InflatedFreeSpace& space, const Eigen::Vector3d& p, const std::string& what) {
  if (!p.allFinite() || !space.InBounds(p)) {
    throw std::invalid_argument("PlanRrtStarMinSnap: " + what + " (" + std::to_string(p.x()) + ", " +
                                std::to_string(p.y()) + ", " + std::to_string(p.z()) +
                                ") is outside the bounds");
  }
  const int k = space.InsideObstacle(p);
  if (k >= 0) {
    throw std::invalid_argument("PlanRrtStarMinSnap: " + what + " (" + std::to_string(p.x()) +
                                ", " + std::to_string(p.y()) + ", " + std::to_string(p.z()) +
                                ") is inside inflated obstacle " + std::to_string(k));
  }
}

struct Leg {
  bool solved{false};
  std::vector<Eigen::Vector3d> path;
  double first_solution_seconds{std::numeric_limits<double>::quiet_NaN()};
  int vertices{0};
};

Leg PlanLeg(const ob::SpaceInformationPtr& si, const Eigen::Vector3d& from, const Eigen::Vector3d& to,
            const RrtStarMinSnapOptions& options, unsigned seed) {
  const Clock::time_point start = Clock::now();
  auto space = si->getStateSpace();
  ob::ScopedState<ob::RealVectorStateSpace> a(space), b(space);
  for (int i = 0; i < 3; ++i) {
    a[i] = from[i];
    b[i] = to[i];
  }
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(a, b);
  pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si));
  Leg leg;
  pdef->setIntermediateSolutionCallback(
      [&leg, start](const ob::Planner*, const std::vector<const ob::State*>&, const ob::Cost&) {
        if (std::isnan(leg.first_solution_seconds)) leg.first_solution_seconds = SecondsSince(start);
      });
  auto planner = std::make_shared<SeededRrtStar>(si, seed);
  if (options.range > 0.0) planner->setRange(options.range);
  planner->setGoalBias(options.goal_bias);
  planner->setRewireFactor(options.rewire_factor);
  planner->setProblemDefinition(pdef);
  planner->setup();
  long calls = 0;
  const long cap = options.max_iterations;
  const double limit = options.time_limit;
  const ob::PlannerTerminationCondition ptc([&calls, cap, limit, start] {
    ++calls;
    return (cap > 0 && calls > cap) || SecondsSince(start) > limit;
  });
  planner->solve(ptc);
  ob::PlannerData data(si);
  planner->getPlannerData(data);
  leg.vertices = static_cast<int>(data.numVertices());
  if (!pdef->hasExactSolution()) return leg;
  auto* path = pdef->getSolutionPath()->as<og::PathGeometric>();
  for (const ob::State* s : path->getStates()) {
    const auto* r = s->as<ob::RealVectorStateSpace::StateType>();
    leg.path.emplace_back(r->values[0], r->values[1], r->values[2]);
  }
  leg.solved = leg.path.size() >= 2;
  if (std::isnan(leg.first_solution_seconds)) leg.first_solution_seconds = SecondsSince(start);
  return leg;
}

bool MotionValid(const ob::SpaceInformationPtr& si, const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
  auto space = si->getStateSpace();
  ob::ScopedState<ob::RealVectorStateSpace> a(space), b(space);
  for (int i = 0; i < 3; ++i) {
    a[i] = p[i];
    b[i] = q[i];
  }
  return si->checkMotion(a.get(), b.get());
}

// Greedy line-of-sight pruning: from each kept waypoint jump to the farthest later one that
// the motion validator accepts.
std::vector<Eigen::Vector3d> Prune(const ob::SpaceInformationPtr& si,
                                   const std::vector<Eigen::Vector3d>& path) {
  std::vector<Eigen::Vector3d> kept = {path.front()};
  size_t i = 0;
  while (i + 1 < path.size()) {
    size_t j = path.size() - 1;
    while (j > i + 1 && !MotionValid(si, path[i], path[j])) --j;
    kept.push_back(path[j]);
    i = j;
  }
  return kept;
}

// Pieces of `traj` with a sample outside the free space, samples spaced at most `spacing`
// metres along the control polygon (which is longer than the piece).
std::vector<int> CollidingPieces(const trajectory::PiecewisePolynomial& traj,
                                 const InflatedFreeSpace& space, double spacing, int& colliding) {
  std::vector<int> pieces;
  colliding = 0;
  for (int j = 0; j < traj.num_pieces(); ++j) {
    const Eigen::MatrixXd& P = traj.control_points(j);
    double length = 0.0;
    for (int i = 0; i + 1 < P.rows(); ++i) length += (P.row(i + 1) - P.row(i)).norm();
    const int samples = std::max(2, static_cast<int>(std::ceil(length / spacing)) + 1);
    bool bad = false;
    for (int i = 0; i < samples; ++i) {
      const double s = static_cast<double>(i) / (samples - 1);
      if (!space.Free(traj.EvaluatePiece(j, s).head<3>())) {
        bad = true;
        ++colliding;
      }
    }
    if (bad) pieces.push_back(j);
  }
  return pieces;
}

trajectory::PiecewisePolynomial Polyline(const std::vector<Eigen::Vector3d>& points, double speed) {
  const std::vector<double> durations = DurationsFromNominalSpeed(points, speed);
  std::vector<Eigen::MatrixXd> pieces;
  for (size_t j = 0; j + 1 < points.size(); ++j) {
    Eigen::MatrixXd P(2, 3);
    P.row(0) = points[j].transpose();
    P.row(1) = points[j + 1].transpose();
    pieces.push_back(P);
  }
  return trajectory::PiecewisePolynomial(durations, std::move(pieces));
}

}  // namespace

std::string_view ToString(RrtStarMinSnapStatus status) {
  switch (status) {
    case RrtStarMinSnapStatus::kSuccess:
      return "success";
    case RrtStarMinSnapStatus::kNoPath:
      return "no_path";
    case RrtStarMinSnapStatus::kSmoothingCollides:
      return "smoothing_collides";
  }
  return "unknown";
}

RrtStarMinSnapResult PlanRrtStarMinSnap(const environment::Environment& env,
                                        const RrtStarMinSnapOptions& options) {
  CheckOptions(options);
  if (!(env.vehicle_radius > 0.0) || !std::isfinite(env.vehicle_radius)) {
    throw std::invalid_argument("PlanRrtStarMinSnap: vehicle_radius = " +
                                std::to_string(env.vehicle_radius) +
                                "; expected a finite value > 0 (m)");
  }
  if (env.bounds.isEmpty() || !env.bounds.min().allFinite() || !env.bounds.max().allFinite()) {
    throw std::invalid_argument("PlanRrtStarMinSnap: bounds are empty or not finite");
  }
  const InflatedFreeSpace free_space(env);
  std::vector<Eigen::Vector3d> stops = {env.start};
  CheckPoint(free_space, env.start, "start");
  for (size_t i = 0; i < env.waypoints.size(); ++i) {
    CheckPoint(free_space, env.waypoints[i], "waypoint " + std::to_string(i));
    stops.push_back(env.waypoints[i]);
  }
  CheckPoint(free_space, env.goal, "goal");
  stops.push_back(env.goal);

  const SilenceOmpl silence;
  const Clock::time_point start = Clock::now();
  ompl::RNG::setSeed(std::max(1u, options.seed));
  auto space = std::make_shared<ob::RealVectorStateSpace>(3);
  ob::RealVectorBounds bounds(3);
  for (int i = 0; i < 3; ++i) {
    bounds.setLow(i, env.bounds.min()[i]);
    bounds.setHigh(i, env.bounds.max()[i]);
  }
  space->setBounds(bounds);
  const unsigned seed = options.seed;
  unsigned leg_seed = seed;
  space->setStateSamplerAllocator([&leg_seed](const ob::StateSpace* s) {
    return std::make_shared<SeededSampler>(s, leg_seed);
  });
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker([&free_space](const ob::State* s) {
    const auto* r = s->as<ob::RealVectorStateSpace::StateType>();
    return free_space.Free(Eigen::Vector3d(r->values[0], r->values[1], r->values[2]));
  });
  si->setStateValidityCheckingResolution(options.collision_resolution);
  si->setup();

  RrtStarMinSnapResult result;
  double first_solution = 0.0;
  std::vector<std::vector<Eigen::Vector3d>> leg_paths;
  for (size_t leg_index = 0; leg_index + 1 < stops.size(); ++leg_index) {
    // Distinct, reproducible seeds per leg for the sampler (read at set-up) and the planner.
    leg_seed = 2654435761u * (seed + 1u) + 7919u * static_cast<unsigned>(leg_index) + 1u;
    Leg leg = PlanLeg(si, stops[leg_index], stops[leg_index + 1], options, leg_seed ^ 0x9e3779b9u);
    result.rrt_vertices += leg.vertices;
    if (!leg.solved) {
      result.status = RrtStarMinSnapStatus::kNoPath;
      result.failed_leg = static_cast<int>(leg_index);
      result.rrt_seconds = result.planning_seconds = SecondsSince(start);
      return result;
    }
    first_solution += leg.first_solution_seconds;
    for (size_t i = result.rrt_path.empty() ? 0 : 1; i < leg.path.size(); ++i) {
      result.rrt_path.push_back(leg.path[i]);
    }
    leg_paths.push_back(std::move(leg.path));
  }
  result.first_solution_seconds = first_solution;
  result.rrt_seconds = SecondsSince(start);
  result.rrt_path_length = 0.0;
  for (size_t i = 0; i + 1 < result.rrt_path.size(); ++i) {
    result.rrt_path_length += (result.rrt_path[i + 1] - result.rrt_path[i]).norm();
  }
  result.polyline = Polyline(result.rrt_path, options.nominal_speed);

  // Smoothing with Richter-style refinement, checked at samples only. Each leg is pruned on its
  // own so every mission waypoint stays a waypoint.
  const Clock::time_point smoothing_start = Clock::now();
  std::vector<Eigen::Vector3d> waypoints = {stops.front()};
  for (const auto& leg : leg_paths) {
    const std::vector<Eigen::Vector3d> kept = options.prune_waypoints ? Prune(si, leg) : leg;
    waypoints.insert(waypoints.end(), kept.begin() + 1, kept.end());
  }
  const double spacing = options.collision_resolution * space->getMaximumExtent();
  result.status = RrtStarMinSnapStatus::kSmoothingCollides;
  for (int round = 0;; ++round) {
    MinimumSnapResult fit = MinimumSnapThroughWaypoints(
        waypoints, DurationsFromNominalSpeed(waypoints, options.nominal_speed), options.min_snap);
    int colliding = 0;
    const std::vector<int> bad = CollidingPieces(fit.trajectory, free_space, spacing, colliding);
    result.trajectory = std::move(fit.trajectory);
    result.snap_cost = fit.snap_cost;
    result.colliding_samples = colliding;
    result.waypoints = waypoints;
    if (bad.empty()) {
      result.status = RrtStarMinSnapStatus::kSuccess;
      break;
    }
    if (round >= options.max_refinements) break;
    std::vector<Eigen::Vector3d> refined;
    size_t next_bad = 0;
    for (size_t j = 0; j < waypoints.size(); ++j) {
      refined.push_back(waypoints[j]);
      if (next_bad < bad.size() && static_cast<size_t>(bad[next_bad]) == j) {
        refined.push_back(0.5 * (waypoints[j] + waypoints[j + 1]));
        ++result.refinements;
        ++next_bad;
      }
    }
    waypoints = std::move(refined);
  }
  result.smoothing_seconds = SecondsSince(smoothing_start);
  result.planning_seconds = SecondsSince(start);

  result.exact = verification::CheckClearance(result.trajectory, env.obstacles, env.vehicle_radius,
                                              options.exact_check);
  result.exact_polyline = verification::CheckClearance(result.polyline, env.obstacles,
                                                       env.vehicle_radius, options.exact_check);
  result.bounds = verification::CheckWithinBounds(result.trajectory, env.bounds);
  return result;
}

}  // namespace clutterfly::baseline
