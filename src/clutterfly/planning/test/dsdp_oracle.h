#pragma once
/** @file
DSDP (Benson and Ye; Debian libdsdp-dev) as an independent SDP solver for tests only. */

#include <Eigen/Core>

#include "clutterfly/optimization/sdp.h"

namespace clutterfly::planning::testing {

/** Solves the reduced problem with DSDP. Returns false unless DSDP reports convergence with a
primal-dual feasible pair. x: reduced variables; objective: c'x + c0. */
bool SolveWithDsdp(const optimization::ReducedSdp& reduced, Eigen::VectorXd* x, double* objective);

}  // namespace clutterfly::planning::testing
