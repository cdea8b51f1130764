#include "clutterfly/planning/planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>

#include "clutterfly/planning/assignment.h"
#include "clutterfly/planning/certificate.h"
#include "clutterfly/planning/paper_misocp.h"
#include "clutterfly/planning/polish.h"

namespace clutterfly::planning {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

planning::ChainSpec MakeSpec(const PlanningProblem& problem, const PieceLayout& layout, int degree) {
  planning::ChainSpec spec;
  spec.num_pieces = layout.num_pieces;
  spec.degree = degree;
  spec.continuity_order = degree - 1;
  spec.cost_derivative = std::min(degree, 4);
  planning::BreakpointConstraint start;
  start.breakpoint = 0;
  start.position = problem.start;
  spec.constraints.push_back(start);
  for (size_t i = 0; i < problem.waypoints.size(); ++i) {
    planning::BreakpointConstraint w;
    w.breakpoint = layout.waypoint_breakpoints.at(i);
    w.position = problem.waypoints[i];
    spec.constraints.push_back(w);
  }
  planning::BreakpointConstraint goal;
  goal.breakpoint = layout.num_pieces;
  goal.position = problem.goal;
  spec.constraints.push_back(goal);
  return spec;
}

trajectory::PiecewisePolynomial UnitPieces(const std::vector<Eigen::MatrixXd>& control_points) {
  return trajectory::PiecewisePolynomial(std::vector<double>(control_points.size(), 1.0),
                                         control_points);
}

}  // namespace

std::string ToString(Formulation f) { return f == Formulation::kTight ? "tight" : "paper"; }

namespace {

struct StatusEntry {
  PlanStatus status;
  const char* name;
  const char* description;
};

// The one table of plan statuses: name (files, JSON, progress) and meaning (messages, --help).
constexpr StatusEntry kStatusTable[] = {
    {PlanStatus::kOptimal, "optimal", "certified; the assignment's gap is closed to the requested gap"},
    {PlanStatus::kFeasible, "feasible",
     "certified; a limit stopped the assignment search with its gap open"},
    {PlanStatus::kInfeasible, "infeasible",
     "no assignment of pieces to regions reaches the goal through the regions"},
    {PlanStatus::kTimeLimit, "time_limit", "the time limit passed without a certified trajectory"},
    {PlanStatus::kCertificateFailed, "certificate_failed",
     "the optimizers' trajectory failed the independent certificate; none is returned"},
    {PlanStatus::kNumericalError, "numerical_error", "the solvers failed without a solution"},
    {PlanStatus::kRouteNotConnected, "route_not_connected",
     "the regions grown do not connect the route, and the free space was not proven to be "
     "disconnected: more regions or samples may connect it"},
};

const StatusEntry& EntryOf(PlanStatus status) {
  for (const StatusEntry& e : kStatusTable) {
    if (e.status == status) return e;
  }
  throw std::logic_error("planning: a PlanStatus without an entry in the status table");
}

}  // namespace

std::string ToString(PlanStatus status) { return EntryOf(status).name; }

const char* Describe(PlanStatus status) { return EntryOf(status).description; }

namespace {

PlanResult PlanWithLayout(const PlanningProblem& problem, const PlannerOptions& options) {
  if (problem.regions == nullptr) {
    throw std::invalid_argument("PlanTrajectory: problem.regions is null; expected a RegionSet");
  }
  if (!(options.time_limit > 0.0)) {
    throw std::invalid_argument("PlanTrajectory: time_limit must be positive, got " +
                                std::to_string(options.time_limit));
  }
  if (options.assignment_degree < 1 || options.polish_degree < 1) {
    throw std::invalid_argument("PlanTrajectory: degrees must be at least 1");
  }
  if (!problem.start.allFinite() || !problem.goal.allFinite()) {
    throw std::invalid_argument("PlanTrajectory: start and goal must be finite");
  }
  const regions::RegionSet& set = *problem.regions;
  std::vector<geometry::HPolytope> polytopes;
  RegionGraph graph;
  for (const regions::Region& r : set.regions()) polytopes.push_back(r.polytope);
  for (int i = 0; i < set.size(); ++i) graph.neighbors.push_back(set.neighbors(i));

  PlanResult result;
  result.stats.num_regions = set.size();
  const PieceLayout layout =
      LayOutPieces(polytopes, graph, problem.start, problem.waypoints, problem.goal,
                   options.point_margin, options.num_pieces, *options.extra_pieces_per_leg);
  if (layout.disconnection != Disconnection::kNone) {
    result.status = PlanStatus::kInfeasible;
    result.disconnection = layout.disconnection;
    result.message = layout.message;
    return result;
  }
  result.stats.num_pieces = layout.num_pieces;
  for (const auto& c : layout.candidates) result.stats.assignment.binaries += static_cast<int>(c.size());

  // 1. Assignment.
  const auto t0 = Clock::now();
  std::vector<int> assignment;
  std::vector<Eigen::MatrixXd> assigned_points;
  bool proven_optimal = false;
  if (options.formulation == Formulation::kTight) {
    AssignmentProblem ap;
    ap.spec = MakeSpec(problem, layout, options.assignment_degree);
    ap.regions = polytopes;
    ap.graph = graph;
    ap.candidates = layout.candidates;
    AssignmentOptions ao;
    ao.margin = options.margin;
    ao.relative_gap = options.relative_gap;
    ao.time_limit = options.time_limit;
    ao.junction_flows = options.tight_junction_flows;
    ao.perspective_cost = options.tight_perspective_cost;
    ao.junction_derivatives = options.tight_junction_flows;
    ao.warm_start = options.tight_warm_start;
    ao.branching = options.tight_branching;
    ao.num_threads = options.threads;
    // Windowed consistency before the search where the chain has at most one piece per leg to
    // spare (the planner's first count): there a count with no assignment is common on long
    // routes (dense forests, mazes) and the windows prove it for a fraction of a search. With two
    // to spare (the first retry) only windows of 3, which still remove candidates cheaply; with
    // more slack the tuples multiply and the pass costs more than it saves (docs/planning.md).
    {
      int spare = layout.num_pieces;
      for (int m : layout.leg_min_pieces) spare -= m;
      const int legs = static_cast<int>(layout.leg_min_pieces.size());
      if (spare <= legs) {
        ao.window_pieces = 5;
      } else if (spare <= 2 * legs) {
        ao.window_pieces = 3;
      }
    }
    if (options.progress) {
      ao.progress = [&](const optimization::BranchAndBoundProgress& p) {
        options.progress(PlanProgress{"assignment", p});
      };
    }
    const AssignmentResult ar = SolveAssignment(ap, ao);
    result.stats.assignment.nodes = ar.nodes;
    result.stats.assignment.lower_bound = ar.lower_bound;
    result.stats.assignment.gap = ar.gap;
    result.stats.assignment.root_bound = ar.root_bound;
    result.stats.assignment.cost = ar.cost;
    using S = optimization::BranchAndBoundResult::Status;
    switch (ar.status) {
      case S::kOptimal:
        proven_optimal = true;
        break;
      case S::kFeasible:
        break;
      case S::kInfeasible:
        result.status = PlanStatus::kInfeasible;
        result.message = "no assignment of pieces to regions satisfies the constraints (" +
                         std::to_string(layout.num_pieces) +
                         " pieces); try more pieces (--pieces) or more regions";
        break;
      case S::kTimeLimit:
      case S::kNodeLimit:
        result.status = PlanStatus::kTimeLimit;
        result.message = "assignment: limit reached without a feasible trajectory";
        break;
      case S::kNumericalError:
        result.status = PlanStatus::kNumericalError;
        result.message = "assignment: relaxations failed without a feasible trajectory";
        break;
    }
    assignment = ar.assignment;
    assigned_points = ar.control_points;
  } else {
    planning::ChainSpec spec = MakeSpec(problem, layout, 3);
    planning::PaperMisocpOptions po;
    po.relative_gap = options.relative_gap;
    po.time_limit = options.time_limit;
    po.allowed_regions = layout.candidates;
    po.containment = options.paper_containment;
    po.margin = options.margin;
    if (options.progress) {
      po.progress = [&](const planning::PaperMisocpProgress& p) {
        optimization::BranchAndBoundProgress b;
        b.nodes_explored = p.nodes_explored;
        b.incumbent = p.incumbent;
        b.lower_bound = p.lower_bound;
        b.elapsed_seconds = p.elapsed_seconds;
        b.gap = std::isfinite(p.incumbent)
                    ? (p.incumbent - p.lower_bound) / std::max(std::abs(p.incumbent), 1e-12)
                    : std::numeric_limits<double>::infinity();
        options.progress(PlanProgress{"assignment", b});
      };
    }
    const planning::PaperMisocpResult pr = planning::SolvePaperMisocp(spec, polytopes, po);
    result.stats.assignment.nodes = pr.nodes_explored;
    result.stats.assignment.lower_bound = pr.lower_bound;
    result.stats.assignment.gap = pr.relative_gap;
    result.stats.assignment.cost = pr.cost;
    switch (pr.status) {
      case planning::SolveStatus::kOptimal:
        proven_optimal = true;
        break;
      case planning::SolveStatus::kFeasible:
        break;
      case planning::SolveStatus::kInfeasible:
        result.status = PlanStatus::kInfeasible;
        result.message = "paper MISOCP: no assignment satisfies the constraints";
        break;
      case planning::SolveStatus::kTimeLimit:
        result.status = PlanStatus::kTimeLimit;
        result.message = "paper MISOCP: time limit without a feasible trajectory";
        break;
      case planning::SolveStatus::kNumericalError:
        result.status = PlanStatus::kNumericalError;
        result.message = "paper MISOCP: " + pr.message;
        break;
    }
    assignment = pr.assignment;
    assigned_points = pr.control_points;
  }
  result.stats.assignment.seconds = Since(t0);
  if (assignment.empty() || assigned_points.empty()) {
    if (result.message.empty()) {
      result.status = PlanStatus::kNumericalError;
      result.message = "assignment returned no trajectory";
    }
    return result;
  }

  // 2. Polish with the assignment fixed: degree-5 SOS containment, minimum snap.
  std::vector<Eigen::MatrixXd> candidate = assigned_points;
  if (options.polish) {
    const auto t1 = Clock::now();
    std::vector<geometry::HPolytope> piece_regions;
    for (int r : assignment) piece_regions.push_back(polytopes[r]);
    planning::PolishOptions so;
    so.margin = options.margin;
    so.hint = assigned_points;
    const planning::PolishResult polished =
        planning::SolveSosPolish(MakeSpec(problem, layout, options.polish_degree), piece_regions, so);
    result.stats.polish.seconds = Since(t1);
    // kFeasible means the SDP stopped at reduced accuracy with containment verified; the
    // certificate below checks the chain exactly either way, so both are worth keeping.
    const bool usable = polished.status == planning::SolveStatus::kOptimal ||
                        polished.status == planning::SolveStatus::kFeasible;
    if (usable && !polished.control_points.empty()) {
      candidate = polished.control_points;
      result.stats.polish.polished = true;
      result.stats.polish.cost = polished.cost;
      if (polished.status == planning::SolveStatus::kFeasible) {
        result.stats.polish.message = "SOS polish reached reduced accuracy: " + polished.message;
      }
    } else {
      result.stats.polish.message = "SOS polish " + planning::ToString(polished.status) + ": " +
                                    polished.message +
                                    "; keeping the assignment's trajectory";
    }
  }

  // 2b. Durations as decisions, over the polished assignment.
  std::vector<double> durations(candidate.size(), 1.0);
  const std::vector<Eigen::MatrixXd> unit_candidate = candidate;
  double allocated_snap = 0.0;
  // The region of each returned piece: the assignment's, or its split (TimeAllocationOptions::
  // split_pieces) when the allocation is kept.
  std::vector<int> piece_assignment = assignment;
  if (options.time_allocation) {
    TimeAllocationStatistics& ta = result.stats.time_allocation;
    ta.requested = true;
    if (!result.stats.polish.polished) {
      ta.message = "not run: the polish was not kept";
    } else {
      const auto t1 = Clock::now();
      std::vector<geometry::HPolytope> piece_regions;
      for (int r : assignment) piece_regions.push_back(polytopes[r]);
      TimeAllocationOptions to = *options.time_allocation;
      to.polish.margin = options.margin;
      to.polish.hint = candidate;  // the polished chain: the first trial's faces
      const TimeAllocationResult allocated =
          AllocateTime(MakeSpec(problem, layout, options.polish_degree), piece_regions, to);
      ta.seconds = Since(t1);
      ta.sdp_solves = allocated.sdp_solves;
      for (double d : allocated.fastest_scaled_durations) ta.uniform_duration += d;  // exact below
      bool keep = allocated.status == SolveStatus::kFeasible && !allocated.control_points.empty();
      if (keep && to.time_weight == 0.0) {
        // Time-optimal: kept only if faster than the uniform timing of the polished chain, both
        // proven (the allocation's program bounds the limits conservatively, so on a field where
        // its descent stops early the exact uniform timing can be the faster one).
        const double uniform = FastestUniformRetime(UnitPieces(candidate), to.limits).trajectory.total_duration();
        const double retimed =
            FastestUniformRetime(trajectory::PiecewisePolynomial(allocated.durations, allocated.control_points),
                                 to.limits)
                .trajectory.total_duration();
        ta.uniform_duration = uniform;
        if (!(retimed < uniform)) {
          keep = false;
          ta.message = "time allocation not faster than the uniform timing (" + std::to_string(retimed) +
                       " s against " + std::to_string(uniform) + " s); unit pieces kept";
        }
      }
      if (keep) {
        candidate = allocated.control_points;
        durations = allocated.durations;
        if (!allocated.piece_of.empty()) {
          piece_assignment.clear();
          for (int j : allocated.piece_of) piece_assignment.push_back(assignment[static_cast<size_t>(j)]);
        }
        ta.allocated = true;
        allocated_snap = allocated.snap;
        for (double d : durations) ta.duration += d;
      } else if (ta.message.empty()) {
        ta.message = "time allocation " + ToString(allocated.status) + " (" +
                     ToString(allocated.binding_limit) + "): " + allocated.message +
                     "; unit pieces kept";
      }
    }
  }

  // 3. Certificate (independent of both optimizers). Never return what fails it.
  const auto t2 = Clock::now();
  CertificateOptions co;
  co.margin = options.certificate_margin;
  trajectory::PiecewisePolynomial traj(durations, candidate);
  CertificateReport report = CertifyTrajectory(traj, piece_assignment, polytopes,
                                               problem.inflated_obstacles, problem.bounds, co);
  if (!report.certified && result.stats.time_allocation.allocated) {
    // The allocated chain failed; the polished unit-time chain may still pass.
    trajectory::PiecewisePolynomial unit = UnitPieces(unit_candidate);
    CertificateReport second = CertifyTrajectory(unit, assignment, polytopes,
                                                 problem.inflated_obstacles, problem.bounds, co);
    result.stats.time_allocation.allocated = false;
    result.stats.time_allocation.message =
        "its chain failed the certificate (" + report.summary + "); unit pieces kept";
    piece_assignment = assignment;
    if (second.certified) {
      traj = unit;
      report = second;
    }
  }
  if (!report.certified && result.stats.polish.polished) {
    // The polished chain failed; the assignment's own chain may still pass.
    trajectory::PiecewisePolynomial fallback = UnitPieces(assigned_points);
    CertificateReport second = CertifyTrajectory(fallback, assignment, polytopes,
                                                 problem.inflated_obstacles, problem.bounds, co);
    result.stats.polish.message = "polished trajectory failed the certificate (" +
                                  report.summary + "); kept the assignment's trajectory";
    result.stats.polish.polished = false;
    if (second.certified) {
      traj = fallback;
      report = second;
    }
  }
  result.stats.certificate_seconds = Since(t2);
  result.certificate = report;
  result.piece_regions = piece_assignment;
  if (!report.certified) {
    result.status = PlanStatus::kCertificateFailed;
    result.message = "CERTIFICATE FAILED, no trajectory returned: " + report.summary;
    return result;
  }
  result.trajectory = traj;
  result.stats.cost = result.stats.time_allocation.allocated ? allocated_snap
                     : result.stats.polish.polished         ? result.stats.polish.cost
                                                            : result.stats.assignment.cost;
  result.status = proven_optimal ? PlanStatus::kOptimal : PlanStatus::kFeasible;
  result.message = ToString(result.status) + " (" + ToString(options.formulation) + "), " +
                   std::to_string(layout.num_pieces) + " pieces, " + report.summary;
  return result;
}

}  // namespace

namespace {

PlannerOptions ResolveDefaults(const PlannerOptions& options) {
  PlannerOptions o = options;
  if (!o.extra_pieces_per_leg) o.extra_pieces_per_leg = o.formulation == Formulation::kPaper ? 3 : 1;
  if (o.threads < 0) {
    throw std::invalid_argument("PlanTrajectory: threads is " + std::to_string(o.threads) +
                                "; expected 0 (the machine's cores) or a positive count");
  }
  if (o.threads == 0) o.threads = static_cast<int>(std::thread::hardware_concurrency());
  // The branch-and-bound solves the children of one node at a time; spread branching makes two.
  o.threads = std::clamp(o.threads, 1, 2);
  if (!(o.certificate_margin >= 0.0) || !std::isfinite(o.certificate_margin)) {
    throw std::invalid_argument("PlanTrajectory: certificate_margin must be a finite distance >= 0 "
                                "(metres), got " + std::to_string(o.certificate_margin));
  }
  return o;
}

}  // namespace

PlanResult PlanTrajectory(const PlanningProblem& problem, const PlannerOptions& requested) {
  const PlannerOptions options = ResolveDefaults(requested);
  PlanResult result = PlanWithLayout(problem, options);
  // With --pieces N given, "no assignment" is a proof for that N: kInfeasible stands.
  if (options.num_pieces != 0) return result;
  // With the piece count chosen automatically, "no assignment" may only mean too few pieces for
  // the chain to bend through the regions (seen in the scaling study: four fields with 4 pieces
  // planned optimally with 2 more per leg). Try more before calling it infeasible; a disconnected
  // region graph is final at once.
  // The extra pieces per leg double with each try (1, 2, 4, 8 by default): a long route whose
  // shortest region path is a few large regions may need several pieces per region to bend
  // through the doors between them (a 40 m building floor: 4 to 6 pieces had no assignment, 14
  // planned).
  PlannerOptions more = options;
  double assignment_seconds = result.stats.assignment.seconds;
  std::string tried = std::to_string(result.stats.num_pieces);
  for (int retry = 0; retry < options.extra_piece_retries; ++retry) {
    if (result.status != PlanStatus::kInfeasible ||
        result.disconnection != Disconnection::kNone) {
      break;
    }
    more.extra_pieces_per_leg = std::max(1, 2 * *more.extra_pieces_per_leg);
    result = PlanWithLayout(problem, more);
    assignment_seconds += result.stats.assignment.seconds;
    tried += ", " + std::to_string(result.stats.num_pieces);
    result.stats.assignment.piece_retries = retry + 1;
  }
  result.stats.assignment.seconds = assignment_seconds;
  if (result.status == PlanStatus::kInfeasible && result.disconnection == Disconnection::kNone) {
    // No assignment for any piece count tried, over a connected region graph: not a proof that
    // no trajectory exists (more pieces might bend through), so not kInfeasible.
    result.status = PlanStatus::kRouteNotConnected;
    result.message += " (tried " + tried + " pieces over a connected region graph; not a proof "
                      "of infeasibility: more pieces, --pieces N, may plan)";
  }
  return result;
}

}  // namespace clutterfly::planning
