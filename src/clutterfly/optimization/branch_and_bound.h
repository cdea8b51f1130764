#pragma once
/** @file
A generic best-first branch-and-bound over binary variables. The caller supplies the convex
relaxation of a node (binaries fixed to 0 or 1, the others relaxed to [0, 1]), and optionally a
primal heuristic and a branching rule; the search is anytime (incumbent, lower bound and gap are
reported through a callback), honours a time limit, a node limit and a relative gap, hands each
child the parent's relaxation (for warm starts) and is deterministic: ties are broken by node
creation order, and with num_threads > 1 only the children of one node are solved at the same
time, then filed in order. Knows nothing of quadrotors.

The caller's problem may carry more structure than the fixings say: the relaxation may derive
further consequences of the fixings (a propagation whose fixpoint depends only on them) and
report the node infeasible, may stop early once its partial bound reaches the cutoff it is
given, and may decide itself whether its solution is feasible for the mixed-integer problem
(for example a big-M relaxation whose solution must also satisfy the constraint without the
big-M term). A branching rule may return any number of children. */

#include <any>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace clutterfly::optimization {

/** Per binary: -1 free, 0 or 1 fixed. */
using BinaryFixings = std::vector<signed char>;

/** What a relaxation solve reports. */
struct Relaxation {
  enum class Status {
    kSolved,      ///< `bound` is a valid lower bound on every completion of the node
    kInfeasible,  ///< the node has no feasible completion (pruned)
    kFailed,      ///< the solve failed: the node keeps its parent's bound and is branched
                  ///< on its free binaries (most fractional in the parent's relaxation), so
                  ///< its subtree is still explored; a failed node with every binary fixed
                  ///< (or the root, unless objective_lower_bound is set) is dropped and the
                  ///< result says so
    kStopped,     ///< the callback gave up on a deadline of its own: the node keeps its
                  ///< parent's bound and the search stops as on its time limit
  };
  /** Whether the relaxed solution is a solution of the mixed-integer problem. */
  enum class Feasibility {
    kByBinaries,   ///< when every binary is within integrality_tolerance of 0 or 1; its
                   ///< objective is `bound`
    kFeasible,     ///< yes, with objective `objective` (the node becomes an incumbent)
    kNotFeasible,  ///< no, whatever the binaries (the node is branched)
  };
  Status status{Status::kFailed};
  /** Lower bound on the objective of the node's subtree (the relaxation's optimum). With
  status kSolved and bound >= the cutoff (RelaxationContext) the node is pruned, and this may
  be the bound of a partial relaxation (a subset of the constraints) that already reached it;
  `binaries` is then not read. */
  double bound{0.0};
  /** Relaxed values of all binaries (size num_binaries), in [0, 1]. */
  Eigen::VectorXd binaries;
  Feasibility feasibility{Feasibility::kByBinaries};
  /** Objective of the relaxed solution where feasibility is kFeasible (finite, normally
  `bound` up to the solver's tolerance). */
  double objective{0.0};
  /** Anything the caller wants back: the relaxed solution, warm-start data. */
  std::any payload;
};

/** A feasible solution of the mixed-integer problem. */
struct Incumbent {
  double objective{0.0};
  /** 0/1 values of all binaries. */
  std::vector<signed char> binaries;
  std::any payload;
};

/** Progress of the search, reported after each node. */
struct BranchAndBoundProgress {
  int nodes_explored{0};
  int open_nodes{0};
  /** +infinity while no incumbent exists. */
  double incumbent{0.0};
  double lower_bound{0.0};
  /** (incumbent - lower_bound) / max(|incumbent|, 1e-12); +infinity without an incumbent. */
  double gap{0.0};
  double elapsed_seconds{0.0};
};

/** What the search tells a relaxation about its node. */
struct RelaxationContext {
  /** Nodes whose bound is >= this are pruned: the incumbent's objective minus the gap
  allowance (max(absolute_gap, relative_gap * |incumbent|)), +infinity without an incumbent.
  A relaxation that bounds the node by parts (lazy constraint generation) may stop as soon as
  its bound reaches it. */
  double cutoff{0.0};
  /** Depth of the node: 0 at the root, a child one more than its parent. */
  int depth{0};
  /** The incumbent's objective, +infinity without one. A relaxation that proves its bound at
  least this may stop there: the node is pruned, and its bound (>= the incumbent) cannot lower
  the reported lower bound below the incumbent. */
  double incumbent{std::numeric_limits<double>::infinity()};
};

/** The problem, as callbacks. */
struct BranchAndBoundProblem {
  int num_binaries{0};
  /** A lower bound on the objective of every feasible solution, where one is known (0 for a
  sum of squares). With it, a failed root relaxation is branched through like any failed node,
  its stand-in having this bound, every binary at 1/2 (so the lowest free one is branched on)
  and no payload; without it (the default) a failed root is dropped. */
  std::optional<double> objective_lower_bound;
  /** Solves the relaxation of a node. `parent` is the parent's relaxation (nullptr at the
  root), for warm starts. Required. */
  std::function<Relaxation(const BinaryFixings& fixings, const Relaxation* parent,
                           const RelaxationContext& context)>
      relax;
  /** Optional primal heuristic (e.g. rounding), called on nodes before they are branched. */
  std::function<std::optional<Incumbent>(const BinaryFixings& fixings,
                                         const Relaxation& relaxation)>
      heuristic;
  /** Optional branching rule: the children's fixings, any number of them, in order of
  preference (each must fix at least one more binary than `fixings` and change none it fixes;
  together they must cover every feasible completion). Not called for a failed node. Default:
  the most fractional binary (ties: lowest index), child 1 first then child 0. */
  std::function<std::vector<BinaryFixings>(const BinaryFixings& fixings,
                                           const Relaxation& relaxation)>
      branch;
};

struct BranchAndBoundOptions {
  /** Stop when (incumbent - bound) <= relative_gap * |incumbent| (or absolute_gap). */
  double relative_gap{1e-4};
  double absolute_gap{1e-9};
  /** Seconds of wall time; must be positive. Checked between relaxation solves. */
  double time_limit{60.0};
  /** Relaxations solved at most (>= 1). */
  int max_nodes{1000000};
  /** A binary within this of 0 or 1 counts as integral. */
  double integrality_tolerance{1e-6};
  /** Call the heuristic on every k-th branched node (1 = all, 0 = root only). */
  int heuristic_period{1};
  /** Threads that solve the children of a branched node at the same time (>= 1; the
  relaxation callback must then be safe to call concurrently). The children are filed in
  order whatever thread solved them, so the search and its result do not depend on this. */
  int num_threads{1};
  /** Until the first incumbent, go depth first: after branching a node, the next node is its
  first child (in the branching rule's order) that stays open, the others wait in the
  best-first queue; at a dead end (no child open) the best-bound node is taken and the dive
  goes on from there. From the first incumbent on, and always when false, best first. Finds
  an incumbent early where the relaxation gives the search nothing else to prune with. */
  bool dive_until_incumbent{false};
  std::function<void(const BranchAndBoundProgress&)> progress;
};

struct BranchAndBoundResult {
  enum class Status {
    kOptimal,     ///< incumbent within the requested gap of the lower bound
    kFeasible,    ///< limit reached with an incumbent; `gap` says how far from proven
    kInfeasible,  ///< the whole tree was pruned without a feasible solution
    kTimeLimit,   ///< time limit reached without a feasible solution
    kNodeLimit,   ///< node limit reached without a feasible solution
    kNumericalError,  ///< no feasible solution, and some relaxations failed (not proven
                      ///< infeasible)
  };
  Status status{Status::kInfeasible};
  std::optional<Incumbent> incumbent;
  /** Lower bound on the optimum over the nodes not pruned against an incumbent (= incumbent
  objective when the tree is exhausted). */
  double lower_bound{0.0};
  /** Smallest bound among the nodes pruned against an incumbent (+infinity if none). They lie
  within the gap allowance below the incumbent, at most, and lower_bound counts them at the
  incumbent's objective; min(lower_bound, pruned_bound) is proven over the whole tree. */
  double pruned_bound{0.0};
  double gap{0.0};
  int nodes_explored{0};
  /** Relaxations that failed. Each was branched through with its parent's bound; only a
  failed leaf (every binary fixed) or root is dropped, and then the bound is not proven over it
  and the status is at best kFeasible. */
  int failed_nodes{0};
  /** Failed relaxations that could not be branched through (dropped). */
  int dropped_nodes{0};
  double seconds{0.0};
};
std::string ToString(BranchAndBoundResult::Status status);

/** Runs the search.
@throws std::invalid_argument if `relax` is empty, num_binaries < 0, an option is out of range,
a relaxation returns binaries of the wrong size, or a branching rule returns a child that does
not extend its parent's fixings. */
[[nodiscard]] BranchAndBoundResult SolveBranchAndBound(const BranchAndBoundProblem& problem,
                                                       const BranchAndBoundOptions& options = {});

}  // namespace clutterfly::optimization
