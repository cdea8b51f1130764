#include "clutterfly/planning/chain_program.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>

#include <Eigen/QR>

#include "clutterfly/planning/interval_sos.h"
#include "clutterfly/trajectory/bernstein.h"

namespace clutterfly::planning {

void ValidateChainSpec(const ChainSpec& spec, const char* who) {
  const std::string w = who;
  if (spec.num_pieces < 1) {
    throw std::invalid_argument(w + ": spec.num_pieces must be >= 1, got " +
                                std::to_string(spec.num_pieces));
  }
  if (spec.degree < 1 || spec.degree > 11) {
    throw std::invalid_argument(w + ": spec.degree must be in [1, 11], got " +
                                std::to_string(spec.degree));
  }
  if (spec.continuity_order < 0 || spec.continuity_order > spec.degree - 1) {
    throw std::invalid_argument(w + ": spec.continuity_order must be in [0, degree-1] = [0, " +
                                std::to_string(spec.degree - 1) + "], got " +
                                std::to_string(spec.continuity_order));
  }
  if (spec.cost_derivative < 0 || spec.cost_derivative > spec.degree) {
    throw std::invalid_argument(w + ": spec.cost_derivative must be in [0, degree] = [0, " +
                                std::to_string(spec.degree) + "], got " +
                                std::to_string(spec.cost_derivative));
  }
  std::set<int> seen;
  for (size_t i = 0; i < spec.constraints.size(); ++i) {
    const BreakpointConstraint& c = spec.constraints[i];
    const std::string name = w + ": spec.constraints[" + std::to_string(i) + "]";
    if (c.breakpoint < 0 || c.breakpoint > spec.num_pieces) {
      throw std::invalid_argument(name + ".breakpoint must be in [0, num_pieces] = [0, " +
                                  std::to_string(spec.num_pieces) + "], got " +
                                  std::to_string(c.breakpoint));
    }
    if (!seen.insert(c.breakpoint).second) {
      throw std::invalid_argument(name + ".breakpoint " + std::to_string(c.breakpoint) +
                                  " is constrained twice; expected one constraint per breakpoint");
    }
    if (!c.position.allFinite()) throw std::invalid_argument(name + ".position is not finite");
    if (c.velocity && !c.velocity->allFinite()) {
      throw std::invalid_argument(name + ".velocity is not finite");
    }
    if (c.acceleration && !c.acceleration->allFinite()) {
      throw std::invalid_argument(name + ".acceleration is not finite");
    }
  }
  if (!spec.durations.empty() && static_cast<int>(spec.durations.size()) != spec.num_pieces) {
    throw std::invalid_argument(w + ": spec.durations must be empty or have num_pieces = " +
                                std::to_string(spec.num_pieces) + " entries, got " +
                                std::to_string(spec.durations.size()));
  }
  for (size_t j = 0; j < spec.durations.size(); ++j) {
    if (!(spec.durations[j] > 0.0) || !std::isfinite(spec.durations[j])) {
      throw std::invalid_argument(w + ": spec.durations[" + std::to_string(j) +
                                  "] must be positive and finite (seconds), got " +
                                  std::to_string(spec.durations[j]));
    }
  }
}

ChainProgram::ChainProgram(const ChainSpec& spec, const char* who)
    : spec_((ValidateChainSpec(spec, who), spec)),
      basis_(spec.num_pieces, spec.degree, spec.continuity_order, spec.durations),
      cost_factor_(trajectory::DerivativeCostFactor(spec.degree, spec.cost_derivative)) {}

optimization::AffineExpr ChainProgram::ControlPoint(int piece, int k, int dim) const {
  const int nc = basis_.num_coefficients();
  const int first = first_variable_ + dim * nc + basis_.first_coefficient(piece);
  const Eigen::MatrixXd& m = basis_.piece_map(piece);
  optimization::AffineExpr e;
  for (int i = 0; i <= spec_.degree; ++i) {
    if (m(k, i) != 0.0) e.Add(first + i, m(k, i));
  }
  return e;
}

std::vector<optimization::AffineExpr> ChainProgram::FaceCoefficients(int piece, const Eigen::Vector3d& a,
                                                       double b) const {
  const int nc = basis_.num_coefficients();
  const int d = spec_.degree;
  const Eigen::MatrixXd& m = basis_.piece_map(piece);
  std::vector<optimization::AffineExpr> out(static_cast<size_t>(d) + 1);
  for (int k = 0; k <= d; ++k) {
    optimization::AffineExpr& e = out[k];
    e.constant = b;
    e.terms.reserve(3 * (d + 1));
    for (int dim = 0; dim < 3; ++dim) {
      if (a(dim) == 0.0) continue;
      const int first = first_variable_ + dim * nc + basis_.first_coefficient(piece);
      for (int i = 0; i <= d; ++i) {
        if (m(k, i) != 0.0) e.Add(first + i, -a(dim) * m(k, i));
      }
    }
  }
  return out;
}

void ChainProgram::EqualityRows(Eigen::MatrixXd* rows, Eigen::VectorXd* rhs) const {
  const int nc = basis_.num_coefficients();
  const int d = spec_.degree;
  const int N = spec_.num_pieces;
  std::vector<Eigen::RowVectorXd> out_rows;
  std::vector<double> out_rhs;
  auto add = [&](int piece, bool at_end, int order, const Eigen::Vector3d& value) {
    Eigen::RowVectorXd local =
        trajectory::BernsteinDerivativeRow(d, order, at_end) * basis_.piece_map(piece);
    // d^o/dt^o = T^-o d^o/ds^o on a timed piece.
    if (timed() && order > 0) local *= std::pow(spec_.durations[piece], -order);
    for (int dim = 0; dim < 3; ++dim) {
      Eigen::RowVectorXd r = Eigen::RowVectorXd::Zero(3 * nc);
      r.segment(dim * nc + basis_.first_coefficient(piece), d + 1) = local;
      out_rows.push_back(r);
      out_rhs.push_back(value(dim));
    }
  };
  for (const BreakpointConstraint& c : spec_.constraints) {
    const int k = c.breakpoint;
    const bool is_end = (k == 0 || k == N);
    if (k < N) {
      add(k, false, 0, c.position);
    } else {
      add(N - 1, true, 0, c.position);
    }
    std::optional<Eigen::Vector3d> derivs[2] = {c.velocity, c.acceleration};
    for (int o = 1; o <= 2; ++o) {
      std::optional<Eigen::Vector3d> v = derivs[o - 1];
      if (!v && is_end) v = Eigen::Vector3d::Zero();
      if (!v) continue;
      // Both sides where they exist; with continuity of this order the second is redundant
      // and is dropped by the elimination.
      if (k < N) add(k, false, o, *v);
      if (k > 0) add(k - 1, true, o, *v);
    }
  }
  rows->resize(static_cast<Eigen::Index>(out_rows.size()), 3 * nc);
  rhs->resize(static_cast<Eigen::Index>(out_rows.size()));
  for (size_t i = 0; i < out_rows.size(); ++i) {
    rows->row(static_cast<Eigen::Index>(i)) = out_rows[i];
    (*rhs)(static_cast<Eigen::Index>(i)) = out_rhs[i];
  }
}

void ChainProgram::AddTo(optimization::SdpProblem* problem, double cost_scale, bool with_cost) {
  const int nc = basis_.num_coefficients();
  const int d = spec_.degree;
  const int N = spec_.num_pieces;
  if (problem->num_variables() != 0) {
    throw std::logic_error("ChainProgram::AddTo: the problem must be empty");
  }
  first_variable_ = problem->AddVariables(3 * nc);
  Eigen::MatrixXd rows;
  Eigen::VectorXd rhs;
  EqualityRows(&rows, &rhs);
  for (int i = 0; i < rows.rows(); ++i) {
    optimization::AffineExpr e(-rhs(i));
    for (int v = 0; v < rows.cols(); ++v) {
      if (rows(i, v) != 0.0) e.Add(first_variable_ + v, rows(i, v));
    }
    problem->AddEquality(e);
  }
  const int nr = static_cast<int>(cost_factor_.rows());
  if (nr == 0 || !with_cost) return;
  const double inv_sqrt_scale = 1.0 / std::sqrt(cost_scale);
  for (int j = 0; j < N; ++j) {
    const int t = problem->AddVariables(1);
    problem->AddObjective(t, 1.0);
    const int block = problem->AddPsdBlock(3 * nr + 1);
    problem->AddToBlock(block, 0, 0, optimization::AffineExpr::Variable(t));
    const Eigen::MatrixXd f = cost_factor_ * basis_.piece_map(j);  // nr x (d+1)
    for (int dim = 0; dim < 3; ++dim) {
      const int first = first_variable_ + dim * nc + basis_.first_coefficient(j);
      for (int r = 0; r < nr; ++r) {
        const int idx = 1 + dim * nr + r;
        optimization::AffineExpr v;
        if (timed()) {
          const double factor = std::sqrt(PieceCostWeight(j) / cost_scale);
          for (int i = 0; i <= d; ++i) {
            if (f(r, i) != 0.0) v.Add(first + i, f(r, i) * factor);
          }
        } else {
          for (int i = 0; i <= d; ++i) {
            if (f(r, i) != 0.0) v.Add(first + i, f(r, i) * inv_sqrt_scale);
          }
        }
        problem->AddToBlock(block, 0, idx, v);
        problem->AddToBlock(block, idx, idx, optimization::AffineExpr(1.0));
      }
    }
  }
}

std::vector<Eigen::MatrixXd> ChainProgram::ControlPoints(const Eigen::VectorXd& y) const {
  const int nc = basis_.num_coefficients();
  const int d = spec_.degree;
  std::vector<Eigen::MatrixXd> out(static_cast<size_t>(spec_.num_pieces));
  for (int j = 0; j < spec_.num_pieces; ++j) {
    Eigen::MatrixXd local(d + 1, 3);
    for (int dim = 0; dim < 3; ++dim) {
      local.col(dim) =
          y.segment(first_variable_ + dim * nc + basis_.first_coefficient(j), d + 1);
    }
    out[j] = basis_.piece_map(j) * local;
  }
  return out;
}

double ChainProgram::Cost(const std::vector<Eigen::MatrixXd>& control_points) const {
  double cost = 0.0;
  if (cost_factor_.rows() == 0) return 0.0;
  if (timed()) {
    for (size_t j = 0; j < control_points.size(); ++j) {
      cost += PieceCostWeight(static_cast<int>(j)) * (cost_factor_ * control_points[j]).squaredNorm();
    }
    return cost;
  }
  for (const Eigen::MatrixXd& P : control_points) cost += (cost_factor_ * P).squaredNorm();
  return cost;
}

double ChainProgram::PieceCostWeight(int piece) const {
  if (!timed()) return 1.0;
  return std::pow(spec_.durations.at(piece), 1 - 2 * spec_.cost_derivative);
}

double ChainProgram::TypicalCostWeight() const {
  if (!timed()) return 1.0;
  double sum = 0.0;
  for (double T : spec_.durations) sum += T;
  return std::pow(sum / spec_.num_pieces, 1 - 2 * spec_.cost_derivative);
}

std::vector<optimization::AffineExpr> ChainProgram::DerivativeControlPoints(int piece, int order,
                                                                             int dim) const {
  const int d = spec_.degree;
  const double T = timed() ? spec_.durations[piece] : 1.0;
  const double factor = trajectory::FallingFactorial(d, order) / std::pow(T, order);
  const Eigen::MatrixXd D = trajectory::ForwardDifferenceMatrix(d, order);
  std::vector<optimization::AffineExpr> out(static_cast<size_t>(D.rows()));
  for (int i = 0; i < D.rows(); ++i) {
    for (int k = 0; k <= d; ++k) {
      if (D(i, k) != 0.0) out[i] += (factor * D(i, k)) * ControlPoint(piece, k, dim);
    }
  }
  return out;
}

namespace {

/** |x| <= t as the PSD arrow block [[t, x'], [x, t I]] (t >= 0 and t^2 >= |x|^2). */
void AddNormBound(optimization::SdpProblem* problem, const optimization::AffineExpr& t,
                  const std::vector<optimization::AffineExpr>& x) {
  const int block = problem->AddPsdBlock(static_cast<int>(x.size()) + 1);
  problem->AddToBlock(block, 0, 0, t);
  for (size_t i = 0; i < x.size(); ++i) {
    problem->AddToBlock(block, 0, static_cast<int>(i) + 1, x[i]);
    problem->AddToBlock(block, static_cast<int>(i) + 1, static_cast<int>(i) + 1, t);
  }
}

}  // namespace

int ChainProgram::AddDynamicLimits(optimization::SdpProblem* problem, const DynamicLimits& limits,
                                   double relative_margin, int slack_variable) const {
  if (first_variable_ < 0) {
    throw std::logic_error("ChainProgram::AddDynamicLimits: call AddTo() first");
  }
  const double keep = 1.0 - relative_margin;
  const double g = limits.gravity;
  auto bound = [&](double value) {
    optimization::AffineExpr t(keep * value);
    if (slack_variable >= 0) t.Add(slack_variable, 1.0);
    return t;
  };
  int added = 0;
  for (int j = 0; j < spec_.num_pieces; ++j) {
    std::vector<std::vector<optimization::AffineExpr>> V(3), A(3);
    for (int dim = 0; dim < 3; ++dim) {
      V[dim] = DerivativeControlPoints(j, 1, dim);
      A[dim] = DerivativeControlPoints(j, 2, dim);
    }
    if (std::isfinite(limits.max_speed)) {
      for (size_t i = 0; i < V[0].size(); ++i) {
        AddNormBound(problem, bound(limits.max_speed), {V[0][i], V[1][i], V[2][i]});
        ++added;
      }
    }
    if (spec_.degree < 2) continue;
    for (size_t i = 0; i < A[0].size(); ++i) {
      const optimization::AffineExpr fz = A[2][i] + optimization::AffineExpr(g);
      if (std::isfinite(limits.max_acceleration)) {
        AddNormBound(problem, bound(limits.max_acceleration), {A[0][i], A[1][i], A[2][i]});
        ++added;
      }
      if (std::isfinite(limits.max_thrust)) {
        AddNormBound(problem, bound(limits.max_thrust), {A[0][i], A[1][i], fz});
        ++added;
      }
      if (limits.min_thrust > 0.0) {
        // f_z >= min_thrust implies |f| >= min_thrust: linear and sufficient.
        optimization::AffineExpr e = fz - optimization::AffineExpr(limits.min_thrust / keep);
        if (slack_variable >= 0) e.Add(slack_variable, 1.0);
        problem->AddNonnegative(e);
        ++added;
      }
      if (std::isfinite(limits.max_tilt)) {
        // The cone |f_xy| <= tan(max_tilt) f_z (convex for max_tilt <= pi/2; at pi/2, f_z >= 0).
        optimization::AffineExpr t = fz;
        if (limits.max_tilt < M_PI / 2) {
          t *= keep * std::tan(limits.max_tilt);
          if (slack_variable >= 0) t.Add(slack_variable, 1.0);
          AddNormBound(problem, t, {A[0][i], A[1][i]});
        } else {
          if (slack_variable >= 0) t.Add(slack_variable, 1.0);
          problem->AddNonnegative(t);
        }
        ++added;
      }
    }
  }
  return added;
}

bool ChainProgram::CostStrictlyConvexOnEqualities() const {
  const int nc = basis_.num_coefficients();
  Eigen::MatrixXd rows;
  Eigen::VectorXd rhs;
  EqualityRows(&rows, &rhs);
  const int nr = static_cast<int>(cost_factor_.rows());
  for (int dim = 0; dim < 3; ++dim) {
    std::vector<Eigen::RowVectorXd> stack;
    for (int j = 0; j < spec_.num_pieces; ++j) {
      const Eigen::MatrixXd f = cost_factor_ * basis_.piece_map(j);
      for (int r = 0; r < nr; ++r) {
        Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(nc);
        row.segment(basis_.first_coefficient(j), spec_.degree + 1) = f.row(r);
        stack.push_back(row);
      }
    }
    for (int i = 0; i < rows.rows(); ++i) {
      const Eigen::RowVectorXd r = rows.row(i).segment(dim * nc, nc);
      if (r.cwiseAbs().maxCoeff() > 0.0) stack.push_back(r / r.norm());
    }
    if (static_cast<int>(stack.size()) < nc) return false;
    Eigen::MatrixXd m(static_cast<Eigen::Index>(stack.size()), nc);
    for (size_t i = 0; i < stack.size(); ++i) m.row(static_cast<Eigen::Index>(i)) = stack[i];
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(m);
    qr.setThreshold(1e-10);
    if (qr.rank() < nc) return false;
  }
  return true;
}

double FaceSlack(const Eigen::MatrixXd& control_points, const Eigen::Vector3d& a, double b) {
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(control_points.rows(), b) -
                            control_points.leftCols(3) * a;
  return trajectory::ExactMinimumOnUnitInterval(q).value;
}

double MinFaceSlack(const Eigen::MatrixXd& control_points, const geometry::HPolytope& region) {
  double best = std::numeric_limits<double>::infinity();
  for (int l = 0; l < region.num_faces(); ++l) {
    best = std::min(best, FaceSlack(control_points, region.A().row(l).transpose(), region.b()(l)));
  }
  return best;
}

}  // namespace clutterfly::planning
