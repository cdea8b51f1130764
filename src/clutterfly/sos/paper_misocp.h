#pragma once
/** @file
The paper's mixed-integer program (Deits and Tedrake 2015; Landry et al. 2016, Sec. IV-B):
degree-3 pieces, binary H (regions x pieces) with one region per piece (eq. 6), big-M
sum-of-squares containment (eq. 14; for a cubic two 2x2 PSD Gram matrices per face, i.e.
rotated second-order cones), continuity to d-1, cost on the squared third derivative. Solved by
branch-and-bound over CSDP relaxations. Kept as the reference "paper mode". */

#include <functional>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/sos/polynomial_program.h"

namespace clutterfly::sos {

struct PaperMisocpProgress {
  int nodes_explored{0};
  double incumbent{0.0};     ///< +inf if none yet
  double lower_bound{0.0};
  double elapsed_seconds{0.0};
};

struct PaperMisocpOptions {
  /** Stop when (incumbent - bound) / |incumbent| <= this. Paper/ICRA 2015: 1 %. */
  double relative_gap{1e-2};
  /** Seconds; must be positive. */
  double time_limit{60.0};
  /** Big-M (metres): must exceed any face violation of any piece; the default is computed from
  the bounding box of all regions if <= 0. */
  double big_m{0.0};
  /** allowed[j] lists the regions piece j may use (empty: all). */
  std::vector<std::vector<int>> allowed_regions;
  /** Called after every node (from the solving thread). */
  std::function<void(const PaperMisocpProgress&)> progress;
};

struct PaperMisocpResult {
  SolveStatus status{SolveStatus::kNumericalError};
  /** Region index of each piece (empty if no solution). */
  std::vector<int> assignment;
  /** (degree+1) x 3 Bernstein control points per piece. */
  std::vector<Eigen::MatrixXd> control_points;
  double cost{0.0};
  double lower_bound{0.0};
  double relative_gap{0.0};
  int nodes_explored{0};
  double solve_seconds{0.0};
  std::string message;
};

/** @throws std::invalid_argument on inconsistent sizes (spec.degree must be 3). */
[[nodiscard]] PaperMisocpResult SolvePaperMisocp(const ChainSpec& spec,
                                                 const std::vector<geometry::HPolytope>& regions,
                                                 const PaperMisocpOptions& options = {});

}  // namespace clutterfly::sos
