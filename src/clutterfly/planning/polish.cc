#include "clutterfly/planning/polish.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>

#include "clutterfly/planning/chain_program.h"
#include "clutterfly/planning/interval_sos.h"

namespace clutterfly::planning {

namespace {

double MinEigenvalue(const Eigen::MatrixXd& m) {
  if (m.size() == 0) return std::numeric_limits<double>::infinity();
  if (m.rows() == 1) return m(0, 0);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(m, Eigen::EigenvaluesOnly);
  return es.eigenvalues().minCoeff();
}

}  // namespace

PolishResult SolveSosPolish(const ChainSpec& spec, const std::vector<geometry::HPolytope>& regions,
                            const PolishOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  ChainProgram chain(spec, "SolveSosPolish");
  if (static_cast<int>(regions.size()) != spec.num_pieces) {
    throw std::invalid_argument("SolveSosPolish: regions.size() must equal spec.num_pieces = " +
                                std::to_string(spec.num_pieces) + ", got " +
                                std::to_string(regions.size()));
  }
  if (!(options.relative_gap > 0.0) || !std::isfinite(options.relative_gap)) {
    throw std::invalid_argument("SolveSosPolish: options.relative_gap must be positive, got " +
                                std::to_string(options.relative_gap));
  }
  if (!(options.margin >= 0.0) || !std::isfinite(options.margin)) {
    throw std::invalid_argument("SolveSosPolish: options.margin must be >= 0 and finite, got " +
                                std::to_string(options.margin));
  }
  ValidateDynamicLimits(options.limits);
  if (!(options.limit_margin >= 0.0 && options.limit_margin < 1.0)) {
    throw std::invalid_argument("SolveSosPolish: options.limit_margin must be in [0, 1), got " +
                                std::to_string(options.limit_margin));
  }
  const DynamicLimits& lim = options.limits;
  const bool with_limits = std::isfinite(lim.max_speed) || std::isfinite(lim.max_acceleration) ||
                           std::isfinite(lim.max_thrust) || lim.min_thrust > 0.0 ||
                           std::isfinite(lim.max_tilt);
  const int N = spec.num_pieces;
  const IntervalSosBasis basis(spec.degree);
  PolishResult result;
  auto finish = [&]() {
    result.solve_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
  };

  std::vector<std::vector<char>> in_sdp(static_cast<size_t>(N));
  const bool all_faces = !options.lazy_faces || !chain.CostStrictlyConvexOnEqualities();
  const bool use_hint = !all_faces && !options.hint.empty();
  if (use_hint && static_cast<int>(options.hint.size()) != N) {
    throw std::invalid_argument("SolveSosPolish: options.hint has " +
                                std::to_string(options.hint.size()) +
                                " pieces; expected 0 or spec.num_pieces = " + std::to_string(N));
  }
  for (int j = 0; j < N; ++j) {
    in_sdp[j].assign(static_cast<size_t>(regions[j].num_faces()), all_faces ? 1 : 0);
    result.faces_total += regions[j].num_faces();
    if (!use_hint) continue;
    const Eigen::MatrixXd& h = options.hint[j];
    if (h.cols() != 3 || h.rows() < 1 || !h.allFinite()) {
      throw std::invalid_argument("SolveSosPolish: options.hint[" + std::to_string(j) +
                                  "] is " + std::to_string(h.rows()) + "x" +
                                  std::to_string(h.cols()) +
                                  "; expected finite (degree+1) x 3 control points");
    }
    for (int l = 0; l < regions[j].num_faces(); ++l) {
      if (FaceSlack(h, regions[j].A().row(l).transpose(), regions[j].b()(l)) <
          options.margin + options.hint_slack) {
        in_sdp[j][l] = 1;
      }
    }
  }
  optimization::SdpOptions sdp_options;
  sdp_options.relative_gap = options.relative_gap;
  sdp_options.solver = options.solver;
  const double violation_threshold = 0.999 * options.margin - 1e-12;
  // 1 without durations; with them, keeps the objective of order one.
  const double cost_scale = chain.TypicalCostWeight();

  // Builds the SDP with the faces in in_sdp: the polish itself, or (phase one) the smallest
  // common slack v added to every face, without cost.
  auto build = [&](optimization::SdpProblem* problem, std::vector<IntervalSosHandle>* handles, bool phase_one) {
    chain.AddTo(problem, cost_scale, !phase_one);
    int slack = -1;
    if (phase_one) {
      slack = problem->AddVariables(1);
      problem->AddObjective(slack, 1.0);
    }
    if (with_limits) {
      chain.AddDynamicLimits(problem, lim, options.limit_margin, slack);
      // Keeps phase one bounded below (the thrust floor alone need not).
      if (phase_one) problem->AddNonnegative(optimization::AffineExpr(1.0).Add(slack, 1.0));
    }
    for (int j = 0; j < N; ++j) {
      for (int l = 0; l < regions[j].num_faces(); ++l) {
        if (!in_sdp[j][l]) continue;
        std::vector<optimization::AffineExpr> q = chain.FaceCoefficients(
            j, regions[j].A().row(l).transpose(), regions[j].b()(l) - options.margin);
        if (phase_one) {
          for (optimization::AffineExpr& e : q) e.Add(slack, 1.0);
        }
        handles->push_back(AddIntervalNonnegativity(problem, basis, q));
      }
    }
  };

  while (true) {
    optimization::SdpProblem problem;
    std::vector<IntervalSosHandle> handles;
    build(&problem, &handles, false);
    const optimization::SdpSolution sol = problem.Solve(sdp_options);
    ++result.sdp_solves;
    result.faces_in_sdp = static_cast<int>(handles.size());
    if (sol.status == optimization::SdpStatus::kInfeasible) {
      // Every round is a relaxation of the full program, so the full program is infeasible too.
      result.status = SolveStatus::kInfeasible;
      result.message = "infeasible: " + sol.message;
      return finish();
    }
    if (sol.status != optimization::SdpStatus::kOptimal && sol.status != optimization::SdpStatus::kReducedAccuracy) {
      // CSDP stalls on problems that are infeasible or have no interior; phase one always has
      // an interior and tells the two apart.
      optimization::SdpProblem phase_one;
      std::vector<IntervalSosHandle> unused;
      build(&phase_one, &unused, true);
      optimization::SdpOptions o;
      o.relative_gap = 1e-9;
      o.solver = options.solver;
      const optimization::SdpSolution p1 = phase_one.Solve(o);
      ++result.sdp_solves;
      if ((p1.status == optimization::SdpStatus::kOptimal || p1.status == optimization::SdpStatus::kReducedAccuracy) &&
          std::min(p1.objective, p1.dual_bound) > 1e-7) {
        result.status = SolveStatus::kInfeasible;
        result.message = with_limits
                             ? "infeasible: the faces and dynamic limits need " +
                                   std::to_string(p1.objective) + " more room (phase one)"
                             : "infeasible: the faces need " + std::to_string(p1.objective) +
                                   " m more room (phase one)";
      } else {
        result.status = SolveStatus::kNumericalError;
        result.message = "SDP solve failed (" + ToString(sol.status) + "): " + sol.message;
      }
      return finish();
    }
    std::vector<Eigen::MatrixXd> points = chain.ControlPoints(sol.y);
    // Exact slack of every face; faces outside the SDP that are violated enter it, together
    // with those within the deepest violation of the margin (they are likely to be hit once
    // the violated ones push the chain back), which saves rounds.
    std::vector<std::vector<double>> slack(static_cast<size_t>(N));
    double min_slack = std::numeric_limits<double>::infinity();
    double deepest = 0.0;
    for (int j = 0; j < N; ++j) {
      slack[j].resize(static_cast<size_t>(regions[j].num_faces()));
      for (int l = 0; l < regions[j].num_faces(); ++l) {
        slack[j][l] = FaceSlack(points[j], regions[j].A().row(l).transpose(), regions[j].b()(l));
        min_slack = std::min(min_slack, slack[j][l]);
        if (!in_sdp[j][l] && slack[j][l] < violation_threshold) {
          deepest = std::max(deepest, options.margin - slack[j][l]);
        }
      }
    }
    bool added = false;
    if (deepest > 0.0) {
      for (int j = 0; j < N; ++j) {
        for (int l = 0; l < regions[j].num_faces(); ++l) {
          if (!in_sdp[j][l] && slack[j][l] < options.margin + deepest) {
            in_sdp[j][l] = 1;
            added = true;
          }
        }
      }
    }
    const double cost = chain.Cost(points);
    if (added) {
      (void)cost;
      continue;
    }
    result.control_points = std::move(points);
    result.cost = cost;
    result.min_face_slack = min_slack;
    result.min_gram_eigenvalue = std::numeric_limits<double>::infinity();
    for (const IntervalSosHandle& h : handles) {
      Eigen::MatrixXd g1, g2;
      GramMatrices(problem, h, sol, &g1, &g2);
      result.min_gram_eigenvalue =
          std::min({result.min_gram_eigenvalue, MinEigenvalue(g1), MinEigenvalue(g2)});
    }
    if (!(min_slack >= 0.0)) {
      result.status = SolveStatus::kNumericalError;
      result.message = "exact containment check failed: min slack " + std::to_string(min_slack) +
                       " m after " + sol.message;
    } else if (sol.status == optimization::SdpStatus::kOptimal) {
      result.status = SolveStatus::kOptimal;
      result.message = "solved";
    } else {
      result.status = SolveStatus::kFeasible;
      result.message = "feasible; " + sol.message;
    }
    return finish();
  }
}

}  // namespace clutterfly::planning
