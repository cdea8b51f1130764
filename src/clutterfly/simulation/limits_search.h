#pragma once
/** @file
The fastest plan of a route that the closed loop flies (issue 14 item 4; `clutterfly maxspeed`).
Two searches over the same seeded Monte-Carlo flights (common random numbers, FindMaxSpeed()'s
pass criteria: every run within the error bound, the rotors unsaturated, no contact):

1. The limits search. Candidates are time-optimal plans of the same route and assignment under
   the scaled limits planning::ScaledLimits(top, s), re-timed by planning::RetimeFixedAssignment()
   (durations re-allocated, or the plan's own uniform timing when that is faster), each certified
   in the plan's regions and proven within its limits before it is flown; a candidate that is
   not certified fails without a flight. The search runs on rungs, each a family of limits with
   one free scale:
   - the scale s of every limit together (the top limits as given): s = 1 first; then halving
     (1/2, 1/4, ... down to min_scale) until one passes; then bisection in log s between the
     passing and the failing scale until their durations, or the scales, are within the relative
     tolerance (the allocation is local: its duration need not be continuous in s);
   - only when s = 1 fails, the top has no body-rate limit and a positive thrust floor: the body
     rate w alone, the other limits at the top (s = 1): body_rate_start halved until one passes
     (down to body_rate_floor), then bisection in log w between the passing and the failing rate,
     as above.
   The answer is the shortest passing candidate over every rung.
2. The uniform search: FindMaxSpeed() on the plan as given (today's uniform retime), the same
   runs, seeds, controller and tolerance.

Whichever passes faster is the chosen plan. Every trajectory the limits search returns is
certified and proven within its limits (the certificate is RetimeFixedAssignment()'s, never
weakened); the uniform retime keeps the plan's path, so its containment certificate holds at any
timing. Deterministic: the same inputs give the same candidates, in the same order, whatever the
thread count. */

#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "clutterfly/environment/environment.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/model/vehicle.h"
#include "clutterfly/planning/dynamic_limits.h"
#include "clutterfly/planning/pipeline.h"
#include "clutterfly/planning/time_allocation.h"
#include "clutterfly/simulation/max_speed.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::simulation {

/** What certifies a re-timing of a plan: the checks the plan itself was certified with. */
struct PlanChecks {
  /** Index into `regions` of every piece of the plan; one per piece. */
  std::vector<int> piece_regions;
  /** The regions {x : A x <= b} (metres). */
  std::vector<geometry::HPolytope> regions;
  /** The obstacles inflated as for the plan (vehicle radius plus tracking margin). */
  std::vector<environment::Obstacle> inflated_obstacles;
  Eigen::AlignedBox3d bounds{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  /** The margin the plan's certificate required (metres, >= 0). */
  double certificate_margin{0.0};
  /** Via points the plan passes at breakpoints (kept by every re-timing), metres. */
  std::vector<Eigen::Vector3d> waypoints;
};

/** Options of SearchLimits(). */
struct LimitsSearchOptions {
  /** The Monte-Carlo flights of every candidate and their pass criteria (runs, seed, error
  bound, saturation, clearance, threads, noise, controller); `flights.relative_tolerance` is the
  tolerance of both searches. */
  MaxSpeedOptions flights;
  /** The top limits (MaxSpeedTopLimits()): s = 1 of the first rung; each finite one is scaled. */
  planning::DynamicLimits top;
  /** False: the uniform search alone (`--search uniform`). */
  bool search_limits{true};
  /** Smallest scale the halving tries; in (0, 1]. */
  double min_scale{1.0 / 16};
  /** Evaluations of one rung's bisection at most (its s = 1 and halving included); >= 1. */
  int max_rung_evaluations{16};
  /** The body-rate rung: its first rate and the lowest it halves to (rad/s; 0 < floor <= start). */
  double body_rate_start{16.0};
  double body_rate_floor{1.0};
  /** The polish's containment margin of the re-timing (metres; the planner's
  PlannerOptions::margin). */
  double polish_margin{1e-6};
};

/** One candidate plan of the limits search. */
struct LimitsCandidate {
  /** The scale and the rung's top body rate (rad/s; infinity: none); its limits are
  planning::ScaledLimits(top with that body rate, scale). */
  double scale{0.0};
  double top_body_rate{std::numeric_limits<double>::infinity()};
  planning::DynamicLimits limits;
  /** Certified in the plan's regions and proven within `limits`. */
  bool certified{false};
  /** Durations re-allocated (false: the plan's uniform timing was faster). */
  bool allocated{false};
  /** Total duration of the candidate (seconds; 0 if the re-timing returned none). */
  double duration{0.0};
  /** Its flights (reason "not certified" and no runs when not certified). */
  MaxSpeedCandidate flights;
  /** The limit that set its timing (planning::FixedAssignmentRetime::binding). */
  std::string binding;
  /** Why it failed ("" if it passed): "not certified: ..." or the flights' reason. */
  std::string problem;
  bool passed() const { return certified && flights.passed; }
};

/** Which plan SearchLimits() chose. */
enum class LimitsSearchChoice {
  kLimits,   ///< the limits search's best candidate
  kUniform,  ///< the uniform retime of the plan
  kNone,     ///< nothing passed
};

/** Outcome of SearchLimits(). */
struct LimitsSearchResult {
  /** Whether the limits search ran, and why not ("" when it did): search_limits false, no
  checks, or a plan whose chain cannot be rebuilt (a via point at no breakpoint). */
  bool limits_run{false};
  std::string not_run;
  /** A passing candidate exists; the fields below describe the shortest one. */
  bool found{false};
  double scale{0.0};
  /** The rung's top limits of the best candidate (the given top, or it with a body rate). */
  planning::DynamicLimits top;
  /** The best candidate's re-timing: its trajectory, proof, certificate and binding. */
  planning::FixedAssignmentRetime best;
  MaxSpeedCandidate best_flights;
  /** The failing scale just above the best on its rung, and its duration (0 if none). */
  double failing_scale{0.0};
  double failing_duration{0.0};
  /** Every candidate, in order of evaluation. */
  std::vector<LimitsCandidate> candidates;
  /** The uniform search of the plan as given (FindMaxSpeed()). */
  MaxSpeedResult uniform;
  /** The faster passing plan of the two (on a tie, the uniform retime) and its trajectory
  (empty for kNone). */
  LimitsSearchChoice choice{LimitsSearchChoice::kNone};
  trajectory::PiecewisePolynomial trajectory;
  /** Total duration of the limits search's best (seconds; 0 if none found). */
  double duration() const { return found ? best.trajectory.total_duration() : 0.0; }
  /** The uniform retime's shortest passing duration (seconds; 0 if none). */
  double uniform_duration() const { return uniform.duration; }
};

/** Progress of SearchLimits(), one event at a time (from worker threads during the runs, one
call at a time). */
struct LimitsSearchEvent {
  enum class Kind {
    kLimitsStarted,     ///< the limits search begins
    kLimitsCandidate,   ///< a candidate was re-timed (scale, top_body_rate, duration, allocated, certified)
    kUniformStarted,    ///< the uniform search begins
    kUniformCandidate,  ///< a uniform candidate begins (evaluation, duration)
    kRuns,              ///< `done` of `total` runs of the current candidate flown
  };
  Kind kind{Kind::kLimitsStarted};
  /** Index of the candidate within its search. */
  int evaluation{0};
  double scale{0.0};
  double top_body_rate{std::numeric_limits<double>::infinity()};
  double duration{0.0};
  bool allocated{false};
  bool certified{false};
  int done{0};
  int total{0};
};
using LimitsSearchProgress = std::function<void(const LimitsSearchEvent&)>;

/** The top limits of the search: the vehicle's collective thrust range less
settings.thrust_margin, and the limits in `settings` (max_acceleration, max_tilt in degrees,
max_jerk, max_body_rate); the speed limit settings.max_speed when `speed_limited`, else none.
@throws planning::PlanSettingsError naming the member as planning::DynamicLimitsOf() (field
"vehicle" when the thrust range with the margin cannot hold hover); std::invalid_argument as
planning::ValidateDynamicLimits(). */
[[nodiscard]] planning::DynamicLimits MaxSpeedTopLimits(const planning::PlanSettings& settings,
                                                        bool speed_limited,
                                                        const model::VehicleParameters& vehicle);

/** The fastest plan of `plan`'s route that the flights fly (the file comment). `checks` may be
null (no regions: the uniform search alone, not_run says so); `clearance` may be null (no
obstacles: the contact criterion is vacuous).
@throws std::invalid_argument naming the option if one is out of range (as FindMaxSpeed(), and
min_scale, max_rung_evaluations, body_rate_start, body_rate_floor, polish_margin), if
checks->piece_regions does not have one entry per piece or names a missing region, or if the
plan is empty or has fewer than 3 outputs. */
[[nodiscard]] LimitsSearchResult SearchLimits(const trajectory::PiecewisePolynomial& plan,
                                              const PlanChecks* checks,
                                              const model::VehicleParameters& vehicle,
                                              const LimitsSearchOptions& options,
                                              const ObstacleClearance* clearance = nullptr,
                                              const LimitsSearchProgress& progress = {});

}  // namespace clutterfly::simulation
