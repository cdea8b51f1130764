#include "clutterfly/planning/time_allocation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "clutterfly/planning/chain_program.h"
#include "clutterfly/trajectory/bernstein.h"

namespace clutterfly::planning {

std::string ToString(BindingLimit limit) {
  switch (limit) {
    case BindingLimit::kNone: return "none";
    case BindingLimit::kRegions: return "regions";
    case BindingLimit::kSpeed: return "max_speed";
    case BindingLimit::kAcceleration: return "max_acceleration";
    case BindingLimit::kMaxThrust: return "max_thrust";
    case BindingLimit::kMinThrust: return "min_thrust";
    case BindingLimit::kTilt: return "max_tilt";
    case BindingLimit::kSeveral: return "several limits together";
  }
  return "unknown";
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool Succeeded(SolveStatus s) { return s == SolveStatus::kOptimal || s == SolveStatus::kFeasible; }

/** Largest norm of a row of the order-th derivative's control points (unit time). */
double PeakDerivativeControlPoint(const Eigen::MatrixXd& control_points, int order) {
  const int d = static_cast<int>(control_points.rows()) - 1;
  if (order > d) return 0.0;
  const Eigen::MatrixXd D = trajectory::FallingFactorial(d, order) *
                            trajectory::ForwardDifferenceMatrix(d, order) *
                            control_points.leftCols(3);
  return D.rowwise().norm().maxCoeff();
}

/** The acceleration (m/s^2) that every finite limit allows around hover: |a| <= budget keeps
|a| <= max_acceleration, max_thrust, min_thrust and the tilt. +infinity if none is finite. */
double AccelerationBudget(const DynamicLimits& l) {
  double budget = l.max_acceleration;
  if (std::isfinite(l.max_thrust)) budget = std::min(budget, l.max_thrust - l.gravity);
  if (l.min_thrust > 0.0) budget = std::min(budget, l.gravity - l.min_thrust);
  if (std::isfinite(l.max_tilt) && l.max_tilt < M_PI / 2) {
    // |a_xy| <= budget <= tan(theta) (g - budget) <= tan(theta) (a_z + g).
    const double t = std::tan(l.max_tilt);
    budget = std::min(budget, l.gravity * t / (1.0 + t));
  }
  return budget;
}

struct Evaluation {
  bool feasible{false};
  SolveStatus status{SolveStatus::kNumericalError};
  double cost{kInf};
  double snap{0.0};
  std::vector<double> durations;
  std::vector<Eigen::MatrixXd> control_points;
};

}  // namespace

TimeAllocationResult AllocateTime(const ChainSpec& spec,
                                  const std::vector<geometry::HPolytope>& regions,
                                  const TimeAllocationOptions& options) {
  const std::string who = "AllocateTime";
  ChainSpec unit = spec;
  unit.durations.clear();
  ValidateChainSpec(unit, "AllocateTime");
  if (spec.cost_derivative < 1) {
    throw std::invalid_argument(who + ": spec.cost_derivative must be >= 1, got " +
                                std::to_string(spec.cost_derivative));
  }
  ValidateDynamicLimits(options.limits);
  if (!(options.time_weight >= 0.0) || !std::isfinite(options.time_weight)) {
    throw std::invalid_argument(who + ": options.time_weight must be >= 0 and finite, got " +
                                std::to_string(options.time_weight));
  }
  if (options.max_sdp_solves < 1) {
    throw std::invalid_argument(who + ": options.max_sdp_solves must be >= 1, got " +
                                std::to_string(options.max_sdp_solves));
  }
  if (!(options.scale_tolerance > 0.0) || !std::isfinite(options.scale_tolerance)) {
    throw std::invalid_argument(who + ": options.scale_tolerance must be positive, got " +
                                std::to_string(options.scale_tolerance));
  }
  if (!(options.min_step > 0.0) || !(options.initial_step >= options.min_step) ||
      !std::isfinite(options.initial_step)) {
    throw std::invalid_argument(who + ": options.min_step and initial_step must satisfy 0 < " +
                                "min_step <= initial_step < infinity, got " +
                                std::to_string(options.min_step) + " and " +
                                std::to_string(options.initial_step));
  }
  if (!(options.max_total_duration > 0.0) || !std::isfinite(options.max_total_duration)) {
    throw std::invalid_argument(who + ": options.max_total_duration must be positive and finite, got " +
                                std::to_string(options.max_total_duration));
  }
  const int N = spec.num_pieces;
  const double w = options.time_weight;
  TimeAllocationResult result;
  std::vector<Eigen::MatrixXd> hint;

  // One polish: the durations fixed (empty: unit pieces), the given limits.
  auto polish = [&](const std::vector<double>& durations, const DynamicLimits& limits) {
    ChainSpec s = unit;
    s.durations = durations;
    PolishOptions o = options.polish;
    o.limits = limits;
    o.hint = hint;
    const PolishResult r = SolveSosPolish(s, regions, o);
    result.sdp_solves += r.sdp_solves;
    ++result.polishes;
    Evaluation e;
    e.status = r.status;
    e.durations = durations;
    if (Succeeded(r.status)) {
      e.feasible = true;
      e.snap = r.cost;
      double total = 0.0;
      for (double T : durations) total += T;
      e.cost = total + w * r.cost;
      e.control_points = r.control_points;
    }
    return e;
  };
  auto budget_left = [&]() { return result.sdp_solves < options.max_sdp_solves; };

  // 1. Initial shape from the unit-time chain without limits.
  const Evaluation free_chain = polish({}, DynamicLimits{});
  if (!free_chain.feasible) {
    result.status = free_chain.status == SolveStatus::kInfeasible ? SolveStatus::kInfeasible
                                                                  : SolveStatus::kNumericalError;
    result.binding_limit = BindingLimit::kRegions;
    result.message = "the unit-time chain without limits failed (" + ToString(free_chain.status) +
                     "): the regions bind";
    return result;
  }
  hint = free_chain.control_points;
  const DynamicLimits& lim = options.limits;
  const double a_budget = AccelerationBudget(lim);
  std::vector<double> T0(static_cast<size_t>(N), 1.0);
  double largest = 0.0;
  for (int j = 0; j < N; ++j) {
    double t = 0.0;
    if (std::isfinite(lim.max_speed)) {
      t = std::max(t, PeakDerivativeControlPoint(free_chain.control_points[j], 1) / lim.max_speed);
    }
    if (std::isfinite(a_budget)) {
      t = std::max(t, std::sqrt(PeakDerivativeControlPoint(free_chain.control_points[j], 2) / a_budget));
    }
    T0[j] = t;
    largest = std::max(largest, t);
  }
  if (largest > 0.0) {
    // A piece that does not move still needs some time.
    for (double& t : T0) t = std::max(t, 1e-3 * largest);
  } else {
    std::fill(T0.begin(), T0.end(), 1.0);
  }
  double sum0 = 0.0;
  for (double t : T0) sum0 += t;
  auto scaled = [&](double alpha) {
    std::vector<double> T = T0;
    for (double& t : T) t *= alpha;
    return T;
  };

  // 2. The fastest feasible common scale (feasibility is monotone in alpha), by bracketing and
  // bisection in log alpha.
  const double alpha_max = options.max_total_duration / sum0;
  Evaluation best;
  auto consider = [&](const Evaluation& e) {
    if (e.feasible && e.cost < best.cost) {
      best = e;
      hint = e.control_points;
    }
  };
  double lo = 0.0;  // infeasible (0: none found)
  double hi = kInf;  // feasible
  double alpha = std::min(1.0, alpha_max);
  Evaluation e = polish(scaled(alpha), lim);
  consider(e);
  if (e.feasible) {
    hi = alpha;
    for (int i = 0; i < 10 && budget_left(); ++i) {
      alpha = hi / 2;
      e = polish(scaled(alpha), lim);
      consider(e);
      if (!e.feasible) {
        lo = alpha;
        break;
      }
      hi = alpha;
    }
  } else {
    lo = alpha;
    while (lo < alpha_max && budget_left()) {
      alpha = std::min(2 * lo, alpha_max);
      e = polish(scaled(alpha), lim);
      consider(e);
      if (e.feasible) {
        hi = alpha;
        break;
      }
      lo = alpha;
    }
  }
  if (!std::isfinite(hi)) {
    result.status = SolveStatus::kInfeasible;
    if (lo < alpha_max) {
      result.message = "no feasible common scale found within the budget of SDP solves";
      result.binding_limit = BindingLimit::kSeveral;
      return result;
    }
    // Which limit binds: the slowest allocation tried, each finite limit relaxed in turn.
    struct Relaxation {
      BindingLimit kind;
      bool finite;
      DynamicLimits limits;
    };
    std::vector<Relaxation> relaxations;
    auto relax = [&](BindingLimit kind, bool finite, auto edit) {
      DynamicLimits l = lim;
      edit(&l);
      relaxations.push_back({kind, finite, l});
    };
    relax(BindingLimit::kSpeed, std::isfinite(lim.max_speed), [](DynamicLimits* l) { l->max_speed = kInf; });
    relax(BindingLimit::kAcceleration, std::isfinite(lim.max_acceleration),
          [](DynamicLimits* l) { l->max_acceleration = kInf; });
    relax(BindingLimit::kMaxThrust, std::isfinite(lim.max_thrust), [](DynamicLimits* l) { l->max_thrust = kInf; });
    relax(BindingLimit::kMinThrust, lim.min_thrust > 0.0, [](DynamicLimits* l) { l->min_thrust = 0.0; });
    relax(BindingLimit::kTilt, std::isfinite(lim.max_tilt), [](DynamicLimits* l) { l->max_tilt = kInf; });
    std::string named;
    result.binding_limit = BindingLimit::kSeveral;
    for (const Relaxation& r : relaxations) {
      if (!r.finite) continue;
      if (polish(scaled(alpha_max), r.limits).feasible) {
        if (result.binding_limit == BindingLimit::kSeveral) result.binding_limit = r.kind;
        named += (named.empty() ? "" : ", ") + ToString(r.kind);
      }
    }
    result.message = "infeasible within max_total_duration " + std::to_string(options.max_total_duration) +
                     " s; " + (named.empty() ? "no single limit relaxed helps" : "relaxing " + named + " alone helps");
    return result;
  }
  while (lo > 0.0 && hi / lo > 1.0 + options.scale_tolerance && budget_left()) {
    const double mid = std::sqrt(lo * hi);
    e = polish(scaled(mid), lim);
    consider(e);
    if (e.feasible) {
      hi = mid;
    } else {
      lo = mid;
    }
  }
  result.fastest_scaled_durations = scaled(hi);
  // The snap of the scaled chain goes as alpha^(1-2k): the best common scale for the weight.
  if (w > 0.0 && best.feasible) {
    const int k = spec.cost_derivative;
    Evaluation at_hi = best;
    if (best.durations != result.fastest_scaled_durations && budget_left()) {
      at_hi = polish(result.fastest_scaled_durations, lim);
    }
    if (at_hi.feasible && at_hi.snap > 0.0) {
      const double a = std::pow((2 * k - 1) * w * at_hi.snap * std::pow(hi, 2 * k - 1) / sum0, 1.0 / (2 * k));
      if (a > hi * (1.0 + options.scale_tolerance) && a <= alpha_max && budget_left()) {
        consider(polish(scaled(a), lim));
      }
    }
  }
  if (!best.feasible) {
    result.status = SolveStatus::kNumericalError;
    result.message = "no polish succeeded on a feasible scale";
    return result;
  }

  result.scaled_durations = best.durations;
  result.scaled_cost = best.cost;

  // 3. Compass search in log T, extreme barrier for infeasible trials.
  double step = options.initial_step;
  while (step >= options.min_step && budget_left()) {
    bool moved = false;
    for (int j = 0; j < N && budget_left(); ++j) {
      for (double sign : {-1.0, 1.0}) {
        if (!budget_left()) break;
        std::vector<double> T = best.durations;
        T[j] *= std::exp(sign * step);
        double total = 0.0;
        for (double t : T) total += t;
        if (total > options.max_total_duration) continue;
        const Evaluation trial = polish(T, lim);
        if (trial.feasible && trial.cost < best.cost) {
          consider(trial);
          moved = true;
          break;
        }
      }
    }
    if (!moved) step /= 2;
  }
  result.converged = step < options.min_step;
  result.status = SolveStatus::kFeasible;
  result.durations = best.durations;
  result.control_points = best.control_points;
  result.cost = best.cost;
  result.snap = best.snap;
  result.message = std::string(result.converged ? "converged" : "budget of SDP solves spent") +
                   " after " + std::to_string(result.polishes) + " polishes (" +
                   std::to_string(result.sdp_solves) + " SDP solves)";
  return result;
}

}  // namespace clutterfly::planning
