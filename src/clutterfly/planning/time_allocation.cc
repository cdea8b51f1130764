#include "clutterfly/planning/time_allocation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include "clutterfly/optimization/qp.h"
#include "clutterfly/planning/chain_basis.h"
#include "clutterfly/planning/chain_program.h"
#include "clutterfly/planning/dense_cone_qp.h"
#include "clutterfly/trajectory/bernstein.h"

namespace clutterfly::planning {
namespace {
std::string Number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.6g", v);
  return buffer;
}
}  // namespace

std::string ToString(BindingLimit limit) {
  switch (limit) {
    case BindingLimit::kNone: return "none";
    case BindingLimit::kRegions: return "regions";
    case BindingLimit::kSpeed: return "max_speed";
    case BindingLimit::kAcceleration: return "max_acceleration";
    case BindingLimit::kMaxThrust: return "max_thrust";
    case BindingLimit::kMinThrust: return "min_thrust";
    case BindingLimit::kTilt: return "max_tilt";
    case BindingLimit::kJerk: return "max_jerk";
    case BindingLimit::kSeveral: return "several limits together";
  }
  return "unknown";
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool Succeeded(SolveStatus s) { return s == SolveStatus::kOptimal || s == SolveStatus::kFeasible; }

/** Largest norm of a row of the order-th derivative's control points (unit time). */
double PeakDerivativeControlPoint(const Eigen::MatrixXd& control_points, int order) {
  const int d = static_cast<int>(control_points.rows()) - 1;
  if (order > d) return 0.0;
  const Eigen::MatrixXd D = trajectory::FallingFactorial(d, order) *
                            trajectory::ForwardDifferenceMatrix(d, order) *
                            control_points.leftCols(3);
  return D.rowwise().norm().maxCoeff();
}

/** The acceleration (m/s^2) that every finite limit allows around hover: |a| <= budget keeps
|a| <= max_acceleration, max_thrust, min_thrust and the tilt. +infinity if none is finite. */
double AccelerationBudget(const DynamicLimits& l) {
  double budget = l.max_acceleration;
  if (std::isfinite(l.max_thrust)) budget = std::min(budget, l.max_thrust - l.gravity);
  if (l.min_thrust > 0.0) budget = std::min(budget, l.gravity - l.min_thrust);
  if (std::isfinite(l.max_tilt) && l.max_tilt < M_PI / 2) {
    // |a_xy| <= budget <= tan(theta) (g - budget) <= tan(theta) (a_z + g).
    const double t = std::tan(l.max_tilt);
    budget = std::min(budget, l.gravity * t / (1.0 + t));
  }
  return budget;
}

/** Per-piece durations that bring each piece of a unit-time chain (its control points) to the
speed and acceleration limits on its own: T_j = max(peak velocity control point / vmax,
sqrt(peak acceleration control point / acceleration budget)); a piece that does not move gets
1e-3 of the longest (it still needs some time), and all 1 when none moves or no limit is finite. */
std::vector<double> LimitShapedDurations(const std::vector<Eigen::MatrixXd>& control_points,
                                         const DynamicLimits& lim) {
  const double a_budget = AccelerationBudget(lim);
  std::vector<double> T0(control_points.size(), 1.0);
  double largest = 0.0;
  for (size_t j = 0; j < control_points.size(); ++j) {
    double t = 0.0;
    if (std::isfinite(lim.max_speed)) {
      t = std::max(t, PeakDerivativeControlPoint(control_points[j], 1) / lim.max_speed);
    }
    if (std::isfinite(a_budget)) {
      t = std::max(t, std::sqrt(PeakDerivativeControlPoint(control_points[j], 2) / a_budget));
    }
    T0[j] = t;
    largest = std::max(largest, t);
  }
  if (largest > 0.0) {
    for (double& t : T0) t = std::max(t, 1e-3 * largest);
  } else {
    std::fill(T0.begin(), T0.end(), 1.0);
  }
  return T0;
}

struct Evaluation {
  bool feasible{false};
  SolveStatus status{SolveStatus::kNumericalError};
  double cost{kInf};
  double snap{0.0};
  std::vector<double> durations;
  std::vector<Eigen::MatrixXd> control_points;
};

}  // namespace

namespace {

/** Throws std::invalid_argument naming the first option out of its range. */
void ValidateTimeAllocation(const ChainSpec& spec, const TimeAllocationOptions& options) {
  const std::string who = "AllocateTime";
  ChainSpec unit = spec;
  unit.durations.clear();
  ValidateChainSpec(unit, "AllocateTime");
  if (spec.cost_derivative < 1) {
    throw std::invalid_argument(who + ": spec.cost_derivative must be >= 1, got " +
                                std::to_string(spec.cost_derivative));
  }
  ValidateDynamicLimits(options.limits);
  if (!(options.time_weight >= 0.0) || !std::isfinite(options.time_weight)) {
    throw std::invalid_argument(who + ": options.time_weight must be >= 0 and finite, got " +
                                std::to_string(options.time_weight));
  }
  if (options.max_sdp_solves < 1) {
    throw std::invalid_argument(who + ": options.max_sdp_solves must be >= 1, got " +
                                std::to_string(options.max_sdp_solves));
  }
  if (!(options.scale_tolerance > 0.0) || !std::isfinite(options.scale_tolerance)) {
    throw std::invalid_argument(who + ": options.scale_tolerance must be positive, got " +
                                std::to_string(options.scale_tolerance));
  }
  if (!(options.min_step > 0.0) || !(options.initial_step >= options.min_step) ||
      !std::isfinite(options.initial_step)) {
    throw std::invalid_argument(who + ": options.min_step and initial_step must satisfy 0 < " +
                                "min_step <= initial_step < infinity, got " +
                                std::to_string(options.min_step) + " and " +
                                std::to_string(options.initial_step));
  }
  if (!(options.max_total_duration > 0.0) || !std::isfinite(options.max_total_duration)) {
    throw std::invalid_argument(who + ": options.max_total_duration must be positive and finite, got " +
                                std::to_string(options.max_total_duration));
  }
  if (options.max_convex_solves < 1) {
    throw std::invalid_argument(who + ": options.max_convex_solves must be >= 1, got " +
                                std::to_string(options.max_convex_solves));
  }
  if (options.dense_solver_max_variables < 0) {
    throw std::invalid_argument(who + ": options.dense_solver_max_variables must be >= 0, got " +
                                std::to_string(options.dense_solver_max_variables));
  }
  if (options.degree_elevation < 0 || options.degree_elevation > 4) {
    throw std::invalid_argument(who + ": options.degree_elevation must be in [0, 4], got " +
                                std::to_string(options.degree_elevation));
  }
  if (options.limit_subdivisions < 0 || options.limit_subdivisions > 4) {
    throw std::invalid_argument(who + ": options.limit_subdivisions must be in [0, 4], got " +
                                std::to_string(options.limit_subdivisions));
  }
  if (!(options.descent_tolerance > 0.0) || !std::isfinite(options.descent_tolerance)) {
    throw std::invalid_argument(who + ": options.descent_tolerance must be positive, got " +
                                std::to_string(options.descent_tolerance));
  }
}

/** The method of the file comment by SOS polishes (TimeAllocationMethod::kSosCompassSearch); the
options are validated. */
TimeAllocationResult AllocateTimeBySosSearch(const ChainSpec& spec,
                                             const std::vector<geometry::HPolytope>& regions,
                                             const TimeAllocationOptions& options) {
  ChainSpec unit = spec;
  unit.durations.clear();
  const int N = spec.num_pieces;
  const double w = options.time_weight;
  TimeAllocationResult result;
  std::vector<Eigen::MatrixXd> hint;

  // One polish: the durations fixed (empty: unit pieces), the given limits.
  auto polish = [&](const std::vector<double>& durations, const DynamicLimits& limits) {
    ChainSpec s = unit;
    s.durations = durations;
    PolishOptions o = options.polish;
    o.limits = limits;
    o.hint = hint;
    const PolishResult r = SolveSosPolish(s, regions, o);
    result.sdp_solves += r.sdp_solves;
    ++result.polishes;
    Evaluation e;
    e.status = r.status;
    e.durations = durations;
    if (Succeeded(r.status)) {
      e.feasible = true;
      e.snap = r.cost;
      double total = 0.0;
      for (double T : durations) total += T;
      e.cost = total + w * r.cost;
      e.control_points = r.control_points;
    }
    return e;
  };
  auto budget_left = [&]() { return result.sdp_solves < options.max_sdp_solves; };

  // 1. Initial shape from the unit-time chain without limits.
  const Evaluation free_chain = polish({}, DynamicLimits{});
  if (!free_chain.feasible) {
    result.status = free_chain.status == SolveStatus::kInfeasible ? SolveStatus::kInfeasible
                                                                  : SolveStatus::kNumericalError;
    result.binding_limit = BindingLimit::kRegions;
    result.message = "the unit-time chain without limits failed (" + ToString(free_chain.status) +
                     "): the regions bind";
    return result;
  }
  hint = free_chain.control_points;
  const DynamicLimits& lim = options.limits;
  const std::vector<double> T0 = LimitShapedDurations(free_chain.control_points, lim);
  double sum0 = 0.0;
  for (double t : T0) sum0 += t;
  auto scaled = [&](double alpha) {
    std::vector<double> T = T0;
    for (double& t : T) t *= alpha;
    return T;
  };

  // 2. The fastest feasible common scale (feasibility is monotone in alpha), by bracketing and
  // bisection in log alpha.
  const double alpha_max = options.max_total_duration / sum0;
  Evaluation best;
  auto consider = [&](const Evaluation& e) {
    if (e.feasible && e.cost < best.cost) {
      best = e;
      hint = e.control_points;
    }
  };
  double lo = 0.0;  // infeasible (0: none found)
  double hi = kInf;  // feasible
  double alpha = std::min(1.0, alpha_max);
  Evaluation e = polish(scaled(alpha), lim);
  consider(e);
  if (e.feasible) {
    hi = alpha;
    for (int i = 0; i < 10 && budget_left(); ++i) {
      alpha = hi / 2;
      e = polish(scaled(alpha), lim);
      consider(e);
      if (!e.feasible) {
        lo = alpha;
        break;
      }
      hi = alpha;
    }
  } else {
    lo = alpha;
    while (lo < alpha_max && budget_left()) {
      alpha = std::min(2 * lo, alpha_max);
      e = polish(scaled(alpha), lim);
      consider(e);
      if (e.feasible) {
        hi = alpha;
        break;
      }
      lo = alpha;
    }
  }
  if (!std::isfinite(hi)) {
    result.status = SolveStatus::kInfeasible;
    if (lo < alpha_max) {
      result.message = "no feasible common scale found within the budget of SDP solves";
      result.binding_limit = BindingLimit::kSeveral;
      return result;
    }
    // Which limit binds: the slowest allocation tried, each finite limit relaxed in turn.
    struct Relaxation {
      BindingLimit kind;
      bool finite;
      DynamicLimits limits;
    };
    std::vector<Relaxation> relaxations;
    auto relax = [&](BindingLimit kind, bool finite, auto edit) {
      DynamicLimits l = lim;
      edit(&l);
      relaxations.push_back({kind, finite, l});
    };
    relax(BindingLimit::kSpeed, std::isfinite(lim.max_speed), [](DynamicLimits* l) { l->max_speed = kInf; });
    relax(BindingLimit::kAcceleration, std::isfinite(lim.max_acceleration),
          [](DynamicLimits* l) { l->max_acceleration = kInf; });
    relax(BindingLimit::kMaxThrust, std::isfinite(lim.max_thrust), [](DynamicLimits* l) { l->max_thrust = kInf; });
    relax(BindingLimit::kMinThrust, lim.min_thrust > 0.0, [](DynamicLimits* l) { l->min_thrust = 0.0; });
    relax(BindingLimit::kTilt, std::isfinite(lim.max_tilt), [](DynamicLimits* l) { l->max_tilt = kInf; });
    std::string named;
    result.binding_limit = BindingLimit::kSeveral;
    for (const Relaxation& r : relaxations) {
      if (!r.finite) continue;
      if (polish(scaled(alpha_max), r.limits).feasible) {
        if (result.binding_limit == BindingLimit::kSeveral) result.binding_limit = r.kind;
        named += (named.empty() ? "" : ", ") + ToString(r.kind);
      }
    }
    result.message = "infeasible within max_total_duration " + std::to_string(options.max_total_duration) +
                     " s; " + (named.empty() ? "no single limit relaxed helps" : "relaxing " + named + " alone helps");
    return result;
  }
  while (lo > 0.0 && hi / lo > 1.0 + options.scale_tolerance && budget_left()) {
    const double mid = std::sqrt(lo * hi);
    e = polish(scaled(mid), lim);
    consider(e);
    if (e.feasible) {
      hi = mid;
    } else {
      lo = mid;
    }
  }
  result.fastest_scaled_durations = scaled(hi);
  // The snap of the scaled chain goes as alpha^(1-2k): the best common scale for the weight.
  if (w > 0.0 && best.feasible) {
    const int k = spec.cost_derivative;
    Evaluation at_hi = best;
    if (best.durations != result.fastest_scaled_durations && budget_left()) {
      at_hi = polish(result.fastest_scaled_durations, lim);
    }
    if (at_hi.feasible && at_hi.snap > 0.0) {
      const double a = std::pow((2 * k - 1) * w * at_hi.snap * std::pow(hi, 2 * k - 1) / sum0, 1.0 / (2 * k));
      if (a > hi * (1.0 + options.scale_tolerance) && a <= alpha_max && budget_left()) {
        consider(polish(scaled(a), lim));
      }
    }
  }
  if (!best.feasible) {
    result.status = SolveStatus::kNumericalError;
    result.message = "no polish succeeded on a feasible scale";
    return result;
  }

  result.scaled_durations = best.durations;
  result.scaled_cost = best.cost;

  // 3. Compass search in log T, extreme barrier for infeasible trials.
  double step = options.initial_step;
  while (step >= options.min_step && budget_left()) {
    bool moved = false;
    for (int j = 0; j < N && budget_left(); ++j) {
      for (double sign : {-1.0, 1.0}) {
        if (!budget_left()) break;
        std::vector<double> T = best.durations;
        T[j] *= std::exp(sign * step);
        double total = 0.0;
        for (double t : T) total += t;
        if (total > options.max_total_duration) continue;
        const Evaluation trial = polish(T, lim);
        if (trial.feasible && trial.cost < best.cost) {
          consider(trial);
          moved = true;
          break;
        }
      }
    }
    if (!moved) step /= 2;
  }
  result.converged = step < options.min_step;
  result.status = SolveStatus::kFeasible;
  result.durations = best.durations;
  result.control_points = best.control_points;
  result.cost = best.cost;
  result.snap = best.snap;
  result.message = std::string(result.converged ? "converged" : "budget of SDP solves spent") +
                   " after " + std::to_string(result.polishes) + " polishes (" +
                   std::to_string(result.sdp_solves) + " SDP solves)";
  return result;
}

/** The Bernstein chain program of the file comment, for one set of durations: the chain of the
spec as clamped B-spline coefficients in physical time (chain_basis.h), its breakpoint
equalities, every Bernstein control point of every piece inside its region by `margin` (linear
rows), the limits on the derivative control points in physical time (of each piece, or of its
2^s sub-intervals by de Casteljau: linear maps of the same coefficients) as second-order cones and
linear rows, and the snap in physical time as the quadratic objective. */
class BernsteinChainProgram {
 public:
  struct Solution {
    bool feasible{false};
    optimization::QpStatus status{optimization::QpStatus::kNumericalError};
    std::vector<Eigen::MatrixXd> control_points;
    /** The cost in physical time, in all and per piece. */
    double snap{0.0};
    std::vector<double> piece_snap;
    /** Per piece: the smallest factor k such that the piece's own control points stay within
    the limits with its duration multiplied by k and its shape in s kept (<= 1 when within;
    0 when no limit applies). */
    std::vector<double> utilization;
    /** With a Scale: the common factor alpha found (the chain's durations are alpha T); else 1. */
    double scale{1.0};
    /** The durations of the chain (seconds): T, or alpha T with a Scale. */
    std::vector<double> durations;
  };

  /** The fastest common scale of fixed duration ratios (Solve() with a Scale): the durations
  are alpha T with alpha a decision. Uniform scaling keeps the chain's breakpoint equalities in s
  (every piece's derivative of order o scales by alpha^-o), so only the limits move: the
  velocity control points of the chain at T must lie within alpha vmax, and the acceleration
  ones within the limits homogenized by gamma (|A| <= gamma amax, |A + gamma g e_z| <= gamma
  f_max, A_z + gamma (g - f_min) >= 0, |A_xy| <= tan(theta) (A_z + gamma g)), the jerk ones within
  eta jmax. Each of these sets is a convex cone that grows with gamma (hover, (0, 1), is inside
  it), so gamma <= alpha^2 and eta <= alpha^3 suffice; both are replaced by their tangents at
  `guess`, which lie below the convex curves (gamma <= 2 a0 alpha - a0^2, eta <= 3 a0^2 alpha -
  2 a0^3): a restriction, so the answer is within the limits at alpha T, and exact at alpha =
  guess. The objective is alpha (the snap a regularizer, 1e-4 of it at the hint). */
  struct Scale {
    double guess{1.0};
    double max_scale{kInf};
  };

  BernsteinChainProgram(const ChainSpec& unit, const std::vector<geometry::HPolytope>& regions,
                        double margin, double limit_margin, int subdivisions, double hint_slack, bool physical_cost,
                        int dense_max_free)
      : spec_(unit),
        regions_(regions),
        margin_(margin),
        keep_(1.0 - limit_margin),
        hint_slack_(hint_slack),
        physical_cost_(physical_cost),
        dense_max_free_(dense_max_free) {
    const int d = spec_.degree;
    for (int order = 1; order <= 3; ++order) {
      // Stacked de Casteljau maps of the derivative's control points onto its sub-intervals.
      const int m = d - order + 1;
      Eigen::MatrixXd split = Eigen::MatrixXd::Identity(std::max(m, 1), std::max(m, 1));
      for (int level = 0; level < subdivisions && m > 1; ++level) {
        Eigen::MatrixXd next(2 * split.rows(), split.cols());
        for (Eigen::Index b = 0; b < split.rows() / m; ++b) {
          const trajectory::BernsteinSplit halves = trajectory::SplitBernstein(split.middleRows(b * m, m), 0.5);
          next.middleRows(2 * b * m, m) = halves.left;
          next.middleRows((2 * b + 1) * m, m) = halves.right;
        }
        split = next;
      }
      derivative_[order - 1] = order <= d ? Eigen::MatrixXd(split * trajectory::FallingFactorial(d, order) *
                                                            trajectory::ForwardDifferenceMatrix(d, order))
                                          : Eigen::MatrixXd(0, d + 1);
    }
  }

  /** Solves with lazy faces: the first round holds the faces within hint_slack of `hint` (all
  faces without one); the faces a round's control points violate, and those within
  kLazyAddSlack of them, join the next round, up to kMaxRounds rounds. Each round is a
  relaxation of the full program, so an infeasible round proves the full program infeasible;
  the last round's chain is checked against every face. `robust`: retry a failed solve with
  shorter steps (else a failure counts as infeasible, the search's extreme barrier). */
  Solution Solve(const std::vector<double>& T, const DynamicLimits& limits, const std::vector<Eigen::MatrixXd>& hint,
                 bool robust, int* rounds, const Scale* scale = nullptr) const {
    constexpr int kMaxRounds = 6;
    constexpr double kLazyAddSlack = 0.01;
    const int N = spec_.num_pieces;
    std::vector<std::vector<char>> active(static_cast<size_t>(N));
    for (int j = 0; j < N; ++j) {
      const geometry::HPolytope& region = regions_[j];
      active[j].assign(static_cast<size_t>(region.num_faces()), hint.empty() ? 1 : 0);
      if (hint.empty()) continue;
      const Eigen::VectorXd slack = FaceSlacks(hint[j], region);
      for (int l = 0; l < region.num_faces(); ++l) active[j][l] = slack(l) < hint_slack_;
    }
    Solution s;
    for (int round = 0; round < kMaxRounds; ++round) {
      ++*rounds;
      s = SolveRound(T, limits, active, robust, scale, hint);
      if (s.control_points.empty()) return s;
      bool added = false;
      bool violated = false;
      for (int j = 0; j < N; ++j) {
        const Eigen::VectorXd slack = FaceSlacks(s.control_points[j], regions_[j]);
        for (Eigen::Index l = 0; l < slack.size(); ++l) {
          if (slack(l) < 0.0) violated = true;
          if (!active[j][l] && slack(l) < kLazyAddSlack) {
            active[j][l] = 1;
            added = true;
          }
        }
      }
      if (!violated) return s;
      s.feasible = false;
      if (!added) return s;
    }
    return s;
  }

  /** Smallest b_l - a_l.P_k over the control points of a piece, per face. */
  static Eigen::VectorXd FaceSlacks(const Eigen::MatrixXd& control_points, const geometry::HPolytope& region) {
    const Eigen::MatrixXd slack =
        (-(control_points.leftCols(3) * region.A().transpose())).rowwise() + region.b().transpose();
    return slack.colwise().minCoeff().transpose();
  }

  /** One round of Solve() with the faces marked in `active`. */
  Solution SolveRound(const std::vector<double>& T, const DynamicLimits& limits,
                      const std::vector<std::vector<char>>& active, bool robust, const Scale* scale,
                      const std::vector<Eigen::MatrixXd>& hint) const {
    using optimization::QpStatus;
    const int N = spec_.num_pieces;
    const int d = spec_.degree;
    const int k = spec_.cost_derivative;
    const ChainBasis basis(N, d, spec_.continuity_order, T);
    const int nc = basis.num_coefficients();
    // With a Scale: alpha, gamma (~ alpha^2) and eta (~ alpha^3) after the chain's coefficients.
    const int ia = 3 * nc;
    const int ig = ia + 1;
    const int ie = ia + 2;
    const int n = 3 * nc + (scale != nullptr ? 3 : 0);
    auto var = [&](int piece, int dim, int i) { return dim * nc + basis.first_coefficient(piece) + i; };
    double total = 0.0;
    for (double t : T) total += t;
    const double cost_scale = std::pow(total / N, 1 - 2 * k);
    const Eigen::MatrixXd F = trajectory::DerivativeCostFactor(d, k);

    std::vector<Eigen::Triplet<double>> p, a, g;
    std::vector<double> b, lo, hi;
    double hint_cost = 0.0;  // the regularizer at the hint (a Scale weighs alpha against it)
    for (int j = 0; j < N; ++j) {
      const Eigen::MatrixXd Fj = F * basis.piece_map(j);
      // The snap in physical time; for the time-optimal search (physical_cost_ false) only a
      // regularizer, with the pieces' weights kept within a factor 100 of the mean's (the true
      // weights T_j^(1-2k) spread over many orders and stall the interior point).
      double weight = std::pow(T[j], 1 - 2 * k) / cost_scale;
      if (!physical_cost_) weight = std::clamp(weight, 1e-2, 1e2);
      const Eigen::MatrixXd H = (2.0 * weight) * (Fj.transpose() * Fj);
      if (scale != nullptr && static_cast<int>(hint.size()) == N) {
        hint_cost += weight * (F * hint[static_cast<size_t>(j)].leftCols(3)).squaredNorm();
      }
      for (int dim = 0; dim < 3; ++dim) {
        for (int r = 0; r <= d; ++r) {
          for (int c = 0; c <= d; ++c) {
            if (H(r, c) != 0.0) p.emplace_back(var(j, dim, r), var(j, dim, c), H(r, c));
          }
        }
      }
    }
    // Breakpoint equalities; a derivative of order <= continuity_order on one side only.
    auto equal = [&](int piece, bool at_end, int order, const Eigen::Vector3d& value) {
      if (order > d) return;
      Eigen::RowVectorXd local = trajectory::BernsteinDerivativeRow(d, order, at_end) * basis.piece_map(piece);
      if (order > 0) local *= std::pow(T[piece], -order);
      for (int dim = 0; dim < 3; ++dim) {
        const int row = static_cast<int>(b.size());
        for (int i = 0; i <= d; ++i) {
          if (local(i) != 0.0) a.emplace_back(row, var(piece, dim, i), local(i));
        }
        b.push_back(value(dim));
      }
    };
    for (const BreakpointConstraint& c : spec_.constraints) {
      const int kb = c.breakpoint;
      const bool is_end = kb == 0 || kb == N;
      if (kb < N) {
        equal(kb, false, 0, c.position);
      } else {
        equal(N - 1, true, 0, c.position);
      }
      const std::optional<Eigen::Vector3d> derivs[2] = {c.velocity, c.acceleration};
      for (int o = 1; o <= 2; ++o) {
        std::optional<Eigen::Vector3d> v = derivs[o - 1];
        if (!v && is_end) v = Eigen::Vector3d::Zero();
        if (!v) continue;
        if (kb < N) equal(kb, false, o, *v);
        if (kb > 0 && (kb == N || o > spec_.continuity_order)) equal(kb - 1, true, o, *v);
      }
    }
    auto inequality = [&](const std::vector<std::pair<int, double>>& terms, double l, double u) {
      const int row = static_cast<int>(lo.size());
      for (const auto& [v, c] : terms) g.emplace_back(row, v, c);
      lo.push_back(l);
      hi.push_back(u);
    };
    // Containment: every control point inside the region.
    for (int j = 0; j < N; ++j) {
      const geometry::HPolytope& region = regions_[j];
      const Eigen::MatrixXd& M = basis.piece_map(j);
      for (int kk = 0; kk <= d; ++kk) {
        for (int l = 0; l < region.num_faces(); ++l) {
          if (!active[j][l]) continue;
          std::vector<std::pair<int, double>> terms;
          for (int dim = 0; dim < 3; ++dim) {
            const double ad = region.A()(l, dim);
            if (ad == 0.0) continue;
            for (int i = 0; i <= d; ++i) {
              if (M(kk, i) != 0.0) terms.emplace_back(var(j, dim, i), ad * M(kk, i));
            }
          }
          inequality(terms, -kInf, region.b()(l) - margin_);
        }
      }
    }
    // Limits on the derivative control points.
    std::vector<optimization::SecondOrderCone> cones;
    // |rows + offsets| <= t_constant + t_terms, every entry divided by `scale` (the limit: the
    // cone's data of order one).
    auto cone = [&](double scale, double t_constant, const std::vector<std::pair<int, double>>& t_terms,
                    const std::vector<std::vector<std::pair<int, double>>>& rows, const Eigen::VectorXd& offsets) {
      optimization::SecondOrderCone c;
      std::vector<Eigen::Triplet<double>> t;
      for (const auto& [v, x] : t_terms) t.emplace_back(0, v, x / scale);
      for (size_t r = 0; r < rows.size(); ++r) {
        for (const auto& [v, x] : rows[r]) t.emplace_back(static_cast<int>(r) + 1, v, x / scale);
      }
      c.C.resize(static_cast<int>(rows.size()) + 1, n);
      c.C.setFromTriplets(t.begin(), t.end());
      c.d = Eigen::VectorXd::Zero(static_cast<int>(rows.size()) + 1);
      c.d(0) = t_constant / scale;
      c.d.tail(offsets.size()) = offsets / scale;
      cones.push_back(std::move(c));
    };
    const double grav = limits.gravity;
    const double jerk = JerkLimit(limits);
    // The right-hand sides of the limits: constants, or with a Scale alpha, gamma or eta times
    // them (Scale's comment).
    using Terms = std::vector<std::pair<int, double>>;
    auto times = [&](int v, double c) { return scale != nullptr ? Terms{{v, c}} : Terms{}; };
    auto constant = [&](double c) { return scale != nullptr ? 0.0 : c; };
    for (int j = 0; j < N; ++j) {
      for (int order = 1; order <= 3; ++order) {
        if (order == 3 && !std::isfinite(jerk)) continue;
        const Eigen::MatrixXd D = derivative_[order - 1] * basis.piece_map(j) / std::pow(T[j], order);
        for (Eigen::Index i = 0; i < D.rows(); ++i) {
          std::vector<std::vector<std::pair<int, double>>> x(3);
          for (int dim = 0; dim < 3; ++dim) {
            for (int c = 0; c <= d; ++c) {
              if (D(i, c) != 0.0) x[dim].emplace_back(var(j, dim, c), D(i, c));
            }
          }
          if (order == 1) {
            if (std::isfinite(limits.max_speed)) {
              const double v = keep_ * limits.max_speed;
              cone(limits.max_speed, constant(v), times(ia, v), x, Eigen::Vector3d::Zero());
            }
            continue;
          }
          if (order == 3) {
            cone(jerk, constant(keep_ * jerk), times(ie, keep_ * jerk), x, Eigen::Vector3d::Zero());
            continue;
          }
          if (std::isfinite(limits.max_acceleration)) {
            const double am = keep_ * limits.max_acceleration;
            cone(limits.max_acceleration, constant(am), times(ig, am), x, Eigen::Vector3d::Zero());
          }
          // Gravity: the offset g e_z, or gamma g with a Scale.
          std::vector<std::pair<int, double>> z_with_gravity = x[2];
          if (scale != nullptr) z_with_gravity.emplace_back(ig, grav);
          const double gravity_offset = scale != nullptr ? 0.0 : grav;
          if (std::isfinite(limits.max_thrust)) {
            const double fm = keep_ * limits.max_thrust;
            cone(limits.max_thrust, constant(fm), times(ig, fm), {x[0], x[1], z_with_gravity},
                 Eigen::Vector3d(0, 0, gravity_offset));
          }
          if (limits.min_thrust > 0.0) {
            if (scale != nullptr) {
              std::vector<std::pair<int, double>> terms = x[2];
              terms.emplace_back(ig, grav - limits.min_thrust / keep_);
              inequality(terms, 0.0, kInf);
            } else {
              inequality(x[2], limits.min_thrust / keep_ - grav, kInf);
            }
          }
          if (std::isfinite(limits.max_tilt)) {
            if (limits.max_tilt < M_PI / 2) {
              const double t = keep_ * std::tan(limits.max_tilt);
              std::vector<std::pair<int, double>> tz = z_with_gravity;
              for (auto& term : tz) term.second *= t;
              cone(grav, t * gravity_offset, tz, {x[0], x[1]}, Eigen::Vector2d::Zero());
            } else {
              inequality(z_with_gravity, -gravity_offset, kInf);
            }
          }
        }
      }
    }
    if (scale != nullptr) {
      // gamma <= 2 a0 alpha - a0^2, eta <= 3 a0^2 alpha - 2 a0^3 (tangents below alpha^2 and
      // alpha^3), alpha in [a0 / 16, max_scale].
      const double a0 = scale->guess;
      const bool has_gamma = std::isfinite(limits.max_acceleration) || std::isfinite(limits.max_thrust) ||
                             limits.min_thrust > 0.0 || std::isfinite(limits.max_tilt);
      if (has_gamma) {
        inequality({{ig, 1.0}, {ia, -2 * a0}}, -kInf, -a0 * a0);
      } else {
        inequality({{ig, 1.0}}, 0.0, 0.0);
      }
      if (std::isfinite(jerk)) {
        inequality({{ie, 1.0}, {ia, -3 * a0 * a0}}, -kInf, -2 * a0 * a0 * a0);
      } else {
        inequality({{ie, 1.0}}, 0.0, 0.0);
      }
      inequality({{ia, 1.0}}, a0 / 16, std::max(scale->max_scale, a0));
    }
    optimization::QpProblem qp;
    qp.P.resize(n, n);
    qp.P.setFromTriplets(p.begin(), p.end());
    qp.q = Eigen::VectorXd::Zero(n);
    if (scale != nullptr) {
      // alpha weighed so that the regularizer at the hint is 1e-4 of it.
      qp.q(ia) = (hint_cost > 0.0 ? 1e4 * hint_cost : 1.0) / scale->guess;
    }
    qp.A.resize(static_cast<int>(b.size()), n);
    qp.A.setFromTriplets(a.begin(), a.end());
    qp.b = Eigen::Map<const Eigen::VectorXd>(b.data(), static_cast<int>(b.size()));
    qp.G.resize(static_cast<int>(lo.size()), n);
    qp.G.setFromTriplets(g.begin(), g.end());
    qp.l = Eigen::Map<const Eigen::VectorXd>(lo.data(), static_cast<int>(lo.size()));
    qp.u = Eigen::Map<const Eigen::VectorXd>(hi.data(), static_cast<int>(hi.size()));
    qp.cones = std::move(cones);
    optimization::QpOptions qo;
    if (!robust) {
      // A trial the interior point has not settled in 20 iterations is near the boundary of
      // the feasible durations; the search treats it as infeasible (the extreme barrier).
      // The common scale's linear objective takes the interior point longer (20 iterations
      // stopped it short of the optimum on walls; 30 to 60 gave the same answers).
      qo.max_iterations = scale != nullptr ? 40 : 20;
    }
    auto failed = [](QpStatus s) {
      return s != QpStatus::kOptimal && s != QpStatus::kOptimalInaccurate && s != QpStatus::kPrimalInfeasible;
    };
    optimization::QpResult r;
    const bool dense = n - static_cast<int>(b.size()) <= dense_max_free_;
    if (dense) {
      // The dense interior point on the free variables (dense_cone_qp.h): a short chain has 15
      // to 50 of them and hundreds of rows, where the sparse KKT solver factorizes a matrix of
      // the rows' order at every iteration.
      DenseConeQpOptions dq;
      dq.max_iterations = qo.max_iterations;
      r = SolveDenseConeQp(qp, dq);
    }
    if (!dense || (robust && failed(r.status))) r = optimization::SolveQp(qp, qo);
    if (robust && failed(r.status)) {
      // As the assignment's SolveRobustly: shorter steps and more refinement.
      optimization::QpOptions careful;
      careful.step_fraction = 0.9;
      careful.refinement_steps = 10;
      careful.refinement_tolerance = 1e-14;
      careful.max_iterations = 300;
      r = optimization::SolveQp(qp, careful);
    }
    Solution out;
    out.status = r.status;
    if (r.status != QpStatus::kOptimal && r.status != QpStatus::kOptimalInaccurate) return out;
    out.durations = T;
    if (scale != nullptr) {
      out.scale = r.x(ia);
      if (!(out.scale > 0.0) || !std::isfinite(out.scale)) return out;
      for (double& t : out.durations) t *= out.scale;
    }
    out.control_points.resize(static_cast<size_t>(N));
    out.piece_snap.resize(static_cast<size_t>(N));
    for (int j = 0; j < N; ++j) {
      Eigen::MatrixXd local(d + 1, 3);
      for (int dim = 0; dim < 3; ++dim) local.col(dim) = r.x.segment(var(j, dim, 0), d + 1);
      out.control_points[j] = basis.piece_map(j) * local;
      out.piece_snap[j] = std::pow(out.durations[j], 1 - 2 * k) * (F * out.control_points[j]).squaredNorm();
      out.snap += out.piece_snap[j];
    }
    // Accepted only if the control points themselves hold (in floating point): within the
    // limits as given (the program had them tightened by limit_margin); Solve() checks the faces.
    out.utilization = Utilization(out.control_points, out.durations, limits);
    for (double u : out.utilization) {
      if (u > 1.0) return out;
    }
    out.feasible = true;
    return out;
  }

  /** Solution::utilization of a chain, each limit apart (index: BindingLimit's kSpeed..kJerk,
  minus 2) or all together (`which` -1). */
  std::vector<double> Utilization(const std::vector<Eigen::MatrixXd>& control_points, const std::vector<double>& T,
                                  const DynamicLimits& limits, int which = -1) const {
    const double grav = limits.gravity;
    std::vector<double> out(control_points.size(), 0.0);
    auto factor = [](double u_max) { return u_max > 0.0 ? 1.0 / std::sqrt(u_max) : kInf; };
    for (size_t j = 0; j < control_points.size(); ++j) {
      double worst = 0.0;
      const Eigen::MatrixXd V = derivative_[0] * control_points[j].leftCols(3) / T[j];
      if ((which < 0 || which == 0) && std::isfinite(limits.max_speed)) {
        worst = std::max(worst, V.rowwise().norm().maxCoeff() / limits.max_speed);
      }
      const Eigen::MatrixXd A = derivative_[1] * control_points[j].leftCols(3) / (T[j] * T[j]);
      for (Eigen::Index i = 0; i < A.rows(); ++i) {
        const Eigen::Vector3d acc = A.row(i).transpose();
        const double a2 = acc.squaredNorm();
        if ((which < 0 || which == 1) && std::isfinite(limits.max_acceleration)) {
          worst = std::max(worst, std::sqrt(std::sqrt(a2) / limits.max_acceleration));
        }
        if ((which < 0 || which == 2) && std::isfinite(limits.max_thrust) && a2 > 0.0) {
          // |u A + g e_z| <= f_max for u in [0, u_max] (u = 1/k^2).
          const double fm = limits.max_thrust;
          const double u_max =
              (-grav * acc.z() + std::sqrt(grav * grav * acc.z() * acc.z() + a2 * (fm * fm - grav * grav))) / a2;
          worst = std::max(worst, factor(u_max));
        }
        if ((which < 0 || which == 3) && limits.min_thrust > 0.0 && acc.z() < 0.0) {
          worst = std::max(worst, factor((grav - limits.min_thrust) / -acc.z()));
        }
        if ((which < 0 || which == 4) && std::isfinite(limits.max_tilt)) {
          if (limits.max_tilt < M_PI / 2) {
            const double t = std::tan(limits.max_tilt);
            const double den = acc.head<2>().norm() - t * acc.z();
            if (den > 0.0) worst = std::max(worst, factor(t * grav / den));
          } else if (acc.z() < 0.0) {
            worst = std::max(worst, factor(grav / -acc.z()));
          }
        }
      }
      const double jerk = JerkLimit(limits);
      if ((which < 0 || which == 5) && std::isfinite(jerk)) {
        const Eigen::MatrixXd J = derivative_[2] * control_points[j].leftCols(3) / (T[j] * T[j] * T[j]);
        worst = std::max(worst, std::cbrt(J.rowwise().norm().maxCoeff() / jerk));
      }
      out[j] = worst;
    }
    return out;
  }

  /** The jerk bound the program imposes: max_jerk, and max_body_rate times the thrust floor
  times cos(tilt) (for a chain without yaw |omega| <= (|j| / |f|) / cos(tilt), |f| >= min_thrust;
  dynamic_limits.h), the tilt bounded by max_tilt, or by asin(max_acceleration / g) below g.
  Without either the program takes cos(pi / 4), a choice, not a bound: the chain's proof
  (ProveDynamicLimits) decides, and a chain it refuses is not returned as allocated. */
  static double JerkLimit(const DynamicLimits& limits) {
    double jerk = limits.max_jerk;
    if (std::isfinite(limits.max_body_rate)) {
      double tilt = M_PI / 4;
      if (std::isfinite(limits.max_tilt)) {
        tilt = limits.max_tilt;
      } else if (limits.max_acceleration < limits.gravity) {
        tilt = std::asin(limits.max_acceleration / limits.gravity);
      }
      jerk = std::min(jerk, limits.max_body_rate * limits.min_thrust * std::cos(tilt));
    }
    return jerk;
  }

 private:
  ChainSpec spec_;
  const std::vector<geometry::HPolytope>& regions_;
  double margin_;
  double keep_;
  double hint_slack_;
  bool physical_cost_;
  int dense_max_free_;
  /** Control points of the first, second and third derivatives (of the sub-intervals) of a piece on
  s in [0, 1], as maps of its Bernstein control points. */
  Eigen::MatrixXd derivative_[3];
};

/** The descent stops once the trust radius on the pieces' shortening falls below this (log T). */
constexpr double kMinTrust = 0.05;

/** Metres: the first round of a trial holds the faces this close to the best chain so far. */
constexpr double kHintSlack = 0.05;

double Sum(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s;
}

/** TimeAllocationMethod::kBernsteinDescent (the file comment); the options are validated. */
TimeAllocationResult AllocateTimeByBernsteinDescent(const ChainSpec& spec,
                                                    const std::vector<geometry::HPolytope>& regions,
                                                    const TimeAllocationOptions& options) {
  using Solution = BernsteinChainProgram::Solution;
  ChainSpec unit = spec;
  unit.durations.clear();
  const int N = spec.num_pieces;
  const int k = spec.cost_derivative;
  const double w = options.time_weight;
  const DynamicLimits& lim = options.limits;
  const BernsteinChainProgram program(unit, regions, options.polish.margin, options.polish.limit_margin,
                                      options.limit_subdivisions, kHintSlack, options.time_weight > 0.0,
                                      options.dense_solver_max_variables);
  TimeAllocationResult result;
  // Each trial starts from the best chain so far (the caller's hint at first).
  std::vector<Eigen::MatrixXd> hint = options.polish.hint;
  for (const Eigen::MatrixXd& h : hint) {
    if (h.cols() < 3) hint.clear();
  }
  if (static_cast<int>(hint.size()) != N) hint.clear();
  bool robust = true;
  auto solve = [&](const std::vector<double>& T, const DynamicLimits& limits) {
    ++result.convex_solves;
    int rounds = 0;
    auto r = program.Solve(T, limits, hint, robust, &rounds);
    result.convex_rounds += rounds;
    return r;
  };
  auto budget_left = [&]() { return result.convex_solves < options.max_convex_solves; };
  auto objective = [&](const std::vector<double>& T, const Solution& s) { return Sum(T) + w * s.snap; };

  const bool any_limit = std::isfinite(lim.max_speed) || std::isfinite(lim.max_acceleration) ||
                         std::isfinite(lim.max_thrust) || lim.min_thrust > 0.0 || std::isfinite(lim.max_tilt) ||
                         std::isfinite(BernsteinChainProgram::JerkLimit(lim));
  // Time-optimal: every trial is the fastest common scale of its duration ratios, the chain's
  // shape a decision (BernsteinChainProgram::Scale), so a trial is never infeasible for its
  // limits and its chain is shaped for speed, not for snap.
  const bool scale_trials = w == 0.0 && options.trial_chains != TrialChains::kLeastSnap && any_limit &&
                            lim.min_thrust <= lim.gravity * (1.0 - options.polish.limit_margin);

  // 1. The unit-time chain without limits; its shape gives T0 (taking the caller's hint, the
  // polished chain, for it instead was tried: other starts, slower on poles11 and the maze).
  Solution free_chain;
  auto solve_free_chain = [&]() {
    free_chain = solve(std::vector<double>(static_cast<size_t>(N), 1.0), DynamicLimits{});
    return free_chain.feasible;
  };
  auto by_sos_polishes = [&]() {
    // Bernstein containment is stricter than the SOS polish's: the search by polishes may
    // still find durations.
    TimeAllocationResult sos = AllocateTimeBySosSearch(spec, regions, options);
    sos.convex_solves = result.convex_solves;
    sos.message = "no chain with its control points in the regions (" + ToString(free_chain.status) +
                  "); by SOS polishes: " + sos.message;
    return sos;
  };
  if (!solve_free_chain()) return by_sos_polishes();
  hint = free_chain.control_points;
  std::vector<double> T0 = LimitShapedDurations(free_chain.control_points, lim);
  auto scale_solve = [&](const std::vector<double>& ratios) {
    ++result.convex_solves;
    int rounds = 0;
    BernsteinChainProgram::Scale sc;
    sc.max_scale = options.max_total_duration / Sum(ratios);
    Solution r = program.Solve(ratios, lim, hint, robust, &rounds, &sc);
    result.convex_rounds += rounds;
    return r;
  };
  Solution current;
  std::vector<double> T;
  double J = kInf;
  bool started_by_scale = false;
  const bool scale_from_start = scale_trials && options.trial_chains == TrialChains::kCommonScale;
  if (scale_from_start) {
    // 2'. The fastest common scale of the ratios T0, the shape a decision: the start, when it
    // is within max_total_duration (else the closed form below names the binding limit).
    Solution s = scale_solve(T0);
    if (s.feasible) {
      T = s.durations;
      J = Sum(T);
      current = std::move(s);
      hint = current.control_points;
      robust = false;
      result.fastest_scaled_durations = T;
      result.scaled_durations = T;
      result.scaled_cost = J;
      started_by_scale = true;
    }
  }
  if (!started_by_scale) {
  // 2. The shape of T0 without limits (equal durations if it does not fit: those are the unit
  // chain's, which does), slowed uniformly to the limits in closed form.
  Solution shape = solve(T0, DynamicLimits{});
  if (!shape.feasible) {
    std::fill(T0.begin(), T0.end(), Sum(T0) / N);
    shape = solve(T0, DynamicLimits{});
  }
  if (!shape.feasible) {
    result.status = SolveStatus::kNumericalError;
    result.message = "the chain of equal durations failed (" + ToString(shape.status) + ")";
    return result;
  }
  double sum0 = Sum(T0);
  std::vector<double> u0 = program.Utilization(shape.control_points, T0, lim);
  double alpha_limits = *std::max_element(u0.begin(), u0.end());
  {
    // The unit chain is the shape of equal durations: start from it when its scale is faster.
    const std::vector<double> ones(static_cast<size_t>(N), 1.0);
    const std::vector<double> u1 = program.Utilization(free_chain.control_points, ones, lim);
    const double alpha_equal = *std::max_element(u1.begin(), u1.end());
    if (N * alpha_equal < sum0 * alpha_limits) {
      T0 = ones;
      shape = free_chain;
      sum0 = N;
      u0 = u1;
      alpha_limits = alpha_equal;
    }
  }
  hint = shape.control_points;
  auto scaled = [&](double alpha) {
    std::vector<double> T = T0;
    for (double& t : T) t *= alpha;
    return T;
  };
  result.fastest_scaled_durations = scaled(alpha_limits);
  double alpha = alpha_limits;
  if (w > 0.0 && shape.snap > 0.0) {
    // The snap of the uniformly scaled shape goes as alpha^(1-2k).
    alpha = std::max(alpha, std::pow((2 * k - 1) * w * shape.snap / sum0, 1.0 / (2 * k)));
  }
  const double alpha_max = options.max_total_duration / sum0;
  // The scaled shape is feasible for the program up to its tightening by limit_margin.
  alpha = std::min(alpha * (1.0 + 4 * options.polish.limit_margin) + 1e-12, alpha_max);
  current = solve(scaled(alpha), lim);
  for (int i = 0; i < 3 && !current.feasible && alpha < alpha_max; ++i) {
    alpha = std::min(alpha * 1.05, alpha_max);
    current = solve(scaled(alpha), lim);
  }
  if (!current.feasible) {
    result.status = SolveStatus::kInfeasible;
    // Which limits the shape slowed to max_total_duration still breaks, each apart.
    std::string named;
    int count = 0;
    result.binding_limit = BindingLimit::kSeveral;
    const BindingLimit kinds[] = {BindingLimit::kSpeed, BindingLimit::kAcceleration, BindingLimit::kMaxThrust,
                                  BindingLimit::kMinThrust, BindingLimit::kTilt, BindingLimit::kJerk};
    for (int which = 0; which < 6; ++which) {
      const std::vector<double> u = program.Utilization(shape.control_points, T0, lim, which);
      if (*std::max_element(u.begin(), u.end()) > alpha_max) {
        named += (named.empty() ? "" : ", ") + ToString(kinds[which]);
        if (++count == 1) result.binding_limit = kinds[which];
      }
    }
    if (count != 1) result.binding_limit = BindingLimit::kSeveral;
    result.message = "infeasible within max_total_duration " + std::to_string(options.max_total_duration) +
                     " s: slowed to it, the chain still breaks " + (named.empty() ? "the limits" : named) +
                     (count == 1 ? "; relaxing " + named + " alone helps" : "");
    return result;
  }
  T = scaled(alpha);
  J = objective(T, current);
  hint = current.control_points;
  robust = false;
  result.scaled_durations = T;
  result.scaled_cost = J;
  }

  // 3. Descent in log T: each piece towards the duration its own limits allow (and, with a
  // time weight, the duration that balances its time against its snap), a common step halved
  // until the trial is feasible and J decreases.
  constexpr double kMaxLogStep = 0.7;
  bool converged = false;
  double cap = kMaxLogStep;  // the trust radius on the shortening of any one piece, in log T
  // Each piece shortened by its utilization (the pieces the common scale left below their
  // limits), within the trust radius, then the trial's fastest common scale; `first`: the first
  // trial re-shapes the current ratios. `follow_up` (after the least-snap descent): stop at the
  // first trial that is not shorter instead of halving the radius (on forest, poles11 and
  // strings the trials after the re-shape never were; walls gains from a run of steps).
  auto scale_descent = [&](bool first, bool follow_up) {
    while (budget_left()) {
      std::vector<double> trial = T;
      double largest_step = 0.0;
      if (!first) {
        for (int j = 0; j < N; ++j) {
          const double u = current.utilization[j];
          const double dj = std::clamp(u > 0.0 ? std::log(u) : -kMaxLogStep, -cap, 0.0);
          trial[j] *= std::exp(dj);
          largest_step = std::max(largest_step, -dj);
        }
        if (largest_step < options.descent_tolerance) {
          converged = true;
          break;
        }
      }
      Solution s = scale_solve(trial);
      const double Jt = s.feasible ? Sum(s.durations) : kInf;
      if (Jt < J) {
        const bool small = J - Jt < options.descent_tolerance * J;
        T = s.durations;
        J = Jt;
        current = std::move(s);
        hint = current.control_points;
        ++result.descent_steps;
        cap = std::min(kMaxLogStep, 2 * cap);
        if (small && !first) converged = true;
      } else if (!first) {
        cap = std::min(cap, largest_step) / 2;
        if (cap < kMinTrust || follow_up) converged = true;
      }
      first = false;
      if (converged) break;
    }
  };
  // The least-snap trials at fixed durations.
  auto snap_descent = [&]() {
  while (!converged && budget_left()) {
    std::vector<double> direction(static_cast<size_t>(N));
    double largest_step = 0.0;
    for (int j = 0; j < N; ++j) {
      const double u = current.utilization[j];
      double dj = u > 0.0 ? std::log(u) : -kMaxLogStep;
      if (w > 0.0) {
        const double free_step =
            current.piece_snap[j] > 0.0
                ? std::log((2 * k - 1) * w * current.piece_snap[j] / T[j]) / (2 * k)
                : -kMaxLogStep;
        dj = std::max(dj, free_step);
      }
      direction[j] = std::clamp(dj, -cap, kMaxLogStep);
      largest_step = std::max(largest_step, std::abs(direction[j]));
    }
    if (largest_step < options.descent_tolerance) {
      converged = true;
      break;
    }
    std::vector<double> trial = T;
    for (int j = 0; j < N; ++j) trial[j] *= std::exp(direction[j]);
    bool moved = false;
    if (Sum(trial) <= options.max_total_duration) {
      Solution s = solve(trial, lim);
      const double Jt = s.feasible ? objective(trial, s) : kInf;
      if (Jt < J) {
        const bool small = J - Jt < options.descent_tolerance * J;
        T = std::move(trial);
        J = Jt;
        current = std::move(s);
        hint = current.control_points;
        moved = true;
        ++result.descent_steps;
        cap = std::min(kMaxLogStep, 2 * cap);
        if (small) converged = true;
      }
    }
    if (!moved) {
      // The pieces that ask for the most are held to half of it; the others still move fully.
      cap = std::min(cap, largest_step) / 2;
      if (cap < kMinTrust) converged = true;
    }
    if (converged) break;
  }
  };
  if (scale_from_start) {
    scale_descent(!started_by_scale, false);
  } else {
    snap_descent();
    if (scale_trials) {
      converged = false;
      cap = kMaxLogStep;
      scale_descent(true, true);
    }
  }
  result.converged = converged;
  result.status = SolveStatus::kFeasible;
  result.durations = T;
  result.control_points = current.control_points;
  result.cost = J;
  result.snap = current.snap;
  result.message = std::string(converged ? "converged" : "budget of convex solves spent") + " after " +
                   std::to_string(result.descent_steps) + " descent steps (" +
                   std::to_string(result.convex_solves) + " second-order cone programs)";
  return result;
}

}  // namespace

TimeAllocationResult AllocateTime(const ChainSpec& spec, const std::vector<geometry::HPolytope>& regions,
                                  const TimeAllocationOptions& options) {
  ValidateTimeAllocation(spec, options);
  if (static_cast<int>(regions.size()) != spec.num_pieces) {
    throw std::invalid_argument("AllocateTime: regions has " + std::to_string(regions.size()) +
                                " entries; expected spec.num_pieces = " + std::to_string(spec.num_pieces));
  }
  if (options.split_pieces) {
    // Every piece in two halves at s = 1/2: breakpoint k becomes 2k, each half in its piece's
    // region, the hint split by de Casteljau (the same path, C-infinity at the new breakpoints).
    ChainSpec split = spec;
    split.num_pieces = 2 * spec.num_pieces;
    split.durations.clear();
    for (BreakpointConstraint& c : split.constraints) c.breakpoint *= 2;
    std::vector<geometry::HPolytope> halves_regions;
    for (const geometry::HPolytope& r : regions) {
      halves_regions.push_back(r);
      halves_regions.push_back(r);
    }
    TimeAllocationOptions o = options;
    o.split_pieces = false;
    if (static_cast<int>(options.polish.hint.size()) == spec.num_pieces) {
      o.polish.hint.clear();
      for (const Eigen::MatrixXd& h : options.polish.hint) {
        const trajectory::BernsteinSplit halves = trajectory::SplitBernstein(h, 0.5);
        o.polish.hint.push_back(halves.left);
        o.polish.hint.push_back(halves.right);
      }
    } else {
      o.polish.hint.clear();
    }
    TimeAllocationResult r = AllocateTime(split, halves_regions, o);
    r.piece_of.clear();
    for (int j = 0; j < spec.num_pieces; ++j) r.piece_of.insert(r.piece_of.end(), {j, j});
    return r;
  }
  if (options.degree_elevation > 0) {
    // Every piece of degree d + e, the continuity and the cost kept: the hint elevated exactly.
    ChainSpec high = spec;
    high.degree = spec.degree + options.degree_elevation;
    high.durations.clear();
    TimeAllocationOptions o = options;
    o.degree_elevation = 0;
    o.polish.hint.clear();
    if (static_cast<int>(options.polish.hint.size()) == spec.num_pieces) {
      for (const Eigen::MatrixXd& h : options.polish.hint) {
        o.polish.hint.push_back(trajectory::ElevateBernstein(h, high.degree));
      }
    }
    return AllocateTime(high, regions, o);
  }
  if (options.method == TimeAllocationMethod::kSosCompassSearch) {
    return AllocateTimeBySosSearch(spec, regions, options);
  }
  return AllocateTimeByBernsteinDescent(spec, regions, options);
}

ChainSpec ChainSpecOfTrajectory(const trajectory::PiecewisePolynomial& trajectory,
                                const std::vector<Eigen::Vector3d>& waypoints, double tolerance) {
  if (trajectory.empty() || trajectory.dim() < 3) {
    throw std::invalid_argument("ChainSpecOfTrajectory: expected a trajectory with at least one piece and 3 outputs");
  }
  ChainSpec spec;
  spec.num_pieces = trajectory.num_pieces();
  spec.degree = trajectory.degree();
  // The continuity the trajectory has: the planner's chains are C^(d-1), a chain allocated with
  // a raised degree keeps the quintic's C^4.
  // A jump counts beyond 1e-6 of the larger of the derivative's size and L / T^order (L the
  // largest coordinate of a control point, T the shortest piece): the rounding of a derivative
  // that is zero on both sides grows as T^-order.
  spec.continuity_order = spec.degree - 1;
  double extent = 0.0;
  double shortest = kInf;
  for (int k = 0; k < spec.num_pieces; ++k) {
    extent = std::max(extent, trajectory.control_points(k).leftCols(3).cwiseAbs().maxCoeff());
    shortest = std::min(shortest, trajectory.durations()[static_cast<size_t>(k)]);
  }
  for (int order = 1; order <= spec.degree - 1; ++order) {
    double scale = 0.0;
    double jump = 0.0;
    for (int k = 1; k < spec.num_pieces; ++k) {
      const Eigen::Vector3d left = trajectory.EvaluatePiece(k - 1, 1.0, order).head<3>();
      const Eigen::Vector3d right = trajectory.EvaluatePiece(k, 0.0, order).head<3>();
      scale = std::max({scale, left.norm(), right.norm()});
      jump = std::max(jump, (left - right).norm());
    }
    if (jump > 1e-6 * std::max(scale, std::max(extent, 1e-3) / std::pow(shortest, order))) {
      spec.continuity_order = order - 1;
      break;
    }
  }
  spec.cost_derivative = std::min(spec.degree, 4);
  auto breakpoint = [&](int k) -> Eigen::Vector3d {
    return k < spec.num_pieces ? Eigen::Vector3d(trajectory.control_points(k).row(0).head<3>().transpose())
                               : Eigen::Vector3d(trajectory.control_points(k - 1).bottomRows(1).leftCols(3).transpose());
  };
  BreakpointConstraint start;
  start.breakpoint = 0;
  start.position = breakpoint(0);
  spec.constraints.push_back(start);
  int last = 0;
  for (size_t i = 0; i < waypoints.size(); ++i) {
    int found = -1;
    for (int k = last + 1; k < spec.num_pieces && found < 0; ++k) {
      if ((breakpoint(k) - waypoints[i]).norm() <= tolerance) found = k;
    }
    if (found < 0) {
      throw std::invalid_argument("ChainSpecOfTrajectory: waypoint " + std::to_string(i + 1) + " (" +
                                  Number(waypoints[i].x()) + ", " + Number(waypoints[i].y()) + ", " +
                                  Number(waypoints[i].z()) + ") is at no breakpoint of the trajectory after breakpoint " +
                                  std::to_string(last));
    }
    BreakpointConstraint w;
    w.breakpoint = found;
    w.position = waypoints[i];
    spec.constraints.push_back(w);
    last = found;
  }
  BreakpointConstraint goal;
  goal.breakpoint = spec.num_pieces;
  goal.position = breakpoint(spec.num_pieces);
  spec.constraints.push_back(goal);
  return spec;
}

DynamicLimits ScaledLimits(const DynamicLimits& top, double s) {
  ValidateDynamicLimits(top);
  if (!(s > 0.0 && s <= 1.0)) {
    throw std::invalid_argument("ScaledLimits: the scale must be in (0, 1], got " + Number(s));
  }
  DynamicLimits l = top;
  l.max_speed = s * top.max_speed;
  l.max_acceleration = s * s * top.max_acceleration;
  l.max_thrust = top.gravity + s * s * (top.max_thrust - top.gravity);
  l.min_thrust = top.gravity - s * s * (top.gravity - top.min_thrust);
  l.max_jerk = s * s * s * top.max_jerk;
  l.max_body_rate = s * top.max_body_rate;
  return l;
}

FixedAssignmentRetime RetimeFixedAssignment(const trajectory::PiecewisePolynomial& plan, const ChainSpec& spec,
                                            const std::vector<int>& piece_regions,
                                            const std::vector<geometry::HPolytope>& regions,
                                            const std::vector<environment::Obstacle>& inflated_obstacles,
                                            const Eigen::AlignedBox3d& bounds, const DynamicLimits& limits,
                                            const CertificateOptions& certificate, TimeAllocationOptions options) {
  if (static_cast<int>(piece_regions.size()) != plan.num_pieces() || spec.num_pieces != plan.num_pieces()) {
    throw std::invalid_argument("RetimeFixedAssignment: piece_regions and spec must have one entry per piece (" +
                                std::to_string(plan.num_pieces()) + ")");
  }
  std::vector<geometry::HPolytope> piece_polytopes;
  for (int r : piece_regions) {
    if (r < 0 || r >= static_cast<int>(regions.size())) {
      throw std::invalid_argument("RetimeFixedAssignment: piece region " + std::to_string(r) + " out of range");
    }
    piece_polytopes.push_back(regions[static_cast<size_t>(r)]);
  }
  FixedAssignmentRetime out;
  UniformRetime uniform = FastestUniformRetime(plan, limits);
  out.uniform_duration = uniform.trajectory.total_duration();
  options.limits = limits;
  options.polish.hint = plan.all_control_points();
  std::optional<UniformRetime> allocated;
  const TimeAllocationResult a = AllocateTime(spec, piece_polytopes, options);
  out.message = a.message;
  if (a.status == SolveStatus::kFeasible && !a.control_points.empty()) {
    UniformRetime r = FastestUniformRetime(trajectory::PiecewisePolynomial(a.durations, a.control_points), limits);
    if (r.trajectory.total_duration() < out.uniform_duration) {
      allocated = std::move(r);
    } else {
      out.message = "allocation not faster than the uniform timing (" + Number(r.trajectory.total_duration()) +
                    " s against " + Number(out.uniform_duration) + " s)";
    }
  } else {
    out.message = "allocation " + ToString(a.status) + " (" + ToString(a.binding_limit) + "): " + a.message;
  }
  if (allocated) {
    CertificateReport c = CertifyTrajectory(allocated->trajectory, piece_regions, regions, inflated_obstacles, bounds,
                                            certificate);
    if (c.certified && allocated->report.within) {
      out.ok = true;
      out.allocated = true;
      out.trajectory = std::move(allocated->trajectory);
      out.proof = std::move(allocated->report);
      out.binding = std::move(allocated->binding);
      out.certificate = std::move(c);
      return out;
    }
    out.message = "the allocated chain failed its certificate (" + c.summary + ")";
  }
  out.certificate = CertifyTrajectory(uniform.trajectory, piece_regions, regions, inflated_obstacles, bounds, certificate);
  out.ok = out.certificate.certified && uniform.report.within;
  out.trajectory = std::move(uniform.trajectory);
  out.proof = std::move(uniform.report);
  out.binding = std::move(uniform.binding);
  return out;
}

}  // namespace clutterfly::planning
