#pragma once
/** @file
The "tight" mixed-integer formulation of the planner and its branch-and-bound.

A chain of N pieces p_j(s), s in [0, 1], of degree d in Bernstein form (control points X_j,
(d+1) x 3) must keep every piece inside one region of its candidate list, with consecutive pieces
in equal or overlapping regions, derivatives 0..continuity_order continuous, the breakpoint
constraints of the ChainSpec, and minimal cost sum_j integral ||p_j^(k)||^2 ds.

Containment is Bernstein containment: every control point of piece j lies in its region (with a
margin), which implies that the whole piece does (convex hull property) but not conversely; see
docs/planning.md for what that gives up. The relaxation of a node is a QP in the convex-hull
("perspective") form of Graphs of Convex Sets (Marcucci et al. 2023): per piece j and candidate
region r a copy X_{jr} with weight y_{jr} in [0, 1], A_r X_{jr,i} <= (b_r - margin) y_{jr},
sum_r y_{jr} = 1, X_j = sum_r X_{jr}; plus, for consecutive pieces, flows y_{j,r,r'} >= 0 on the
edges of the intersection graph (sum_{r'} y_{j,r,r'} = y_{jr}, sum_r y_{j,r,r'} = y_{j+1,r'}) with
junction copies w_{j,r,r'} in y_{j,r,r'} (R_r cap R_{r'}) summing to the end point of X_{jr} and
to the start point of X_{j+1,r'}. With integral y this is exactly the mixed-integer problem; with
fractional y it is a convex relaxation much tighter than big-M. Each copy is charged the
perspective of the cost, t_{jr} >= ||L X_{jr}||^2 / y_{jr} (a rotated second-order cone), as in
Graphs of Convex Sets; the relaxation is then a conic QP for our own solver
(optimization/qp.h). */

#include <functional>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/optimization/branch_and_bound.h"
#include "clutterfly/optimization/qp.h"
#include "clutterfly/planning/region_graph.h"
#include "clutterfly/planning/chain_spec.h"

namespace clutterfly::planning {

/** Data of the assignment problem. */
struct AssignmentProblem {
  /** Chain: pieces, degree, continuity, cost derivative, breakpoint constraints (velocities
  and accelerations at the first and last breakpoint default to zero, as in planning::ChainSpec). */
  planning::ChainSpec spec;
  std::vector<geometry::HPolytope> regions;
  RegionGraph graph;
  /** candidates[j]: regions piece j may use (sorted); must have spec.num_pieces entries. */
  std::vector<std::vector<int>> candidates;
};

/** How a node of the branch-and-bound is split. */
enum class AssignmentBranching {
  /** Split the piece whose region copies lie farthest apart (the relaxation averaging pieces on
  either side of an obstacle) into two groups of candidate regions, far from each other; falls
  back to kMostAmbiguous where no piece is split between distinct places. The default; fewer
  nodes than kMostAmbiguous on the courses and random fields (BENCHMARKS.md, planning). */
  kSpread,
  /** Fix the most ambiguous piece's most likely region, or forbid it. */
  kMostAmbiguous,
};

struct AssignmentOptions {
  /** Distance (metres) every control point keeps from every face of its region. */
  double margin{1e-6};
  /** Branch-and-bound stopping gap and limits. */
  double relative_gap{1e-2};
  double time_limit{10.0};
  int max_nodes{100000};
  /** Use the edge flows and junction copies (tighter relaxation, larger QPs). Off by default:
  on the random mazes measured (bench/results/planning.md) it raised the root bound on some
  instances but cost 2-6x more time per node. */
  bool junction_flows{false};
  /** Charge each copy the perspective of its cost, t_{jr} >= ||L X_{jr}||^2 / y_{jr} (a
  rotated second-order cone per copy), instead of charging the aggregate: much tighter when
  the relaxation splits a piece between regions on either side of an obstacle. Off by
  default: on the mazes measured it did not raise the root bound (copies can mix parallel
  low-snap pieces) and made nodes several times slower. */
  bool perspective_cost{false};
  /** Junction copies carry the differences of orders 0..continuity_order, not only the
  position, so each flow path of copies is continuous on its own. */
  bool junction_derivatives{false};
  AssignmentBranching branching{AssignmentBranching::kSpread};
  /** Run the rounding heuristic (SolveAssignment) on branched nodes. Without it incumbents come
  only from relaxations whose aggregate chain is a solution. */
  bool rounding{true};
  /** Threads solving the two children of a branched node at once (>= 1). The search and its
  result do not depend on it (children are filed in order). */
  int num_threads{1};
  /** Warm-start each child's QP from its parent's solution. Off by default, as in
  PlannerOptions::tight_warm_start: a warm-started interior point takes more iterations on these
  QPs than a cold one. */
  bool warm_start{false};
  /** Windowed consistency before the search (0 or 1: off; else the longest window w): every
  window of w consecutive pieces, with its regions fixed, must have a solution of its own (a small
  fixed-assignment QP per tuple of regions); regions on no chain of feasible windows leave the
  candidates, no such chain at all proves the problem infeasible without a search, and the
  windows' optima bound every node from below. Passes of width 3, 5, ... up to w, each starting
  from what the previous one left, the next only if one removed a candidate. Off by default;
  PlanTrajectory turns it on (widths 3 and 5) where a chain has at most one piece per leg to
  spare, and with width 3 where it has at most two. */
  int window_pieces{0};
  /** Chains of fewer pieces skip the pass (their searches are short and their nodes cheap). */
  int window_min_pieces{10};
  /** The pass is skipped when its width-3 windows have more than this many tuples per piece,
  and a pass of any width stops (without effect) when it would solve more. */
  int window_budget_per_piece{30};
  /** Settings of every relaxation QP; node QPs use these tolerances. */
  optimization::QpOptions qp{};
  std::function<void(const optimization::BranchAndBoundProgress&)> progress;
};

/** Solution of the QP with every piece's region fixed. */
struct FixedAssignmentResult {
  optimization::QpStatus status{optimization::QpStatus::kNumericalError};
  /** (d+1) x 3 Bernstein control points per piece (empty unless optimal). */
  std::vector<Eigen::MatrixXd> control_points;
  double cost{0.0};
  int qp_iterations{0};
};

/** Solves the convex program for a fixed assignment (assignment[j] = region of piece j). A
chain with non-adjacent consecutive regions is reported kPrimalInfeasible without a solve.
@throws std::invalid_argument on inconsistent sizes or region indices out of range. */
[[nodiscard]] FixedAssignmentResult SolveFixedAssignment(const AssignmentProblem& problem,
                                                         const std::vector<int>& assignment,
                                                         const AssignmentOptions& options = {});

struct AssignmentResult {
  optimization::BranchAndBoundResult::Status status{
      optimization::BranchAndBoundResult::Status::kInfeasible};
  /** Region of every piece and the control points of the best chain found (empty if none). */
  std::vector<int> assignment;
  std::vector<Eigen::MatrixXd> control_points;
  double cost{0.0};
  /** Proven lower bound over all assignments, relative gap, and the root relaxation's bound. */
  double lower_bound{0.0};
  double gap{0.0};
  double root_bound{0.0};
  int nodes{0};
  int failed_nodes{0};
  /** Interior-point iterations over every QP solved (relaxations and heuristic solves). */
  long qp_iterations{0};
  int heuristic_solves{0};
  /** Node QPs that failed from the parent's warm start and were solved again cold. */
  int warm_start_retries{0};
  /** Careful re-solves of node QPs that failed twice: shorter steps and more refinement, then
  (if that failed too) also a stronger static regularization; each counts. */
  int careful_retries{0};
  double seconds{0.0};
  /** The windowed pass (AssignmentOptions::window_pieces): tuple QPs solved, of them
  infeasible, and (piece, region) candidates it removed. */
  int window_qps{0};
  int window_infeasible_qps{0};
  int window_removed{0};
  /** The windows' lower bound over all chains (0 without the pass). */
  double window_bound{0.0};
  /** Tuples whose window fits a chain at rest or moving along one line (cost 0, no QP), and
  the pass's wall time. */
  int window_resting{0};
  double window_seconds{0.0};
};

/** Branch-and-bound over the tight formulation: best-first, branching as options.branching says
(by default kSpread: among the pieces whose aggregate leaves every candidate region, the one
whose region copies lie farthest apart, split into two groups of regions), with a rounding
heuristic (the most likely chain through the relaxation's weights, by dynamic programming over
the intersection graph, solved as a fixed-assignment QP; options.rounding). A node whose relaxed
aggregate pieces each lie in one of their candidate regions (consecutive ones adjacent) is a
solution at its relaxation's cost and is not branched; every incumbent taken from a relaxation
is solved again on its own chain before it is returned. lower_bound is the least relaxation
bound over the nodes left open or pruned. With options.window_pieces >= 2 (and a chain long enough
and within the budget) the windowed consistency pass runs first: it may prove the problem
infeasible without a node (status kInfeasible, nodes 0), removes only candidates that no solution
uses, and raises each node's bound to the windows' bound where that is higher.
@throws std::invalid_argument on inconsistent sizes (candidates vs num_pieces, region indices,
graph size) or invalid options. */
[[nodiscard]] AssignmentResult SolveAssignment(const AssignmentProblem& problem,
                                               const AssignmentOptions& options = {});

}  // namespace clutterfly::planning
