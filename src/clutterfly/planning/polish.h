#pragma once
/** @file
Fixed-assignment polish: with every piece's region fixed, the minimum-snap chain of degree-d
pieces with sum-of-squares containment (paper eq. 13-15), solved as an SDP (by the native
interior-point solver of native_sdp.h by default, or by CSDP; see PolishOptions::solver). */

#include <vector>

#include <Eigen/Core>

#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/planning/chain_spec.h"
#include "clutterfly/planning/dynamic_limits.h"
#include "clutterfly/optimization/sdp.h"

namespace clutterfly::planning {

struct PolishOptions {
  /** Relative duality-gap target passed to CSDP. */
  double relative_gap{1e-8};
  /** Containment margin (metres): each face polynomial must satisfy b - a.p(s) >= margin. A
  small positive margin keeps the exact certificate valid despite solver round-off. */
  double margin{1e-6};
  /** Lazy face generation: solve with the faces violated so far only, check every face
  exactly (real roots of the derivative), add the violated ones and solve again until none is
  violated. The answer is the optimum of the full program (each round is a relaxation of it and
  the last one is feasible for it); faces never added are certified by the exact check rather
  than by a Gram matrix. false: every face in one SDP. */
  bool lazy_faces{true};
  /** Lazy faces: a chain expected to lie close to the answer (for example the assignment's,
  (d+1) x 3 Bernstein control points per piece of any degree; empty for none). Faces whose
  exact slack along it is below hint_slack start in the SDP, which saves the first rounds
  (the first round is otherwise the unconstrained chain). The answer does not depend on it. */
  std::vector<Eigen::MatrixXd> hint;
  /** Metres; see hint. The default is wide enough that on the courses the first SDP already
  holds every face the answer needs (BENCHMARKS.md, planning). */
  double hint_slack{0.02};
  /** SDP solver: the native sparse interior-point method (default; much faster than CSDP on
  these many-small-block programs, BENCHMARKS.md; falls back on CSDP if it fails) or CSDP itself
  (the reference). */
  optimization::SdpSolver solver{optimization::SdpSolver::kNative};
  /** Dynamic limits imposed as constraints (ChainProgram::AddDynamicLimits: sufficient convex
  conditions on the derivative control points in physical time, so that ProveDynamicLimits()
  finds the result within them). Default: all infinite, nothing added. Without
  spec.durations the pieces last 1 s each. */
  DynamicLimits limits;
  /** Relative tightening (>= 0, < 1) of every finite limit against solver round-off. */
  double limit_margin{1e-6};
};

struct PolishResult {
  SolveStatus status{SolveStatus::kNumericalError};
  /** One (degree+1) x 3 matrix of Bernstein control points per piece (s in [0, 1]). */
  std::vector<Eigen::MatrixXd> control_points;
  /** The objective value (sum of integrals of squared cost derivative). */
  double cost{0.0};
  /** Smallest eigenvalue over all Gram matrices at the solution (>= -tolerance when valid). */
  double min_gram_eigenvalue{0.0};
  /** Wall time of the solve (seconds). */
  double solve_seconds{0.0};
  std::string message;
  /** Smallest exact slack min_s (b - a.p_j(s)) over every piece and every face of its region
  (metres; >= 0 whenever the status is kOptimal or kFeasible). */
  double min_face_slack{0.0};
  /** Number of CSDP solves (rounds of lazy face generation). */
  int sdp_solves{0};
  /** Faces with an SOS certificate in the final SDP, and faces in all (sum over pieces). */
  int faces_in_sdp{0};
  int faces_total{0};
};

/** Solves the polish. `regions[j]` is the region of piece j (size must equal spec.num_pieces).
Statuses: kOptimal (the SDP solver converged, containment verified exactly), kFeasible (the
solver reached reduced accuracy only; containment verified, cost optimal to about 1e-6), kInfeasible (no chain of this spec fits the
regions), kNumericalError (CSDP failed, or the exact check found a face violated).
min_gram_eigenvalue is +infinity when the final SDP has no face.
@throws std::invalid_argument on inconsistent sizes or indices (message names the field), on an
invalid spec (see ValidateChainSpec in chain_program.h), if options.relative_gap is not
positive or options.margin is negative or not finite, if options.limits is invalid (see
ValidateDynamicLimits) or options.limit_margin is outside [0, 1). */
[[nodiscard]] PolishResult SolveSosPolish(const ChainSpec& spec,
                                          const std::vector<geometry::HPolytope>& regions,
                                          const PolishOptions& options = {});

}  // namespace clutterfly::planning
