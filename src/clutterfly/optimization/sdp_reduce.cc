// SdpProblem::Reduce(): elimination of the equalities and of unused variables (sdp.h).
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Eigenvalues>

#include "clutterfly/optimization/sdp.h"

namespace clutterfly::optimization {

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


}  // namespace clutterfly::optimization
