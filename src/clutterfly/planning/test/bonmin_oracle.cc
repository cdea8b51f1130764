#include "bonmin_oracle.h"

#include <cmath>
#include <map>

#include <BonBonminSetup.hpp>
#include <BonCbc.hpp>
#include <BonTMINLP.hpp>

namespace clutterfly::planning::testing {

namespace {

using Ipopt::Index;
using Ipopt::Number;

/** Linear row: sparse coefficients, lower and upper bound. */
struct Row {
  std::map<int, double> coef;
  double lo;
  double hi;
};

class BigMProgram : public Bonmin::TMINLP {
 public:
  explicit BigMProgram(const BonminInstance& in) : in_(in) {
    N_ = in.num_pieces;
    R_ = static_cast<int>(in.regions.size());
    num_p_ = 12 * N_;
    n_ = num_p_ + R_ * N_;
    // Continuity of derivatives 0..2 between pieces, per axis; Bernstein rows of a cubic.
    const double d0[4] = {0, 0, 0, 1}, d1[4] = {0, 0, -3, 3}, d2[4] = {0, 6, -12, 6};
    const double s0[4] = {1, 0, 0, 0}, s1[4] = {-3, 3, 0, 0}, s2[4] = {6, -12, 6, 0};
    const double* end_rows[3] = {d0, d1, d2};
    const double* start_rows[3] = {s0, s1, s2};
    for (int j = 0; j + 1 < N_; ++j) {
      for (int o = 0; o < 3; ++o) {
        for (int a = 0; a < 3; ++a) {
          Row r{{}, 0.0, 0.0};
          for (int k = 0; k < 4; ++k) {
            if (end_rows[o][k] != 0) r.coef[P(j, k, a)] += end_rows[o][k];
            if (start_rows[o][k] != 0) r.coef[P(j + 1, k, a)] -= start_rows[o][k];
          }
          rows_.push_back(r);
        }
      }
    }
    for (int o = 0; o < 3; ++o) {
      for (int a = 0; a < 3; ++a) {
        Row rs{{}, o == 0 ? in.start(a) : 0.0, o == 0 ? in.start(a) : 0.0};
        Row rg{{}, o == 0 ? in.goal(a) : 0.0, o == 0 ? in.goal(a) : 0.0};
        for (int k = 0; k < 4; ++k) {
          if (start_rows[o][k] != 0) rs.coef[P(0, k, a)] += start_rows[o][k];
          if (end_rows[o][k] != 0) rg.coef[P(N_ - 1, k, a)] += end_rows[o][k];
        }
        rows_.push_back(rs);
        rows_.push_back(rg);
      }
    }
    for (int j = 0; j < N_; ++j) {
      Row r{{}, 1.0, 1.0};
      for (int q = 0; q < R_; ++q) r.coef[H(q, j)] = 1.0;
      rows_.push_back(r);
    }
    for (int q = 0; q < R_; ++q) {
      const auto& reg = in.regions[q];
      for (int l = 0; l < reg.num_faces(); ++l) {
        for (int j = 0; j < N_; ++j) {
          for (int k = 0; k < 4; ++k) {
            Row r{{}, -1e19, reg.b()(l) + in.big_m - in.margin};
            for (int a = 0; a < 3; ++a) {
              if (reg.A()(l, a) != 0.0) r.coef[P(j, k, a)] = reg.A()(l, a);
            }
            r.coef[H(q, j)] = in.big_m;
            rows_.push_back(r);
          }
        }
      }
    }
    // Objective Hessian: per piece and axis, 2 * 36 w w' with w = (-1, 3, -3, 1).
    const double w[4] = {-1, 3, -3, 1};
    for (int j = 0; j < N_; ++j) {
      for (int a = 0; a < 3; ++a) {
        for (int k = 0; k < 4; ++k) {
          for (int m = 0; m <= k; ++m) hess_[{P(j, k, a), P(j, m, a)}] += 72.0 * w[k] * w[m];
        }
      }
    }
  }

  int P(int j, int k, int a) const { return (j * 4 + k) * 3 + a; }
  int H(int q, int j) const { return num_p_ + q * N_ + j; }

  bool get_variables_types(Index n, VariableType* types) override {
    for (int i = 0; i < n; ++i) types[i] = i < num_p_ ? CONTINUOUS : BINARY;
    return true;
  }
  bool get_variables_linearity(Index n, Ipopt::TNLP::LinearityType* types) override {
    for (int i = 0; i < n; ++i) types[i] = i < num_p_ ? Ipopt::TNLP::NON_LINEAR : Ipopt::TNLP::LINEAR;
    return true;
  }
  bool get_constraints_linearity(Index m, Ipopt::TNLP::LinearityType* types) override {
    for (int i = 0; i < m; ++i) types[i] = Ipopt::TNLP::LINEAR;
    return true;
  }
  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h,
                    Ipopt::TNLP::IndexStyleEnum& style) override {
    n = n_;
    m = static_cast<Index>(rows_.size());
    nnz_jac = 0;
    for (const Row& r : rows_) nnz_jac += static_cast<Index>(r.coef.size());
    nnz_h = static_cast<Index>(hess_.size());
    style = Ipopt::TNLP::C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    for (int i = 0; i < n; ++i) {
      xl[i] = i < num_p_ ? -1e19 : 0.0;
      xu[i] = i < num_p_ ? 1e19 : 1.0;
    }
    for (int i = 0; i < m; ++i) {
      gl[i] = rows_[i].lo;
      gu[i] = rows_[i].hi;
    }
    return true;
  }
  bool get_starting_point(Index n, bool, Number* x, bool, Number*, Number*, Index, bool,
                          Number*) override {
    // Straight line from start to goal, equal weights on the regions.
    for (int j = 0; j < N_; ++j) {
      for (int k = 0; k < 4; ++k) {
        const double s = (j + k / 3.0) / N_;
        for (int a = 0; a < 3; ++a) x[P(j, k, a)] = (1 - s) * in_.start(a) + s * in_.goal(a);
      }
    }
    for (int i = num_p_; i < n; ++i) x[i] = 1.0 / R_;
    return true;
  }
  bool eval_f(Index, const Number* x, bool, Number& f) override {
    f = 0.0;
    for (int j = 0; j < N_; ++j) {
      for (int a = 0; a < 3; ++a) {
        const double v = x[P(j, 3, a)] - 3 * x[P(j, 2, a)] + 3 * x[P(j, 1, a)] - x[P(j, 0, a)];
        f += 36.0 * v * v;
      }
    }
    return true;
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* g) override {
    for (int i = 0; i < n; ++i) g[i] = 0.0;
    const double w[4] = {-1, 3, -3, 1};
    for (int j = 0; j < N_; ++j) {
      for (int a = 0; a < 3; ++a) {
        const double v = x[P(j, 3, a)] - 3 * x[P(j, 2, a)] + 3 * x[P(j, 1, a)] - x[P(j, 0, a)];
        for (int k = 0; k < 4; ++k) g[P(j, k, a)] += 72.0 * v * w[k];
      }
    }
    return true;
  }
  bool eval_g(Index, const Number* x, bool, Index m, Number* g) override {
    for (int i = 0; i < m; ++i) {
      double s = 0.0;
      for (const auto& [c, v] : rows_[i].coef) s += v * x[c];
      g[i] = s;
    }
    return true;
  }
  bool eval_jac_g(Index, const Number*, bool, Index m, Index, Index* irow, Index* jcol,
                  Number* values) override {
    int e = 0;
    for (int i = 0; i < m; ++i) {
      for (const auto& [c, v] : rows_[i].coef) {
        if (values == nullptr) {
          irow[e] = i;
          jcol[e] = c;
        } else {
          values[e] = v;
        }
        ++e;
      }
    }
    return true;
  }
  bool eval_h(Index, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index,
              Index* irow, Index* jcol, Number* values) override {
    int e = 0;
    for (const auto& [ij, v] : hess_) {
      if (values == nullptr) {
        irow[e] = ij.first;
        jcol[e] = ij.second;
      } else {
        values[e] = obj_factor * v;
      }
      ++e;
    }
    return true;
  }
  bool eval_gi(Index, const Number* x, bool, Index i, Number& gi) override {
    gi = 0.0;
    for (const auto& [c, v] : rows_[i].coef) gi += v * x[c];
    return true;
  }
  bool eval_grad_gi(Index, const Number*, bool, Index i, Index& nele, Index* jcol,
                    Number* values) override {
    nele = static_cast<Index>(rows_[i].coef.size());
    int e = 0;
    for (const auto& [c, v] : rows_[i].coef) {
      if (values == nullptr) {
        jcol[e] = c;
      } else {
        values[e] = v;
      }
      ++e;
    }
    return true;
  }
  void finalize_solution(SolverReturn status, Index n, const Number* x, Number obj) override {
    status_ = status;
    if (x != nullptr) x_.assign(x, x + n);
    obj_ = obj;
  }
  const BranchingInfo* branchingInfo() const override { return nullptr; }
  const SosInfo* sosConstraints() const override { return nullptr; }

  SolverReturn status_{MINLP_ERROR};
  std::vector<double> x_;
  double obj_{0.0};
  int N_{0}, R_{0}, num_p_{0}, n_{0};

 private:
  BonminInstance in_;
  std::vector<Row> rows_;
  std::map<std::pair<int, int>, double> hess_;
};

}  // namespace

BonminResult SolveWithBonmin(const BonminInstance& instance, const std::string& algorithm,
                             double time_limit_seconds) {
  Ipopt::SmartPtr<BigMProgram> program = new BigMProgram(instance);
  Bonmin::BonminSetup setup;
  setup.initializeOptionsAndJournalist();
  auto opts = setup.options();
  opts->SetStringValue("bonmin.algorithm", algorithm);
  opts->SetStringValue("bonmin.variable_selection", "most-fractional");
  opts->SetNumericValue("bonmin.time_limit", time_limit_seconds);
  opts->SetNumericValue("bonmin.allowable_fraction_gap", 1e-7);
  opts->SetNumericValue("bonmin.allowable_gap", 1e-9);
  opts->SetStringValue("check_derivatives_for_naninf", "yes");
  opts->SetIntegerValue("bonmin.bb_log_level", 0);
  opts->SetIntegerValue("bonmin.nlp_log_level", 0);
  opts->SetIntegerValue("bonmin.lp_log_level", 0);
  opts->SetIntegerValue("bonmin.milp_log_level", 0);
  opts->SetIntegerValue("bonmin.oa_log_level", 0);
  opts->SetIntegerValue("print_level", 0);
  opts->SetStringValue("sb", "yes");
  opts->SetNumericValue("tol", 1e-9);
  setup.initialize(Ipopt::GetRawPtr(program));
  Bonmin::Bab bab;
  bab(setup);
  BonminResult out;
  const auto status = bab.mipStatus();
  out.status = status == Bonmin::Bab::FeasibleOptimal ? "optimal"
               : status == Bonmin::Bab::ProvenInfeasible ? "infeasible"
               : status == Bonmin::Bab::Feasible ? "feasible"
                                                 : "no solution";
  out.infeasible = status == Bonmin::Bab::ProvenInfeasible;
  if (status != Bonmin::Bab::FeasibleOptimal || bab.bestSolution() == nullptr) return out;
  out.solved = true;
  out.cost = bab.bestObj();
  const double* x = bab.bestSolution();
  const int N = instance.num_pieces;
  const int R = static_cast<int>(instance.regions.size());
  for (int j = 0; j < N; ++j) {
    Eigen::MatrixXd P(4, 3);
    for (int k = 0; k < 4; ++k) {
      for (int a = 0; a < 3; ++a) P(k, a) = x[(j * 4 + k) * 3 + a];
    }
    out.control_points.push_back(P);
    int best = 0;
    for (int q = 1; q < R; ++q) {
      if (x[12 * N + q * N + j] > x[12 * N + best * N + j]) best = q;
    }
    out.assignment.push_back(best);
  }
  return out;
}

}  // namespace clutterfly::planning::testing
