#pragma once
/** @file
The whole planning pipeline in one call: environment -> inflated obstacles -> IRIS regions ->
assignment -> polish -> certificate, with the time of every stage. Used by the CLI, the demo and
the benchmarks. */

#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "clutterfly/environment/environment.h"
#include "clutterfly/environment/inflation.h"
#include "clutterfly/planning/dynamic_limits.h"
#include "clutterfly/planning/planner.h"
#include "clutterfly/regions/region_set.h"
#include "clutterfly/regions/seeding.h"

namespace clutterfly::planning {

struct PipelineOptions {
  regions::SegmentationOptions segmentation{};
  PlannerOptions planner{};
  /** Tracking allowance (metres, >= 0): obstacles are inflated by the vehicle radius plus this
  for the regions and the certificate, so a vehicle that tracks within it does not touch the
  true obstacles (measured tracking error at 1 m/s on the courses: 5 to 9 mm). 0 is the paper's
  inflation by the radius alone. */
  double tracking_margin{0.0};
  /** How obstacles are inflated (environment/inflation.h): bevel planes within (1 + tolerance)
  of the exact offset by default, or the paper's face shifting. The regions, the planner's and
  the world-frame certificates all use this one inflation. */
  environment::InflationOptions inflation{};
  /** If non-null, these regions are used instead of segmenting (e.g. loaded from a file);
  world frame. */
  const regions::RegionSet* regions{nullptr};
  /** Plan in a local frame: everything translated by -LocalFrameOrigin(bounds) (the bounds'
  centre rounded to whole metres), the plan, regions and inflated obstacles translated back,
  and the certificate run again on the world-frame result (see PlanThroughEnvironment()).
  Off: the solvers see world coordinates, which fail far from the origin (1000 m and beyond). */
  bool local_frame{true};
};

struct PipelineResult {
  std::vector<environment::Obstacle> inflated_obstacles;
  regions::RegionSet regions;
  /** The segmentation's report (coverage, regions per stage, whether it connected the route),
  its `regions` moved into `regions` above; default (all zero) when regions were given. */
  regions::SegmentationResult segmentation;
  PlanResult plan;
  /** The local frame's origin in the world (world = local + frame_origin); zero when
  PipelineOptions::local_frame is off. Every other member is in the world frame. */
  Eigen::Vector3d frame_origin{0, 0, 0};
  double inflation_seconds{0.0};
  double segmentation_seconds{0.0};
  /** Inflation + segmentation + assignment + polish + certificate. */
  double total_seconds{0.0};
};

/** The local frame's origin for a world box: its centre, each coordinate rounded to a whole
metre (so the origin is exact and a coordinate within a factor 2 of it translates exactly,
Sterbenz). */
[[nodiscard]] Eigen::Vector3d LocalFrameOrigin(const Eigen::AlignedBox3d& bounds);

/** Runs the pipeline on a validated environment (environment::ValidateEnvironment()). When the
plan is infeasible and the segmentation did not connect the route, the status stays kInfeasible
only if the segmentation proved the route's break real (route_proven_disconnected: no free path
exists) and the message says so; otherwise it becomes kRouteNotConnected, the message giving the
regions grown against the caps and the coverage, since more regions (or samples) are then the
remedy, not more pieces.

With options.local_frame (the default) the obstacles, bounds, mission, seeds and given regions
are translated by -o, o = LocalFrameOrigin(bounds), before inflation: regions, assignment,
polish and the planner's certificate all run in coordinates of the field's size, so a field far
from the origin plans as it does at the origin (the same problem up to the rounding of the
translation). The trajectory's control points, the regions (b + A o, ellipsoid centres, seeds)
and the inflated obstacles are then translated back, and the certificate
(CertifyTrajectory()) is run again on those world-frame values with the planner's margin: the
result's certificate is that world-frame proof, so the rounding of both translations is inside
it. A plan whose world-frame certificate fails is returned as kCertificateFailed without a
trajectory. Durations are not touched by the translation.
@throws std::invalid_argument from the stages on bad input (e.g. a seed inside an obstacle),
or if tracking_margin is negative or not finite. */
[[nodiscard]] PipelineResult PlanThroughEnvironment(const environment::Environment& environment,
                                                    const PipelineOptions& options = {});

/** The default body-rate limit of a plan (rad/s): the largest of 8, 10 and 15 at which the
simulated Crazyflie (TVLQR, the on-board attitude loop, 20 ms motor lag) flew time-allocated
plans of the four courses at 1 m/s within the default 1 cm tracking margin, without divergence
(bench/results/limits.md, "A default body-rate limit"). */
inline constexpr double kDefaultMaxBodyRate = 10.0;

/** A plan request in plain values with the defaults of `clutterfly plan` (docs/cli.md): what the
command line and the Python module both turn into PipelineOptions, so the two plan alike. */
struct PlanSettings {
  /** Retime the certified plan uniformly to this total duration (seconds, > 0)... */
  std::optional<double> duration;
  /** ...or to this peak speed (m/s, > 0); neither: the fastest uniform timing within the
  limits below (TimePlan()). */
  std::optional<double> speed;
  /** Total pieces; 0 chooses them from the region graph (PlannerOptions::num_pieces); >= 0. */
  int pieces{0};
  /** Formulation: "tight" (Formulation::kTight) or "paper" (Formulation::kPaper). */
  std::string mode{"tight"};
  /** Tight mode's branching rule: "spread" or "most-ambiguous" (AssignmentBranching). */
  std::string branching{"spread"};
  /** Branch-and-bound time limit (seconds, > 0). */
  double time_limit{10.0};
  /** Branch-and-bound stopping gap (relative, >= 0). */
  double gap{0.01};
  /** Segmentation: most IRIS regions, and the free-space coverage to stop at. */
  int max_regions{40};
  double coverage{0.8};
  /** Regions file the caller loaded instead of growing regions (recorded only; empty: grown). */
  std::string regions_file;
  /** Threads for growing regions and for the branch-and-bound (>= 0; 0: all cores). */
  int threads{0};
  /** The certificate demands this distance (m, >= 0) between every piece and every face of its
  region, beyond the inflation (CertificateOptions::margin). */
  double require_margin{0.0};
  /** Obstacles are inflated by the vehicle radius plus this (m, >= 0) for planning and the
  certificate: an allowance for tracking error (5 to 9 mm measured at 1 m/s). */
  double tracking_margin{0.01};
  /** Obstacle inflation: "bevel" (face, edge and vertex planes, every point within the radius
  times 1 + inflation_tolerance of the obstacle) or "faces" (the paper's face shifting; a box's
  corners reach sqrt 3 times the radius); PipelineOptions::inflation. */
  std::string inflation{"bevel"};
  double inflation_tolerance{environment::InflationOptions{}.tolerance};
  /** Dynamic limits the certified plan is timed under and proven against (DynamicLimits):
  speed (m/s, > 0), acceleration (m/s^2, > 0; unset: none beyond the thrust), tilt (degrees from
  vertical, in (0, 90]; unset: none beyond the thrust). */
  double max_speed{1.0};
  std::optional<double> max_acceleration;
  std::optional<double> max_tilt;
  /** Jerk limit (m/s^3, > 0; unset: none) and body-rate limit (rad/s, > 0, bounded through the
  jerk and the thrust floor, DynamicLimits::max_body_rate; unset or +infinity: none, the plans of
  earlier versions). The body rate is limited by default (kDefaultMaxBodyRate): without a limit
  the time allocation shrinks pieces to tens of milliseconds, with jerks of hundreds of m/s^3
  that the vehicle's motors and attitude loop cannot follow (docs/planning.md). */
  std::optional<double> max_jerk;
  std::optional<double> max_body_rate{kDefaultMaxBodyRate};
  /** The vehicle's mass-normalized collective thrust range (m/s^2) with every rotor at its
  least and its greatest speed, and gravity: by default the paper's Crazyflie
  (model::CollectiveThrustRange of the default model::VehicleParameters; callers with a vehicle
  file set them from it). thrust_margin (in [0, 0.5)) of the range is kept free at each end for
  attitude control; the rest bounds |a + g e_z|. */
  double vehicle_min_thrust{4.0 * 0.005022 * 2.8 / 0.034};
  double vehicle_max_thrust{4.0 * 0.005022 * 40.87 / 0.034};
  double gravity{9.81};
  double thrust_margin{0.2};
  /** Durations of the pieces as decisions (PlannerOptions::time_allocation) under the limits,
  minimizing total time + time_weight * snap (>= 0, finite; 0: time-optimal). Off by default: ten
  to twenty extra small convex programs. */
  bool time_allocation{false};
  double time_weight{0.0};
  /** How the durations are searched: "descent" (TimeAllocationMethod::kBernsteinDescent) or
  "sos-search" (kSosCompassSearch). */
  std::string time_allocation_method{"descent"};
  /** Split every polished piece in two before the allocation (TimeAllocationOptions::
  split_pieces): twice the pieces, often shorter durations, a larger program. */
  bool time_allocation_split{false};
  /** Raise the pieces' degree by this much (in [0, 4]) before the allocation, the continuity
  kept (TimeAllocationOptions::degree_elevation): free control points in every piece, shorter
  durations, a larger program. */
  int time_allocation_degree_elevation{0};
};

/** A PlanSettings member out of range: field() is the member's name ("time_limit"), detail()
what was expected; what() is "FIELD: DETAIL". */
class PlanSettingsError : public std::invalid_argument {
 public:
  PlanSettingsError(std::string field, std::string detail);
  const std::string& field() const { return field_; }
  const std::string& detail() const { return detail_; }

 private:
  std::string field_;
  std::string detail_;
};

/** The pipeline options `settings` ask for (segmentation, planner, tracking margin); progress
callbacks and `regions` are left for the caller to set.
@throws PlanSettingsError if time_limit is not positive, gap is negative, pieces or threads is
negative, require_margin or tracking_margin is negative or not finite, or mode or branching is
not one of its names (checked in that order); then inflation not "bevel" or "faces", or
inflation_tolerance outside [0.01, 1]. */
[[nodiscard]] PipelineOptions PipelineOptionsOf(const PlanSettings& settings);

/** The dynamic limits of `settings` (the speed limit is settings.speed, up to the proof's
tolerance, when a peak speed is asked for). @throws PlanSettingsError naming the member
(max_speed, max_acceleration, max_tilt, max_jerk, max_body_rate, thrust_margin; "vehicle" when the thrust range with the
margin cannot hold hover). */
[[nodiscard]] DynamicLimits DynamicLimitsOf(const PlanSettings& settings);

/** A certified plan timed within its limits. */
struct TimedPlan {
  /** False when the timing the settings ask for (duration or speed) breaks a limit; then
  `trajectory` is empty and `message` names the limit. */
  bool within{false};
  trajectory::PiecewisePolynomial trajectory;
  /** The proof of the limits for `trajectory` (or for the rejected timing). */
  DynamicLimitsReport proof;
  /** The limit that set the timing (FastestUniformRetime), "" for a timing the settings gave. */
  std::string binding;
  std::string message;
};

/** The planner's unit-duration trajectory timed as `settings` ask: uniformly scaled to
settings.duration or to the peak speed settings.speed, with the limits proven; else the fastest
uniform timing within DynamicLimitsOf(settings) (FastestUniformRetime).
@throws PlanSettingsError as DynamicLimitsOf(); std::invalid_argument from
PiecewisePolynomial::ScaledToDuration() and ScaledToPeakSpeed() (not positive; a path that never
moves). */
[[nodiscard]] TimedPlan TimePlan(const trajectory::PiecewisePolynomial& unit_time,
                                 const PlanSettings& settings);

/** TimePlan()'s trajectory. @throws std::domain_error with TimedPlan::message when the timing
asked for breaks a limit; as TimePlan(). */
[[nodiscard]] trajectory::PiecewisePolynomial TimedTrajectory(
    const trajectory::PiecewisePolynomial& unit_time, const PlanSettings& settings);

}  // namespace clutterfly::planning
