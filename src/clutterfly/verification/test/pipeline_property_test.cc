// The guarantee at scale (issue 7, item 4): the planning pipeline on seeded random forests and
// string fields; every trajectory it returns is checked exactly against the TRUE obstacles and
// the vehicle radius (CheckClearance, written apart from the planner's certificate), and every
// failure must carry a status and an explanation. The planner certifies against the inflated
// obstacles, which contain the Minkowski sum of the true ones with the ball, so the true
// clearance must be >= radius (up to 1e-6 m of numerical slack).
//
// Default suite: 20 problems. LONG target (CLUTTERFLY_LONG_TESTS=ON): 1000 problems, seeds from
// CLUTTERFLY_PROPERTY_FIRST_SEED (default 0), count from CLUTTERFLY_PROPERTY_COUNT.
// With CLUTTERFLY_PROPERTY_LIMITS=1 every returned trajectory is timed as `clutterfly plan` times
// it (TimePlan under the default PlanSettings' limits: 1 m/s, the Crazyflie's thrust range less
// its margin) and its limits are checked twice: the proof (ProveDynamicLimits) and dense
// sampling of speed, thrust and tilt; with CLUTTERFLY_PROPERTY_TIME_ALLOCATION=1 the pieces'
// durations are allocated (PlannerOptions::time_allocation) before that timing; with
// CLUTTERFLY_PROPERTY_BODY_RATE=W (rad/s) a body-rate limit joins the limits, and the samples
// check the roll and pitch rate |j - (j.z_b) z_b| / |f| against it too. (issue 14)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>

#include "clutterfly/environment/mission.h"
#include "clutterfly/planning/pipeline.h"
#include "clutterfly/verification/property_check.h"

#ifndef CLUTTERFLY_PROPERTY_PROBLEMS
#define CLUTTERFLY_PROPERTY_PROBLEMS 20
#endif

namespace clutterfly::verification {
namespace {

int EnvInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : fallback;
}

/** Limits checks over the run (CLUTTERFLY_PROPERTY_LIMITS). */
struct LimitsTally {
  int timed{0};
  int allocated{0};
  int proof_violations{0};
  int sampled_violations{0};
  double worst_sampled_speed_ratio{0.0};
  double worst_sampled_thrust_ratio{0.0};
  double worst_sampled_rate_ratio{0.0};
};
LimitsTally g_limits;

/** Dense sampling (2001 points a piece) of speed and thrust against the limits: an independent
check of the proof's verdict (a sample above a limit is a violation, whatever the proof says). */
void SampleLimits(const trajectory::PiecewisePolynomial& t, const planning::DynamicLimits& l) {
  double t0 = 0.0;
  bool bad = false;
  for (int j = 0; j < t.num_pieces(); ++j) {
    const double T = t.durations()[j];
    for (int i = 0; i <= 2000; ++i) {
      const double tt = std::min(t0 + T * i / 2000.0, t.total_duration());
      const Eigen::Vector3d v = t.Position(tt, 1);
      const Eigen::Vector3d f = t.Position(tt, 2) + Eigen::Vector3d(0, 0, l.gravity);
      g_limits.worst_sampled_speed_ratio = std::max(g_limits.worst_sampled_speed_ratio, v.norm() / l.max_speed);
      g_limits.worst_sampled_thrust_ratio = std::max(g_limits.worst_sampled_thrust_ratio, f.norm() / l.max_thrust);
      if (v.norm() > l.max_speed * (1 + 1e-9) || f.norm() > l.max_thrust * (1 + 1e-9) ||
          f.norm() < l.min_thrust * (1 - 1e-9)) {
        bad = true;
      }
      if (std::isfinite(l.max_body_rate)) {
        const Eigen::Vector3d j = t.Position(tt, 3);
        const Eigen::Vector3d z = f.normalized();
        const double rate = (j - j.dot(z) * z).norm() / f.norm();
        g_limits.worst_sampled_rate_ratio = std::max(g_limits.worst_sampled_rate_ratio, rate / l.max_body_rate);
        if (rate > l.max_body_rate * (1 + 1e-9)) bad = true;
      }
    }
    t0 += T;
  }
  if (bad) ++g_limits.sampled_violations;
}

PlannerAnswer PlanWithPipeline(const environment::Environment& env) {
  environment::ValidateEnvironment(env);  // throws std::invalid_argument: an explained failure
  const bool limits = EnvInt("CLUTTERFLY_PROPERTY_LIMITS", 0) != 0;
  const bool allocate = EnvInt("CLUTTERFLY_PROPERTY_TIME_ALLOCATION", 0) != 0;
  planning::PlanSettings settings;
  if (const char* rate = std::getenv("CLUTTERFLY_PROPERTY_BODY_RATE")) settings.max_body_rate = std::atof(rate);
  planning::PipelineOptions po;
  if (allocate) {
    planning::TimeAllocationOptions ta;
    ta.time_weight = 0.0;
    ta.limits = planning::DynamicLimitsOf(settings);
    po.planner.time_allocation = ta;
  }
  const planning::PipelineResult r = planning::PlanThroughEnvironment(env, po);
  PlannerAnswer a;
  a.status = planning::ToString(r.plan.status);
  a.explanation = r.plan.message;
  a.returned_trajectory = (r.plan.status == planning::PlanStatus::kOptimal ||
                           r.plan.status == planning::PlanStatus::kFeasible) &&
                          !r.plan.trajectory.empty();
  if (a.returned_trajectory) a.trajectory = r.plan.trajectory;
  if (a.returned_trajectory && (limits || allocate)) {
    if (r.plan.stats.time_allocation.allocated) ++g_limits.allocated;
    const planning::TimedPlan timed = planning::TimePlan(r.plan.trajectory, settings);
    ++g_limits.timed;
    const planning::DynamicLimits l = planning::DynamicLimitsOf(settings);
    if (!timed.within || !planning::ProveDynamicLimits(timed.trajectory, l, 1e-9).within) ++g_limits.proof_violations;
    SampleLimits(timed.trajectory, l);
    a.trajectory = timed.trajectory;
  }
  return a;
}

TEST(PipelinePropertyTest, NoReturnedTrajectoryPenetratesAndEveryFailureIsExplained) {
  const int count = EnvInt("CLUTTERFLY_PROPERTY_COUNT", CLUTTERFLY_PROPERTY_PROBLEMS);
  const auto first = static_cast<std::uint32_t>(EnvInt("CLUTTERFLY_PROPERTY_FIRST_SEED", 0));
  const PropertyReport report = CheckPlannerOnRandomProblems(count, first, PlanWithPipeline);
  std::printf("problems %d, trajectories %d, penetrations %d, unproven %d, out of bounds %d, "
              "failures %d (unexplained %d), least clearance %.6g m\n",
              report.problems, report.trajectories, report.penetrations, report.unproven,
              report.out_of_bounds, report.failures, report.unexplained_failures,
              report.min_clearance);
  for (const auto& [status, n] : report.failure_statuses) std::printf("  %s: %d\n", status.c_str(), n);
  if (g_limits.timed > 0) {
    std::printf("limits: timed %d (allocated %d), proof violations %d, sampled violations %d, "
                "largest sampled speed / limit %.9f, thrust / ceiling %.9f, body rate / limit %.9f\n",
                g_limits.timed, g_limits.allocated, g_limits.proof_violations, g_limits.sampled_violations,
                g_limits.worst_sampled_speed_ratio, g_limits.worst_sampled_thrust_ratio,
                g_limits.worst_sampled_rate_ratio);
  }
  EXPECT_EQ(g_limits.proof_violations, 0);
  EXPECT_EQ(g_limits.sampled_violations, 0);
  for (const std::string& v : report.violations) ADD_FAILURE() << v;
  EXPECT_EQ(report.penetrations, 0);
  EXPECT_EQ(report.unproven, 0);
  EXPECT_EQ(report.out_of_bounds, 0);
  EXPECT_EQ(report.unexplained_failures, 0);
  EXPECT_EQ(report.problems, count);
}

}  // namespace
}  // namespace clutterfly::verification
