#include "clutterfly/planning/planner.h"

#include "clutterfly/planning/certificate.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "clutterfly/planning/assignment.h"
#include "clutterfly/sos/paper_misocp.h"
#include "clutterfly/sos/polish.h"

namespace clutterfly::planning {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

sos::ChainSpec MakeSpec(const PlanningProblem& problem, const PieceLayout& layout, int degree) {
  sos::ChainSpec spec;
  spec.num_pieces = layout.num_pieces;
  spec.degree = degree;
  spec.continuity_order = degree - 1;
  spec.cost_derivative = std::min(degree, 4);
  sos::BreakpointConstraint start;
  start.breakpoint = 0;
  start.position = problem.start;
  spec.constraints.push_back(start);
  for (size_t i = 0; i < problem.waypoints.size(); ++i) {
    sos::BreakpointConstraint w;
    w.breakpoint = layout.waypoint_breakpoints.at(i);
    w.position = problem.waypoints[i];
    spec.constraints.push_back(w);
  }
  sos::BreakpointConstraint goal;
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

std::string ToString(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOptimal:
      return "optimal";
    case PlanStatus::kFeasible:
      return "feasible";
    case PlanStatus::kInfeasible:
      return "infeasible";
    case PlanStatus::kTimeLimit:
      return "time limit";
    case PlanStatus::kCertificateFailed:
      return "certificate failed";
    case PlanStatus::kNumericalError:
      return "numerical error";
  }
  return "unknown";
}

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
                   options.point_margin, options.num_pieces, options.extra_pieces_per_leg);
  if (layout.disconnection != Disconnection::kNone) {
    result.status = PlanStatus::kInfeasible;
    result.disconnection = layout.disconnection;
    result.message = layout.message;
    return result;
  }
  result.stats.num_pieces = layout.num_pieces;
  for (const auto& c : layout.candidates) result.stats.binaries += static_cast<int>(c.size());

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
    if (options.progress) {
      ao.progress = [&](const optimization::BranchAndBoundProgress& p) {
        options.progress(PlanProgress{"assignment", p});
      };
    }
    const AssignmentResult ar = SolveAssignment(ap, ao);
    result.stats.nodes = ar.nodes;
    result.stats.lower_bound = ar.lower_bound;
    result.stats.gap = ar.gap;
    result.stats.root_bound = ar.root_bound;
    result.stats.assignment_cost = ar.cost;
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
    sos::ChainSpec spec = MakeSpec(problem, layout, 3);
    sos::PaperMisocpOptions po;
    po.relative_gap = options.relative_gap;
    po.time_limit = options.time_limit;
    po.allowed_regions = layout.candidates;
    po.containment = options.paper_containment;
    po.margin = options.margin;
    if (options.progress) {
      po.progress = [&](const sos::PaperMisocpProgress& p) {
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
    const sos::PaperMisocpResult pr = sos::SolvePaperMisocp(spec, polytopes, po);
    result.stats.nodes = pr.nodes_explored;
    result.stats.lower_bound = pr.lower_bound;
    result.stats.gap = pr.relative_gap;
    result.stats.assignment_cost = pr.cost;
    switch (pr.status) {
      case sos::SolveStatus::kOptimal:
        proven_optimal = true;
        break;
      case sos::SolveStatus::kFeasible:
        break;
      case sos::SolveStatus::kInfeasible:
        result.status = PlanStatus::kInfeasible;
        result.message = "paper MISOCP: no assignment satisfies the constraints";
        break;
      case sos::SolveStatus::kTimeLimit:
        result.status = PlanStatus::kTimeLimit;
        result.message = "paper MISOCP: time limit without a feasible trajectory";
        break;
      case sos::SolveStatus::kNumericalError:
        result.status = PlanStatus::kNumericalError;
        result.message = "paper MISOCP: " + pr.message;
        break;
    }
    assignment = pr.assignment;
    assigned_points = pr.control_points;
  }
  result.stats.assignment_seconds = Since(t0);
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
    sos::PolishOptions so;
    so.margin = options.margin;
    so.hint = assigned_points;
    const sos::PolishResult polished =
        sos::SolveSosPolish(MakeSpec(problem, layout, options.polish_degree), piece_regions, so);
    result.stats.polish_seconds = Since(t1);
    // kFeasible means the SDP stopped at reduced accuracy with containment verified; the
    // certificate below checks the chain exactly either way, so both are worth keeping.
    const bool usable = polished.status == sos::SolveStatus::kOptimal ||
                        polished.status == sos::SolveStatus::kFeasible;
    if (usable && !polished.control_points.empty()) {
      candidate = polished.control_points;
      result.stats.polished = true;
      result.stats.polish_cost = polished.cost;
      if (polished.status == sos::SolveStatus::kFeasible) {
        result.stats.polish_message = "SOS polish reached reduced accuracy: " + polished.message;
      }
    } else {
      result.stats.polish_message = "SOS polish " + sos::ToString(polished.status) + ": " +
                                    polished.message +
                                    "; keeping the assignment's trajectory";
    }
  }

  // 3. Certificate (independent of both optimizers). Never return what fails it.
  const auto t2 = Clock::now();
  trajectory::PiecewisePolynomial traj = UnitPieces(candidate);
  SafetyReport report = CertifyTrajectory(traj, assignment, polytopes,
                                               problem.inflated_obstacles, problem.bounds);
  if (!report.certified && result.stats.polished) {
    // The polished chain failed; the assignment's own chain may still pass.
    trajectory::PiecewisePolynomial fallback = UnitPieces(assigned_points);
    SafetyReport second = CertifyTrajectory(fallback, assignment, polytopes,
                                                 problem.inflated_obstacles, problem.bounds);
    result.stats.polish_message = "polished trajectory failed the certificate (" +
                                  report.summary + "); kept the assignment's trajectory";
    result.stats.polished = false;
    if (second.certified) {
      traj = fallback;
      report = second;
    }
  }
  // Second, independent containment proof (Bernstein bound with de Casteljau subdivision and a
  // rounding allowance, planning/certificate.h): both must pass.
  if (report.certified) {
    const CertificateReport containment = CertifyContainment(traj, assignment, polytopes);
    if (!containment.valid) {
      report.certified = false;
      report.summary = "containment subdivision check failed: " + containment.message;
    }
  }
  result.stats.certificate_seconds = Since(t2);
  result.certificate = report;
  result.piece_regions = assignment;
  if (!report.certified) {
    result.status = PlanStatus::kCertificateFailed;
    result.message = "CERTIFICATE FAILED, no trajectory returned: " + report.summary;
    return result;
  }
  result.trajectory = traj;
  result.stats.cost = result.stats.polished ? result.stats.polish_cost : result.stats.assignment_cost;
  result.status = proven_optimal ? PlanStatus::kOptimal : PlanStatus::kFeasible;
  result.message = ToString(result.status) + " (" + ToString(options.formulation) + "), " +
                   std::to_string(layout.num_pieces) + " pieces, " + report.summary;
  return result;
}

}  // namespace

PlanResult PlanTrajectory(const PlanningProblem& problem, const PlannerOptions& options) {
  PlanResult result = PlanWithLayout(problem, options);
  if (options.num_pieces != 0 || options.extra_piece_retries <= 0) return result;
  // With the piece count chosen automatically, "no assignment" may only mean too few pieces for
  // the chain to bend through the regions (seen in the scaling study: four fields with 4 pieces
  // planned optimally with 2 more per leg). Try more before calling it infeasible; a disconnected
  // region graph is final at once.
  PlannerOptions more = options;
  double assignment_seconds = result.stats.assignment_seconds;
  std::string tried = std::to_string(result.stats.num_pieces);
  for (int retry = 0; retry < options.extra_piece_retries; ++retry) {
    if (result.status != PlanStatus::kInfeasible ||
        result.disconnection != Disconnection::kNone) {
      break;
    }
    more.extra_pieces_per_leg += 1;
    result = PlanWithLayout(problem, more);
    assignment_seconds += result.stats.assignment_seconds;
    tried += ", " + std::to_string(result.stats.num_pieces);
    result.stats.piece_retries = retry + 1;
  }
  result.stats.assignment_seconds = assignment_seconds;
  if (result.status == PlanStatus::kInfeasible && result.disconnection == Disconnection::kNone &&
      result.stats.piece_retries > 0) {
    result.message += " (tried " + tried + " pieces)";
  }
  return result;
}

}  // namespace clutterfly::planning
