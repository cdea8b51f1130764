#include "clutterfly/simulation/max_speed.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "clutterfly/flatness/flatness.h"
#include "clutterfly/model/require.h"

namespace clutterfly::simulation {

using model::Require;

namespace {

void CheckOptions(const MaxSpeedOptions& o) {
  Require(o.runs > 0, "MaxSpeedOptions::runs", o.runs, "> 0");
  Require(std::isfinite(o.max_error) && o.max_error > 0.0, "MaxSpeedOptions::max_error",
          o.max_error, "> 0");
  Require(std::isfinite(o.max_saturation_time) && o.max_saturation_time >= 0.0,
          "MaxSpeedOptions::max_saturation_time", o.max_saturation_time, ">= 0");
  Require(std::isfinite(o.min_clearance), "MaxSpeedOptions::min_clearance", o.min_clearance,
          "a finite value");
  Require(o.relative_tolerance > 0.0 && o.relative_tolerance < 1.0,
          "MaxSpeedOptions::relative_tolerance", o.relative_tolerance, "a value in (0, 1)");
  Require(o.max_evaluations >= 2, "MaxSpeedOptions::max_evaluations", o.max_evaluations, ">= 2");
  Require(o.min_duration_fraction > 0.0 && o.min_duration_fraction < 1.0,
          "MaxSpeedOptions::min_duration_fraction", o.min_duration_fraction, "a value in (0, 1)");
  Require(std::isfinite(o.max_duration_factor) && o.max_duration_factor >= 1.0,
          "MaxSpeedOptions::max_duration_factor", o.max_duration_factor, ">= 1");
  Require(o.threads >= 0, "MaxSpeedOptions::threads", o.threads, ">= 0");
}

}  // namespace

unsigned RunSeed(unsigned base, int run) {
  std::uint64_t z = (static_cast<std::uint64_t>(base) << 32) ^ static_cast<std::uint64_t>(run);
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return static_cast<unsigned>(z & 0xffffffffULL);
}

MaxSpeedCandidate EvaluateDuration(const trajectory::PiecewisePolynomial& trajectory,
                                   const model::VehicleParameters& vehicle, double duration,
                                   const MaxSpeedOptions& options,
                                   const ObstacleClearance* clearance,
                                   const MaxSpeedProgress& progress, int evaluation) {
  CheckOptions(options);
  Require(std::isfinite(duration) && duration > 0.0, "MaxSpeedOptions::(duration)", duration,
          "> 0");
  MaxSpeedCandidate c;
  c.duration = duration;
  const trajectory::PiecewisePolynomial plan = trajectory.ScaledToDuration(duration);
  c.peak_speed = plan.PeakSpeed();
  c.min_clearance = std::numeric_limits<double>::infinity();
  // Quick rejection: the nominal itself is singular or needs more than the rotors give.
  flatness::FeasibilityOptions fo;
  fo.flatness = options.tvlqr.flatness;
  fo.sample_step = std::min(2e-3, duration / 200.0);
  const flatness::FeasibilityReport feasibility = flatness::AnalyzeTrajectory(plan, vehicle, fo);
  if (feasibility.status != flatness::FeasibilityStatus::kFeasible) {
    c.reason = feasibility.status == flatness::FeasibilityStatus::kSingular ? "singular"
                                                                            : "rotor limits";
    c.failed_runs = options.runs;
    return c;
  }
  std::optional<control::TvlqrController> synthesized;
  try {
    synthesized.emplace(control::TvlqrController::Synthesize(plan, vehicle, options.tvlqr));
  } catch (const std::domain_error&) {  // a singularity between the feasibility samples
    c.reason = "singular";
    c.failed_runs = options.runs;
    return c;
  } catch (const std::runtime_error&) {  // Riccati divergence: far too aggressive
    c.reason = "tvlqr";
    c.failed_runs = options.runs;
    return c;
  }
  const control::TvlqrController& controller = *synthesized;

  std::vector<SimulationResult> results(options.runs);
  std::atomic<int> next{0};
  std::mutex progress_mutex;
  int done = 0;
  auto worker = [&]() {
    for (int i = next.fetch_add(1); i < options.runs; i = next.fetch_add(1)) {
      SimulationOptions so = options.simulation;
      so.seed = RunSeed(options.seed, i);
      so.log_rate_hz = 0.0;
      results[i] = Simulate(controller, so, clearance);
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(evaluation, duration, ++done, options.runs);
      }
    }
  };
  int threads = options.threads > 0 ? options.threads
                                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min(threads, options.runs);
  if (threads <= 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (int i = 0; i < threads; ++i) pool.emplace_back(worker);
    for (std::thread& t : pool) t.join();
  }

  double rms_sum = 0.0;
  std::string reason;
  for (const SimulationResult& r : results) {
    const TrackingMetrics& m = r.metrics;
    c.worst_max_error = std::max(c.worst_max_error, m.max_position_error);
    c.worst_saturation_time = std::max(c.worst_saturation_time, m.saturation_time);
    c.min_clearance = std::min(c.min_clearance, m.min_clearance);
    rms_sum += m.rms_position_error;
    std::string why;
    if (r.status == SimulationStatus::kDiverged) why = "diverged";
    else if (m.max_position_error > options.max_error) why = "error";
    else if (m.saturation_time > options.max_saturation_time) why = "saturation";
    else if (!(m.min_clearance > options.min_clearance)) why = "clearance";
    if (!why.empty()) {
      ++c.failed_runs;
      if (reason.empty()) reason = why;
    }
  }
  c.mean_rms_error = rms_sum / options.runs;
  c.passed = c.failed_runs == 0;
  c.reason = reason;
  return c;
}

MaxSpeedResult FindMaxSpeed(const trajectory::PiecewisePolynomial& trajectory,
                            const model::VehicleParameters& vehicle,
                            const MaxSpeedOptions& options, const ObstacleClearance* clearance,
                            const MaxSpeedProgress& progress) {
  CheckOptions(options);
  if (trajectory.empty() || trajectory.dim() < 3) {
    throw std::invalid_argument("FindMaxSpeed: the trajectory is empty or has fewer than 3 outputs");
  }
  MaxSpeedResult result;
  const double base = trajectory.total_duration();
  const double lowest = options.min_duration_fraction * base;
  const double highest = options.max_duration_factor * base;
  auto evaluate = [&](double duration) {
    const int index = static_cast<int>(result.candidates.size());
    result.candidates.push_back(
        EvaluateDuration(trajectory, vehicle, duration, options, clearance, progress, index));
    return result.candidates.back();
  };
  auto budget_left = [&] {
    return static_cast<int>(result.candidates.size()) < options.max_evaluations;
  };

  double pass = 0.0, fail = 0.0;
  MaxSpeedCandidate best;
  MaxSpeedCandidate first = evaluate(base);
  if (first.passed) {
    pass = base;
    best = first;
    // Shrink by halves until a failure or the lower bound.
    double d = base;
    while (budget_left()) {
      d = std::max(0.5 * d, lowest);
      const MaxSpeedCandidate c = evaluate(d);
      if (!c.passed) {
        fail = d;
        break;
      }
      pass = d;
      best = c;
      if (d <= lowest) break;
    }
    if (fail == 0.0) {
      result.status =
          pass <= lowest ? MaxSpeedStatus::kLowerBoundReached : MaxSpeedStatus::kEvaluationLimit;
    }
  } else {
    fail = base;
    double d = base;
    while (budget_left() && d < highest) {
      d = std::min(2.0 * d, highest);
      const MaxSpeedCandidate c = evaluate(d);
      if (c.passed) {
        pass = d;
        best = c;
        break;
      }
      fail = d;
    }
    if (pass == 0.0) {
      result.status = d >= highest ? MaxSpeedStatus::kNeverPasses : MaxSpeedStatus::kEvaluationLimit;
    }
  }
  if (pass > 0.0 && fail > 0.0) {
    result.status = MaxSpeedStatus::kFound;
    while ((pass - fail) / pass > options.relative_tolerance) {
      if (!budget_left()) {
        result.status = MaxSpeedStatus::kEvaluationLimit;
        break;
      }
      const double mid = 0.5 * (pass + fail);
      const MaxSpeedCandidate c = evaluate(mid);
      if (c.passed) {
        pass = mid;
        best = c;
      } else {
        fail = mid;
      }
    }
  }
  result.duration = pass;
  result.failing_duration = fail;
  result.best = best;
  result.peak_speed = pass > 0.0 ? best.peak_speed : 0.0;
  return result;
}

}  // namespace clutterfly::simulation
