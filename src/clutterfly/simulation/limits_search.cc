#include "clutterfly/simulation/limits_search.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "clutterfly/model/require.h"
#include "clutterfly/planning/certificate.h"

namespace clutterfly::simulation {

namespace {

void CheckOptions(const LimitsSearchOptions& o) {
  const model::FieldCheck require("LimitsSearchOptions::");
  require(o.min_scale > 0.0 && o.min_scale <= 1.0, "min_scale", o.min_scale, "a value in (0, 1]");
  require(o.max_rung_evaluations >= 1, "max_rung_evaluations", o.max_rung_evaluations, ">= 1");
  require(std::isfinite(o.body_rate_start) && o.body_rate_start > 0.0, "body_rate_start",
          o.body_rate_start, "> 0");
  require(o.body_rate_floor > 0.0 && o.body_rate_floor <= o.body_rate_start, "body_rate_floor",
          o.body_rate_floor, "a value in (0, body_rate_start]");
  require(std::isfinite(o.polish_margin) && o.polish_margin >= 0.0, "polish_margin",
          o.polish_margin, ">= 0");
}

void CheckChecks(const trajectory::PiecewisePolynomial& plan, const PlanChecks& c) {
  if (c.piece_regions.size() != static_cast<size_t>(plan.num_pieces())) {
    throw std::invalid_argument("SearchLimits: checks.piece_regions has " +
                                std::to_string(c.piece_regions.size()) + " entries; expected one per piece (" +
                                std::to_string(plan.num_pieces()) + ")");
  }
  for (size_t k = 0; k < c.piece_regions.size(); ++k) {
    if (c.piece_regions[k] < 0 || c.piece_regions[k] >= static_cast<int>(c.regions.size())) {
      throw std::invalid_argument("SearchLimits: checks.piece_regions[" + std::to_string(k) + "] = " +
                                  std::to_string(c.piece_regions[k]) + " is not a region index (0 to " +
                                  std::to_string(c.regions.size()) + " - 1)");
    }
  }
}

/** The limits search proper (the file comment's part 1), into `out`. */
void RunLimitsSearch(const trajectory::PiecewisePolynomial& plan, const PlanChecks& checks,
                     const model::VehicleParameters& vehicle, const LimitsSearchOptions& options,
                     const ObstacleClearance* clearance, const LimitsSearchProgress& progress,
                     LimitsSearchResult& out) {
  const double tolerance = options.flights.relative_tolerance;
  const planning::DynamicLimits& top = options.top;
  out.top = top;
  planning::ChainSpec spec;
  try {
    spec = planning::ChainSpecOfTrajectory(plan, checks.waypoints, 1e-6);
  } catch (const std::invalid_argument& e) {
    out.not_run = e.what();
    return;
  }
  out.limits_run = true;
  planning::CertificateOptions co;
  co.margin = checks.certificate_margin;
  planning::TimeAllocationOptions ta;
  ta.time_weight = 0.0;  // time-optimal
  ta.polish.margin = options.polish_margin;
  int evaluation = 0;
  planning::DynamicLimits rung_top = top;
  auto evaluate = [&](double scale) {
    LimitsCandidate c;
    c.scale = scale;
    c.top_body_rate = rung_top.max_body_rate;
    c.limits = planning::ScaledLimits(rung_top, scale);
    planning::FixedAssignmentRetime rt = planning::RetimeFixedAssignment(
        plan, spec, checks.piece_regions, checks.regions, checks.inflated_obstacles, checks.bounds,
        c.limits, co, ta);
    c.certified = rt.ok;
    c.allocated = rt.allocated;
    c.duration = rt.trajectory.empty() ? 0.0 : rt.trajectory.total_duration();
    c.binding = rt.binding;
    if (progress) {
      LimitsSearchEvent e;
      e.kind = LimitsSearchEvent::Kind::kLimitsCandidate;
      e.evaluation = evaluation;
      e.scale = scale;
      e.top_body_rate = rung_top.max_body_rate;
      e.duration = c.duration;
      e.allocated = rt.allocated;
      e.certified = rt.ok;
      progress(e);
    }
    if (!rt.ok) {
      c.problem = "not certified: " + (rt.certificate.certified ? rt.proof.summary : rt.certificate.summary);
      c.flights.reason = "not certified";
    } else {
      MaxSpeedProgress runs;
      if (progress) {
        runs = [&](int index, double duration, int done, int total) {
          LimitsSearchEvent e;
          e.kind = LimitsSearchEvent::Kind::kRuns;
          e.evaluation = index;
          e.duration = duration;
          e.done = done;
          e.total = total;
          progress(e);
        };
      }
      c.flights = EvaluateDuration(rt.trajectory, vehicle, c.duration, options.flights, clearance, runs, evaluation);
      c.problem = c.flights.passed ? "" : c.flights.reason;
    }
    ++evaluation;
    const bool passed = c.passed();
    if (passed && (!out.found || c.duration < out.best.trajectory.total_duration())) {
      out.found = true;
      out.best = std::move(rt);
      out.best_flights = c.flights;
      out.scale = scale;
      out.top = rung_top;
    }
    out.candidates.push_back(std::move(c));
    return passed;
  };
  // One rung of scales (the file comment); returns true when s = 1 passed.
  auto search_rung = [&]() {
    const size_t first = out.candidates.size();
    auto evaluations_of_rung = [&]() { return static_cast<int>(out.candidates.size() - first); };
    double pass = 0.0, fail = 0.0;
    double pass_duration = 0.0, fail_duration = 0.0;
    if (evaluate(1.0)) return true;
    fail = 1.0;
    fail_duration = out.candidates.back().duration;
    for (double s = 0.5; s >= options.min_scale; s /= 2) {
      if (evaluate(s)) {
        pass = s;
        pass_duration = out.candidates.back().duration;
        break;
      }
      fail = s;
      fail_duration = out.candidates.back().duration;
    }
    if (pass == 0.0) return false;
    while (evaluations_of_rung() < options.max_rung_evaluations && pass_duration > 0.0 &&
           (pass_duration - fail_duration) > tolerance * pass_duration && fail / pass > 1.0 + tolerance) {
      const double mid = std::sqrt(pass * fail);
      if (evaluate(mid)) {
        pass = mid;
        pass_duration = out.candidates.back().duration;
      } else {
        fail = mid;
        fail_duration = out.candidates.back().duration;
      }
    }
    if (out.found && out.top.max_body_rate == rung_top.max_body_rate && out.scale == pass) {
      out.failing_scale = fail;
      out.failing_duration = fail_duration;
    }
    return false;
  };
  // First rung: the scale of every limit together.
  rung_top = top;
  if (search_rung() || std::isfinite(top.max_body_rate) || !(top.min_thrust > 0.0)) return;
  // Second rung: the body rate alone, the other limits at the top (s = 1).
  auto at_rate = [&](double w) {
    rung_top = top;
    rung_top.max_body_rate = w;
    return evaluate(1.0);
  };
  double pass = 0.0, fail = std::numeric_limits<double>::infinity();
  double pass_duration = 0.0, fail_duration = out.candidates.front().duration;
  for (double w = options.body_rate_start; w >= options.body_rate_floor; w /= 2) {
    if (at_rate(w)) {
      pass = w;
      pass_duration = out.candidates.back().duration;
      break;
    }
    fail = w;
    fail_duration = out.candidates.back().duration;
  }
  if (pass == 0.0 || !std::isfinite(fail)) return;
  for (int i = 0; i < options.max_rung_evaluations && (pass_duration - fail_duration) > tolerance * pass_duration &&
                  fail / pass > 1.0 + tolerance;
       ++i) {
    const double mid = std::sqrt(pass * fail);
    if (at_rate(mid)) {
      pass = mid;
      pass_duration = out.candidates.back().duration;
    } else {
      fail = mid;
      fail_duration = out.candidates.back().duration;
    }
  }
}

}  // namespace

planning::DynamicLimits MaxSpeedTopLimits(const planning::PlanSettings& settings, bool speed_limited,
                                          const model::VehicleParameters& vehicle) {
  planning::PlanSettings s = settings;
  const model::ThrustRange range = model::CollectiveThrustRange(vehicle);
  s.vehicle_min_thrust = range.min;
  s.vehicle_max_thrust = range.max;
  s.gravity = vehicle.gravity;
  if (!speed_limited) s.max_speed = 1.0;  // a placeholder that DynamicLimitsOf() accepts
  planning::DynamicLimits top = planning::DynamicLimitsOf(s);
  if (!speed_limited) top.max_speed = std::numeric_limits<double>::infinity();
  planning::ValidateDynamicLimits(top);
  return top;
}

LimitsSearchResult SearchLimits(const trajectory::PiecewisePolynomial& plan, const PlanChecks* checks,
                                const model::VehicleParameters& vehicle, const LimitsSearchOptions& options,
                                const ObstacleClearance* clearance, const LimitsSearchProgress& progress) {
  CheckOptions(options);
  if (plan.empty() || plan.dim() < 3) {
    throw std::invalid_argument("SearchLimits: the plan is empty or has fewer than 3 outputs");
  }
  LimitsSearchResult out;
  out.top = options.top;
  if (!options.search_limits) {
    out.not_run = "the uniform search alone was asked for";
  } else if (checks == nullptr) {
    out.not_run = "no regions to certify a re-timing in";
  } else {
    CheckChecks(plan, *checks);
    planning::ValidateDynamicLimits(options.top);
    if (progress) progress({LimitsSearchEvent::Kind::kLimitsStarted});
    RunLimitsSearch(plan, *checks, vehicle, options, clearance, progress, out);
  }
  if (progress) progress({LimitsSearchEvent::Kind::kUniformStarted});
  int last_evaluation = -1;
  MaxSpeedProgress uniform_progress;
  if (progress) {
    uniform_progress = [&](int evaluation, double duration, int done, int total) {
      LimitsSearchEvent e;
      e.evaluation = evaluation;
      e.duration = duration;
      if (evaluation != last_evaluation) {
        last_evaluation = evaluation;
        e.kind = LimitsSearchEvent::Kind::kUniformCandidate;
        progress(e);
      }
      e.kind = LimitsSearchEvent::Kind::kRuns;
      e.done = done;
      e.total = total;
      progress(e);
    };
  }
  out.uniform = FindMaxSpeed(plan, vehicle, options.flights, clearance, uniform_progress);
  const double limits_duration = out.duration();
  if (out.found && (out.uniform.duration <= 0.0 || limits_duration < out.uniform.duration)) {
    out.choice = LimitsSearchChoice::kLimits;
    out.trajectory = out.best.trajectory;
  } else if (out.uniform.duration > 0.0) {
    out.choice = LimitsSearchChoice::kUniform;
    out.trajectory = plan.ScaledToDuration(out.uniform.duration);
  }
  return out;
}

}  // namespace clutterfly::simulation
