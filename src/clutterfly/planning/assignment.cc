#include "clutterfly/planning/assignment.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <thread>
#include <tuple>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCore>

#include "clutterfly/geometry/lp.h"
#include "clutterfly/trajectory/bernstein.h"

namespace clutterfly::planning {

using optimization::BinaryFixings;
using optimization::BranchAndBoundResult;
using optimization::QpProblem;
using optimization::QpResult;
using optimization::QpStatus;
using optimization::Relaxation;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/** A control point may leave its region, shrunk by the margin, by this much (metres) and still
count as inside when a relaxation's aggregate chain is read as a solution (the QP's feasibility
tolerance; the chain is solved again on its own before it is returned). */
constexpr double kContainTolerance = 1e-9;

/** A linear term. */
struct Term {
  int var;
  double coef;
};

/** Accumulates a sparse QP row by row. */
class QpBuilder {
 public:
  int Add(int count) {
    const int first = n_;
    n_ += count;
    return first;
  }
  int n() const { return n_; }
  void Equality(const std::vector<Term>& terms, double rhs) {
    const int row = static_cast<int>(b_.size());
    for (const Term& t : terms) a_.emplace_back(row, t.var, t.coef);
    b_.push_back(rhs);
  }
  void Inequality(const std::vector<Term>& terms, double lo, double hi) {
    const int row = static_cast<int>(l_.size());
    for (const Term& t : terms) g_.emplace_back(row, t.var, t.coef);
    l_.push_back(lo);
    u_.push_back(hi);
  }
  /** Adds value to the linear cost of variable i. */
  void Linear(int i, double value) { q_.emplace_back(i, value); }
  /** Adds the cone constraint (rows[0] x, rows[1] x, ...) in {(t, v) : t >= ||v||}. */
  void Cone(const std::vector<std::vector<Term>>& rows) { cones_.push_back(rows); }
  /** Adds value to P(i, j) and P(j, i) (once on the diagonal). */
  void Hessian(int i, int j, double value) {
    p_.emplace_back(i, j, value);
    if (i != j) p_.emplace_back(j, i, value);
  }
  QpProblem Build() const {
    QpProblem qp;
    qp.P.resize(n_, n_);
    qp.P.setFromTriplets(p_.begin(), p_.end());
    qp.q = Eigen::VectorXd::Zero(n_);
    for (const auto& [i, v] : q_) qp.q[i] += v;
    for (const auto& rows : cones_) {
      optimization::SecondOrderCone c;
      std::vector<Eigen::Triplet<double>> t;
      for (size_t r = 0; r < rows.size(); ++r)
        for (const Term& term : rows[r]) t.emplace_back(static_cast<int>(r), term.var, term.coef);
      c.C.resize(static_cast<int>(rows.size()), n_);
      c.C.setFromTriplets(t.begin(), t.end());
      c.d = Eigen::VectorXd::Zero(static_cast<int>(rows.size()));
      qp.cones.push_back(std::move(c));
    }
    qp.A.resize(static_cast<int>(b_.size()), n_);
    qp.A.setFromTriplets(a_.begin(), a_.end());
    qp.b = Eigen::Map<const Eigen::VectorXd>(b_.data(), static_cast<int>(b_.size()));
    qp.G.resize(static_cast<int>(l_.size()), n_);
    qp.G.setFromTriplets(g_.begin(), g_.end());
    qp.l = Eigen::Map<const Eigen::VectorXd>(l_.data(), static_cast<int>(l_.size()));
    qp.u = Eigen::Map<const Eigen::VectorXd>(u_.data(), static_cast<int>(u_.size()));
    return qp;
  }

 private:
  int n_{0};
  std::vector<Eigen::Triplet<double>> a_, g_, p_;
  std::vector<double> b_, l_, u_;
  std::vector<std::pair<int, double>> q_;
  std::vector<std::vector<std::vector<Term>>> cones_;
};

/** Semantic key of a variable, stable across nodes (for warm starts). */
enum class VarKind : uint64_t {
  kAggregate = 0,
  kCopy = 1,
  kWeight = 2,
  kFlow = 3,
  kJunction = 4,
  kEpigraph = 5
};
uint64_t Key(VarKind kind, int piece, int r, int r2, int local) {
  return (static_cast<uint64_t>(kind) << 60) | (static_cast<uint64_t>(piece) << 44) |
         (static_cast<uint64_t>(r + 1) << 28) | (static_cast<uint64_t>(r2 + 1) << 12) |
         static_cast<uint64_t>(local);
}

/** What SolveRobustly() spent: interior-point iterations and retries. */
struct SolveCounts {
  long qp_iterations{0};
  int warm_start_retries{0};
  int careful_retries{0};
};

/** SolveQp with up to three retries: from the default start if a warm start failed (a warm
start from the parent can steer the interior point badly), then with shorter steps and more
refinement if the solve failed numerically (seen on a 100-region field: "no progress" at
iteration 20; the careful solve took 21 iterations to the optimum and closed the 77 % gap the
failed node had left open), and if that failed too, once more with the static regularization
raised to 1e-6 (seen on a dense 1000-pole forest, 27 pieces, 1968 variables: the careful solve
stopped at iteration 19 with a dual residual of 2.5e5; the regularized one solves it, and
iterative refinement keeps the answer to the unregularized system's tolerances). The first
attempt stops at kFirstAttemptIterations (a 6 x 6 maze's root QP spent its full 100 iterations
there before the retries solved it) and runs with the static regularization raised to
kFirstAttemptRegularization: on mazes the unregularized and careful solves failed numerically at
most nodes and the regularized retry solved them, so starting regularized spares two failed
solves per node; the tolerances are still met on the unregularized system (refinement), and on
the 104 regression fields statuses are unchanged and costs agree to 1e-10 (bench/results/
routes.md). The retries then run as before. Adds the iterations and retries to `stats`. */
constexpr int kFirstAttemptIterations = 50;
constexpr double kFirstAttemptRegularization = 1e-7;

QpResult SolveRobustly(const QpProblem& qp, const optimization::QpOptions& options,
                       const optimization::QpWarmStart& warm, SolveCounts* stats,
                       double cutoff = std::numeric_limits<double>::infinity()) {
  // A solve still short of the tolerances after kFirstAttemptIterations has stalled far more
  // often than it converges later: go to the retries instead of spending the full limit.
  optimization::QpOptions first = options;
  first.max_iterations = std::min(options.max_iterations, kFirstAttemptIterations);
  first.regularization = std::max(options.regularization, kFirstAttemptRegularization);
  // One refinement step: the residual falls 20 to 50 times per step and never reaches the
  // tolerance in three, so two more steps cost solves without changing the iterates' path (on
  // the 104 regression fields: the same statuses and nodes, costs within 6e-9); the careful
  // retries keep the full count.
  first.refinement_steps = std::min(options.refinement_steps, 1);
  first.cutoff = cutoff;  // kCutoff: proven >= cutoff (qp.h), the node is pruned
  QpResult r = optimization::SolveQp(qp, first, warm);
  stats->qp_iterations += r.iterations;
  auto failed = [](const QpResult& x) {
    return x.status != QpStatus::kOptimal && x.status != QpStatus::kOptimalInaccurate &&
           x.status != QpStatus::kPrimalInfeasible && x.status != QpStatus::kDualInfeasible &&
           x.status != QpStatus::kCutoff;
  };
  if (failed(r) && warm.x.size() > 0) {
    r = optimization::SolveQp(qp, first);
    stats->qp_iterations += r.iterations;
    ++stats->warm_start_retries;
  }
  if (failed(r)) {
    optimization::QpOptions careful = options;
    careful.step_fraction = std::min(options.step_fraction, 0.9);
    careful.refinement_steps = std::max(options.refinement_steps, 10);
    careful.refinement_tolerance = std::min(options.refinement_tolerance, 1e-14);
    careful.max_iterations = 3 * options.max_iterations;
    r = optimization::SolveQp(qp, careful);
    stats->qp_iterations += r.iterations;
    ++stats->careful_retries;
    if (failed(r)) {
      careful.regularization = std::max(options.regularization, 1e-6);
      r = optimization::SolveQp(qp, careful);
      stats->qp_iterations += r.iterations;
      ++stats->careful_retries;
    }
  }
  return r;
}

/** A node's QP and where its variables are. */
struct NodeProgram {
  std::vector<std::vector<int>> cand;
  std::vector<int> agg;
  std::vector<std::vector<int>> copy;
  std::vector<std::vector<int>> weight;
  QpProblem qp;
  std::vector<uint64_t> keys;
};

/** What a solved node hands on: its candidate sets, its solution keyed for warm starts, the
aggregate control points. */
struct NodePayload {
  std::vector<std::vector<int>> cand;
  std::vector<std::pair<uint64_t, double>> solution;  // sorted by key
  std::vector<std::pair<uint64_t, double>> duals_unused;
  std::vector<Eigen::MatrixXd> control_points;
  double cost{0.0};
  /** control_points solve the fixed-assignment QP of the chain (a heuristic's incumbent). */
  bool fixed_solution{false};
  /** Per piece and candidate (as in `cand`): the mean control point of the copy's piece,
  X_{jr} / y_{jr}, where y_{jr} > 0 (NaN elsewhere, and for pieces with one candidate). */
  std::vector<std::vector<Eigen::Vector3d>> copy_centroids;
  /** Per piece: the least Violation() of its aggregate over its candidate regions (<= 0 when
  some candidate contains it). */
  std::vector<double> violation;
};

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/** Per region: max(1, the largest |coordinate| of its bounding box) for the regions named in
`used` (six LPs each), NaN for the others (the node QPs' x_bound, qp.h: every variable of a node
program without junction flows or epigraph variables is a control point in a weight times a
candidate region, or a weight in [0, 1]). */
std::vector<double> RegionCoordinateBounds(const std::vector<geometry::HPolytope>& regions,
                                           const std::vector<std::vector<int>>& used) {
  std::vector<double> out(regions.size(), kNaN);
  for (const std::vector<int>& c : used) {
    for (int r : c) {
      double& b = out[static_cast<size_t>(r)];
      if (!std::isnan(b)) continue;
      const Eigen::AlignedBox3d box = regions[static_cast<size_t>(r)].BoundingBox();
      b = std::max({1.0, box.min().cwiseAbs().maxCoeff(), box.max().cwiseAbs().maxCoeff()});
    }
  }
  return out;
}

class Formulation {
 public:
  Formulation(const Formulation&) = delete;  // region_bounds_ may point into the object
  Formulation& operator=(const Formulation&) = delete;
  /** `region_bounds` (optional, RegionCoordinateBounds()): per region, a bound on the
  coordinates of its points, NaN where unknown; without it the regions of p.candidates are
  bounded here (six LPs a region). */
  Formulation(const AssignmentProblem& p, const AssignmentOptions& o,
              const std::vector<double>* region_bounds = nullptr)
      : p_(p), o_(o) {
    if (!o.junction_flows && !o.perspective_cost) {
      if (region_bounds != nullptr) {
        region_bounds_ = region_bounds;
      } else {
        own_bounds_ = RegionCoordinateBounds(p.regions, p.candidates);
        region_bounds_ = &own_bounds_;
      }
    }
    const planning::ChainSpec& s = p.spec;
    N_ = s.num_pieces;
    d_ = s.degree;
    Q_ = trajectory::DerivativeCostMatrix(d_, s.cost_derivative);
    L_ = trajectory::DerivativeCostFactor(d_, s.cost_derivative);
    // The extents bound the junction copies only (six LPs a region: computed where used).
    if (o.junction_flows) {
      for (const geometry::HPolytope& R : p.regions) {
        const Eigen::AlignedBox3d box = R.BoundingBox();
        extent_.push_back(box.sizes());
      }
    }
    pair_index_.resize(N_);
    for (int j = 0; j < N_; ++j) {
      for (size_t k = 0; k < p.candidates[j].size(); ++k) {
        pair_index_[j].push_back(num_pairs_++);
        pair_piece_.push_back(j);
        pair_region_.push_back(p.candidates[j][k]);
      }
    }
  }

  int num_pairs() const { return num_pairs_; }
  int pair_piece(int pair) const { return pair_piece_[pair]; }
  int pair_region(int pair) const { return pair_region_[pair]; }
  int PairOf(int piece, int region) const {
    const auto& c = p_.candidates[piece];
    const auto it = std::lower_bound(c.begin(), c.end(), region);
    if (it == c.end() || *it != region) return -1;
    return pair_index_[piece][it - c.begin()];
  }

  /** Candidate sets after applying fixings and time-expanded propagation; empty if none. */
  std::vector<std::vector<int>> Propagate(const BinaryFixings& fix) const {
    std::vector<std::vector<int>> cand(N_);
    for (int j = 0; j < N_; ++j) {
      int forced = -1;
      for (size_t k = 0; k < p_.candidates[j].size(); ++k) {
        const signed char v = fix[pair_index_[j][k]];
        if (v == 1) {
          if (forced >= 0) return {};
          forced = p_.candidates[j][k];
        }
        if (v != 0) cand[j].push_back(p_.candidates[j][k]);
      }
      if (forced >= 0) cand[j] = {forced};
      if (cand[j].empty()) return {};
    }
    cand = PruneCandidates(p_.graph, std::move(cand));
    if (cand.empty() || cand[0].empty()) return {};
    return cand;
  }

  NodeProgram Build(std::vector<std::vector<int>> cand) const {
    NodeProgram np;
    np.cand = std::move(cand);
    const auto& cs = np.cand;
    const int nc = (d_ + 1) * 3;
    QpBuilder B;
    std::vector<uint64_t>& keys = np.keys;
    auto add = [&](int count, VarKind kind, int piece, int r, int r2) {
      const int first = B.Add(count);
      for (int k = 0; k < count; ++k) keys.push_back(Key(kind, piece, r, r2, k));
      return first;
    };
    np.agg.resize(N_);
    np.copy.resize(N_);
    np.weight.resize(N_);
    for (int j = 0; j < N_; ++j) np.agg[j] = add(nc, VarKind::kAggregate, j, -1, -1);
    for (int j = 0; j < N_; ++j) {
      if (cs[j].size() < 2) continue;
      for (int r : cs[j]) {
        np.copy[j].push_back(add(nc, VarKind::kCopy, j, r, -1));
        np.weight[j].push_back(add(1, VarKind::kWeight, j, r, -1));
      }
    }
    auto X = [&](int first, int i, int dim) { return first + i * 3 + dim; };
    std::vector<Term> t;
    // Cost: sum_j sum_dim c'Qc with P = 2Q so that 1/2 x'Px is the cost itself; with the
    // perspective option a piece with several candidate regions pays instead
    // sum_r t_{jr} with t_{jr} y_{jr} >= ||L X_{jr}||^2 (added below).
    for (int j = 0; j < N_; ++j) {
      if (o_.perspective_cost && cs[j].size() > 1) continue;
      for (int dim = 0; dim < 3; ++dim) {
        for (int a = 0; a <= d_; ++a) {
          for (int b = a; b <= d_; ++b) {
            if (Q_(a, b) != 0.0) {
              B.Hessian(X(np.agg[j], a, dim), X(np.agg[j], b, dim), 2.0 * Q_(a, b));
            }
          }
        }
      }
    }
    // Continuity of derivatives 0..r at interior breakpoints. Where both sides have several
    // candidates and junction flows decompose the junction, the orders they carry are implied
    // (and left out: redundant equalities only hurt the interior-point method).
    const int junction_orders =
        !o_.junction_flows ? 0 : (o_.junction_derivatives ? p_.spec.continuity_order + 1 : 1);
    auto junction_decomposed = [&](int j) {
      return junction_orders > 0 && cs[j].size() > 1 && cs[j + 1].size() > 1;
    };
    for (int j = 0; j + 1 < N_; ++j) {
      for (int k = junction_decomposed(j) ? junction_orders : 0; k <= p_.spec.continuity_order;
           ++k) {
        const Eigen::RowVectorXd we = trajectory::ForwardDifferenceRow(d_, k, true),
                                 ws = trajectory::ForwardDifferenceRow(d_, k, false);
        for (int dim = 0; dim < 3; ++dim) {
          t.clear();
          for (int i = 0; i <= d_; ++i) {
            if (we[i] != 0.0) t.push_back({X(np.agg[j], i, dim), we[i]});
            if (ws[i] != 0.0) t.push_back({X(np.agg[j + 1], i, dim), -ws[i]});
          }
          B.Equality(t, 0.0);
        }
      }
    }
    // Containment of a point (first variable `first`, control point i) in region r, scaled by
    // weight variable `w` (or by 1 when w < 0).
    auto contain = [&](int first, int i, int r, int w) {
      const geometry::HPolytope& R = p_.regions[r];
      for (int f = 0; f < R.num_faces(); ++f) {
        t.clear();
        for (int dim = 0; dim < 3; ++dim) {
          const double a = R.A()(f, dim);
          if (a != 0.0) t.push_back({X(first, i, dim), a});
        }
        const double rhs = R.b()[f] - o_.margin;
        if (w >= 0) {
          t.push_back({w, -rhs});
          B.Inequality(t, -kInf, 0.0);
        } else {
          B.Inequality(t, -kInf, rhs);
        }
      }
    };
    for (int j = 0; j < N_; ++j) {
      if (cs[j].size() == 1) {
        for (int i = 0; i <= d_; ++i) contain(np.agg[j], i, cs[j][0], -1);
        continue;
      }
      const int m = static_cast<int>(cs[j].size());
      for (int i = 0; i <= d_; ++i) {
        for (int dim = 0; dim < 3; ++dim) {
          t.clear();
          t.push_back({X(np.agg[j], i, dim), 1.0});
          for (int a = 0; a < m; ++a) t.push_back({X(np.copy[j][a], i, dim), -1.0});
          B.Equality(t, 0.0);
        }
      }
      // sum_r y_jr = 1 (implied by the flows from the previous piece when those exist).
      if (!(j > 0 && junction_decomposed(j - 1))) {
        t.clear();
        for (int a = 0; a < m; ++a) t.push_back({np.weight[j][a], 1.0});
        B.Equality(t, 1.0);
      }
      for (int a = 0; a < m; ++a) {
        B.Inequality({{np.weight[j][a], 1.0}}, 0.0, kInf);
        for (int i = 0; i <= d_; ++i) contain(np.copy[j][a], i, cs[j][a], np.weight[j][a]);
        if (o_.perspective_cost) {
          // (t + y, t - y, 2 L X) in the second-order cone  <=>  t y >= ||L X||^2, t, y >= 0.
          const int tv = add(1, VarKind::kEpigraph, j, cs[j][a], -1);
          B.Linear(tv, 1.0);
          std::vector<std::vector<Term>> rows;
          rows.push_back({{tv, 1.0}, {np.weight[j][a], 1.0}});
          rows.push_back({{tv, 1.0}, {np.weight[j][a], -1.0}});
          for (int dim = 0; dim < 3; ++dim) {
            for (int row = 0; row < L_.rows(); ++row) {
              std::vector<Term> r;
              for (int i = 0; i <= d_; ++i) {
                if (L_(row, i) != 0.0) r.push_back({X(np.copy[j][a], i, dim), 2.0 * L_(row, i)});
              }
              rows.push_back(std::move(r));
            }
          }
          B.Cone(rows);
        }
      }
    }
    // Breakpoint constraints: on the aggregate of a piece with one candidate region, and on
    // every copy of a piece with several (scaled by its weight: the perspective of an equality),
    // which ties each copy to the start, goal and waypoints.
    for (const planning::BreakpointConstraint& c : p_.spec.constraints) {
      const bool outer = c.breakpoint == 0 || c.breakpoint == N_;
      std::vector<std::pair<int, bool>> sides;  // (piece, constraint at its end)
      if (c.breakpoint > 0) sides.emplace_back(c.breakpoint - 1, true);
      if (c.breakpoint < N_) sides.emplace_back(c.breakpoint, false);
      for (const auto& [piece, end] : sides) {
        // On aggregates an interior constraint is imposed once, on the later piece (continuity
        // carries it over); copies of either side are tied separately.
        const bool multi = cs[piece].size() > 1;
        if (!multi && !outer && end) continue;
        auto impose = [&](int order, const Eigen::Vector3d& value) {
          if (order > d_) return;
          const Eigen::RowVectorXd w = trajectory::BernsteinDerivativeRow(d_, order, end);
          const int copies = multi ? static_cast<int>(cs[piece].size()) : 1;
          for (int a = 0; a < copies; ++a) {
            const int first = multi ? np.copy[piece][a] : np.agg[piece];
            for (int dim = 0; dim < 3; ++dim) {
              t.clear();
              for (int i = 0; i <= d_; ++i) {
                if (w[i] != 0.0) t.push_back({X(first, i, dim), w[i]});
              }
              if (multi) {
                if (value[dim] != 0.0) t.push_back({np.weight[piece][a], -value[dim]});
                B.Equality(t, 0.0);
              } else {
                B.Equality(t, value[dim]);
              }
            }
          }
        };
        impose(0, c.position);
        if (c.velocity) {
          impose(1, *c.velocity);
        } else if (outer) {
          impose(1, Eigen::Vector3d::Zero());
        }
        if (c.acceleration) {
          impose(2, *c.acceleration);
        } else if (outer) {
          impose(2, Eigen::Vector3d::Zero());
        }
      }
    }
    // Junctions between consecutive pieces.
    for (int j = 0; j + 1 < N_; ++j) {
      const int ma = static_cast<int>(cs[j].size()), mb = static_cast<int>(cs[j + 1].size());
      if (ma == 1 && mb == 1) continue;
      if (ma == 1 || mb == 1) {
        // The free side's copies must meet the fixed region at the junction.
        const bool left_fixed = ma == 1;
        const int fixed_region = left_fixed ? cs[j][0] : cs[j + 1][0];
        const int piece = left_fixed ? j + 1 : j;
        const int point = left_fixed ? 0 : d_;
        for (size_t a = 0; a < cs[piece].size(); ++a) {
          if (cs[piece][a] == fixed_region) continue;
          contain(np.copy[piece][a], point, fixed_region, np.weight[piece][a]);
        }
        continue;
      }
      if (!o_.junction_flows) continue;
      struct Edge {
        int a, b, f, w;
      };
      // Each edge carries the junction's differences of order 0..r (3 each): the copies of
      // piece j decompose their end over the edges, the copies of piece j+1 their start, so
      // every flow path is continuous on its own. Order 0 lies in both regions.
      const int orders = junction_orders;
      std::vector<Edge> edges;
      for (int a = 0; a < ma; ++a) {
        for (int b = 0; b < mb; ++b) {
          const int ra = cs[j][a], rb = cs[j + 1][b];
          if (!p_.graph.Adjacent(ra, rb)) continue;
          Edge e{a, b, add(1, VarKind::kFlow, j, ra, rb),
                 add(3 * orders, VarKind::kJunction, j, ra, rb)};
          edges.push_back(e);
          B.Inequality({{e.f, 1.0}}, 0.0, kInf);
          contain(e.w, 0, ra, e.f);
          if (rb != ra) contain(e.w, 0, rb, e.f);
          // Differences of order k of control points in a region are bounded by 2^(k-1) times
          // its extent; in perspective form this bounds the junction copies (and removes the
          // directions in which they would otherwise be free).
          for (int k = 1; k < orders; ++k) {
            for (int dim = 0; dim < 3; ++dim) {
              const double bound = std::ldexp(1.0, k - 1) *
                                   std::max(extent_[ra][dim], extent_[rb][dim]);
              B.Inequality({{e.w + 3 * k + dim, 1.0}, {e.f, -bound}}, -kInf, 0.0);
              B.Inequality({{e.w + 3 * k + dim, 1.0}, {e.f, bound}}, 0.0, kInf);
            }
          }
        }
      }
      for (int side = 0; side < 2; ++side) {
        const int piece = j + side;
        const int count = side == 0 ? ma : mb;
        for (int a = 0; a < count; ++a) {
          auto mine = [&](const Edge& e) { return (side == 0 ? e.a : e.b) == a; };
          t.clear();
          for (const Edge& e : edges)
            if (mine(e)) t.push_back({e.f, 1.0});
          t.push_back({np.weight[piece][a], -1.0});
          B.Equality(t, 0.0);
          for (int k = 0; k < orders; ++k) {
            const Eigen::RowVectorXd w = trajectory::ForwardDifferenceRow(d_, k, side == 0);
            for (int dim = 0; dim < 3; ++dim) {
              t.clear();
              for (const Edge& e : edges)
                if (mine(e)) t.push_back({e.w + 3 * k + dim, 1.0});
              for (int i = 0; i <= d_; ++i) {
                if (w[i] != 0.0) t.push_back({X(np.copy[piece][a], i, dim), -w[i]});
              }
              B.Equality(t, 0.0);
            }
          }
        }
      }
    }
    np.qp = B.Build();
    // Without flows and epigraph variables every variable is a control point in (a weight
    // times) a candidate region or a weight in [0, 1]: twice the largest coordinate of the
    // regions' boxes bounds them, which lets the QP prove infeasibility sooner (qp.h, x_bound).
    if (region_bounds_ != nullptr) {
      // Over the regions this program uses; none where one of them has no bound.
      double bound = 1.0;
      for (const std::vector<int>& c : np.cand) {
        for (int r : c) {
          const double b = (*region_bounds_)[static_cast<size_t>(r)];
          bound = std::isnan(b) ? kNaN : std::max(bound, b);
          if (std::isnan(bound)) break;
        }
        if (std::isnan(bound)) break;
      }
      if (std::isfinite(bound)) np.qp.x_bound = 2.0 * bound;
    }
    return np;
  }

  std::vector<Eigen::MatrixXd> ControlPoints(const NodeProgram& np, const Eigen::VectorXd& x) const {
    std::vector<Eigen::MatrixXd> cps(N_, Eigen::MatrixXd(d_ + 1, 3));
    for (int j = 0; j < N_; ++j)
      for (int i = 0; i <= d_; ++i)
        for (int dim = 0; dim < 3; ++dim) cps[j](i, dim) = x[np.agg[j] + i * 3 + dim];
    return cps;
  }

  double Cost(const std::vector<Eigen::MatrixXd>& cps) const {
    double c = 0.0;
    for (const auto& P : cps) c += (P.transpose() * Q_ * P).trace();
    return c;
  }

  /** Relaxed weights of every pair (0 for pairs the node removed). */
  Eigen::VectorXd Weights(const NodeProgram& np, const Eigen::VectorXd& x) const {
    Eigen::VectorXd y = Eigen::VectorXd::Zero(num_pairs_);
    for (int j = 0; j < N_; ++j) {
      if (np.cand[j].size() == 1) {
        y[PairOf(j, np.cand[j][0])] = 1.0;
        continue;
      }
      for (size_t a = 0; a < np.cand[j].size(); ++a) {
        y[PairOf(j, np.cand[j][a])] = std::clamp(x[np.weight[j][a]], 0.0, 1.0);
      }
    }
    return y;
  }

  /** The mean control point of every copy, divided by its weight (see NodePayload). */
  std::vector<std::vector<Eigen::Vector3d>> CopyCentroids(const NodeProgram& np,
                                                          const Eigen::VectorXd& x) const {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::vector<std::vector<Eigen::Vector3d>> c(N_);
    for (int j = 0; j < N_; ++j) {
      c[j].assign(np.cand[j].size(), Eigen::Vector3d::Constant(nan));
      if (np.cand[j].size() < 2) continue;
      for (size_t a = 0; a < np.cand[j].size(); ++a) {
        const double y = x[np.weight[j][a]];
        if (!(y > kActiveWeight)) continue;
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (int i = 0; i <= d_; ++i)
          for (int dim = 0; dim < 3; ++dim) sum[dim] += x[np.copy[j][a] + i * 3 + dim];
        c[j][a] = sum / ((d_ + 1) * y);
      }
    }
    return c;
  }

  /** A point that stands for region r where the relaxation gives a piece no weight in it. */
  const Eigen::Vector3d& RegionCenter(int r) const {
    if (center_.empty()) center_.assign(p_.regions.size(), std::nullopt);
    if (!center_[r]) center_[r] = p_.regions[r].ChebyshevBall().center;
    return *center_[r];
  }

  /** How far the control points of piece P leave region r shrunk by the margin: the largest
  A_f p_i - (b_f - margin) over faces f and control points i (<= 0 when r contains them). */
  double Violation(const Eigen::MatrixXd& P, int r) const {
    const geometry::HPolytope& R = p_.regions[r];
    const Eigen::MatrixXd v = P * R.A().transpose();  // (d+1) x faces
    double worst = -kInf;
    for (int f = 0; f < R.num_faces(); ++f) {
      worst = std::max(worst, v.col(f).maxCoeff() - (R.b()[f] - o_.margin));
    }
    return worst;
  }

  /** Per piece and candidate (as in cand): Violation() of the aggregate piece cps[j]. */
  std::vector<std::vector<double>> Violations(const std::vector<std::vector<int>>& cand,
                                              const std::vector<Eigen::MatrixXd>& cps) const {
    std::vector<std::vector<double>> v(N_);
    for (int j = 0; j < N_; ++j) {
      for (int r : cand[j]) v[j].push_back(Violation(cps[j], r));
    }
    return v;
  }

  /** A chain of candidate regions, consecutive ones adjacent, each containing its aggregate
  piece (Violation() <= tolerance): the first such chain in candidate order, or empty. */
  std::vector<int> ContainedChain(const std::vector<std::vector<int>>& cand,
                                  const std::vector<std::vector<double>>& viol,
                                  double tolerance) const {
    constexpr int kUnreached = -2;
    std::vector<std::vector<int>> from(N_);
    for (int j = 0; j < N_; ++j) {
      from[j].assign(cand[j].size(), kUnreached);
      for (size_t a = 0; a < cand[j].size(); ++a) {
        if (!(viol[j][a] <= tolerance)) continue;
        if (j == 0) {
          from[j][a] = -1;
          continue;
        }
        for (size_t b = 0; b < cand[j - 1].size(); ++b) {
          if (from[j - 1][b] != kUnreached && p_.graph.Adjacent(cand[j - 1][b], cand[j][a])) {
            from[j][a] = static_cast<int>(b);
            break;
          }
        }
      }
    }
    int a = -1;
    for (size_t k = 0; k < cand[N_ - 1].size() && a < 0; ++k) {
      if (from[N_ - 1][k] != kUnreached) a = static_cast<int>(k);
    }
    if (a < 0) return {};
    std::vector<int> chain(N_);
    for (int j = N_ - 1; j >= 0; --j) {
      chain[j] = cand[j][a];
      a = from[j][a];
    }
    return chain;
  }

  /** Weights below this count as zero when reading copies. */
  static constexpr double kActiveWeight = 1e-6;

  int N() const { return N_; }
  int d() const { return d_; }
  const AssignmentProblem& problem() const { return p_; }
  const AssignmentOptions& options() const { return o_; }

 private:
  const AssignmentProblem& p_;
  const AssignmentOptions& o_;
  int N_{0};
  int d_{0};
  Eigen::MatrixXd Q_;
  Eigen::MatrixXd L_;  // L'L = Q
  std::vector<Eigen::Vector3d> extent_;  // bounding-box sizes of the regions (metres; junction flows)
  // Per region: max(1, largest |coordinate| of its bounding box), NaN where not computed (given
  // by the caller, or computed here for the regions of p.candidates).
  std::vector<double> own_bounds_;
  const std::vector<double>* region_bounds_{nullptr};
  int num_pairs_{0};
  std::vector<std::vector<int>> pair_index_;
  std::vector<int> pair_piece_;
  std::vector<int> pair_region_;
  mutable std::vector<std::optional<Eigen::Vector3d>> center_;
};

/** Where the relaxation splits piece j between regions that lie apart, it averages pieces on
different sides of an obstacle: the most informative branching. Picks the piece whose copies are
most spread out (weighted variance of their mean control points), among the pieces `eligible`
marks (all when it is empty), and splits its candidates in two groups along the principal axis of that scatter, where the weighted between-group variance
(Ward's criterion) is largest. Candidates without weight join the group whose mean is nearer
to their region's Chebyshev centre. Returns the piece (-1 if no piece is split between distinct
places) and one group (a mask over cand[piece]); the other is the complement. */
std::pair<int, std::vector<bool>> SpreadBranch(const Formulation& form,
                                               const std::vector<std::vector<int>>& cand,
                                               const Eigen::VectorXd& weights,
                                               const std::vector<std::vector<Eigen::Vector3d>>& centroid,
                                               const std::vector<bool>& eligible) {
  constexpr double kMinSpread = 1e-8;  // m^2
  int best_piece = -1;
  double best_spread = kMinSpread;
  for (int j = 0; j < form.N(); ++j) {
    if (cand[j].size() < 2) continue;
    if (!eligible.empty() && !eligible[j]) continue;
    double w = 0.0;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (size_t a = 0; a < cand[j].size(); ++a) {
      if (!centroid[j][a].allFinite()) continue;
      const double y = weights[form.PairOf(j, cand[j][a])];
      w += y;
      mean += y * centroid[j][a];
    }
    if (!(w > 0.0)) continue;
    mean /= w;
    double spread = 0.0;
    for (size_t a = 0; a < cand[j].size(); ++a) {
      if (!centroid[j][a].allFinite()) continue;
      spread += weights[form.PairOf(j, cand[j][a])] * (centroid[j][a] - mean).squaredNorm();
    }
    if (spread > best_spread) {
      best_spread = spread;
      best_piece = j;
    }
  }
  if (best_piece < 0) return {-1, {}};
  const int j = best_piece;
  const int m = static_cast<int>(cand[j].size());
  std::vector<int> active;
  for (int a = 0; a < m; ++a) {
    if (centroid[j][a].allFinite()) active.push_back(a);
  }
  const int k = static_cast<int>(active.size());
  auto weight_of = [&](int b) { return weights[form.PairOf(j, cand[j][active[b]])]; };
  auto point_of = [&](int b) -> const Eigen::Vector3d& { return centroid[j][active[b]]; };
  // Order the copies along the principal axis of their weighted scatter and take the split
  // of that order with the largest between-group variance (Ward's criterion).
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double total = 0.0;
  for (int b = 0; b < k; ++b) {
    mean += weight_of(b) * point_of(b);
    total += weight_of(b);
  }
  mean /= total;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (int b = 0; b < k; ++b) {
    scatter += weight_of(b) * (point_of(b) - mean) * (point_of(b) - mean).transpose();
  }
  const Eigen::Vector3d axis = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter)
                                   .eigenvectors()
                                   .col(2);
  std::vector<int> order(k);
  for (int b = 0; b < k; ++b) order[b] = b;
  std::stable_sort(order.begin(), order.end(), [&](int a1, int a2) {
    return axis.dot(point_of(a1)) < axis.dot(point_of(a2));
  });
  int best_split = -1;
  double best = -1.0;
  Eigen::Vector3d c1 = Eigen::Vector3d::Zero(), c2 = Eigen::Vector3d::Zero();  // group means
  Eigen::Vector3d prefix = Eigen::Vector3d::Zero();
  double prefix_w = 0.0;
  for (int i = 1; i < k; ++i) {
    prefix += weight_of(order[i - 1]) * point_of(order[i - 1]);
    prefix_w += weight_of(order[i - 1]);
    const double rest_w = total - prefix_w;
    if (!(prefix_w > 0.0) || !(rest_w > 0.0)) continue;
    const Eigen::Vector3d m1 = prefix / prefix_w;
    const Eigen::Vector3d m2 = (total * mean - prefix) / rest_w;
    const double v = prefix_w * rest_w / total * (m1 - m2).squaredNorm();
    if (v > best) {
      best = v;
      best_split = i;
      c1 = m1;
      c2 = m2;
    }
  }
  if (best_split < 0) return {-1, {}};
  std::vector<bool> group(m, false);
  for (int i = 0; i < best_split; ++i) group[active[order[i]]] = true;
  for (int a = 0; a < m; ++a) {
    if (centroid[j][a].allFinite()) continue;
    const Eigen::Vector3d& c = form.RegionCenter(cand[j][a]);
    group[a] = (c - c1).squaredNorm() <= (c - c2).squaredNorm();
  }
  return {j, group};
}

void Validate(const AssignmentProblem& p, const char* who) {
  const int R = static_cast<int>(p.regions.size());
  const planning::ChainSpec& s = p.spec;
  auto fail = [&](const std::string& m) { throw std::invalid_argument(std::string(who) + ": " + m); };
  if (s.num_pieces < 1) fail("spec.num_pieces is " + std::to_string(s.num_pieces) + "; expected >= 1");
  if (s.degree < 1 || s.degree > 15) {
    fail("spec.degree is " + std::to_string(s.degree) + "; expected 1..15");
  }
  if (s.continuity_order < 0 || s.continuity_order >= s.degree) {
    fail("spec.continuity_order is " + std::to_string(s.continuity_order) + "; expected 0.." +
         std::to_string(s.degree - 1));
  }
  if (s.cost_derivative < 0 || s.cost_derivative > s.degree) {
    fail("spec.cost_derivative is " + std::to_string(s.cost_derivative) + "; expected 0.." +
         std::to_string(s.degree));
  }
  for (const auto& c : s.constraints) {
    if (c.breakpoint < 0 || c.breakpoint > s.num_pieces) {
      fail("spec.constraints has breakpoint " + std::to_string(c.breakpoint) + "; expected 0.." +
           std::to_string(s.num_pieces));
    }
  }
  if (p.graph.size() != R) {
    fail("graph has " + std::to_string(p.graph.size()) + " regions; expected " +
         std::to_string(R) + " (the size of regions)");
  }
  if (static_cast<int>(p.candidates.size()) != s.num_pieces) {
    fail("candidates has " + std::to_string(p.candidates.size()) + " entries; expected " +
         std::to_string(s.num_pieces) + " (spec.num_pieces)");
  }
  for (size_t j = 0; j < p.candidates.size(); ++j) {
    for (int r : p.candidates[j]) {
      if (r < 0 || r >= R) {
        fail("candidates[" + std::to_string(j) + "] holds region " + std::to_string(r) +
             "; expected 0.." + std::to_string(R - 1));
      }
    }
    if (!std::is_sorted(p.candidates[j].begin(), p.candidates[j].end()) ||
        std::adjacent_find(p.candidates[j].begin(), p.candidates[j].end()) !=
            p.candidates[j].end()) {
      fail("candidates[" + std::to_string(j) + "] is not sorted and unique");
    }
  }
}

void ValidateOptions(const AssignmentOptions& o, const char* who) {
  if (!(o.margin >= 0.0) || !std::isfinite(o.margin)) {
    throw std::invalid_argument(std::string(who) + ": options.margin is " +
                                std::to_string(o.margin) + "; expected a finite number >= 0");
  }
  if (o.num_threads < 1) {
    throw std::invalid_argument(std::string(who) + ": options.num_threads is " +
                                std::to_string(o.num_threads) + "; expected >= 1");
  }
}

std::vector<std::pair<uint64_t, double>> KeyedSolution(const NodeProgram& np,
                                                       const Eigen::VectorXd& x) {
  std::vector<std::pair<uint64_t, double>> s(np.keys.size());
  for (size_t k = 0; k < np.keys.size(); ++k) s[k] = {np.keys[k], x[k]};
  std::sort(s.begin(), s.end());
  return s;
}

Eigen::VectorXd WarmStartFrom(const NodeProgram& np,
                              const std::vector<std::pair<uint64_t, double>>& parent) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(np.keys.size());
  for (size_t k = 0; k < np.keys.size(); ++k) {
    const auto it = std::lower_bound(parent.begin(), parent.end(),
                                     std::make_pair(np.keys[k], -kInf));
    if (it != parent.end() && it->first == np.keys[k]) x[k] = it->second;
  }
  return x;
}

/** The breakpoint constraints of pieces a..a+w-1 of `s` as a chain of w pieces of its own: the
constraints at breakpoints a..a+w, shifted; one at a window end that is not the chain's first or
last breakpoint is dropped (the window program would read it as a chain end at rest), which
only relaxes the window. */
planning::ChainSpec WindowSpec(const planning::ChainSpec& s, int a, int w) {
  planning::ChainSpec ws = s;
  ws.num_pieces = w;
  ws.constraints.clear();
  if (!s.durations.empty()) ws.durations.assign(s.durations.begin() + a, s.durations.begin() + a + w);
  for (planning::BreakpointConstraint c : s.constraints) {
    if (c.breakpoint < a || c.breakpoint > a + w) continue;
    const bool chain_end = c.breakpoint == 0 || c.breakpoint == s.num_pieces;
    const int local = c.breakpoint - a;
    if ((local == 0 || local == w) && !chain_end) continue;
    c.breakpoint = local;
    ws.constraints.push_back(std::move(c));
  }
  return ws;
}

/** Whether window a (pieces a..a+w-1) carries a breakpoint constraint (then its programs depend
on where it is, not only on its regions). */
bool WindowConstrained(const planning::ChainSpec& s, int a, int w) {
  for (const planning::BreakpointConstraint& c : s.constraints) {
    if (c.breakpoint >= a && c.breakpoint <= a + w) return true;
  }
  return false;
}

/** Whether a chain at rest at one point fits the window: the point inside every region of
`tuple` with `margin`, and equal to every position the spec pins, whose velocities and
accelerations are zero or free. The point is checked exactly. */
bool RestingChainFits(const std::vector<geometry::HPolytope>& regions, const std::vector<int>& tuple,
                      const planning::ChainSpec& spec, double margin) {
  std::vector<int> distinct = tuple;
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  int rows = 0;
  for (int r : distinct) rows += regions[r].num_faces();
  Eigen::MatrixXd A(rows, 3);
  Eigen::VectorXd b(rows);
  int at = 0;
  for (int r : distinct) {
    const int f = regions[r].num_faces();
    A.middleRows(at, f) = regions[r].A();
    b.segment(at, f) = regions[r].b().array() - margin;
    at += f;
  }
  std::optional<Eigen::Vector3d> pinned;
  for (const planning::BreakpointConstraint& c : spec.constraints) {
    if ((c.velocity && !c.velocity->isZero(0.0)) || (c.acceleration && !c.acceleration->isZero(0.0))) {
      return false;
    }
    if (pinned && *pinned != c.position) return false;
    pinned = c.position;
  }
  Eigen::VectorXd x(3);
  if (pinned) {
    x = *pinned;
  } else {
    if (!(geometry::MinimumMaxViolation(A, b, 1.0, &x) < 0.0)) return false;
  }
  return rows == 0 || (A * x - b).maxCoeff() <= 0.0;
}

/** The distinct programs a windowed pass of width w over `cand` could solve, without solving any:
the tuples of regions of every window (consecutive regions adjacent), those of windows without
constraints counted once; stops counting above `cap`. */
int CountWindowTuples(const AssignmentProblem& problem, int w, int cap) {
  const int N = problem.spec.num_pieces;
  if (w < 2 || N < w) return 0;
  std::set<std::pair<int, std::vector<int>>> seen;
  std::vector<int> t;
  for (int a = 0; a + w <= N && static_cast<int>(seen.size()) <= cap; ++a) {
    const int where = WindowConstrained(problem.spec, a, w) ? a : -1;
    std::function<void(int)> extend = [&](int k) {
      if (static_cast<int>(seen.size()) > cap) return;
      if (k == w) {
        seen.emplace(where, t);
        return;
      }
      for (int r : problem.candidates[a + k]) {
        if (k > 0 && !problem.graph.Adjacent(t[k - 1], r)) continue;
        t.push_back(r);
        extend(k + 1);
        t.pop_back();
      }
    };
    extend(0);
  }
  return static_cast<int>(seen.size());
}

/** Whether a chain moving at constant velocity along one straight line fits a window without
breakpoint constraints: p(t) = p0 + v t on t in [0, w], piece k (t in [k, k+1]) inside region
tuple[k] with `margin`. A line piece lies in a convex region when its two ends do, and its cost is
0, the least there is; one LP in (p0, v), the segment checked exactly. */
bool LinearChainFits(const std::vector<geometry::HPolytope>& regions, const std::vector<int>& tuple,
                     double margin) {
  int rows = 0;
  for (int r : tuple) rows += 2 * regions[r].num_faces();
  Eigen::MatrixXd A(rows, 6);
  Eigen::VectorXd b(rows);
  int at = 0;
  for (size_t k = 0; k < tuple.size(); ++k) {
    const geometry::HPolytope& R = regions[tuple[k]];
    for (const double t : {static_cast<double>(k), static_cast<double>(k + 1)}) {
      const int f = R.num_faces();
      A.block(at, 0, f, 3) = R.A();
      A.block(at, 3, f, 3) = t * R.A();
      b.segment(at, f) = R.b().array() - margin;
      at += f;
    }
  }
  Eigen::VectorXd z(6);
  if (!(geometry::MinimumMaxViolation(A, b, 1.0, &z) < 0.0)) return false;
  return (A * z - b).maxCoeff() <= 0.0;
}

/** What PruneByWindows found. */
struct WindowPruning {
  /** False: skipped (too few pieces, or the tuple budget ran out); candidates unchanged. */
  bool applied{false};
  /** No chain of regions has all its windows feasible: the problem is infeasible. */
  bool infeasible{false};
  std::vector<std::vector<int>> candidates;
  int qps{0};
  int infeasible_qps{0};
  long qp_iterations{0};
  int resting{0};
  int w{0};
  /** tuples[a]: the tuples of window a on a chain of feasible windows, with a lower bound on
  the cost of pieces a..a+w-1 over every chain through them (the window program's optimum). */
  std::vector<std::vector<std::pair<std::vector<int>, double>>> tuples;
};

/** Windowed consistency: a chain of regions r_0..r_{N-1} can carry a solution only if every
window of w consecutive pieces, with its regions fixed and the breakpoint constraints that fall
inside it, has a solution (each is the full problem with constraints dropped). Windows are
walked from the start: the tuples of window a+1 are the one-region extensions of the feasible
tuples of window a (consecutive regions adjacent, within the candidates); each new tuple is one
small fixed-assignment QP, shared by every window position without constraints. No feasible
tuple at some window proves the problem infeasible; otherwise a backward pass keeps the tuples
on a chain of feasible windows, and the candidates shrink to the regions they use. Only a QP
reported primal infeasible removes a tuple (a failed solve keeps it). Stops without effect when
more than `budget` tuples would be solved, or past `deadline` (checked between windows). */
WindowPruning PruneByWindows(const AssignmentProblem& problem, const AssignmentOptions& options,
                             int w, int budget, std::chrono::steady_clock::time_point deadline,
                             const std::vector<double>* region_bounds) {
  WindowPruning out;
  out.candidates = problem.candidates;
  const int N = problem.spec.num_pieces;
  if (w < 2 || N < w) return out;
  AssignmentOptions so = options;
  so.junction_flows = false;
  so.perspective_cost = false;
  const int threads = std::max(1, options.num_threads);
  // One sub-problem per thread (the programs are built from it).
  std::vector<AssignmentProblem> subs(threads);
  for (AssignmentProblem& sub : subs) {
    sub.regions = problem.regions;
    sub.graph = problem.graph;
  }
  // (window or -1, tuple) -> a lower bound on the window's cost, +infinity if infeasible.
  std::map<std::pair<int, std::vector<int>>, double> cache;
  auto key_of = [&](int a, const std::vector<int>& tuple) {
    return std::make_pair(WindowConstrained(problem.spec, a, w) ? a : -1, tuple);
  };
  auto solve_one = [&](AssignmentProblem& sub, int a, const std::vector<int>& tuple,
                       SolveCounts* counts) {
    sub.spec = WindowSpec(problem.spec, a, w);
    sub.candidates.assign(w, {});
    for (int k = 0; k < w; ++k) sub.candidates[k] = {tuple[k]};
    Formulation form(sub, so, region_bounds);
    const NodeProgram np = form.Build(sub.candidates);
    const QpResult r = SolveRobustly(np.qp, so.qp, optimization::QpWarmStart{}, counts);
    if (r.status == QpStatus::kPrimalInfeasible) return kInf;
    if (r.status == QpStatus::kOptimal || r.status == QpStatus::kOptimalInaccurate) {
      return std::max(0.0, std::min(r.objective, r.dual_objective));
    }
    return 0.0;  // a failed solve proves nothing
  };
  // The bounds of the tuples of window a, in order: cached, of cost 0 without a QP (a chain at
  // rest at one point of every region of the tuple and of every position the window pins, or,
  // without constraints, a chain moving along one line: 0 is the least cost there is), or solved,
  // on up to `threads` threads (each result lands in its own slot, so the outcome does not depend
  // on the thread count).
  auto solve = [&](int a, const std::vector<std::vector<int>>& batch) {
    std::vector<double> bound(batch.size(), 0.0);
    std::vector<size_t> todo;
    const planning::ChainSpec spec = WindowSpec(problem.spec, a, w);
    for (size_t i = 0; i < batch.size(); ++i) {
      const auto it = cache.find(key_of(a, batch[i]));
      if (it != cache.end()) {
        bound[i] = it->second;
      } else if (RestingChainFits(problem.regions, batch[i], spec, options.margin) ||
                 (spec.constraints.empty() &&
                  LinearChainFits(problem.regions, batch[i], options.margin))) {
        ++out.resting;
        cache.emplace(key_of(a, batch[i]), 0.0);
      } else {
        todo.push_back(i);
      }
    }
    std::vector<SolveCounts> counts(todo.size());
    std::atomic<size_t> next{0};
    auto work = [&](int t) {
      for (size_t k = next++; k < todo.size(); k = next++) {
        bound[todo[k]] = solve_one(subs[t], a, batch[todo[k]], &counts[k]);
      }
    };
    if (threads > 1 && todo.size() > 1) {
      std::vector<std::thread> pool;
      for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
      work(0);
      for (std::thread& th : pool) th.join();
    } else {
      work(0);
    }
    for (size_t k = 0; k < todo.size(); ++k) {
      const size_t i = todo[k];
      out.qp_iterations += counts[k].qp_iterations;
      ++out.qps;
      if (bound[i] == kInf) ++out.infeasible_qps;
      cache.emplace(key_of(a, batch[i]), bound[i]);
    }
    return bound;
  };
  const RegionGraph& g = problem.graph;
  const auto& cand = problem.candidates;
  // tuples[a]: the feasible tuples of window a whose prefix windows are all feasible.
  std::vector<std::vector<std::pair<std::vector<int>, double>>> tuples(N - w + 1);
  int solved = 0;
  {
    std::vector<int> t;
    std::vector<std::vector<int>> all;
    std::function<void(int)> extend = [&](int k) {
      if (k == w) {
        all.push_back(t);
        return;
      }
      for (int r : cand[k]) {
        if (k > 0 && !g.Adjacent(t[k - 1], r)) continue;
        t.push_back(r);
        extend(k + 1);
        t.pop_back();
      }
    };
    extend(0);
    if (static_cast<int>(all.size()) > budget) return out;
    solved += static_cast<int>(all.size());
    const std::vector<double> c = solve(0, all);
    for (size_t i = 0; i < all.size(); ++i) {
      if (c[i] < kInf) tuples[0].emplace_back(all[i], c[i]);
    }
  }
  for (int a = 1; a <= N - w; ++a) {
    std::set<std::vector<int>> next;
    for (const auto& [t, c] : tuples[a - 1]) {
      std::vector<int> u(t.begin() + 1, t.end());
      u.push_back(0);
      for (int r : cand[a + w - 1]) {
        if (!g.Adjacent(t.back(), r)) continue;
        u.back() = r;
        next.insert(u);
      }
    }
    solved += static_cast<int>(next.size());
    if (solved > budget || std::chrono::steady_clock::now() > deadline) return out;
    const std::vector<std::vector<int>> batch(next.begin(), next.end());
    const std::vector<double> c = solve(a, batch);
    for (size_t i = 0; i < batch.size(); ++i) {
      if (c[i] < kInf) tuples[a].emplace_back(batch[i], c[i]);
    }
    if (tuples[a].empty()) break;
  }
  out.applied = true;
  if (tuples[0].empty() || tuples[N - w].empty()) {
    out.infeasible = true;
    for (auto& c : out.candidates) c.clear();
    return out;
  }
  // Backward: keep the tuples that some kept tuple of the next window extends.
  for (int a = N - w - 1; a >= 0; --a) {
    std::set<std::vector<int>> prefixes;
    for (const auto& [u, c] : tuples[a + 1]) prefixes.emplace(u.begin(), u.end() - 1);
    std::vector<std::pair<std::vector<int>, double>> keep;
    for (const auto& tc : tuples[a]) {
      if (prefixes.count(std::vector<int>(tc.first.begin() + 1, tc.first.end()))) keep.push_back(tc);
    }
    tuples[a] = std::move(keep);
  }
  std::vector<std::set<int>> used(N);
  for (int a = 0; a <= N - w; ++a) {
    for (const auto& [t, c] : tuples[a]) {
      for (int k = 0; k < w; ++k) used[a + k].insert(t[k]);
    }
  }
  for (int j = 0; j < N; ++j) out.candidates[j].assign(used[j].begin(), used[j].end());
  out.w = w;
  out.tuples = std::move(tuples);
  return out;
}

/** A lower bound on the cost of every chain within `cand` whose windows are all feasible: the
cost is a sum over pieces, so for disjoint windows at a = o, o + w, ... it is at least the sum of
their tuples' window optima, minimized over the chains of kept tuples (consecutive windows'
tuples adjacent at their ends); the best offset o. +infinity when no chain remains; 0 without
windows. */
double WindowBound(const WindowPruning& wp, const std::vector<std::vector<int>>& cand,
                   const RegionGraph& g) {
  if (wp.tuples.empty()) return 0.0;
  const int w = wp.w;
  const int N = static_cast<int>(cand.size());
  auto inside = [&](const std::vector<int>& t, int a) {
    for (int k = 0; k < w; ++k) {
      if (!std::binary_search(cand[a + k].begin(), cand[a + k].end(), t[k])) return false;
    }
    return true;
  };
  double best = 0.0;
  for (int o = 0; o < w && o + w <= N; ++o) {
    std::vector<double> prev;
    const std::vector<std::pair<std::vector<int>, double>>* prev_tuples = nullptr;
    for (int a = o; a + w <= N; a += w) {
      const auto& tu = wp.tuples[a];
      std::vector<double> cur(tu.size(), kInf);
      for (size_t i = 0; i < tu.size(); ++i) {
        if (!inside(tu[i].first, a)) continue;
        double base = prev_tuples ? kInf : 0.0;
        if (prev_tuples) {
          for (size_t k = 0; k < prev_tuples->size(); ++k) {
            if (prev[k] < base && g.Adjacent((*prev_tuples)[k].first.back(), tu[i].first.front())) {
              base = prev[k];
            }
          }
        }
        if (base < kInf) cur[i] = base + tu[i].second;
      }
      prev = std::move(cur);
      prev_tuples = &tu;
    }
    double m = kInf;
    for (double v : prev) m = std::min(m, v);
    best = std::max(best, m);
  }
  return best;
}

}  // namespace

FixedAssignmentResult SolveFixedAssignment(const AssignmentProblem& problem,
                                           const std::vector<int>& assignment,
                                           const AssignmentOptions& options) {
  Validate(problem, "SolveFixedAssignment");
  ValidateOptions(options, "SolveFixedAssignment");
  const int N = problem.spec.num_pieces;
  if (static_cast<int>(assignment.size()) != N) {
    throw std::invalid_argument("SolveFixedAssignment: assignment has " +
                                std::to_string(assignment.size()) + " entries; expected " +
                                std::to_string(N) + " (spec.num_pieces)");
  }
  for (int j = 0; j < N; ++j) {
    if (assignment[j] < 0 || assignment[j] >= static_cast<int>(problem.regions.size())) {
      throw std::invalid_argument("SolveFixedAssignment: assignment[" + std::to_string(j) +
                                  "] is " + std::to_string(assignment[j]) + "; expected 0.." +
                                  std::to_string(problem.regions.size() - 1));
    }
  }
  FixedAssignmentResult out;
  for (int j = 0; j + 1 < N; ++j) {
    if (!problem.graph.Adjacent(assignment[j], assignment[j + 1])) {
      out.status = QpStatus::kPrimalInfeasible;
      return out;
    }
  }
  std::vector<std::vector<int>> cand(N);
  for (int j = 0; j < N; ++j) cand[j] = {assignment[j]};
  // The coordinate bounds of the assigned regions only (this is the rounding heuristic's call).
  const std::vector<double> bounds = RegionCoordinateBounds(problem.regions, cand);
  Formulation form(problem, options, &bounds);
  const NodeProgram np = form.Build(cand);
  SolveCounts stats;
  const QpResult r = SolveRobustly(np.qp, options.qp, optimization::QpWarmStart{}, &stats);
  out.status = r.status == QpStatus::kOptimalInaccurate ? QpStatus::kOptimal : r.status;
  out.qp_iterations = static_cast<int>(stats.qp_iterations);
  if (out.status == QpStatus::kOptimal) {
    out.control_points = form.ControlPoints(np, r.x);
    out.cost = form.Cost(out.control_points);
  }
  return out;
}

namespace {

/** The branch-and-bound of SolveAssignment over the given candidates. */
AssignmentResult Search(const AssignmentProblem& problem, const AssignmentOptions& options,
                        const WindowPruning* windows, const std::vector<double>* region_bounds) {
  const auto t0 = std::chrono::steady_clock::now();
  Formulation form(problem, options, region_bounds);
  const int N = form.N();
  AssignmentResult out;

  std::mutex counts_mutex;
  optimization::BranchAndBoundProblem bnb;
  bnb.num_binaries = form.num_pairs();
  bnb.relax = [&](const BinaryFixings& fix, const Relaxation* parent,
                  const optimization::RelaxationContext& context) {
    Relaxation rel;
    std::vector<std::vector<int>> cand = form.Propagate(fix);
    if (cand.empty()) {
      rel.status = Relaxation::Status::kInfeasible;
      return rel;
    }
    // The windows' bound needs no QP: a node it prunes or proves infeasible is not solved.
    const double window_bound = windows ? WindowBound(*windows, cand, problem.graph) : 0.0;
    if (window_bound == kInf) {
      rel.status = Relaxation::Status::kInfeasible;
      return rel;
    }
    if (window_bound >= context.cutoff) {
      rel.status = Relaxation::Status::kSolved;
      rel.bound = window_bound;
      return rel;
    }
    const NodeProgram np = form.Build(std::move(cand));
    optimization::QpWarmStart warm;
    if (options.warm_start && parent) {
      const auto& pp = std::any_cast<const std::shared_ptr<NodePayload>&>(parent->payload);
      warm.x = WarmStartFrom(np, pp->solution);
    }
    SolveCounts counts;
    // A node QP proven to cost at least the incumbent stops there (QpOptions::cutoff).
    const QpResult r = SolveRobustly(np.qp, options.qp, warm, &counts, context.incumbent);
    {
      // Children may be solved on several threads (options.num_threads).
      const std::lock_guard<std::mutex> lock(counts_mutex);
      out.qp_iterations += counts.qp_iterations;
      out.warm_start_retries += counts.warm_start_retries;
      out.careful_retries += counts.careful_retries;
    }
    if (r.status == QpStatus::kPrimalInfeasible) {
      rel.status = Relaxation::Status::kInfeasible;
      return rel;
    }
    if (r.status == QpStatus::kCutoff) {  // bound >= incumbent >= the prune threshold
      rel.status = Relaxation::Status::kSolved;
      rel.bound = r.dual_objective;
      return rel;
    }
    if (r.status != QpStatus::kOptimal && r.status != QpStatus::kOptimalInaccurate) {
      rel.status = Relaxation::Status::kFailed;
      return rel;
    }
    rel.status = Relaxation::Status::kSolved;
    rel.bound = std::max(std::min(r.objective, r.dual_objective), window_bound);
    rel.binaries = form.Weights(np, r.x);
    auto payload = std::make_shared<NodePayload>();
    payload->cand = np.cand;
    payload->solution = KeyedSolution(np, r.x);
    payload->control_points = form.ControlPoints(np, r.x);
    payload->copy_centroids = form.CopyCentroids(np, r.x);
    payload->cost = r.objective;
    const std::vector<std::vector<double>> viol =
        form.Violations(np.cand, payload->control_points);
    payload->violation.resize(N);
    for (int j = 0; j < N; ++j) {
      payload->violation[j] = *std::min_element(viol[j].begin(), viol[j].end());
    }
    // The aggregate chain may already be a solution although the weights are fractional: a
    // piece whose copies lie in overlapping regions can sit in one of them (the interior point
    // returns the centre of a face of optima, splitting weight between equivalent regions).
    // Then the node's optimum is this objective and the node closes (no branching under it).
    const std::vector<int> chain = form.ContainedChain(np.cand, viol, kContainTolerance);
    if (!chain.empty()) {
      rel.feasibility = Relaxation::Feasibility::kFeasible;
      rel.objective = form.Cost(payload->control_points);
      rel.binaries.setZero();
      for (int j = 0; j < N; ++j) rel.binaries[form.PairOf(j, chain[j])] = 1.0;
    }
    rel.payload = payload;
    return rel;
  };

  bnb.branch = [&](const BinaryFixings& fix, const Relaxation& rel) {
    const auto& pl = std::any_cast<const std::shared_ptr<NodePayload>&>(rel.payload);
    int best_piece = -1, best_region = -1;
    double best_max = kInf;
    for (int j = 0; j < N; ++j) {
      if (pl->cand[j].size() < 2) continue;
      double mx = -1.0;
      int arg = -1;
      for (int r : pl->cand[j]) {
        const double y = rel.binaries[form.PairOf(j, r)];
        if (y > mx) {
          mx = y;
          arg = r;
        }
      }
      if (mx < best_max) {
        best_max = mx;
        best_piece = j;
        best_region = arg;
      }
    }
    std::vector<BinaryFixings> children;
    if (best_piece < 0) return children;
    if (options.branching == AssignmentBranching::kSpread) {
      // Branch where the aggregate leaves every candidate region: a piece that already lies in
      // one of them gains nothing from being split (both children keep the parent's bound).
      std::vector<bool> outside(N, false);
      bool any_outside = false;
      for (int j = 0; j < N; ++j) {
        outside[j] = pl->cand[j].size() > 1 && pl->violation[j] > kContainTolerance;
        any_outside = any_outside || outside[j];
      }
      if (!any_outside) outside.clear();
      auto [piece, group] =
          SpreadBranch(form, pl->cand, rel.binaries, pl->copy_centroids, outside);
      if (piece < 0 && !outside.empty()) {
        std::tie(piece, group) =
            SpreadBranch(form, pl->cand, rel.binaries, pl->copy_centroids, {});
      }
      if (piece >= 0) {
        BinaryFixings first = fix, second = fix;
        for (size_t a = 0; a < pl->cand[piece].size(); ++a) {
          const int pr = form.PairOf(piece, pl->cand[piece][a]);
          (group[a] ? second : first)[pr] = 0;
        }
        children.push_back(std::move(first));
        children.push_back(std::move(second));
        return children;
      }
    }
    const int pair = form.PairOf(best_piece, best_region);
    BinaryFixings one = fix, zero = fix;
    one[pair] = 1;
    zero[pair] = 0;
    children.push_back(std::move(one));
    children.push_back(std::move(zero));
    return children;
  };

  std::set<std::vector<int>> tried;
  // Rounding fails (an infeasible chain) at most nodes of mazes and dense forests, where the
  // relaxation's weights point through walls; each failure is a QP solved before the node's
  // children. After kRoundingFailures failures in a row it skips the next kRoundingPeriod - 1
  // nodes, and so on after every further failure, until it succeeds again (the sequence of
  // calls is serial, hence deterministic).
  constexpr int kRoundingFailures = 2, kRoundingPeriod = 4;
  int failures_in_row = 0, skip = 0;
  bnb.heuristic = [&](const BinaryFixings&, const Relaxation& rel)
      -> std::optional<optimization::Incumbent> {
    const auto& pl = std::any_cast<const std::shared_ptr<NodePayload>&>(rel.payload);
    if (skip > 0) {
      --skip;
      return std::nullopt;
    }
    // Most likely chain: maximize the sum of weights along a chain of adjacent regions.
    std::vector<std::vector<double>> score(N);
    std::vector<std::vector<int>> from(N);
    for (int j = 0; j < N; ++j) {
      const auto& c = pl->cand[j];
      score[j].assign(c.size(), -kInf);
      from[j].assign(c.size(), -1);
      for (size_t a = 0; a < c.size(); ++a) {
        const double y = rel.binaries[form.PairOf(j, c[a])];
        if (j == 0) {
          score[j][a] = y;
          continue;
        }
        const auto& prev = pl->cand[j - 1];
        for (size_t b = 0; b < prev.size(); ++b) {
          if (!std::isfinite(score[j - 1][b]) || !problem.graph.Adjacent(prev[b], c[a])) continue;
          if (score[j - 1][b] + y > score[j][a]) {
            score[j][a] = score[j - 1][b] + y;
            from[j][a] = static_cast<int>(b);
          }
        }
      }
    }
    int a = -1;
    double best = -kInf;
    for (size_t k = 0; k < score[N - 1].size(); ++k) {
      if (score[N - 1][k] > best) {
        best = score[N - 1][k];
        a = static_cast<int>(k);
      }
    }
    if (a < 0) return std::nullopt;
    std::vector<int> chain(N);
    for (int j = N - 1; j >= 0; --j) {
      chain[j] = pl->cand[j][a];
      a = from[j][a];
    }
    if (!tried.insert(chain).second) return std::nullopt;
    ++out.heuristic_solves;
    const FixedAssignmentResult f = SolveFixedAssignment(problem, chain, options);
    out.qp_iterations += f.qp_iterations;
    if (f.status != QpStatus::kOptimal) {
      if (++failures_in_row >= kRoundingFailures) skip = kRoundingPeriod - 1;
      return std::nullopt;
    }
    failures_in_row = 0;
    optimization::Incumbent inc;
    inc.objective = f.cost;
    inc.binaries.assign(form.num_pairs(), 0);
    for (int j = 0; j < N; ++j) inc.binaries[form.PairOf(j, chain[j])] = 1;
    auto payload = std::make_shared<NodePayload>();
    payload->control_points = f.control_points;
    payload->cost = f.cost;
    payload->fixed_solution = true;
    inc.payload = payload;
    return inc;
  };

  if (!options.rounding) bnb.heuristic = nullptr;
  optimization::BranchAndBoundOptions bo;
  bo.relative_gap = options.relative_gap;
  bo.time_limit = options.time_limit;
  bo.max_nodes = options.max_nodes;
  bo.num_threads = options.num_threads;
  bo.progress = options.progress;
  bool root_seen = false;
  auto inner_progress = bo.progress;
  bo.progress = [&](const optimization::BranchAndBoundProgress& p) {
    if (!root_seen) {
      out.root_bound = p.lower_bound;
      root_seen = true;
    }
    if (inner_progress) inner_progress(p);
  };
  const BranchAndBoundResult r = optimization::SolveBranchAndBound(bnb, bo);
  out.status = r.status;
  // Nodes pruned against the incumbent lie within the gap allowance below it: the bound proven
  // over the whole tree includes them (the search's lower_bound counts them at the incumbent).
  out.lower_bound = std::min(r.lower_bound, r.pruned_bound);
  out.gap = r.gap;
  if (r.incumbent) {
    const double inc = r.incumbent->objective;
    out.gap = (inc - out.lower_bound) / std::max(std::abs(inc), 1e-12);
  }
  out.nodes = r.nodes_explored;
  out.failed_nodes = r.failed_nodes;
  if (r.incumbent) {
    out.assignment.resize(N);
    for (int k = 0; k < form.num_pairs(); ++k) {
      if (r.incumbent->binaries[k] == 1) out.assignment[form.pair_piece(k)] = form.pair_region(k);
    }
    // An incumbent from a relaxation is re-solved on its own chain: the returned trajectory
    // then does not carry the tiny weights of other copies that a relaxation leaves behind.
    // A heuristic's incumbent already is that solution.
    const auto& pl = std::any_cast<const std::shared_ptr<NodePayload>&>(r.incumbent->payload);
    FixedAssignmentResult f;
    if (!pl->fixed_solution) {
      f = SolveFixedAssignment(problem, out.assignment, options);
      out.qp_iterations += f.qp_iterations;
    }
    if (pl->fixed_solution || f.status != QpStatus::kOptimal) {
      out.control_points = pl->control_points;
      out.cost = form.Cost(out.control_points);
    } else {
      out.control_points = f.control_points;
      out.cost = f.cost;
    }
    // The gap of what is returned: the chain's own cost (a relaxation's incumbent was priced at
    // its aggregate, feasible only up to the QP's tolerances) against the proven bound.
    out.gap = std::max(0.0, out.cost - out.lower_bound) / std::max(std::abs(out.cost), 1e-12);
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace

AssignmentResult SolveAssignment(const AssignmentProblem& problem,
                                 const AssignmentOptions& options) {
  Validate(problem, "SolveAssignment");
  ValidateOptions(options, "SolveAssignment");
  const auto t0 = std::chrono::steady_clock::now();
  // The pass pays where node programs are large and the search long; a short chain, or one
  // whose shortest windows already have more tuples than the budget, goes straight to the search.
  if (options.window_pieces < 2 || problem.spec.num_pieces < options.window_min_pieces ||
      CountWindowTuples(problem, std::min(3, options.window_pieces),
                        options.window_budget_per_piece * problem.spec.num_pieces) >
          options.window_budget_per_piece * problem.spec.num_pieces) {
    return Search(problem, options, nullptr, nullptr);
  }
  // Short windows first: each pass starts from the candidates the previous one left, so the
  // longer windows enumerate far fewer tuples.
  WindowPruning wp;
  wp.candidates = problem.candidates;
  // The candidate regions' coordinate bounds (the programs' x_bound), once for the windows and
  // the search (its candidates are a subset).
  const std::vector<double> region_bounds = RegionCoordinateBounds(problem.regions, problem.candidates);
  {
    int qps = 0, infeasible_qps = 0, resting = 0;
    long iterations = 0;
    std::vector<int> widths;
    for (int w = 3; w < options.window_pieces; w += 2) widths.push_back(w);
    widths.push_back(options.window_pieces);
    const int budget = options.window_budget_per_piece * problem.spec.num_pieces;
    // The pass stops (without effect) once the search's whole time limit has passed.
    const auto deadline =
        t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                 std::chrono::duration<double>(options.time_limit));
    AssignmentProblem staged;
    staged.spec = problem.spec;
    staged.regions = problem.regions;
    staged.graph = problem.graph;
    for (int w : widths) {
      staged.candidates = wp.candidates;
      WindowPruning next = PruneByWindows(staged, options, w, budget, deadline, &region_bounds);
      qps += next.qps;
      infeasible_qps += next.infeasible_qps;
      resting += next.resting;
      iterations += next.qp_iterations;
      if (!next.applied) break;
      const bool removed = next.candidates != staged.candidates;
      wp = std::move(next);
      if (wp.infeasible) break;
      wp.candidates = PruneCandidates(problem.graph, wp.candidates);
      // Longer windows cost more tuples each; they are tried only where shorter ones found
      // infeasible windows to build on.
      if (!removed) break;
    }
    wp.qps = qps;
    wp.infeasible_qps = infeasible_qps;
    wp.resting = resting;
    wp.qp_iterations = iterations;
  }
  const double window_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  AssignmentResult out;
  if (wp.infeasible) {
    out.status = BranchAndBoundResult::Status::kInfeasible;
  } else {
    AssignmentProblem pruned;
    const AssignmentProblem* p = &problem;
    if (wp.applied && wp.candidates != problem.candidates) {
      pruned.spec = problem.spec;
      pruned.regions = problem.regions;
      pruned.graph = problem.graph;
      pruned.candidates = PruneCandidates(problem.graph, wp.candidates);
      p = &pruned;
    }
    AssignmentOptions inner = options;
    inner.time_limit = std::max(1e-3, options.time_limit - window_seconds);
    out = Search(*p, inner, wp.applied ? &wp : nullptr, &region_bounds);
    if (wp.applied) out.window_bound = WindowBound(wp, p->candidates, problem.graph);
  }
  out.window_seconds = window_seconds;
  out.window_qps = wp.qps;
  out.window_resting = wp.resting;
  out.window_infeasible_qps = wp.infeasible_qps;
  out.qp_iterations += wp.qp_iterations;
  for (size_t j = 0; j < problem.candidates.size(); ++j) {
    out.window_removed += static_cast<int>(problem.candidates[j].size() - wp.candidates[j].size());
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace clutterfly::planning
