#pragma once
/** @file
Maximum-volume ellipsoid inscribed in a 3-D polytope: the ellipsoid step of IRIS (Deits and
Tedrake, "Computing large convex regions of obstacle-free space through semidefinite
programming", WAFR 2014, section 3.2).

Problem, for P = {x : A x <= b} with unit rows a_i:

    maximize    log det C
    subject to  ||C a_i|| + a_i.d <= b_i   (i = 1..m),   C symmetric positive definite,

whose solution {C u + d : ||u|| <= 1} is the largest ellipsoid inside P (the constraint for face
i is exactly "the ellipsoid lies on the inner side of face i").

Method: a primal-dual interior-point method of our own for this second-order-cone program with a
log-det objective. Each face contributes one 4-dimensional Lorentz cone (b_i - a_i.d, C a_i); the
Newton system uses Nesterov-Todd scaling and Mehrotra's predictor-corrector, and is reduced to
one 9 x 9 positive-definite system (6 entries of C, 3 of d) per solve, with analytic
derivatives. Its assembly costs O(m) with a small constant: the cones' scaling matrices are
rank-one plus a fixed part, and the fixed parts of all faces sum into one 3 x 3 matrix. The
per-face arithmetic runs on faces stored as structure-of-arrays, two faces per SIMD register;
the 3 x 3 and 9 x 9 algebra uses fixed-size Eigen types. The iteration runs in the affine frame
of the starting ellipsoid (where that ellipsoid is the unit ball), so thin polytopes are as well
conditioned as round ones once a warm start is known; the cold start is the Dikin ellipsoid at
the analytic centre, which has the polytope's shape.

Guarantees: every iterate is strictly inside (||C a_i|| + a_i.d < b_i for every face and C
positive definite), so the returned ellipsoid never leaves P whatever the status. On kOptimal the
duality gap bounds how far the volume is from the optimum: log(optimal volume / volume) <= gap (up to
the dual residual, which is driven below the tolerance too). Duplicate and redundant faces are
harmless (they only add cones). */

#include <Eigen/Core>

namespace clutterfly::regions {

/** Outcome of SolveMvie(). The ellipsoid in the result is inside the polytope in every case
where it is returned (kOptimal, kIterationLimit, kNumericalFailure). */
enum class MvieStatus {
  /** Duality gap and dual residual below MvieOptions::tolerance. */
  kOptimal,
  /** MvieOptions::max_iterations reached first; the ellipsoid is feasible, possibly suboptimal. */
  kIterationLimit,
  /** The polytope has no interior: its Chebyshev radius is at most MvieOptions::min_radius (it
  is empty or flat). The ellipsoid in the result is meaningless (C = 0). */
  kEmpty,
  /** The polytope is unbounded (it holds a ball of radius max_radius, or the ellipsoid grew
  past max_radius along some axis). C and d are the last feasible iterate. */
  kUnbounded,
  /** The Newton system lost positive definiteness or produced a non-finite step; the last
  (feasible) iterate is returned. Never seen on valid input; reported, not hidden. */
  kNumericalFailure,
};

/** "optimal", "iteration limit", "empty", "unbounded", "numerical failure". */
const char* ToString(MvieStatus status);

/** Options for SolveMvie(). */
struct MvieOptions {
  /** Target duality gap on log det C: at kOptimal the volume is within a relative
  (1 - exp(-tolerance)) ~ tolerance of the maximum. Also the bound on the scaled dual residual.
  Must be in (0, 0.1]. */
  double tolerance{1e-8};
  /** Newton (predictor-corrector) iterations at most; must be positive. */
  int max_iterations{100};
  /** Fraction of the step to the boundary of the cones taken at each iteration; in (0, 1). */
  double step_fraction{0.99};
  /** A warm-start ellipsoid is scaled about its centre to this fraction of the largest scale
  that keeps it inside the polytope, so the first iterate is strictly inside; in (0, 1). */
  double warm_start_shrink{0.9};
  /** A polytope whose largest inscribed ball has radius (metres) at most this counts as
  having no interior (kEmpty); must be positive. */
  double min_radius{1e-12};
  /** Radius (metres) beyond which the polytope counts as unbounded (kUnbounded); must exceed
  min_radius. */
  double max_radius{1e9};
};

/** Result of SolveMvie(). The ellipsoid is {C u + d : ||u|| <= 1}. */
struct MvieResult {
  MvieStatus status{MvieStatus::kNumericalFailure};
  /** Symmetric positive definite shape matrix (metres), zero on kEmpty. */
  Eigen::Matrix3d C{Eigen::Matrix3d::Zero()};
  /** Centre (metres). */
  Eigen::Vector3d d{Eigen::Vector3d::Zero()};
  /** log det C (log of metres^3); the volume is (4/3) pi exp(log_det). -infinity on kEmpty. */
  double log_det{0.0};
  /** Volume (4/3) pi det C in m^3. */
  double volume{0.0};
  /** Final duality gap (sum of cone inner products); bounds log(optimal volume / volume) at kOptimal. */
  double duality_gap{0.0};
  /** Interior-point iterations taken. */
  int iterations{0};
  /** True if the given warm start was used (its centre was strictly inside), false if the
  solver started from the Chebyshev ball instead. */
  bool warm_started{false};
};

/** Maximum-volume ellipsoid inscribed in {x : A x <= b}, from the Chebyshev ball (the centre of
the largest inscribed ball, found by an LP).
@param A m x 3 face normals (any positive length; rows are normalized internally).
@param b m offsets (metres).
@throws std::invalid_argument if A.rows() != b.size() ("A has 5 rows but b has 4 entries"), if
an entry is not finite (naming the row), if a row of A has norm below 1e-12 (naming the row), or
if an option is out of range (naming the option, its value and the range). */
[[nodiscard]] MvieResult SolveMvie(const Eigen::Ref<const Eigen::MatrixX3d>& A,
                                   const Eigen::Ref<const Eigen::VectorXd>& b,
                                   const MvieOptions& options = {});

/** As above, warm-started from the ellipsoid {C0 u + d0}: if d0 is strictly inside, the start
is that ellipsoid scaled about d0 to warm_start_shrink of the largest scale that fits (it may
grow or shrink); otherwise the Chebyshev ball is used (MvieResult::warm_started says which).
@throws std::invalid_argument as above, or if C0 or d0 is not finite or C0 is not symmetric
positive definite ("warm start C0 is not symmetric positive definite"). */
[[nodiscard]] MvieResult SolveMvie(const Eigen::Ref<const Eigen::MatrixX3d>& A,
                                   const Eigen::Ref<const Eigen::VectorXd>& b,
                                   const Eigen::Matrix3d& C0, const Eigen::Vector3d& d0,
                                   const MvieOptions& options = {});

}  // namespace clutterfly::regions
