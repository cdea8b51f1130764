#pragma once
/** @file
A primal-dual interior-point SDP solver of our own for the reduced LMI problem of sdp.h,

    minimize c'x + c0  subject to  S(x) = F0 + sum_i x_i F_i psd (block diagonal),

written for the shape of sum-of-squares trajectory programs: many small PSD blocks (2x2 and
3x3 Gram matrices, small epigraph blocks), scalar inequalities, and variables that each touch a
few blocks. CSDP forms and factors the Schur complement M_ij = tr(F_i X F_j S^-1) as a dense
k x k matrix (O(k^3) per iteration, k ~ 6 per face); here M is assembled block by block into a
sparse matrix and factored by a sparse LDL' with AMD ordering, so an iteration costs about
linear time in the number of faces.

Method: infeasible-start path following with the HKM (H..K..M) search direction and Mehrotra's
predictor-corrector (Helmberg, Rendl, Vanderbei and Wolkowicz 1996, the same direction as
CSDP), separate primal and dual step lengths, iterative refinement of the Newton system, and
CSDP's measures for infeasibility certificates (-<F0, X> / ||A(X)|| > 1e8: the LMI is
infeasible). Stops at the relative gap and feasibility tolerances of SdpOptions. */

#include <Eigen/Core>

#include "clutterfly/optimization/sdp.h"

namespace clutterfly::optimization {

/** Solves a reduced problem with the native solver; same contract as SolveReducedWithCsdp()
(x: reduced variables; status, objective, dual_bound, message and an iteration count in
csdp_return_code's place: -1, since CSDP is not called). */
void SolveReducedNative(const ReducedSdp& reduced, const SdpOptions& options, Eigen::VectorXd* x,
                        SdpSolution* solution);

}  // namespace clutterfly::optimization
