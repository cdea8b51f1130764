#include "clutterfly/optimization/sdp.h"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "clutterfly/optimization/sdp_csdp.h"
#include "clutterfly/optimization/sdp_native.h"

namespace clutterfly::optimization {

// ---------------------------------------------------------------------------------------------
// AffineExpr

AffineExpr AffineExpr::Variable(int variable, double coefficient) {
  AffineExpr e;
  e.terms.emplace_back(variable, coefficient);
  return e;
}

AffineExpr& AffineExpr::Add(int variable, double coefficient) {
  terms.emplace_back(variable, coefficient);
  return *this;
}

AffineExpr& AffineExpr::operator+=(const AffineExpr& other) {
  constant += other.constant;
  terms.insert(terms.end(), other.terms.begin(), other.terms.end());
  return *this;
}

AffineExpr& AffineExpr::operator-=(const AffineExpr& other) {
  constant -= other.constant;
  for (const auto& [v, c] : other.terms) terms.emplace_back(v, -c);
  return *this;
}

AffineExpr& AffineExpr::operator*=(double factor) {
  constant *= factor;
  for (auto& t : terms) t.second *= factor;
  return *this;
}

double AffineExpr::Evaluate(const Eigen::VectorXd& y) const {
  double value = constant;
  for (const auto& [v, c] : terms) value += c * y(v);
  return value;
}

AffineExpr operator+(AffineExpr a, const AffineExpr& b) { return a += b; }
AffineExpr operator-(AffineExpr a, const AffineExpr& b) { return a -= b; }
AffineExpr operator*(double factor, AffineExpr a) { return a *= factor; }

std::string ToString(SdpStatus status) {
  switch (status) {
    case SdpStatus::kOptimal: return "optimal";
    case SdpStatus::kReducedAccuracy: return "reduced accuracy";
    case SdpStatus::kInfeasible: return "infeasible";
    case SdpStatus::kUnbounded: return "unbounded";
    case SdpStatus::kIterationLimit: return "iteration limit";
    case SdpStatus::kNumericalError: return "numerical error";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------------------
// SdpProblem: building

int SdpProblem::AddVariables(int count) {
  if (count < 0) {
    throw std::invalid_argument("SdpProblem::AddVariables: count must be >= 0, got " +
                                std::to_string(count));
  }
  const int first = num_variables_;
  num_variables_ += count;
  objective_.resize(num_variables_, 0.0);
  return first;
}

void SdpProblem::AddObjective(int variable, double coefficient) {
  if (variable < 0 || variable >= num_variables_) {
    throw std::invalid_argument("SdpProblem::AddObjective: variable " + std::to_string(variable) +
                                " out of range [0, " + std::to_string(num_variables_) + ")");
  }
  if (!std::isfinite(coefficient)) {
    throw std::invalid_argument("SdpProblem::AddObjective: coefficient of variable " +
                                std::to_string(variable) + " is not finite");
  }
  objective_[variable] += coefficient;
}

void SdpProblem::AddObjectiveConstant(double value) {
  if (!std::isfinite(value)) {
    throw std::invalid_argument("SdpProblem::AddObjectiveConstant: value is not finite");
  }
  objective_constant_ += value;
}

int SdpProblem::AddPsdBlock(int size) {
  if (size < 1) {
    throw std::invalid_argument("SdpProblem::AddPsdBlock: size must be >= 1, got " +
                                std::to_string(size));
  }
  block_sizes_.push_back(size);
  return static_cast<int>(block_sizes_.size()) - 1;
}

void SdpProblem::CheckExpr(const AffineExpr& expr, const char* what) const {
  if (!std::isfinite(expr.constant)) {
    throw std::invalid_argument(std::string("SdpProblem::") + what + ": constant is not finite");
  }
  for (const auto& [v, c] : expr.terms) {
    if (v < 0 || v >= num_variables_) {
      throw std::invalid_argument(std::string("SdpProblem::") + what + ": variable " +
                                  std::to_string(v) + " out of range [0, " +
                                  std::to_string(num_variables_) + ")");
    }
    if (!std::isfinite(c)) {
      throw std::invalid_argument(std::string("SdpProblem::") + what +
                                  ": coefficient of variable " + std::to_string(v) +
                                  " is not finite");
    }
  }
}

void SdpProblem::AppendTerms(int block, int row, int col, const AffineExpr& expr) {
  if (row > col) std::swap(row, col);
  if (expr.constant != 0.0) terms_.push_back({block, row, col, -1, expr.constant});
  for (const auto& [v, c] : expr.terms) {
    if (c != 0.0) terms_.push_back({block, row, col, v, c});
  }
}

void SdpProblem::AddToBlock(int block, int row, int col, const AffineExpr& expr) {
  if (block < 0 || block >= num_psd_blocks()) {
    throw std::invalid_argument("SdpProblem::AddToBlock: block " + std::to_string(block) +
                                " out of range [0, " + std::to_string(num_psd_blocks()) + ")");
  }
  const int size = block_sizes_[block];
  if (row < 0 || row >= size || col < 0 || col >= size) {
    throw std::invalid_argument("SdpProblem::AddToBlock: entry (" + std::to_string(row) + ", " +
                                std::to_string(col) + ") out of range for block " +
                                std::to_string(block) + " of size " + std::to_string(size));
  }
  CheckExpr(expr, "AddToBlock");
  AppendTerms(block, row, col, expr);
}

int SdpProblem::AddNonnegative(const AffineExpr& expr) {
  CheckExpr(expr, "AddNonnegative");
  inequalities_.push_back(expr);
  return static_cast<int>(inequalities_.size()) - 1;
}

void SdpProblem::AddEquality(const AffineExpr& expr) {
  CheckExpr(expr, "AddEquality");
  equalities_.push_back(expr);
}

void SdpProblem::EvaluateConstraints(const Eigen::VectorXd& y, std::vector<Eigen::MatrixXd>* blocks,
                                     Eigen::VectorXd* inequalities) const {
  if (y.size() != num_variables_) {
    throw std::invalid_argument("SdpProblem::EvaluateConstraints: y has size " +
                                std::to_string(y.size()) + ", expected " +
                                std::to_string(num_variables_));
  }
  if (blocks != nullptr) {
    blocks->assign(block_sizes_.size(), Eigen::MatrixXd());
    for (size_t b = 0; b < block_sizes_.size(); ++b) {
      (*blocks)[b] = Eigen::MatrixXd::Zero(block_sizes_[b], block_sizes_[b]);
    }
    for (const Term& t : terms_) {
      const double v = t.variable < 0 ? t.value : t.value * y(t.variable);
      Eigen::MatrixXd& m = (*blocks)[t.block];
      m(t.row, t.col) += v;
      if (t.row != t.col) m(t.col, t.row) += v;
    }
  }
  if (inequalities != nullptr) {
    inequalities->resize(static_cast<Eigen::Index>(inequalities_.size()));
    for (size_t k = 0; k < inequalities_.size(); ++k) {
      (*inequalities)(static_cast<Eigen::Index>(k)) = inequalities_[k].Evaluate(y);
    }
  }
}

SdpSolution SdpProblem::Solve(const SdpOptions& options) const {
  if (!(options.relative_gap > 0.0) || !std::isfinite(options.relative_gap)) {
    throw std::invalid_argument("SdpOptions::relative_gap must be positive and finite, got " +
                                std::to_string(options.relative_gap));
  }
  if (!(options.feasibility_tolerance > 0.0) || !std::isfinite(options.feasibility_tolerance)) {
    throw std::invalid_argument(
        "SdpOptions::feasibility_tolerance must be positive and finite, got " +
        std::to_string(options.feasibility_tolerance));
  }
  if (options.max_iterations < 1) {
    throw std::invalid_argument("SdpOptions::max_iterations must be >= 1, got " +
                                std::to_string(options.max_iterations));
  }
  const auto start = std::chrono::steady_clock::now();
  SdpSolution solution;
  ReducedSdp reduced;
  const SdpStatus reduce_status = Reduce(&reduced);
  auto finish = [&]() {
    solution.solve_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  if (reduce_status != SdpStatus::kOptimal) {
    solution.status = reduce_status;
    solution.message = reduce_status == SdpStatus::kInfeasible
                           ? "infeasible: equalities inconsistent, or a constant block or "
                             "inequality violated"
                           : "unbounded: a variable with an objective coefficient is unconstrained";
    finish();
    return solution;
  }
  solution.reduced_variables = reduced.num_variables;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(reduced.num_variables);
  if (reduced.num_variables == 0) {
    // Everything is constant and was checked by Reduce().
    solution.status = SdpStatus::kOptimal;
    solution.message = "solved (no free variables)";
    solution.objective = solution.dual_bound = reduced.objective_constant;
  } else if (options.solver == SdpSolver::kNative) {
    SolveReducedNative(reduced, options, &x, &solution);
    const SdpStatus s = solution.status;
    if (options.fallback_to_csdp && (s == SdpStatus::kNumericalError ||
                                     s == SdpStatus::kIterationLimit || s == SdpStatus::kUnbounded)) {
      const std::string native_message = solution.message;
      const int iterations = solution.iterations;
      SolveReducedWithCsdp(reduced, options, &x, &solution);
      solution.iterations = iterations;
      solution.message += " (after the native solver: " + native_message + ")";
    }
  } else {
    SolveReducedWithCsdp(reduced, options, &x, &solution);
  }
  if (solution.status != SdpStatus::kInfeasible && solution.status != SdpStatus::kUnbounded) {
    solution.y.resize(num_variables_);
    for (int v = 0; v < num_variables_; ++v) solution.y(v) = reduced.expansion[v].Evaluate(x);
    double obj = objective_constant_;
    for (int v = 0; v < num_variables_; ++v) obj += objective_[v] * solution.y(v);
    solution.objective = obj;
    EvaluateConstraints(solution.y, &solution.block_values, &solution.inequality_values);
  }
  finish();
  return solution;
}

}  // namespace clutterfly::optimization
