// Bonmin (B-OA, most-fractional variable selection) as an oracle for the branch-and-bound on the paper's big-M program with Bernstein
// containment (the form Bonmin can take: linear constraints, quadratic cost), on a 16-binary
// instance, against brute-force enumeration of all 256 assignments.

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "bonmin_oracle.h"
#include "clutterfly/planning/chain_program.h"
#include "clutterfly/planning/paper_misocp.h"
#include "oracles.h"

namespace clutterfly::planning {
namespace {

using testing::At;
using testing::Box;

TEST(BonminOracleTest, BernsteinBigMMatchesBruteForceAndBranchAndBound) {
  // Four overlapping boxes around an L-shaped bend, four pieces: 16 binaries.
  testing::BonminInstance in;
  in.num_pieces = 4;
  in.start = {0, 0, 0};
  in.goal = {1.6, 1.2, 0.1};
  in.regions = {Box({-0.3, -0.3, -0.3}, {1.2, 0.4, 0.4}), Box({0.6, -0.3, -0.3}, {1.5, 1.2, 0.5}),
                Box({0.9, 0.8, -0.3}, {2.4, 1.9, 0.5}), Box({-0.3, -0.3, -0.3}, {2.4, 0.25, 0.2})};
  ChainSpec spec;
  spec.num_pieces = in.num_pieces;
  spec.degree = 3;
  spec.continuity_order = 2;
  spec.cost_derivative = 3;
  spec.constraints = {At(0, in.start), At(in.num_pieces, in.goal)};

  PaperMisocpOptions o;
  o.containment = MisocpContainment::kBernstein;
  o.relative_gap = 1e-7;
  const PaperMisocpResult bb = SolvePaperMisocp(spec, in.regions, o);
  ASSERT_EQ(bb.status, SolveStatus::kOptimal) << bb.message;
  in.big_m = bb.big_m_used;
  in.margin = o.margin;

  // Brute force: every assignment as a convex program (LP rows + epigraph, CSDP).
  double best = std::numeric_limits<double>::infinity();
  int feasible = 0;
  const int R = static_cast<int>(in.regions.size());
  for (int code = 0; code < 256; ++code) {
    ChainProgram chain(spec, "brute force");
    optimization::SdpProblem p;
    chain.AddTo(&p);
    int c = code;
    for (int j = 0; j < in.num_pieces; ++j, c /= R) {
      const auto& reg = in.regions[c % R];
      for (int l = 0; l < reg.num_faces(); ++l) {
        for (const optimization::AffineExpr& e :
             chain.FaceCoefficients(j, reg.A().row(l).transpose(), reg.b()(l) - in.margin)) {
          p.AddNonnegative(e);
        }
      }
    }
    const optimization::SdpSolution s = p.Solve();
    if (s.status != optimization::SdpStatus::kOptimal) continue;
    ++feasible;
    best = std::min(best, chain.Cost(chain.ControlPoints(s.y)));
  }
  ASSERT_GT(feasible, 1);
  EXPECT_NEAR(bb.cost, best, 1e-5 * best);

  // B-OA (outer approximation, Cbc on the MILP master): 0.1-0.3 s here; B-BB takes 5-15 s.
  const testing::BonminResult bonmin = testing::SolveWithBonmin(in, "B-OA", 120.0);
  ASSERT_TRUE(bonmin.solved) << bonmin.status;
  // Ipopt tolerance 1e-9 on an O(10) objective.
  EXPECT_NEAR(bonmin.cost, best, 1e-5 * best);
  for (int j = 0; j < in.num_pieces; ++j) {
    const auto& reg = in.regions[bonmin.assignment[j]];
    const Eigen::VectorXd slack =
        (reg.b().replicate(1, 4) - reg.A() * bonmin.control_points[j].transpose()).colwise().minCoeff();
    EXPECT_GE(slack.minCoeff(), -1e-6) << "Bonmin piece " << j;
  }
}

}  // namespace
}  // namespace clutterfly::planning
