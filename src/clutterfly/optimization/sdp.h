#pragma once
/** @file
The SDP front end: a small semidefinite-program builder in linear-matrix-inequality form,
    minimize    c'y + c0
    subject to  F_b(y) = F_b0 + sum_i y_i F_bi  is positive semidefinite   (each PSD block b),
                g_k(y) >= 0                                              (each scalar inequality),
                h_e(y) == 0                                              (each equality),
with free variables y. Solve() eliminates the equalities and unused variables (Reduce(), in
sdp_reduce.cc: Gaussian elimination with partial pivoting, row by row, which keeps the interior
of the remaining LMI non-empty for interior-point iterations), collects the scalar inequalities
into one diagonal (LP) block, and hands the reduced problem to one of two back ends
(SdpOptions::solver): CSDP (sdp_csdp.h, the reference) or the native interior point
(sdp_native.h), with an optional fall-back from the native solver to CSDP. This module builds no
planning program: the formulations live in planning/. */

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace clutterfly::optimization {

/** An affine expression  constant + sum_k coefficient_k * y[variable_k]. */
struct AffineExpr {
  double constant{0.0};
  std::vector<std::pair<int, double>> terms;

  AffineExpr() = default;
  /** A constant. */
  AffineExpr(double value) : constant(value) {}  // NOLINT: implicit on purpose

  /** The expression `coefficient * y[variable]`. */
  static AffineExpr Variable(int variable, double coefficient = 1.0);

  /** Adds `coefficient * y[variable]` (no merging of duplicates; they are summed on use). */
  AffineExpr& Add(int variable, double coefficient);
  AffineExpr& operator+=(const AffineExpr& other);
  AffineExpr& operator-=(const AffineExpr& other);
  AffineExpr& operator*=(double factor);

  /** Value at y. */
  double Evaluate(const Eigen::VectorXd& y) const;
};
AffineExpr operator+(AffineExpr a, const AffineExpr& b);
AffineExpr operator-(AffineExpr a, const AffineExpr& b);
AffineExpr operator*(double factor, AffineExpr a);

/** Outcome of SdpProblem::Solve(). */
enum class SdpStatus {
  kOptimal,          ///< CSDP return code 0
  kReducedAccuracy,  ///< CSDP code 3: solved, but not to full accuracy
  kInfeasible,       ///< the LMI has no solution (CSDP code 2, or inconsistent equalities)
  kUnbounded,        ///< the objective is unbounded below (CSDP code 1, or a free direction)
  kIterationLimit,   ///< CSDP code 4
  kNumericalError,   ///< CSDP codes 5 to 10 (stuck at the edge of feasibility, singular, NaN)
};
std::string ToString(SdpStatus status);

/** Which solver SdpProblem::Solve() uses. */
enum class SdpSolver {
  /** CSDP (libsdp): dense Schur complement, the reference. */
  kCsdp,
  /** Our own interior-point method with a sparse Schur complement (native_sdp.h): much faster
  for many small blocks; cross-checked against CSDP in the tests. */
  kNative,
};

/** Solver settings. For CSDP they fill its `paramstruc` (the others keep CSDP's defaults); the
native solver uses the same tolerances with the same meaning. */
struct SdpOptions {
  SdpSolver solver{SdpSolver::kCsdp};
  /** Relative duality gap at which CSDP stops (its objtol); must be positive. */
  double relative_gap{1e-8};
  /** Relative primal and dual infeasibility at which CSDP stops (axtol, atytol); positive. */
  double feasibility_tolerance{1e-8};
  /** Iteration limit (>= 1). */
  int max_iterations{100};
  /** CSDP's objective perturbation (perturbobj); on by default as in CSDP. */
  bool perturb_objective{true};
  /** With the native solver: if it ends in kNumericalError, kIterationLimit or kUnbounded, solve
  again with CSDP and return CSDP's answer (the message says so). */
  bool fallback_to_csdp{true};
};

/** What SdpProblem::Solve() returns. */
struct SdpSolution {
  SdpStatus status{SdpStatus::kNumericalError};
  /** CSDP's return code (-1 when CSDP was not called). */
  int csdp_return_code{-1};
  /** All variables (eliminated ones recovered from the equalities). Filled for kOptimal,
  kReducedAccuracy, kIterationLimit and kNumericalError (CSDP's best iterate). */
  Eigen::VectorXd y;
  /** c'y + c0 at y. */
  double objective{0.0};
  /** CSDP's primal objective (the dual bound): a lower bound on the optimum when its
  multipliers are feasible; equal to `objective` within relative_gap at kOptimal. */
  double dual_bound{0.0};
  /** F_b(y) for every PSD block, recomputed from y in the order the blocks were added. */
  std::vector<Eigen::MatrixXd> block_values;
  /** g_k(y) for every scalar inequality, in the order added. */
  Eigen::VectorXd inequality_values;
  /** Number of variables left after eliminating equalities (CSDP's constraint count). */
  int reduced_variables{0};
  /** Wall time of Solve() in seconds. */
  double solve_seconds{0.0};
  /** Interior-point iterations (native solver; 0 for CSDP, which does not report them). */
  int iterations{0};
  std::string message;
};

/** The problem after elimination of equalities and of unused variables: the form handed to
an SDP solver (exposed so that tests can hand the same data to an independent solver).

Blocks 0..num_psd_blocks-1 are PSD blocks of the given sizes; if has_lp_block, one more
diagonal block of size lp_size follows (each diagonal entry >= 0). Each block is
constant + sum_i x_i * coefficient_i, with x the reduced variables. */
struct ReducedSdp {
  struct Entry {
    int block;
    int row;     ///< row <= col; for the LP block row == col
    int col;
    double value;
  };
  int num_variables{0};
  std::vector<int> block_sizes;  ///< PSD blocks, then the LP block (if any)
  bool has_lp_block{false};
  /** Objective c (reduced) and constant. */
  Eigen::VectorXd objective;
  double objective_constant{0.0};
  /** Constant parts, upper triangle (row <= col). */
  std::vector<Entry> constant;
  /** coefficients[i]: the entries of F_i for reduced variable i, upper triangle, sorted. */
  std::vector<std::vector<Entry>> coefficients;
  /** Full y: y[v] = expansion[v] evaluated at the reduced variables x. */
  std::vector<AffineExpr> expansion;
};

/** Builds and solves an SDP in the form of the file comment. Not thread-safe for concurrent
modification; distinct problems may be solved from different threads. */
class SdpProblem {
 public:
  /** Adds `count` free variables (count >= 0); returns the index of the first.
  @throws std::invalid_argument if count < 0. */
  int AddVariables(int count);
  int num_variables() const { return num_variables_; }

  /** Adds `coefficient * y[variable]` to the objective (minimized).
  @throws std::invalid_argument if variable is out of range or coefficient not finite. */
  void AddObjective(int variable, double coefficient);
  /** Adds a constant to the objective. */
  void AddObjectiveConstant(double value);

  /** Adds a PSD block of the given size (>= 1), initially zero; returns its index.
  @throws std::invalid_argument if size < 1. */
  int AddPsdBlock(int size);
  int num_psd_blocks() const { return static_cast<int>(block_sizes_.size()); }
  int block_size(int block) const { return block_sizes_.at(block); }

  /** Adds `expr` to entry (row, col) of `block` and, if row != col, to (col, row) too.
  @throws std::invalid_argument if the block, the indices or a variable are out of range, or a
  coefficient is not finite (the message names which). */
  void AddToBlock(int block, int row, int col, const AffineExpr& expr);

  /** Adds the scalar constraint expr >= 0; returns its index.
  @throws std::invalid_argument as AddToBlock(). */
  int AddNonnegative(const AffineExpr& expr);
  int num_inequalities() const { return static_cast<int>(inequalities_.size()); }

  /** Adds the constraint expr == 0. @throws std::invalid_argument as AddToBlock(). */
  void AddEquality(const AffineExpr& expr);
  int num_equalities() const { return static_cast<int>(equalities_.size()); }

  /** Eliminates the equalities and unused variables. Returns the status kOptimal on success,
  kInfeasible if the equalities are inconsistent (relative tolerance 1e-9), kUnbounded if a
  variable with a nonzero objective appears in no block. */
  SdpStatus Reduce(ReducedSdp* reduced) const;

  /** Reduces and solves with the back end of options.solver (falling back to CSDP as
  options.fallback_to_csdp says). @throws std::invalid_argument if an option is out of range. */
  [[nodiscard]] SdpSolution Solve(const SdpOptions& options = {}) const;

  /** Recomputes every block and inequality at a given full y (size num_variables()). */
  void EvaluateConstraints(const Eigen::VectorXd& y, std::vector<Eigen::MatrixXd>* blocks,
                           Eigen::VectorXd* inequalities) const;

 private:
  struct Term {
    int block;  ///< PSD block index, or -1 - k for inequality k
    int row;
    int col;
    int variable;  ///< -1 for the constant
    double value;
  };
  void CheckExpr(const AffineExpr& expr, const char* what) const;
  void AppendTerms(int block, int row, int col, const AffineExpr& expr);

  int num_variables_{0};
  std::vector<double> objective_;
  double objective_constant_{0.0};
  std::vector<int> block_sizes_;
  std::vector<Term> terms_;
  std::vector<AffineExpr> inequalities_;
  std::vector<AffineExpr> equalities_;
};



}  // namespace clutterfly::optimization
