#include "clutterfly/verification/property_check.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include "clutterfly/environment/random_fields.h"

namespace clutterfly::verification {
namespace {

// Least margin of x outside the obstacles inflated by r (faces moved out): for each obstacle the
// largest face excess a.x - b - r (positive outside), minimized over obstacles. Written here,
// apart from the environment module's clearance code.
double InflatedMargin(const environment::Environment& env, const Eigen::Vector3d& x) {
  double margin = std::numeric_limits<double>::infinity();
  for (const auto& o : env.obstacles) {
    const auto& h = o.halfspaces;
    if (h.num_faces() == 0) continue;
    const double excess = (h.A() * x - h.b()).maxCoeff() - env.vehicle_radius;
    margin = std::min(margin, excess);
  }
  return margin;
}

}  // namespace

environment::Environment RandomPlanningProblem(std::uint32_t seed) {
  std::mt19937 rng(seed * 2654435761u + 12345u);
  std::uniform_real_distribution<double> radius(0.03, 0.07);
  environment::Environment env;
  if (seed % 2 == 0) {
    environment::RandomForestOptions o;
    o.num_poles = std::uniform_int_distribution<int>(3, 30)(rng);
    o.vehicle_radius = radius(rng);
    o.seed = rng();
    env = environment::GenerateRandomForest(o);
    env.name = "forest" + std::to_string(o.num_poles) + "_" + std::to_string(seed);
  } else {
    environment::RandomStringFieldOptions o;
    o.num_strings = std::uniform_int_distribution<int>(2, 12)(rng);
    o.vehicle_radius = radius(rng);
    o.seed = rng();
    env = environment::GenerateRandomStringField(o);
    env.name = "strings" + std::to_string(o.num_strings) + "_" + std::to_string(seed);
  }
  const Eigen::Vector3d lo = env.bounds.min(), hi = env.bounds.max();
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto draw = [&]() {
    return Eigen::Vector3d(lo.x() + u(rng) * (hi.x() - lo.x()), lo.y() + u(rng) * (hi.y() - lo.y()),
                           lo.z() + u(rng) * (hi.z() - lo.z()));
  };
  constexpr double kMargin = 5e-3;
  const double min_separation = 0.5 * (hi - lo).norm();
  for (int attempt = 0; attempt < 2000; ++attempt) {
    const Eigen::Vector3d a = draw(), b = draw();
    if ((a - b).norm() < min_separation) continue;
    if (InflatedMargin(env, a) < kMargin || InflatedMargin(env, b) < kMargin) continue;
    env.start = a;
    env.goal = b;
    break;
  }
  return env;
}

PropertyReport CheckPlannerOnRandomProblems(
    int count, std::uint32_t first_seed,
    const std::function<PlannerAnswer(const environment::Environment&)>& planner,
    const PropertyCheckOptions& options) {
  if (count < 0) {
    throw std::invalid_argument("CheckPlannerOnRandomProblems: count = " + std::to_string(count) +
                                "; expected >= 0");
  }
  if (!(options.clearance_tolerance >= 0.0)) {
    throw std::invalid_argument("PropertyCheckOptions::clearance_tolerance = " +
                                std::to_string(options.clearance_tolerance) + "; expected >= 0");
  }
  PropertyReport report;
  auto violation = [&](const std::string& text) {
    if (static_cast<int>(report.violations.size()) < options.max_reported_violations) {
      report.violations.push_back(text);
    }
  };
  for (int i = 0; i < count; ++i) {
    const std::uint32_t seed = first_seed + static_cast<std::uint32_t>(i);
    const environment::Environment env = RandomPlanningProblem(seed);
    PlannerAnswer answer;
    try {
      answer = planner(env);
    } catch (const std::invalid_argument& e) {
      answer = PlannerAnswer{};
      answer.status = "rejected";
      answer.explanation = e.what();
    }
    ++report.problems;
    if (answer.returned_trajectory && !answer.trajectory.empty()) {
      ++report.trajectories;
      const ClearanceResult c = CheckClearance(answer.trajectory, env.obstacles,
                                               env.vehicle_radius, options.exact_check);
      report.min_clearance = std::min(report.min_clearance, c.clearance_lower());
      std::ostringstream where;
      where << env.name << " (seed " << seed << "): ";
      if (c.min_distance_upper < env.vehicle_radius - options.clearance_tolerance) {
        ++report.penetrations;
        where << "penetrates obstacle " << c.worst_obstacle << " by "
              << env.vehicle_radius - c.min_distance_upper << " m at t = " << c.worst_time << " s";
        violation(where.str());
      } else if (c.min_distance_lower < env.vehicle_radius - options.clearance_tolerance) {
        ++report.unproven;
        where << "clearance not proven: distance in [" << c.min_distance_lower << ", "
              << c.min_distance_upper << "] m, radius " << env.vehicle_radius;
        violation(where.str());
      }
      const BoundsCheckResult b = CheckWithinBounds(answer.trajectory, env.bounds,
                                                    options.clearance_tolerance);
      if (!b.inside) {
        ++report.out_of_bounds;
        violation(env.name + ": leaves the bounds by " + std::to_string(b.max_violation) + " m");
      }
    } else {
      ++report.failures;
      auto it = std::find_if(report.failure_statuses.begin(), report.failure_statuses.end(),
                             [&](const auto& p) { return p.first == answer.status; });
      if (it == report.failure_statuses.end()) {
        report.failure_statuses.emplace_back(answer.status, 1);
      } else {
        ++it->second;
      }
      if (answer.status.empty() || answer.explanation.empty()) {
        ++report.unexplained_failures;
        violation(env.name + ": no trajectory and no explanation (status '" + answer.status + "')");
      }
    }
    if (options.on_problem) options.on_problem(seed, env, answer);
  }
  return report;
}

}  // namespace clutterfly::verification
