#pragma once
/** @file
Time allocation: the durations of the pieces of a fixed-assignment chain as decisions,
    minimize over T > 0:  J(T) = sum_j T_j + w * snap(T)
where snap(T) is the least snap (in physical time) of a chain with the durations fixed at T,
inside its regions and within the dynamic limits (dynamic_limits.h): rest-to-rest, the
waypoints' positions kept. J is not convex in T jointly with the chain, but for fixed T the
chain is a convex program; the search over T runs over a sequence of them. Two methods:

kBernsteinDescent (the default). Each trial is one second-order cone program solved by the
dense interior point of dense_cone_qp.h when it is small (optimization/qp.h's sparse one
otherwise, TimeAllocationOptions::dense_solver_max_variables), the "Bernstein chain program":
every Bernstein
control point of every piece inside its region (linear; by the convex hull property the whole
piece is inside for all t), and the limits on the control points of the velocity and the
acceleration in physical time (of each piece, or of its 2^limit_subdivisions halves by de
Casteljau, which tightens the hull): |V_i| <= max_speed, |A_i| <= max_acceleration,
|A_i + g e_z| <= max_thrust (cones), A_i,z + g >= min_thrust (linear), |A_i,xy| <=
tan(max_tilt) (A_i,z + g) (a cone), and on the third derivative's |J_i| <= min(max_jerk,
max_body_rate * min_thrust) (a cone; the chain has no yaw and |omega| <= |j| / |f|,
dynamic_limits.h): each set is convex, so the limits hold for all t, as in
ChainProgram::AddDynamicLimits (which has no jerk: kSosCompassSearch leaves jerk and body rate
to the uniform retime after it). It is a sufficient condition for what the SOS polish allows;
both are proven again on the result by the planner's certificate and ProveDynamicLimits.
 1. Initial shape: the unit-time chain without limits; piece j gets
    T0_j = max(v_j / max_speed, sqrt(a_j / a_budget)) from its largest velocity and
    acceleration control points (a_budget: the acceleration thrust and tilt leave around hover).
 2. Common scale in closed form: the chain of shape T0 without limits, slowed uniformly
    (T -> alpha T divides velocity control points by alpha and acceleration control points by
    alpha^2; thrust and tilt sets are star-shaped around hover): the smallest alpha at which its
    control points satisfy every limit is a maximum over control points of closed-form roots
    (the "utilization" below), and that scaled chain is feasible for the program at alpha T0.
    The unit chain (the shape of equal durations) is scaled the same way, and whichever of the
    two shapes gives the shorter total is the start. With w > 0 the snap of the scaled shape goes
    as alpha^(1-2k), which gives the weight's best common scale in closed form; the larger of the
    two scales is taken.
 3. Descent in log T. At the current chain, piece j's utilization u_j is the factor by which its
    own duration could be multiplied, its shape in s kept, until its control points reach a
    limit (u_j = 1 where a limit is active). The step is d_j = log u_j (w = 0), or with w > 0
    the larger of log u_j and the log of the duration that balances the piece's time against its
    snap with the shape kept, T_j ((2k-1) w snap_j / T_j)^(1/(2k)) (the per-piece time gradient
    of Wang et al., "Geometrically constrained trajectory optimization for multicopters", T-RO
    2022, and of Richter, Bry and Roy, ISRR 2013, set to zero). Shortening is held to a trust
    radius rho in log T (d_j >= -rho; lengthening to 0.7): the trial T e^d is kept when it is
    feasible with a lower J, and rho doubles (up to 0.7); otherwise rho halves to half the
    largest step asked, so the pieces that asked for little still move fully while the ones the
    chain's continuity holds back are tried with less (a trust-region method on the extreme
    barrier: infeasible trials count as J = infinity). The search stops when rho < 0.05, when the
    largest |d_j| or the relative decrease of J is below descent_tolerance, or when
    max_convex_solves are spent. J decreases monotonically; the answer is local, not proven
    optimal.
 Common-scale trials (time-optimal, w = 0; TimeAllocationOptions::trial_chains). A trial can
 instead be the fastest common scale of its durations' ratios, the chain's shape a decision:
 with T -> alpha T the breakpoint equalities in s do not move, the velocity control points must
 lie within alpha max_speed, the acceleration ones within the thrust, tilt and acceleration sets
 homogenized by gamma, the jerk ones within eta times the jerk bound; each set is a convex cone
 that grows with gamma (it holds hover), so gamma <= alpha^2 and eta <= alpha^3 suffice, and
 these are replaced by their tangents at alpha = 1 (below the convex curves: a restriction,
 exact at 1). One second-order cone program, objective alpha (the snap only a regularizer):
 the trial's durations are alpha T and its chain is shaped for speed rather than for snap (a
 trial is never infeasible for its limits, only for its regions). The common-scale descent:
 each piece shortened by its utilization (the pieces the common scale left below their limits)
 within the trust radius, that trial's fastest common scale, kept when the total is shorter,
 the radius doubled or halved as above. With kLeastSnapThenCommonScale (what the pipeline
 asks for) it runs after
 the least-snap descent, from its result, first re-shaping its final ratios, and stops at its
 first trial that is not shorter, so its total is never longer than that descent's (the proven uniform retimes of the two can still differ a
 little); kCommonScale starts it from the common scale of the ratios T0 instead (the closed form
 above when that fails, which also names a binding limit). Both descents are local.
 Trials use lazy faces: the first round holds the faces within 5 cm of the best chain so far
 (the caller's PolishOptions::hint at first, if any), the faces a round's control points come
 within 1 cm of join the next; every round is a relaxation, so an infeasible round rejects the
 trial and the last round is checked against every face.
With degree_elevation e the chain is searched at degree d + e with the spec's continuity kept
(the hint elevated exactly): each piece then has free control points of its own.
The result is the program's chain at the final T (no SOS program). If no chain of unit pieces
has its control points in the regions (Bernstein containment is stricter than SOS containment),
the method falls back to kSosCompassSearch.

kSosCompassSearch (the first method, kept for comparison): each trial is one SOS polish
(polish.h) with the limits as constraints, the common scale by doubling and bisection, then a
compass search in log T (Kolda, Lewis and Torczon, "Optimization by direct search", SIAM
Review 45(3), 2003) with the extreme barrier (Audet and Dennis, SIAM J. Optim. 17(1), 2006),
one piece at a time, within max_sdp_solves.

Every step is deterministic. */

#include <string>
#include <vector>

#include <Eigen/Core>

#include <Eigen/Geometry>

#include "clutterfly/environment/environment.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/planning/certificate.h"
#include "clutterfly/planning/chain_spec.h"
#include "clutterfly/planning/dynamic_limits.h"
#include "clutterfly/planning/polish.h"

namespace clutterfly::planning {

/** Which constraint keeps a time allocation from being feasible. */
enum class BindingLimit {
  kNone,          ///< feasible
  kRegions,       ///< the chain does not fit its regions even without limits
  kSpeed,         ///< DynamicLimits::max_speed
  kAcceleration,  ///< DynamicLimits::max_acceleration
  kMaxThrust,     ///< DynamicLimits::max_thrust
  kMinThrust,     ///< DynamicLimits::min_thrust
  kTilt,          ///< DynamicLimits::max_tilt
  kJerk,          ///< DynamicLimits::max_jerk, or max_body_rate through it
  kSeveral,       ///< no single limit relaxed makes it feasible
};
std::string ToString(BindingLimit limit);

/** How the durations are searched (see the file comment). */
enum class TimeAllocationMethod {
  kBernsteinDescent,  ///< second-order cone programs, descent in log T (default)
  kSosCompassSearch,  ///< SOS polishes, compass search in log T
};

/** kBernsteinDescent, time-optimal (time_weight 0): the chain each trial solves for. */
enum class TrialChains {
  /** The least-snap chain within the limits at fixed durations (the first descent; the default
  here, so RetimeFixedAssignment and maxspeed's limits search keep it). */
  kLeastSnap,
  /** That descent, then trials of the fastest common scale of their durations' ratios, the
  chain's shape a decision, from its result (its total never longer; what `plan
  --time-allocation` uses, PipelineOptionsOf). */
  kLeastSnapThenCommonScale,
  /** Common-scale trials from the start (the closed-form start's ratios). */
  kCommonScale,
};

struct TimeAllocationOptions {
  TimeAllocationMethod method{TimeAllocationMethod::kBernsteinDescent};
  /** w in J = sum_j T_j + w * snap, s per unit of the cost (s^(2k) / m^2 for k =
  spec.cost_derivative); >= 0 and finite. */
  double time_weight{1e-3};
  /** The limits imposed on every trial (PolishOptions::limits is overwritten with these). */
  DynamicLimits limits;
  /** Settings of each polish (margin, solver, ...); hint and limits are set by AllocateTime().
  kBernsteinDescent uses its margin (containment of the control points) and limit_margin. */
  PolishOptions polish;
  /** kSosCompassSearch: no polish is started once this many SDP solves are spent (>= 1); the
  last polish may add its lazy-face rounds. */
  int max_sdp_solves{40};
  /** kBernsteinDescent: most second-order cone programs solved (>= 1). */
  int max_convex_solves{40};
  /** kBernsteinDescent: the limits are imposed on the derivative control points of the
  2^limit_subdivisions equal sub-intervals of every piece (in [0, 4]; 0: of the piece). */
  int limit_subdivisions{1};
  /** kBernsteinDescent: the descent stops when its largest step in log T or the relative
  decrease of J is below this (> 0). */
  double descent_tolerance{1e-3};
  /** kBernsteinDescent with time_weight 0: which chains the trials solve for (file comment). */
  TrialChains trial_chains{TrialChains::kLeastSnap};
  /** kSosCompassSearch: relative precision of the bisection on the common scale (> 0). */
  double scale_tolerance{1e-3};
  /** kSosCompassSearch, compass search: first and last step in log T (0 < min_step <= initial_step). */
  double initial_step{0.25};
  double min_step{0.02};
  /** Seconds (> 0): no allocation with a longer total duration is tried; a problem whose limits
  need more is reported infeasible. */
  double max_total_duration{1000.0};
  /** Split every piece in two at s = 1/2 before the search (de Casteljau: the same path, each
  half in its piece's region, the hint split the same way): twice the pieces and the durations,
  room for a piece to accelerate and brake within the limits (one piece per region is what kept
  walls slower than GCOPTER, bench/results/limits.md). The result then has 2 N pieces and
  TimeAllocationResult::piece_of maps them to the spec's. */
  bool split_pieces{false};
  /** Raise every piece's degree by this much before the search (in [0, 4]; 0 by default):
  the spec's continuity and cost derivative are kept, so a degree-5 C^4 chain becomes a
  degree-7 C^4 chain with two free control points a piece (the hint elevated exactly, the same
  path). Room for the chain to shape each piece for speed where the quintic's one free
  coefficient a piece ties neighbouring durations together (docs/planning.md). The result's
  control_points then have degree spec.degree + degree_elevation. */
  int degree_elevation{0};
  /** kBernsteinDescent: a trial with at most this many free variables (the chain's coefficients
  less its breakpoint equalities) is solved by the dense interior point of dense_cone_qp.h (a
  first solve it fails is retried by optimization/qp.h's solver), a larger one by
  optimization/qp.h's sparse homogeneous solver, as before (>= 0; 0: the sparse one always). The dense solver's
  iteration costs rows x free variables^2, the sparse one's grows about linearly with the
  chain: they crossed between 51 (a 6-piece degree-7 chain, dense faster) and 81 (the 1000-pole
  forest's 28 pieces, sparse 2.4 times faster; bench/results/limits.md). */
  int dense_solver_max_variables{60};
};

struct TimeAllocationResult {
  /** kFeasible: durations found that satisfy every limit (J locally minimized by the compass
  search, not proven optimal); kInfeasible: none within max_total_duration (binding_limit says
  which limit binds); kNumericalError: every polish failed. */
  SolveStatus status{SolveStatus::kNumericalError};
  /** Seconds per piece. */
  std::vector<double> durations;
  /** (d+1) x 3 Bernstein control points per piece, s in [0, 1] (piece j lasts durations[j]). */
  std::vector<Eigen::MatrixXd> control_points;
  /** J = sum_j T_j + w * snap (seconds), and the snap term alone (physical units). */
  double cost{0.0};
  double snap{0.0};
  /** The common-scale allocation of step 2 (seconds per piece) and its J (seconds), where the
  refinement starts: cost <= scaled_cost. */
  std::vector<double> scaled_durations;
  double scaled_cost{0.0};
  /** The fastest feasible common scale (seconds per piece): kSosCompassSearch from the
  bisection; kBernsteinDescent the closed-form scale of the shape T0 without limits (the
  program may allow a faster common scale). */
  std::vector<double> fastest_scaled_durations;
  /** Total SDP solves and polishes (each polish is one or more SDP solves); 0 for
  kBernsteinDescent unless it fell back to the polishes. */
  int sdp_solves{0};
  int polishes{0};
  /** kBernsteinDescent: trials (second-order cone programs with lazy faces), their rounds
  (solves of the interior point) and descent steps taken. */
  int convex_solves{0};
  int convex_rounds{0};
  int descent_steps{0};
  /** True when the search stopped on its tolerance (not on the budget). */
  bool converged{false};
  BindingLimit binding_limit{BindingLimit::kNone};
  std::string message;
  /** With TimeAllocationOptions::split_pieces: the spec's piece each result piece came from
  (0, 0, 1, 1, ...); empty otherwise (one result piece per spec piece). */
  std::vector<int> piece_of;
};

/** Allocates the durations of the pieces of `spec` (its durations are ignored) in `regions`
(one per piece) under `options.limits`, as described in the file comment.
@throws std::invalid_argument on an invalid spec or regions (as SolveSosPolish; regions not one
per piece), invalid limits,
a spec.cost_derivative < 1, or an option out of its documented range (the message names it). */
[[nodiscard]] TimeAllocationResult AllocateTime(const ChainSpec& spec,
                                                const std::vector<geometry::HPolytope>& regions,
                                                const TimeAllocationOptions& options = {});

/** The chain of a planned trajectory, for re-timing it with its assignment fixed: the degree of
`trajectory`, the continuity it has (the largest c <= d - 1 with the derivatives of orders 1..c
equal across every breakpoint to 1e-6 of their size, or of L / T^order, L the largest coordinate
and T the shortest piece: C^(d-1) for the planner's chains, C^4 for one allocated with
degree_elevation) and the cost derivative min(d, 4), at rest
at its first and last points, and each of `waypoints`, in order, at the first breakpoint after
the previous one's where the trajectory passes within `tolerance` metres of it (the planner puts
every waypoint at a breakpoint). Durations empty.
@throws std::invalid_argument on an empty trajectory, fewer than 3 outputs, or a waypoint at no
breakpoint (the message names it). */
[[nodiscard]] ChainSpec ChainSpecOfTrajectory(const trajectory::PiecewisePolynomial& trajectory,
                                              const std::vector<Eigen::Vector3d>& waypoints,
                                              double tolerance = 1e-6);

/** A family of limits that generalizes the uniform time scale: for s in (0, 1], what every
trajectory within `top` satisfies once slowed uniformly by 1/s, and nothing more:
    max_speed s v,  max_acceleration s^2 a,  thrust in [g - s^2 (g - f_min), g + s^2 (f_max - g)],
    max_tilt unchanged (s^2 |a_xy| <= tan(theta) (s^2 a_z + g) follows from the limit at s = 1),
    max_jerk s^3 j,  max_body_rate s w  (dynamic_limits.h).
An allocation under ScaledLimits(top, s) can therefore always be at least as fast as the uniform
retime by 1/s of one under `top`; s = 1 is `top`.
@throws std::invalid_argument unless 0 < s <= 1; as ValidateDynamicLimits(top). */
[[nodiscard]] DynamicLimits ScaledLimits(const DynamicLimits& top, double s);

/** A planned chain re-timed with its assignment (regions, pieces' region sequence) fixed. */
struct FixedAssignmentRetime {
  /** True when `trajectory` is certified in its regions and proven within the limits. */
  bool ok{false};
  trajectory::PiecewisePolynomial trajectory;
  /** True when the allocation (AllocateTime) gave `trajectory`; false when the uniform retime
  of the given chain was faster (or the allocation failed or was not certified). */
  bool allocated{false};
  /** The proven fastest uniform timing of the given chain within the limits (seconds): what
  the allocation is compared against. */
  double uniform_duration{0.0};
  DynamicLimitsReport proof;
  /** The limit that set the final uniform scale (FastestUniformRetime::binding). */
  std::string binding;
  CertificateReport certificate;
  /** The allocation's message (why it was not kept, when it was not). */
  std::string message;
};

/** Re-times `plan` (any timing; its control points are the chain's start) under `limits`:
AllocateTime(spec, the regions of piece_regions, options with these limits, the plan as the
hint), the allocated chain's fastest uniform timing within the limits proven
(FastestUniformRetime, so the proof holds exactly whatever the program's conservatism), and
kept when it is faster than the fastest uniform timing of `plan` itself and passes
CertifyTrajectory() against the same regions, obstacles and bounds; otherwise the uniform
timing of `plan`, certified the same way. Deterministic.
@throws std::invalid_argument as AllocateTime(), CertifyTrajectory() and ProveDynamicLimits(). */
[[nodiscard]] FixedAssignmentRetime RetimeFixedAssignment(
    const trajectory::PiecewisePolynomial& plan, const ChainSpec& spec,
    const std::vector<int>& piece_regions, const std::vector<geometry::HPolytope>& regions,
    const std::vector<environment::Obstacle>& inflated_obstacles, const Eigen::AlignedBox3d& bounds,
    const DynamicLimits& limits, const CertificateOptions& certificate = {},
    TimeAllocationOptions options = {});

}  // namespace clutterfly::planning
