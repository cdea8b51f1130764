#pragma once
/** @file
The planner's top-level API: a mission (start, waypoints, goal) through a set of overlapping
obstacle-free regions, solved as a mixed-integer program (which region each polynomial piece
uses), polished with the assignment fixed, and certified. */

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/environment/environment.h"
#include "clutterfly/optimization/branch_and_bound.h"
#include "clutterfly/planning/assignment.h"
#include "clutterfly/planning/certificate.h"
#include "clutterfly/planning/time_allocation.h"
#include "clutterfly/planning/region_graph.h"
#include "clutterfly/regions/region_set.h"
#include "clutterfly/planning/paper_misocp.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::planning {

/** Which mixed-integer formulation assigns pieces to regions. */
enum class Formulation {
  /** Default: convex hull of "piece j lies in one of its regions" (perspective formulation over
  the region intersection graph, as in Graphs of Convex Sets) with Bernstein containment, solved
  by our own best-first branch-and-bound over our own interior-point QP/SOCP. */
  kTight,
  /** The paper's: degree-3 pieces, big-M sum-of-squares containment (MISOCP), branch-and-bound
  over CSDP relaxations (planning::SolvePaperMisocp). */
  kPaper,
};
std::string ToString(Formulation f);

/** The mission and what the certificate checks against. */
struct PlanningProblem {
  Eigen::Vector3d start{0, 0, 0};
  Eigen::Vector3d goal{0, 0, 0};
  std::vector<Eigen::Vector3d> waypoints;
  /** Obstacle-free regions and their intersection graph. */
  const regions::RegionSet* regions{nullptr};
  /** The obstacles inflated by the vehicle radius (for the certificate). */
  std::vector<environment::Obstacle> inflated_obstacles;
  Eigen::AlignedBox3d bounds{Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()};
};

/** Progress of PlanTrajectory(): the branch-and-bound state. */
struct PlanProgress {
  std::string stage;  ///< "assignment", "polish", "certificate"
  optimization::BranchAndBoundProgress bnb;
};

struct PlannerOptions {
  Formulation formulation{Formulation::kTight};
  /** Degree of the pieces in the assignment program (tight mode; paper mode always uses 3). */
  int assignment_degree{5};
  /** Degree of the polished pieces (the paper: 5, minimum snap). */
  int polish_degree{5};
  /** Solve the fixed-assignment SOS polish (CSDP) after the assignment. */
  bool polish{true};
  /** Total pieces; 0 chooses them from the region graph (shortest path per leg + extra). */
  int num_pieces{0};
  /** Pieces added to every leg's shortest region path when num_pieces == 0 (>= 0); unset: 1
  in tight mode, 3 in paper mode (cubic C2 pieces at rest at both ends bend little, so the
  paper's mode needs more pieces per leg to find a chain through the same regions). */
  std::optional<int> extra_pieces_per_leg;
  /** With num_pieces == 0: if no assignment exists (the region graph being connected), plan
  again with twice the extra pieces per leg, up to this many times (0: not at all); if none has
  an assignment the status is kRouteNotConnected (not kInfeasible: no proof for other piece
  counts). With num_pieces given, no assignment is kInfeasible (a proof for that count). Each try
  has the full time_limit; stats.assignment_seconds sums them. */
  int extra_piece_retries{3};
  /** Branch-and-bound stopping gap (relative). */
  double relative_gap{1e-2};
  /** Seconds for the assignment; must be positive. */
  double time_limit{30.0};
  /** Distance (metres) every control point keeps inside its region's faces in the QP, and the
  margin of the SOS polish. */
  double margin{1e-6};
  /** Tight mode: add the edge flows and junction copies of the intersection graph to the
  relaxation (tighter bounds, larger QPs). Off by default: the plain perspective containment
  closes the gap on the courses at the root or within a few nodes, and the flows make every
  relaxation QP an order of magnitude slower (BENCHMARKS.md, planning). */
  bool tight_junction_flows{false};
  /** Tight mode: charge each region copy the perspective of its cost (rotated cones). Off by
  default for the same reason. */
  bool tight_perspective_cost{false};
  /** Tight mode: start each node's interior point from its parent's solution. Off by default:
  a warm-started interior point needs more iterations than a cold one on these QPs
  (BENCHMARKS.md, planning). */
  bool tight_warm_start{false};
  /** Tight mode: how nodes are split (see AssignmentBranching). */
  AssignmentBranching tight_branching{AssignmentBranching::kSpread};
  /** Threads solving the children of a branched node at once (>= 0; 0: the machine's cores).
  Capped at 2, the children a node has under spread branching. The result does not depend on
  it; it changes the wall time only. */
  int threads{1};
  /** Paper mode: the containment of each cubic piece in its region. kSumOfSquares is the
  paper's equation (14) (exact for a cubic on [0, 1]); kBernstein asks the control points to lie
  inside the region (conservative), which is the same program the tight mode solves at degree 3,
  so the two must agree on the optimum (tested). */
  planning::MisocpContainment paper_containment{planning::MisocpContainment::kSumOfSquares};
  /** Distance (metres, >= 0) the certificate demands between every piece and every face of its
  region (CertificateOptions::margin); the optimizers keep `margin` only. */
  double certificate_margin{0.0};
  /** With a value, the durations of the pieces are decisions after the polish: AllocateTime()
  over the polished assignment (its limits and time weight, the polished chain as its hint); the
  returned trajectory then has those durations, within its limits by the program's constraints
  (and certified as always). With time weight 0 it is kept only if its proven fastest uniform
  timing beats the polished chain's. Unset (the default): unit pieces, timed later by the
  caller. */
  std::optional<TimeAllocationOptions> time_allocation;
  /** The start/goal/waypoints must lie this far (metres) inside a region to count as in it. */
  double point_margin{1e-6};
  std::function<void(const PlanProgress&)> progress;
};

enum class PlanStatus {
  kOptimal,            ///< certified, gap closed to relative_gap
  kFeasible,           ///< certified, time or node limit reached with a gap (see stats.gap)
  kInfeasible,         ///< no chain of regions (message names the disconnected part) or proven
  kTimeLimit,          ///< time limit without any solution
  kCertificateFailed,  ///< the optimizer's answer did not pass the certificate: no trajectory
  kNumericalError,     ///< solver failure without a solution
  kRouteNotConnected,  ///< the regions grown do not connect the route, or (automatic piece
                       ///< count) no chain of the piece counts tried does, but no proof that
                       ///< the free space does not (kInfeasible is proven)
};
/** Machine-readable name, as written in files and JSON: "optimal", "feasible", "infeasible",
"time_limit", "certificate_failed", "numerical_error", "route_not_connected". */
std::string ToString(PlanStatus status);
/** What the status means, one line for people. */
const char* Describe(PlanStatus status);

/** The mixed-integer program that assigns pieces to regions (its own objective: the cost of
degree-`assignment_degree` pieces under Bernstein or SOS containment). */
struct AssignmentStatistics {
  /** Region choices (binaries) over all pieces. */
  int binaries{0};
  int nodes{0};
  /** Objective of the best assignment found (the incumbent). */
  double cost{0.0};
  /** Proven lower bound of this program's optimum, and the bound of its root relaxation. */
  double lower_bound{0.0};
  double root_bound{0.0};
  /** (cost - lower_bound) / |cost|. */
  double gap{0.0};
  /** Wall time, all piece-count retries included. */
  double seconds{0.0};
  /** Times the plan was retried with one more piece per leg (extra_piece_retries). */
  int piece_retries{0};
};

/** The fixed-assignment polish (a convex SOS program of degree `polish_degree`; its optimum is
not bounded by the assignment's lower bound, the two programs differ). */
struct PolishStatistics {
  /** True when the returned trajectory is the polished one. */
  bool polished{false};
  double cost{0.0};
  double seconds{0.0};
  /** Why the polish was not kept, or reduced accuracy; empty otherwise. */
  std::string message;
};

/** The time allocation after the polish (PlannerOptions::time_allocation). */
struct TimeAllocationStatistics {
  /** Asked for, and whether its durations are those of the returned trajectory. */
  bool requested{false};
  bool allocated{false};
  int sdp_solves{0};
  double seconds{0.0};
  /** Total durations (s): the fastest common scale of the unit pieces within the limits, and
  the allocation's. */
  double uniform_duration{0.0};
  double duration{0.0};
  /** Why the allocation was not kept; empty otherwise. */
  std::string message;
};

struct PlanStatistics {
  int num_regions{0};
  int num_pieces{0};
  AssignmentStatistics assignment;
  PolishStatistics polish;
  TimeAllocationStatistics time_allocation;
  double certificate_seconds{0.0};
  /** Cost of the returned trajectory: polish.cost when polished, else assignment.cost; with
  the time allocation kept, the allocated chain's snap integral in physical time. */
  double cost{0.0};
};

struct PlanResult {
  PlanStatus status{PlanStatus::kNumericalError};
  std::string message;
  /** Unit-duration pieces (normalized time) until the caller retimes it, or with
  time_allocation the allocated durations (seconds); empty unless the status is kOptimal or
  kFeasible (a certified trajectory). */
  trajectory::PiecewisePolynomial trajectory;
  /** Region index of each piece. */
  std::vector<int> piece_regions;
  CertificateReport certificate;
  PlanStatistics stats;
  /** For kInfeasible from the graph: which part is disconnected. */
  Disconnection disconnection{Disconnection::kNone};
};

/** Plans and certifies. Never returns a trajectory that failed the certificate.
@throws std::invalid_argument if problem.regions is null or options are out of range. */
[[nodiscard]] PlanResult PlanTrajectory(const PlanningProblem& problem,
                                        const PlannerOptions& options = {});

}  // namespace clutterfly::planning
