#include "clutterfly/sos/sdp.h"

#include "clutterfly/sos/native_sdp.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <new>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>

extern "C" {
#include <declarations.h>
}

namespace clutterfly::sos {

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

// ---------------------------------------------------------------------------------------------
// SdpProblem: elimination

namespace {

/** Sparse expression over the free (non-eliminated) variables, kept merged and sorted. */
struct SparseRow {
  double constant{0.0};
  std::vector<std::pair<int, double>> terms;  // sorted by variable, no duplicates
};

}  // namespace

SdpStatus SdpProblem::Reduce(ReducedSdp* reduced) const {
  const int n = num_variables_;
  // 1. Equalities, one at a time: substitute the variables already eliminated, pick the
  // largest remaining coefficient as pivot, and substitute the new pivot into the earlier
  // eliminations so that every eliminated variable is expressed in free variables only.
  std::vector<char> eliminated(static_cast<size_t>(n), 0);
  std::vector<SparseRow> elim(static_cast<size_t>(n));
  std::vector<int> elim_order;
  Eigen::VectorXd dense = Eigen::VectorXd::Zero(n);
  std::vector<int> touched;
  std::vector<char> is_touched(static_cast<size_t>(n), 0);
  for (const AffineExpr& eq : equalities_) {
    double constant = eq.constant;
    double magnitude = std::abs(eq.constant);
    touched.clear();
    auto accumulate = [&](int v, double c) {
      if (!is_touched[v]) {
        is_touched[v] = 1;
        touched.push_back(v);
      }
      dense(v) += c;
    };
    for (const auto& [v, c] : eq.terms) {
      if (eliminated[v]) {
        constant += c * elim[v].constant;
        magnitude += std::abs(c * elim[v].constant);
        for (const auto& [u, cu] : elim[v].terms) accumulate(u, c * cu);
      } else {
        accumulate(v, c);
      }
      magnitude += std::abs(c);
    }
    int pivot = -1;
    double best = 0.0;
    double row_max = 0.0;
    for (int v : touched) row_max = std::max(row_max, std::abs(dense(v)));
    for (int v : touched) {
      if (std::abs(dense(v)) > best) {
        best = std::abs(dense(v));
        pivot = v;
      }
    }
    const bool degenerate = pivot < 0 || best <= 1e-12 * magnitude;
    if (degenerate) {
      for (int v : touched) {
        dense(v) = 0.0;
        is_touched[v] = 0;
      }
      if (std::abs(constant) > 1e-9 * std::max(1.0, magnitude)) return SdpStatus::kInfeasible;
      continue;
    }
    SparseRow sol;
    const double pivot_value = dense(pivot);
    sol.constant = -constant / pivot_value;
    std::sort(touched.begin(), touched.end());
    for (int v : touched) {
      if (v != pivot && std::abs(dense(v)) > 1e-15 * row_max) {
        sol.terms.emplace_back(v, -dense(v) / pivot_value);
      }
      dense(v) = 0.0;
      is_touched[v] = 0;
    }
    // Substitute y_pivot = sol into earlier eliminations.
    for (int e : elim_order) {
      SparseRow& row = elim[e];
      auto it = std::find_if(row.terms.begin(), row.terms.end(),
                             [pivot](const auto& t) { return t.first == pivot; });
      if (it == row.terms.end()) continue;
      const double c = it->second;
      row.terms.erase(it);
      row.constant += c * sol.constant;
      std::vector<std::pair<int, double>> merged;
      merged.reserve(row.terms.size() + sol.terms.size());
      size_t i = 0, j = 0;
      while (i < row.terms.size() || j < sol.terms.size()) {
        if (j == sol.terms.size() ||
            (i < row.terms.size() && row.terms[i].first < sol.terms[j].first)) {
          merged.push_back(row.terms[i++]);
        } else if (i == row.terms.size() || sol.terms[j].first < row.terms[i].first) {
          merged.emplace_back(sol.terms[j].first, c * sol.terms[j].second);
          ++j;
        } else {
          const double s = row.terms[i].second + c * sol.terms[j].second;
          if (s != 0.0) merged.emplace_back(row.terms[i].first, s);
          ++i;
          ++j;
        }
      }
      row.terms = std::move(merged);
    }
    elim[pivot] = std::move(sol);
    eliminated[pivot] = 1;
    elim_order.push_back(pivot);
  }

  // 2. Substitute into the objective, blocks and inequalities. Collect per (variable, block,
  // row, col) contributions over free variables.
  struct Contribution {
    int variable;  // free variable, or -1 for constants
    int block;     // PSD block, or -1 - k for inequality k
    int row;
    int col;
    double value;
  };
  std::vector<Contribution> contributions;
  contributions.reserve(terms_.size() * 2);
  auto push = [&](int variable, int block, int row, int col, double value) {
    if (variable >= 0 && eliminated[variable]) {
      const SparseRow& r = elim[variable];
      if (r.constant != 0.0) contributions.push_back({-1, block, row, col, value * r.constant});
      for (const auto& [u, cu] : r.terms) contributions.push_back({u, block, row, col, value * cu});
    } else {
      contributions.push_back({variable, block, row, col, value});
    }
  };
  for (const Term& t : terms_) push(t.variable, t.block, t.row, t.col, t.value);
  for (size_t k = 0; k < inequalities_.size(); ++k) {
    const int b = -1 - static_cast<int>(k);
    const AffineExpr& e = inequalities_[k];
    if (e.constant != 0.0) contributions.push_back({-1, b, 0, 0, e.constant});
    for (const auto& [v, c] : e.terms) push(v, b, 0, 0, c);
  }
  Eigen::VectorXd objective = Eigen::VectorXd::Zero(n);
  double objective_constant = objective_constant_;
  for (int v = 0; v < n; ++v) {
    if (objective_[v] == 0.0) continue;
    if (eliminated[v]) {
      objective_constant += objective_[v] * elim[v].constant;
      for (const auto& [u, cu] : elim[v].terms) objective(u) += objective_[v] * cu;
    } else {
      objective(v) += objective_[v];
    }
  }

  // Merge duplicates; drop sums that cancel to round-off of their parts.
  std::sort(contributions.begin(), contributions.end(),
            [](const Contribution& a, const Contribution& b) {
              if (a.variable != b.variable) return a.variable < b.variable;
              if (a.block != b.block) return a.block < b.block;
              if (a.col != b.col) return a.col < b.col;
              return a.row < b.row;
            });
  std::vector<Contribution> merged;
  merged.reserve(contributions.size());
  for (size_t i = 0; i < contributions.size();) {
    size_t j = i;
    double sum = 0.0;
    double part = 0.0;
    while (j < contributions.size() && contributions[j].variable == contributions[i].variable &&
           contributions[j].block == contributions[i].block &&
           contributions[j].row == contributions[i].row &&
           contributions[j].col == contributions[i].col) {
      sum += contributions[j].value;
      part = std::max(part, std::abs(contributions[j].value));
      ++j;
    }
    if (std::abs(sum) > 1e-13 * part) {
      Contribution c = contributions[i];
      c.value = sum;
      merged.push_back(c);
    }
    i = j;
  }

  // 3. Which free variables are used; which blocks/inequalities are constant.
  const int num_blocks = num_psd_blocks();
  const int num_ineq = num_inequalities();
  std::vector<char> used(static_cast<size_t>(n), 0);
  std::vector<char> block_has_var(static_cast<size_t>(num_blocks), 0);
  std::vector<char> ineq_has_var(static_cast<size_t>(num_ineq), 0);
  for (const Contribution& c : merged) {
    if (c.variable < 0) continue;
    used[c.variable] = 1;
    if (c.block >= 0) {
      block_has_var[c.block] = 1;
    } else {
      ineq_has_var[-1 - c.block] = 1;
    }
  }
  double objective_scale = 1.0;
  for (int v = 0; v < n; ++v) objective_scale = std::max(objective_scale, std::abs(objective(v)));
  for (int v = 0; v < n; ++v) {
    if (!eliminated[v] && !used[v] && std::abs(objective(v)) > 1e-13 * objective_scale) {
      return SdpStatus::kUnbounded;
    }
  }
  // Constant blocks and inequalities are checked here and left out of the solver's problem.
  std::vector<Eigen::MatrixXd> constant_blocks(static_cast<size_t>(num_blocks));
  Eigen::VectorXd constant_ineq = Eigen::VectorXd::Zero(num_ineq);
  for (int b = 0; b < num_blocks; ++b) {
    if (!block_has_var[b]) constant_blocks[b] = Eigen::MatrixXd::Zero(block_sizes_[b], block_sizes_[b]);
  }
  for (const Contribution& c : merged) {
    if (c.variable >= 0) continue;
    if (c.block >= 0) {
      if (!block_has_var[c.block]) {
        constant_blocks[c.block](c.row, c.col) += c.value;
        if (c.row != c.col) constant_blocks[c.block](c.col, c.row) += c.value;
      }
    } else if (!ineq_has_var[-1 - c.block]) {
      constant_ineq(-1 - c.block) += c.value;
    }
  }
  for (int b = 0; b < num_blocks; ++b) {
    if (block_has_var[b]) continue;
    const Eigen::MatrixXd& m = constant_blocks[b];
    const double scale = std::max(1.0, m.cwiseAbs().maxCoeff());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(m, Eigen::EigenvaluesOnly);
    if (es.eigenvalues().minCoeff() < -1e-10 * scale) return SdpStatus::kInfeasible;
  }
  for (int k = 0; k < num_ineq; ++k) {
    if (!ineq_has_var[k] && constant_ineq(k) < -1e-10 * std::max(1.0, std::abs(constant_ineq(k)))) {
      return SdpStatus::kInfeasible;
    }
  }

  // 4. Numbering: reduced variables, and solver blocks with rows that are identically zero
  // removed (such rows would make every point of the LMI singular).
  std::vector<int> reduced_index(static_cast<size_t>(n), -1);
  int k = 0;
  for (int v = 0; v < n; ++v) {
    if (!eliminated[v] && used[v]) reduced_index[v] = k++;
  }
  std::vector<std::vector<int>> row_map(static_cast<size_t>(num_blocks));
  std::vector<int> solver_block(static_cast<size_t>(num_blocks), -1);
  ReducedSdp out;
  out.num_variables = k;
  {
    std::vector<std::vector<char>> row_used(static_cast<size_t>(num_blocks));
    for (int b = 0; b < num_blocks; ++b) {
      if (block_has_var[b]) row_used[b].assign(static_cast<size_t>(block_sizes_[b]), 0);
    }
    for (const Contribution& c : merged) {
      if (c.block < 0 || !block_has_var[c.block]) continue;
      row_used[c.block][c.row] = 1;
      row_used[c.block][c.col] = 1;
    }
    for (int b = 0; b < num_blocks; ++b) {
      if (!block_has_var[b]) continue;
      row_map[b].assign(static_cast<size_t>(block_sizes_[b]), -1);
      int size = 0;
      for (int r = 0; r < block_sizes_[b]; ++r) {
        if (row_used[b][r]) row_map[b][r] = size++;
      }
      solver_block[b] = static_cast<int>(out.block_sizes.size());
      out.block_sizes.push_back(size);
    }
  }
  std::vector<int> lp_index(static_cast<size_t>(num_ineq), -1);
  int lp_size = 0;
  for (int q = 0; q < num_ineq; ++q) {
    if (ineq_has_var[q]) lp_index[q] = lp_size++;
  }
  const int lp_block = static_cast<int>(out.block_sizes.size());
  if (lp_size > 0) {
    out.has_lp_block = true;
    out.block_sizes.push_back(lp_size);
  }
  out.objective = Eigen::VectorXd::Zero(k);
  for (int v = 0; v < n; ++v) {
    if (reduced_index[v] >= 0) out.objective(reduced_index[v]) = objective(v);
  }
  out.objective_constant = objective_constant;
  out.coefficients.assign(static_cast<size_t>(k), {});
  for (const Contribution& c : merged) {
    ReducedSdp::Entry e{};
    if (c.block >= 0) {
      if (!block_has_var[c.block]) continue;
      e.block = solver_block[c.block];
      e.row = row_map[c.block][c.row];
      e.col = row_map[c.block][c.col];
      if (e.row > e.col) std::swap(e.row, e.col);
    } else {
      const int q = -1 - c.block;
      if (!ineq_has_var[q]) continue;
      e.block = lp_block;
      e.row = e.col = lp_index[q];
    }
    e.value = c.value;
    if (c.variable < 0) {
      out.constant.push_back(e);
    } else {
      out.coefficients[reduced_index[c.variable]].push_back(e);
    }
  }
  auto by_position = [](const ReducedSdp::Entry& a, const ReducedSdp::Entry& b) {
    if (a.block != b.block) return a.block < b.block;
    if (a.col != b.col) return a.col < b.col;
    return a.row < b.row;
  };
  std::sort(out.constant.begin(), out.constant.end(), by_position);
  for (auto& list : out.coefficients) std::sort(list.begin(), list.end(), by_position);

  // 5. Expansion back to the full variables.
  out.expansion.assign(static_cast<size_t>(n), AffineExpr());
  for (int v = 0; v < n; ++v) {
    AffineExpr& e = out.expansion[v];
    if (eliminated[v]) {
      e.constant = elim[v].constant;
      for (const auto& [u, cu] : elim[v].terms) {
        if (reduced_index[u] >= 0) e.terms.emplace_back(reduced_index[u], cu);
      }
    } else if (reduced_index[v] >= 0) {
      e.terms.emplace_back(reduced_index[v], 1.0);
    }
  }
  *reduced = std::move(out);
  return SdpStatus::kOptimal;
}

// ---------------------------------------------------------------------------------------------
// CSDP

namespace {

/** CSDP's op_o keeps a static pointer to its work arrays: never run two solves at once. */
std::mutex& CsdpMutex() {
  static std::mutex mutex;
  return mutex;
}

template <typename T>
T* CAlloc(size_t count) {
  void* p = std::calloc(count == 0 ? 1 : count, sizeof(T));
  if (p == nullptr) throw std::bad_alloc();
  return static_cast<T*>(p);
}

/** Owns every allocation handed to CSDP and frees it with CSDP's own routines. */
struct CsdpData {
  int n{0};
  int k{0};
  blockmatrix C{0, nullptr};
  double* a{nullptr};
  constraintmatrix* constraints{nullptr};
  blockmatrix X{0, nullptr};
  blockmatrix Z{0, nullptr};
  double* y{nullptr};
  bool have_solution{false};  // X, y, Z allocated by initsoln

  blockmatrix work1{0, nullptr}, work2{0, nullptr}, work3{0, nullptr};
  blockmatrix bestx{0, nullptr}, bestz{0, nullptr}, cholxinv{0, nullptr}, cholzinv{0, nullptr};
  blockmatrix Zi{0, nullptr}, dZ{0, nullptr}, dX{0, nullptr};
  bool have_work{false};
  bool have_packed{false};
  bool have_steps{false};
  double* vec[8]{};
  double* diagO{nullptr};
  double* rhs{nullptr};
  double* dy{nullptr};
  double* dy1{nullptr};
  double* Fp{nullptr};
  double* besty{nullptr};
  double* O{nullptr};
  sparseblock** byblocks{nullptr};
  constraintmatrix fill{nullptr};
  bool have_fill{false};

  ~CsdpData() {
    if (have_fill) {
      sparseblock* p = fill.blocks;
      while (p != nullptr) {
        sparseblock* next = p->next;
        std::free(p->entries);
        std::free(p->iindices);
        std::free(p->jindices);
        std::free(p);
        p = next;
      }
    }
    std::free(byblocks);
    std::free(O);
    std::free(besty);
    std::free(Fp);
    std::free(dy1);
    std::free(dy);
    std::free(rhs);
    std::free(diagO);
    for (double* v : vec) std::free(v);
    if (have_steps) {
      free_mat(Zi);
      free_mat(dZ);
      free_mat(dX);
    }
    if (have_packed) {
      free_mat_packed(bestx);
      free_mat_packed(bestz);
      free_mat_packed(cholxinv);
      free_mat_packed(cholzinv);
    }
    if (have_work) {
      free_mat(work1);
      free_mat(work2);
      free_mat(work3);
    }
    if (have_solution) {
      // free_prob releases C, a, the constraints, X, y and Z.
      free_prob(n, k, C, a, constraints, X, y, Z);
      return;
    }
    if (constraints != nullptr) {
      for (int i = 1; i <= k; ++i) {
        sparseblock* p = constraints[i].blocks;
        while (p != nullptr) {
          sparseblock* next = p->next;
          std::free(p->entries);
          std::free(p->iindices);
          std::free(p->jindices);
          std::free(p);
          p = next;
        }
      }
      std::free(constraints);
    }
    std::free(a);
    if (C.blocks != nullptr) {
      for (int b = 1; b <= C.nblocks; ++b) std::free(C.blocks[b].data.vec);
      std::free(C.blocks);
    }
  }
};

SdpStatus StatusFromCsdp(int code) {
  switch (code) {
    case 0: return SdpStatus::kOptimal;
    case 1: return SdpStatus::kUnbounded;   // CSDP's primal (our dual) infeasible
    case 2: return SdpStatus::kInfeasible;  // CSDP's dual (our problem) infeasible
    case 3: return SdpStatus::kReducedAccuracy;
    case 4: return SdpStatus::kIterationLimit;
    default: return SdpStatus::kNumericalError;
  }
}

std::string CsdpCodeMessage(int code) {
  switch (code) {
    case 0: return "solved";
    case 1: return "CSDP: primal infeasible (our problem unbounded or infeasible)";
    case 2: return "CSDP: dual infeasible (our problem infeasible)";
    case 3: return "CSDP: solved with reduced accuracy";
    case 4: return "CSDP: maximum iterations reached";
    case 5: return "CSDP: stuck at edge of primal feasibility";
    case 6: return "CSDP: stuck at edge of dual feasibility";
    case 7: return "CSDP: lack of progress";
    case 8: return "CSDP: X, Z or O was singular";
    case 9: return "CSDP: NaN or Inf values";
    default: return "CSDP: return code " + std::to_string(code);
  }
}

}  // namespace

void SolveReducedWithCsdp(const ReducedSdp& reduced, const SdpOptions& options, Eigen::VectorXd* x,
                          SdpSolution* solution) {
  CsdpData d;
  const int k = reduced.num_variables;
  const int nb = static_cast<int>(reduced.block_sizes.size());
  int n = 0;
  for (int s : reduced.block_sizes) n += s;
  d.n = n;
  d.k = k;
  const int lp_block = reduced.has_lp_block ? nb - 1 : -1;

  // C = -F0 (CSDP's dual slack is Z = sum_i y_i A_i - C).
  d.C.nblocks = nb;
  d.C.blocks = CAlloc<blockrec>(static_cast<size_t>(nb) + 1);
  for (int b = 0; b < nb; ++b) {
    blockrec& r = d.C.blocks[b + 1];
    r.blocksize = reduced.block_sizes[b];
    if (b == lp_block) {
      r.blockcategory = DIAG;
      r.data.vec = CAlloc<double>(static_cast<size_t>(r.blocksize) + 1);
    } else {
      r.blockcategory = MATRIX;
      r.data.mat = CAlloc<double>(static_cast<size_t>(r.blocksize) * r.blocksize);
    }
  }
  for (const ReducedSdp::Entry& e : reduced.constant) {
    blockrec& r = d.C.blocks[e.block + 1];
    if (r.blockcategory == DIAG) {
      r.data.vec[e.row + 1] = -e.value;
    } else {
      const int s = r.blocksize;
      r.data.mat[static_cast<size_t>(e.col) * s + e.row] = -e.value;
      r.data.mat[static_cast<size_t>(e.row) * s + e.col] = -e.value;
    }
  }
  d.a = CAlloc<double>(static_cast<size_t>(k) + 1);
  for (int i = 0; i < k; ++i) d.a[i + 1] = reduced.objective(i);

  // Constraint matrices A_i = F_i, one sparse block per (variable, block).
  d.constraints = CAlloc<constraintmatrix>(static_cast<size_t>(k) + 1);
  std::vector<sparseblock*> last_by_block(static_cast<size_t>(nb) + 1, nullptr);
  d.byblocks = CAlloc<sparseblock*>(static_cast<size_t>(nb) + 1);
  for (int i = 0; i < k; ++i) {
    const auto& list = reduced.coefficients[i];
    sparseblock* tail = nullptr;
    for (size_t s = 0; s < list.size();) {
      size_t t = s;
      while (t < list.size() && list[t].block == list[s].block) ++t;
      const int count = static_cast<int>(t - s);
      auto* p = CAlloc<sparseblock>(1);
      p->entries = CAlloc<double>(static_cast<size_t>(count) + 1);
      p->iindices = CAlloc<int>(static_cast<size_t>(count) + 1);
      p->jindices = CAlloc<int>(static_cast<size_t>(count) + 1);
      p->numentries = count;
      p->blocknum = list[s].block + 1;
      p->blocksize = reduced.block_sizes[list[s].block];
      p->constraintnum = i + 1;
      for (int q = 0; q < count; ++q) {
        const ReducedSdp::Entry& e = list[s + q];
        p->entries[q + 1] = e.value;
        p->iindices[q + 1] = e.row + 1;
        p->jindices[q + 1] = e.col + 1;
      }
      // Dense handling in CSDP's O computation pays when the block is big relative to its
      // entries; the same trade-off as CSDP's easy_sdp, written here for our data.
      const bool is_diag = list[s].block == lp_block;
      const double bs = p->blocksize;
      p->issparse = (is_diag || count <= 5 ||
                     static_cast<double>(k) * count * count <= 0.125 * bs * bs * bs)
                        ? 1
                        : 0;
      if (tail == nullptr) {
        d.constraints[i + 1].blocks = p;
      } else {
        tail->next = p;
      }
      tail = p;
      // Chain blocks with the same number in increasing constraint order.
      sparseblock*& last = last_by_block[p->blocknum];
      if (last == nullptr) {
        d.byblocks[p->blocknum] = p;
      } else {
        last->nextbyblock = p;
      }
      last = p;
      s = t;
    }
  }

  alloc_mat(d.C, &d.work1);
  alloc_mat(d.C, &d.work2);
  alloc_mat(d.C, &d.work3);
  d.have_work = true;
  alloc_mat_packed(d.C, &d.bestx);
  alloc_mat_packed(d.C, &d.bestz);
  alloc_mat_packed(d.C, &d.cholxinv);
  alloc_mat_packed(d.C, &d.cholzinv);
  d.have_packed = true;
  alloc_mat(d.C, &d.Zi);
  alloc_mat(d.C, &d.dZ);
  alloc_mat(d.C, &d.dX);
  d.have_steps = true;
  const size_t nk = static_cast<size_t>(std::max(n, k)) + 1;
  for (double*& v : d.vec) v = CAlloc<double>(nk);
  d.diagO = CAlloc<double>(nk);
  d.rhs = CAlloc<double>(static_cast<size_t>(k) + 1);
  d.dy = CAlloc<double>(static_cast<size_t>(k) + 1);
  d.dy1 = CAlloc<double>(static_cast<size_t>(k) + 1);
  d.Fp = CAlloc<double>(static_cast<size_t>(k) + 1);
  d.besty = CAlloc<double>(static_cast<size_t>(k) + 1);
  const size_t ldam = (k % 2 == 0) ? static_cast<size_t>(k) + 1 : static_cast<size_t>(k);
  d.O = CAlloc<double>(ldam * ldam);

  makefill(k, d.C, d.constraints, &d.fill, d.work1, 0);
  d.have_fill = true;
  sort_entries(k, d.C, d.constraints);
  initsoln(n, k, d.C, d.a, d.constraints, &d.X, &d.y, &d.Z);
  d.have_solution = true;

  paramstruc params{};
  params.axtol = options.feasibility_tolerance;
  params.atytol = options.feasibility_tolerance;
  params.objtol = options.relative_gap;
  params.pinftol = 1.0e8;
  params.dinftol = 1.0e8;
  params.maxiter = options.max_iterations;
  params.minstepfrac = 0.90;
  params.maxstepfrac = 0.97;
  params.minstepp = 1.0e-8;
  params.minstepd = 1.0e-8;
  params.usexzgap = 1;
  params.tweakgap = 0;
  params.affine = 0;
  params.perturbobj = options.perturb_objective ? 1 : 0;
  params.fastmode = 0;

  double pobj = 0.0;
  double dobj = 0.0;
  int code = 0;
  {
    std::lock_guard<std::mutex> lock(CsdpMutex());
    code = sdp(n, k, d.C, d.a, reduced.objective_constant, d.constraints, d.byblocks, d.fill, d.X,
               d.y, d.Z, d.cholxinv, d.cholzinv, &pobj, &dobj, d.work1, d.work2, d.work3,
               d.vec[0], d.vec[1], d.vec[2], d.vec[3], d.vec[4], d.vec[5], d.vec[6], d.vec[7],
               d.diagO, d.bestx, d.besty, d.bestz, d.Zi, d.O, d.rhs, d.dZ, d.dX, d.dy, d.dy1,
               d.Fp, 0, params);
  }
  x->resize(k);
  for (int i = 0; i < k; ++i) (*x)(i) = d.y[i + 1];
  solution->csdp_return_code = code;
  solution->status = StatusFromCsdp(code);
  solution->message = CsdpCodeMessage(code);
  // CSDP: pobj = tr(C X) + offset (its primal, maximized: our lower bound), dobj = a'y + offset.
  solution->objective = dobj;
  solution->dual_bound = pobj;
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

}  // namespace clutterfly::sos
