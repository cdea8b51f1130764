#pragma once
/** @file
Bonmin (COIN-OR, EPL; Debian coinor-libbonmin-dev) as an independent solver of the paper's
big-M program with Bernstein containment, for tests and benchmarks only. The model is written
here from scratch in the per-piece Bernstein basis (not the module's B-spline chain):

  minimize   sum_j sum_axes 36 (P_j3 - 3 P_j2 + 3 P_j1 - P_j0)^2          (squared jerk)
  subject to C2 continuity, start and goal at rest, sum_r H_rj = 1,
             a_rl . P_jk + M H_rj <= b_rl + M - margin   for every r, l, j, k,
             H binary. */

#include <string>
#include <vector>

#include <Eigen/Core>

#include "clutterfly/geometry/hpolytope.h"

namespace clutterfly::planning::testing {

struct BonminInstance {
  int num_pieces{3};
  Eigen::Vector3d start{0, 0, 0};
  Eigen::Vector3d goal{0, 0, 0};
  std::vector<geometry::HPolytope> regions;
  double big_m{10.0};
  double margin{1e-6};
};

struct BonminResult {
  bool solved{false};     ///< Bonmin reported an optimal integer solution
  bool infeasible{false};
  double cost{0.0};
  std::vector<int> assignment;
  std::vector<Eigen::MatrixXd> control_points;  ///< 4 x 3 per piece
  std::string status;
};

/** algorithm: "B-BB", "B-OA", "B-Hyb", ... (variable selection most-fractional). */
BonminResult SolveWithBonmin(const BonminInstance& instance, const std::string& algorithm,
                             double time_limit_seconds);

}  // namespace clutterfly::planning::testing
