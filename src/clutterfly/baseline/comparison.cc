#include "clutterfly/baseline/comparison.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <time.h>

#include "clutterfly/baseline/min_snap.h"

namespace clutterfly::baseline {
namespace {

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double Median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double SampledLength(const trajectory::PiecewisePolynomial& t) {
  double length = 0.0;
  for (int j = 0; j < t.num_pieces(); ++j) {
    Eigen::Vector3d prev = t.EvaluatePiece(j, 0.0).head<3>();
    for (int i = 1; i <= 200; ++i) {
      const Eigen::Vector3d p = t.EvaluatePiece(j, i / 200.0).head<3>();
      length += (p - prev).norm();
      prev = p;
    }
  }
  return length;
}

void FillTrajectoryMetrics(const trajectory::PiecewisePolynomial& t,
                           const environment::Environment& env, const ComparisonOptions& options,
                           ComparisonRun& run) {
  run.has_trajectory = true;
  run.path_length = SampledLength(t);
  if (t.PeakSpeed() > 0.0) {
    run.snap_cost = IntegratedSquaredSnap(t.ScaledToPeakSpeed(options.reference_speed));
  }
  run.inside_bounds = verification::CheckWithinBounds(t, env.bounds).inside;
}

void FillDepth(ComparisonRun& run) {
  if (run.exact.verdict == verification::ClearanceVerdict::kPenetrates) {
    run.penetration_depth = run.exact.radius - run.exact.min_distance_upper;
  }
}

std::string Fixed(double x, int digits) {
  if (std::isnan(x)) return "-";
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << x;
  return s.str();
}

std::string General(double x) {
  if (std::isnan(x)) return "-";
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}

}  // namespace

std::vector<ComparisonRun> RunComparison(const std::vector<environment::Environment>& environments,
                                         const std::vector<NamedPlanner>& others,
                                         const ComparisonOptions& options) {
  if (options.baseline_runs < 0) {
    throw std::invalid_argument("ComparisonOptions::baseline_runs = " +
                                std::to_string(options.baseline_runs) + "; expected >= 0");
  }
  if (!(options.reference_speed > 0.0) || !std::isfinite(options.reference_speed)) {
    throw std::invalid_argument("ComparisonOptions::reference_speed = " +
                                std::to_string(options.reference_speed) + "; expected > 0 (m/s)");
  }
  std::vector<ComparisonRun> runs;
  for (const environment::Environment& env : environments) {
    for (int i = 0; i < options.baseline_runs; ++i) {
      RrtStarMinSnapOptions o = options.baseline;
      o.seed = options.first_seed + static_cast<unsigned>(i);
      o.exact_check = options.exact_check;
      const double cpu0 = ThreadCpuSeconds();
      const RrtStarMinSnapResult r = PlanRrtStarMinSnap(env, o);
      const double cpu = ThreadCpuSeconds() - cpu0;
      ComparisonRun run;
      run.planner = options.baseline_name;
      run.environment = env.name;
      run.seed = o.seed;
      run.status = std::string(ToString(r.status));
      run.planning_seconds = r.planning_seconds;
      run.planning_cpu_seconds = cpu;
      run.first_solution_seconds = r.first_solution_seconds;
      run.refinements = r.refinements;
      // A smoothed trajectory whose own samples collide is a failure the pipeline reports, not a
      // trajectory it returns: only successes count.
      if (r.status == RrtStarMinSnapStatus::kSuccess) {
        FillTrajectoryMetrics(r.trajectory, env, options, run);
        run.exact = r.exact;
        run.exact_polyline = r.exact_polyline;
        FillDepth(run);
      }
      if (options.on_run) options.on_run(run);
      runs.push_back(std::move(run));
    }
    for (const NamedPlanner& planner : others) {
      const double cpu0 = ThreadCpuSeconds();
      const PlannerOutcome outcome = planner.plan(env);
      const double cpu = ThreadCpuSeconds() - cpu0;
      ComparisonRun run;
      run.planner = planner.name;
      run.environment = env.name;
      run.status = outcome.status;
      run.planning_seconds = outcome.planning_seconds;
      run.planning_cpu_seconds = cpu;
      if (outcome.trajectory && !outcome.trajectory->empty()) {
        FillTrajectoryMetrics(*outcome.trajectory, env, options, run);
        run.exact = verification::CheckClearance(*outcome.trajectory, env.obstacles,
                                                 env.vehicle_radius, options.exact_check);
        FillDepth(run);
      }
      if (options.on_run) options.on_run(run);
      runs.push_back(std::move(run));
    }
  }
  return runs;
}

std::vector<ComparisonSummary> SummarizeComparison(const std::vector<ComparisonRun>& runs) {
  std::vector<ComparisonSummary> out;
  auto summarize = [&](const std::string& planner, const std::string& environment,
                       bool all_environments) {
    ComparisonSummary s;
    s.planner = planner;
    s.environment = environment;
    std::vector<double> times, cpus, firsts, snaps, lengths;
    for (const ComparisonRun& r : runs) {
      if (r.planner != planner || (!all_environments && r.environment != environment)) continue;
      ++s.runs;
      times.push_back(r.planning_seconds);
      cpus.push_back(r.planning_cpu_seconds);
      firsts.push_back(r.first_solution_seconds);
      if (!r.has_trajectory) continue;
      ++s.trajectories;
      snaps.push_back(r.snap_cost);
      lengths.push_back(r.path_length);
      if (r.exact.verdict == verification::ClearanceVerdict::kPenetrates) ++s.penetrating;
      if (r.exact.verdict == verification::ClearanceVerdict::kUndecided) ++s.undecided;
      if (r.exact_polyline &&
          r.exact_polyline->verdict == verification::ClearanceVerdict::kPenetrates) {
        ++s.polyline_penetrating;
      }
      s.max_penetration_depth = std::max(s.max_penetration_depth, r.penetration_depth);
      const double c = r.exact.clearance_lower();
      if (std::isnan(s.min_clearance) || c < s.min_clearance) s.min_clearance = c;
    }
    s.median_planning_seconds = Median(times);
    s.median_planning_cpu_seconds = Median(cpus);
    s.median_first_solution_seconds = Median(firsts);
    s.median_snap_cost = Median(snaps);
    s.median_path_length = Median(lengths);
    out.push_back(s);
  };
  std::vector<std::pair<std::string, std::string>> keys;
  std::vector<std::string> planners;
  for (const ComparisonRun& r : runs) {
    const auto key = std::make_pair(r.planner, r.environment);
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
    if (std::find(planners.begin(), planners.end(), r.planner) == planners.end()) {
      planners.push_back(r.planner);
    }
  }
  for (const auto& [planner, environment] : keys) summarize(planner, environment, false);
  for (const std::string& planner : planners) summarize(planner, "all", true);
  return out;
}

std::string FormatComparisonMarkdown(const std::vector<ComparisonSummary>& summaries) {
  std::ostringstream s;
  s << "| planner | environment | runs | trajectories | penetrating (exact) | rate | "
       "RRT* polyline penetrating | "
       "deepest [mm] | least clearance [mm] | median planning wall [s] | median planning CPU [s] | "
       "median first solution [ms] | median snap cost | median length [m] |\n";
  s << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const ComparisonSummary& c : summaries) {
    s << "| " << c.planner << " | " << c.environment << " | " << c.runs << " | " << c.trajectories
      << " | " << c.penetrating << (c.undecided ? " (+" + std::to_string(c.undecided) + " undecided)" : "")
      << " | " << Fixed(100.0 * c.penetration_rate(), 0) << " % | "
      << (c.planner.rfind("rrt*", 0) == 0 ? std::to_string(c.polyline_penetrating) : std::string("-"))
      << " | "
      << Fixed(1000.0 * c.max_penetration_depth, 2) << " | " << Fixed(1000.0 * c.min_clearance, 2)
      << " | " << Fixed(c.median_planning_seconds, 3) << " | "
      << Fixed(c.median_planning_cpu_seconds, 3) << " | "
      << Fixed(1000.0 * c.median_first_solution_seconds, 1) << " | " << General(c.median_snap_cost)
      << " | " << Fixed(c.median_path_length, 3) << " |\n";
  }
  return s.str();
}

}  // namespace clutterfly::baseline
