#include "clutterfly/planning/pipeline.h"

#include <chrono>
#include <optional>
#include <cmath>
#include <cstdio>
#include <utility>
#include <stdexcept>
#include <string>

#include "clutterfly/regions/iris.h"

namespace clutterfly::planning {
namespace {

// Every position of the planning problem moved by `shift` (metres): world -> local with -o,
// local -> world with +o. Faces keep their unit normals: b + a.shift.
geometry::HPolytope Translated(const geometry::HPolytope& p, const Eigen::Vector3d& shift) {
  return geometry::HPolytope(p.A(), p.b() + p.A() * shift);
}

environment::Obstacle Translated(const environment::Obstacle& o, const Eigen::Vector3d& shift) {
  environment::Obstacle t;
  t.name = o.name;
  t.hull = geometry::VPolytope(o.hull.vertices().colwise() + shift);
  t.halfspaces = Translated(o.halfspaces, shift);
  return t;
}

std::vector<environment::Obstacle> Translated(const std::vector<environment::Obstacle>& obstacles,
                                              const Eigen::Vector3d& shift) {
  std::vector<environment::Obstacle> out;
  out.reserve(obstacles.size());
  for (const auto& o : obstacles) out.push_back(Translated(o, shift));
  return out;
}

regions::RegionSet Translated(const regions::RegionSet& set, const Eigen::Vector3d& shift) {
  std::vector<regions::Region> moved;
  moved.reserve(set.regions().size());
  for (const regions::Region& r : set.regions()) {
    regions::Region t = r;
    t.polytope = Translated(r.polytope, shift);
    t.ellipsoid = geometry::Ellipsoid(r.ellipsoid.C(), r.ellipsoid.d() + shift);
    t.seed = r.seed + shift;
    moved.push_back(std::move(t));
  }
  return regions::RegionSet(std::move(moved), set.min_overlap_depth());
}

environment::Environment Translated(const environment::Environment& e, const Eigen::Vector3d& shift) {
  environment::Environment t = e;
  t.obstacles = Translated(e.obstacles, shift);
  t.bounds = Eigen::AlignedBox3d(e.bounds.min() + shift, e.bounds.max() + shift);
  t.start = e.start + shift;
  t.goal = e.goal + shift;
  for (auto& w : t.waypoints) w += shift;
  for (auto& s : t.seeds) s += shift;
  return t;
}

trajectory::PiecewisePolynomial Translated(const trajectory::PiecewisePolynomial& traj,
                                           const Eigen::Vector3d& shift) {
  if (traj.empty()) return traj;
  std::vector<Eigen::MatrixXd> points = traj.all_control_points();
  for (Eigen::MatrixXd& p : points) p.leftCols<3>().rowwise() += shift.transpose();
  return trajectory::PiecewisePolynomial(traj.durations(), std::move(points));
}

// The pipeline in the frame `environment` is given in. `inflated`, when given, are its obstacles
// already inflated (in that frame); else they are inflated here.
PipelineResult PlanInFrame(const environment::Environment& environment,
                           const PipelineOptions& options,
                           std::vector<environment::Obstacle>* inflated = nullptr);

}  // namespace

Eigen::Vector3d LocalFrameOrigin(const Eigen::AlignedBox3d& bounds) {
  Eigen::Vector3d o = bounds.center();
  for (int i = 0; i < 3; ++i) o[i] = std::isfinite(o[i]) ? std::round(o[i]) : 0.0;
  return o;
}

PipelineResult PlanThroughEnvironment(const environment::Environment& world,
                                      const PipelineOptions& options) {
  if (!options.local_frame) return PlanInFrame(world, options);
  const Eigen::Vector3d origin = LocalFrameOrigin(world.bounds);
  PipelineOptions local_options = options;
  std::optional<regions::RegionSet> local_regions;
  if (options.regions != nullptr) {
    local_regions = Translated(*options.regions, -origin);
    local_options.regions = &*local_regions;
  }
  if (!(options.tracking_margin >= 0.0) || !std::isfinite(options.tracking_margin)) {
    throw std::invalid_argument("PlanThroughEnvironment: tracking_margin must be a finite "
                                "distance >= 0 (metres), got " +
                                std::to_string(options.tracking_margin));
  }
  // The world certificate checks the regions against the true obstacles inflated in the world
  // frame (not the local inflation translated back), so no translation enters that check. The
  // local frame plans with these translated (planes and vertices moved; the same sets up to
  // rounding), not inflated a second time.
  const auto inflation_start = std::chrono::steady_clock::now();
  std::vector<environment::Obstacle> world_inflated = environment::InflateObstacles(
      world.obstacles, world.vehicle_radius + options.tracking_margin, options.inflation);
  std::vector<environment::Obstacle> local_inflated = Translated(world_inflated, -origin);
  const double inflation_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - inflation_start).count();
  // Seeds in an obstacle or outside the bounds are named in world coordinates, as the user
  // gave them (the segmentation would name the local ones).
  if (options.regions == nullptr) {
    const regions::ObstacleSet set(world_inflated);
    const std::vector<regions::Seed> seeds = regions::SeedsOf(world);
    for (size_t i = 0; i < seeds.size(); ++i) {
      const Eigen::Vector3d& p = seeds[i].point;
      char what[200];
      std::snprintf(what, sizeof(what), "SegmentFreeSpace: %s seed %zu at (%.9g, %.9g, %.9g)",
                    seeds[i].kind.c_str(), i, p.x(), p.y(), p.z());
      if (!p.allFinite()) throw std::invalid_argument(std::string(what) + " is not finite");
      const int inside = set.ObstacleContaining(p);
      if (inside >= 0) {
        throw std::invalid_argument(std::string(what) + " lies inside inflated obstacle '" +
                                    set.name(inside) + "'");
      }
    }
  }
  PipelineResult out;
  try {
    out = PlanInFrame(Translated(world, -origin), local_options, &local_inflated);
  } catch (const std::invalid_argument& e) {
    char frame[160];
    std::snprintf(frame, sizeof(frame), " (planning in the local frame: world = local + (%.9g, %.9g, %.9g))",
                  origin.x(), origin.y(), origin.z());
    throw std::invalid_argument(e.what() + std::string(frame));
  }
  out.inflation_seconds += inflation_seconds;
  out.total_seconds += inflation_seconds;
  const auto t0 = std::chrono::steady_clock::now();
  out.frame_origin = origin;
  out.inflated_obstacles = std::move(world_inflated);
  out.regions = options.regions != nullptr ? *options.regions : Translated(out.regions, origin);
  PlanResult& plan = out.plan;
  if (!plan.trajectory.empty()) {
    plan.trajectory = Translated(plan.trajectory, origin);
    // The proof is about the world-frame numbers that are returned, not the local ones.
    std::vector<geometry::HPolytope> polytopes;
    polytopes.reserve(out.regions.regions().size());
    for (const auto& r : out.regions.regions()) polytopes.push_back(r.polytope);
    CertificateOptions co;
    co.margin = options.planner.certificate_margin;
    plan.certificate = CertifyTrajectory(plan.trajectory, plan.piece_regions, polytopes,
                                         out.inflated_obstacles, world.bounds, co);
    if (!plan.certificate.certified) {
      plan.status = PlanStatus::kCertificateFailed;
      plan.message = "the plan made in the local frame (origin " + std::to_string(origin.x()) + ", " +
                     std::to_string(origin.y()) + ", " + std::to_string(origin.z()) +
                     " m) failed the certificate once translated back to the world frame: " +
                     plan.certificate.summary;
      plan.trajectory = trajectory::PiecewisePolynomial();
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  plan.stats.certificate_seconds += seconds;
  out.total_seconds += seconds;
  return out;
}

namespace {

PipelineResult PlanInFrame(const environment::Environment& environment,
                           const PipelineOptions& options,
                           std::vector<environment::Obstacle>* inflated) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  PipelineResult out;
  if (!(options.tracking_margin >= 0.0) || !std::isfinite(options.tracking_margin)) {
    throw std::invalid_argument("PlanThroughEnvironment: tracking_margin must be a finite "
                                "distance >= 0 (metres), got " +
                                std::to_string(options.tracking_margin));
  }
  out.inflated_obstacles =
      inflated != nullptr
          ? std::move(*inflated)
          : environment::InflateObstacles(environment.obstacles,
                                          environment.vehicle_radius + options.tracking_margin,
                                          options.inflation);
  const auto t1 = Clock::now();
  out.inflation_seconds = std::chrono::duration<double>(t1 - t0).count();
  if (options.regions != nullptr) {
    out.regions = *options.regions;
  } else {
    out.segmentation = regions::SegmentFreeSpaceWithReport(
        out.inflated_obstacles, environment.bounds, regions::SeedsOf(environment),
        options.segmentation);
    out.regions = std::move(out.segmentation.regions);
    out.segmentation.regions = regions::RegionSet();
  }
  out.segmentation_seconds = std::chrono::duration<double>(Clock::now() - t1).count();
  PlanningProblem problem;
  problem.start = environment.start;
  problem.goal = environment.goal;
  problem.waypoints = environment.waypoints;
  problem.regions = &out.regions;
  problem.inflated_obstacles = out.inflated_obstacles;
  problem.bounds = environment.bounds;
  out.plan = PlanTrajectory(problem, options.planner);
  if (options.regions == nullptr && out.plan.status == PlanStatus::kInfeasible &&
      !out.segmentation.route_connected) {
    char note[320];
    if (out.segmentation.route_proven_disconnected) {
      // Proven on the voxel grid of possibly-free cells (regions/free_space_grid.h).
      std::snprintf(note, sizeof(note),
                    " (proven: no free path joins route point %d and route point %d at this "
                    "inflation, whatever regions are grown)",
                    out.segmentation.disconnected_leg, out.segmentation.disconnected_leg + 1);
    } else {
      out.plan.status = PlanStatus::kRouteNotConnected;
      std::snprintf(note, sizeof(note),
                    " (the segmentation did not connect the route: %d regions (cap %d, %d along "
                    "a known free path), %.0f %% of free space covered; the free space was not "
                    "proven disconnected: more regions or samples may connect it)",
                    out.regions.size(), options.segmentation.max_regions,
                    options.segmentation.max_route_regions, 100.0 * out.segmentation.coverage);
    }
    out.plan.message += note;
  }
  out.total_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

}  // namespace

PlanSettingsError::PlanSettingsError(std::string field, std::string detail)
    : std::invalid_argument(field + ": " + detail), field_(std::move(field)), detail_(std::move(detail)) {}

PipelineOptions PipelineOptionsOf(const PlanSettings& s) {
  if (!(s.time_limit > 0.0)) throw PlanSettingsError("time_limit", "expected a positive number of seconds");
  if (!(s.gap >= 0.0)) throw PlanSettingsError("gap", "expected a relative gap >= 0");
  if (s.pieces < 0) throw PlanSettingsError("pieces", "expected 0 (automatic) or a positive count");
  if (s.threads < 0) throw PlanSettingsError("threads", "expected 0 (all cores) or a positive count");
  if (!(s.require_margin >= 0.0) || !std::isfinite(s.require_margin)) {
    throw PlanSettingsError("require_margin", "expected a distance >= 0 in metres");
  }
  if (!(s.tracking_margin >= 0.0) || !std::isfinite(s.tracking_margin)) {
    throw PlanSettingsError("tracking_margin", "expected a distance >= 0 in metres");
  }
  if (s.mode != "tight" && s.mode != "paper") {
    throw PlanSettingsError("mode", "'" + s.mode + "', expected 'tight' or 'paper'");
  }
  if (s.branching != "spread" && s.branching != "most-ambiguous") {
    throw PlanSettingsError("branching", "'" + s.branching + "', expected 'spread' or 'most-ambiguous'");
  }
  PipelineOptions po;
  po.tracking_margin = s.tracking_margin;
  try {
    po.inflation.method = environment::ParseInflationMethod(s.inflation);
  } catch (const std::invalid_argument&) {
    throw PlanSettingsError("inflation", "'" + s.inflation + "', expected 'bevel' or 'faces'");
  }
  po.inflation.tolerance = s.inflation_tolerance;
  if (!(s.inflation_tolerance >= environment::kMinInflationTolerance &&
        s.inflation_tolerance <= environment::kMaxInflationTolerance)) {
    throw PlanSettingsError("inflation_tolerance",
                            "expected a fraction of the vehicle radius in [0.01, 1]");
  }
  po.segmentation.max_regions = s.max_regions;
  po.segmentation.coverage_target = s.coverage;
  po.segmentation.num_threads = s.threads;
  po.inflation.num_threads = s.threads;  // the inflation's workers (the result does not depend on it)
  po.planner.formulation = s.mode == "paper" ? Formulation::kPaper : Formulation::kTight;
  po.planner.num_pieces = s.pieces;
  po.planner.threads = s.threads;
  po.planner.tight_branching =
      s.branching == "spread" ? AssignmentBranching::kSpread : AssignmentBranching::kMostAmbiguous;
  po.planner.relative_gap = s.gap;
  po.planner.time_limit = s.time_limit;
  po.planner.certificate_margin = s.require_margin;
  if (s.time_allocation) {
    if (!(s.time_weight >= 0.0) || !std::isfinite(s.time_weight)) {
      throw PlanSettingsError("time_weight", "expected a finite weight >= 0");
    }
    TimeAllocationOptions ta;
    if (s.time_allocation_method == "descent") {
      ta.method = TimeAllocationMethod::kBernsteinDescent;
    } else if (s.time_allocation_method == "sos-search") {
      ta.method = TimeAllocationMethod::kSosCompassSearch;
    } else {
      throw PlanSettingsError("time_allocation_method",
                              "'" + s.time_allocation_method + "', expected 'descent' or 'sos-search'");
    }
    ta.time_weight = s.time_weight;
    ta.split_pieces = s.time_allocation_split;
    if (s.time_allocation_degree_elevation < 0 || s.time_allocation_degree_elevation > 4) {
      throw PlanSettingsError("time_allocation_degree_elevation",
                              "expected 0 to 4, got " + std::to_string(s.time_allocation_degree_elevation));
    }
    ta.degree_elevation = s.time_allocation_degree_elevation;
    // Common-scale trials after the least-snap descent (time_allocation.h; never a longer total).
    ta.trial_chains = TrialChains::kLeastSnapThenCommonScale;
    ta.limits = DynamicLimitsOf(s);
    po.planner.time_allocation = ta;
  }
  return po;
}

DynamicLimits DynamicLimitsOf(const PlanSettings& s) {
  auto positive = [](double v, const char* field, const char* unit) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw PlanSettingsError(field, "expected a positive number of " + std::string(unit) + ", got " +
                                         std::to_string(v));
    }
  };
  DynamicLimits l;
  positive(s.max_speed, "max_speed", "m/s");
  l.max_speed = s.max_speed;
  // A peak speed asked for is the speed limit, up to the proof's tolerance on the peak the
  // retime puts exactly there.
  if (s.speed) l.max_speed = std::max(l.max_speed, *s.speed * (1.0 + 1e-6));
  if (s.max_acceleration) {
    positive(*s.max_acceleration, "max_acceleration", "m/s^2");
    l.max_acceleration = *s.max_acceleration;
  }
  if (s.max_tilt) {
    if (!(*s.max_tilt > 0.0 && *s.max_tilt <= 90.0)) {
      throw PlanSettingsError("max_tilt", "expected an angle in (0, 90] degrees, got " +
                                              std::to_string(*s.max_tilt));
    }
    l.max_tilt = *s.max_tilt * M_PI / 180.0;
  }
  if (s.max_jerk) {
    positive(*s.max_jerk, "max_jerk", "m/s^3");
    l.max_jerk = *s.max_jerk;
  }
  // +infinity lifts the body-rate limit (the command line's --max-body-rate inf).
  if (s.max_body_rate && !(std::isinf(*s.max_body_rate) && *s.max_body_rate > 0.0)) {
    positive(*s.max_body_rate, "max_body_rate", "rad/s");
    l.max_body_rate = *s.max_body_rate;
  }
  if (!(s.thrust_margin >= 0.0 && s.thrust_margin < 0.5)) {
    throw PlanSettingsError("thrust_margin", "expected a fraction in [0, 0.5) of the rotors' thrust "
                                             "range, got " + std::to_string(s.thrust_margin));
  }
  const double reserve = s.thrust_margin * (s.vehicle_max_thrust - s.vehicle_min_thrust);
  l.gravity = s.gravity;
  l.min_thrust = s.vehicle_min_thrust + reserve;
  l.max_thrust = s.vehicle_max_thrust - reserve;
  if (!(s.gravity > 0.0) || !(l.min_thrust >= 0.0) || l.min_thrust >= l.gravity || l.max_thrust <= l.gravity) {
    char detail[240];
    std::snprintf(detail, sizeof(detail),
                  "its rotors give a collective thrust of %.3g to %.3g m/s^2, %.3g to %.3g with the "
                  "thrust margin %g: it could not hold hover (g = %.3g m/s^2)",
                  s.vehicle_min_thrust, s.vehicle_max_thrust, l.min_thrust, l.max_thrust, s.thrust_margin,
                  s.gravity);
    throw PlanSettingsError("vehicle", detail);
  }
  return l;
}

TimedPlan TimePlan(const trajectory::PiecewisePolynomial& unit_time, const PlanSettings& settings) {
  const DynamicLimits limits = DynamicLimitsOf(settings);
  TimedPlan out;
  if (settings.duration || settings.speed) {
    trajectory::PiecewisePolynomial timed = settings.duration ? unit_time.ScaledToDuration(*settings.duration)
                                                              : unit_time.ScaledToPeakSpeed(*settings.speed);
    out.proof = ProveDynamicLimits(timed, limits, 1e-9);
    out.within = out.proof.within;
    if (out.within) {
      out.trajectory = std::move(timed);
    } else {
      char asked[80];
      if (settings.duration) {
        std::snprintf(asked, sizeof(asked), "a duration of %g s", *settings.duration);
      } else {
        std::snprintf(asked, sizeof(asked), "a peak speed of %g m/s", *settings.speed);
      }
      out.message = std::string("the plan timed to ") + asked + " is outside the limits (" +
                    out.proof.summary + "); a longer duration or a lower speed, or neither (the fastest "
                    "uniform timing within the limits)";
    }
    return out;
  }
  UniformRetime fastest = FastestUniformRetime(unit_time, limits);
  out.within = true;
  out.trajectory = std::move(fastest.trajectory);
  out.proof = std::move(fastest.report);
  out.binding = std::move(fastest.binding);
  return out;
}

trajectory::PiecewisePolynomial TimedTrajectory(const trajectory::PiecewisePolynomial& unit_time,
                                                const PlanSettings& settings) {
  TimedPlan t = TimePlan(unit_time, settings);
  if (!t.within) throw std::domain_error(t.message);
  return std::move(t.trajectory);
}

}  // namespace clutterfly::planning
