#pragma once
/** @file
The CSDP back end of SdpProblem::Solve() (Borchers, "CSDP, a C library for semidefinite
programming", Optim. Methods Softw. 1999). The reduced problem is CSDP's dual form
(min a'y s.t. A'(y) - C = Z psd), so free variables need no splitting. CSDP is called through
its lower-level `sdp()` routine with parameters set in code: no `param.csdp` is read from the
working directory and nothing is printed. CSDP keeps one piece of global state (a static
work-array pointer in its `op_o` routine), so calls into CSDP are serialized by a process-wide
mutex; building and post-processing run in parallel. All memory CSDP allocates is released
before the call returns. */

#include <Eigen/Core>

#include "clutterfly/optimization/sdp.h"

namespace clutterfly::optimization {

/** Solves a reduced problem with CSDP. On return, x holds the
reduced variables (CSDP's y) and the status/return code/objectives are set in `solution`
(y, block_values and inequality_values are left to the caller). */
void SolveReducedWithCsdp(const ReducedSdp& reduced, const SdpOptions& options, Eigen::VectorXd* x,
                          SdpSolution* solution);

}  // namespace clutterfly::optimization
