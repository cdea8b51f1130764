#include "clutterfly/planning/certificate.h"

#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "clutterfly/planning/assignment.h"
#include "clutterfly/planning/test/box_world.h"

namespace clutterfly::planning {
namespace {

AssignmentProblem MazeProblem(const testing::BoxWorld& w) {
  const PieceLayout layout = LayOutPieces(w.regions, w.graph, w.start, {}, w.goal, 1e-6, 0, 1);
  AssignmentProblem p;
  p.spec.num_pieces = layout.num_pieces;
  p.spec.degree = 5;
  p.spec.continuity_order = 4;
  p.spec.cost_derivative = 4;
  sos::BreakpointConstraint c0, c1;
  c0.breakpoint = 0;
  c0.position = w.start;
  c1.breakpoint = layout.num_pieces;
  c1.position = w.goal;
  p.spec.constraints = {c0, c1};
  p.regions = w.regions;
  p.graph = w.graph;
  p.candidates = layout.candidates;
  return p;
}

TEST(CertificateTest, AcceptsPlannedTrajectoriesAndRejectsOnePushedOneMillimetreOut) {
  std::mt19937 rng(31);
  for (int trial = 0; trial < 3; ++trial) {
    const testing::BoxWorld w = testing::RandomMaze(rng, 3, 3, 0.7);
    const AssignmentProblem p = MazeProblem(w);
    const AssignmentResult r = SolveAssignment(p);
    ASSERT_FALSE(r.control_points.empty());
    const trajectory::PiecewisePolynomial traj(std::vector<double>(p.spec.num_pieces, 1.0),
                                               r.control_points);
    const CertificateReport ok = CertifyContainment(traj, r.assignment, p.regions);
    EXPECT_TRUE(ok.valid) << ok.message;
    // Push the piece closest to a face 1 mm through that face (along its normal).
    int piece = 0;
    for (const auto& pc : ok.pieces)
      if (pc.min_margin < ok.pieces[piece].min_margin) piece = pc.piece;
    const int face = ok.pieces[piece].face;
    const Eigen::Vector3d n = p.regions[r.assignment[piece]].A().row(face).transpose();
    std::vector<Eigen::MatrixXd> cps = r.control_points;
    const double push = ok.pieces[piece].min_margin + 1e-3;
    for (int i = 0; i < cps[piece].rows(); ++i) cps[piece].row(i) += push * n.transpose();
    const trajectory::PiecewisePolynomial bad(std::vector<double>(p.spec.num_pieces, 1.0), cps);
    const CertificateReport rej = CertifyContainment(bad, r.assignment, p.regions);
    EXPECT_FALSE(rej.valid);
    EXPECT_FALSE(rej.pieces[piece].certified);
    EXPECT_LT(rej.pieces[piece].min_margin, -0.9e-3);
  }
}

TEST(CertificateTest, CurveInsideWithControlPointsOutsideNeedsSubdivision) {
  // A cubic whose middle control points (y = 0.4) poke out of the box (y <= 0.35) but whose
  // curve stays inside: y(s) = 1.2 s (1 - s) peaks at 0.3.
  const geometry::HPolytope box = geometry::HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 0.35, 1)));
  Eigen::MatrixXd P(4, 3);
  P << 0, 0, 0, 0.3, 0.4, 0, 0.6, 0.4, 0, 0.9, 0, 0;
  const trajectory::PiecewisePolynomial t({1.0}, {P});
  const CertificateReport rep = CertifyContainment(t, {0}, {box});
  EXPECT_TRUE(rep.valid) << rep.message;
  EXPECT_NEAR(rep.min_margin, 0.35 - 0.3, 1e-3);
}

TEST(CertificateTest, ThrowsOnBadInput) {
  const geometry::HPolytope box = geometry::HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1)));
  const trajectory::PiecewisePolynomial t({1.0}, {Eigen::MatrixXd::Zero(4, 3)});
  try {
    (void)CertifyContainment(t, {0, 0}, {box});
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("region_of_piece has 2 entries; expected 1"),
              std::string::npos);
  }
  try {
    (void)CertifyContainment(t, {3}, {box});
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("region_of_piece[0] is 3; expected 0..0"),
              std::string::npos);
  }
  CertificateOptions o;
  o.margin = -1;
  try {
    (void)CertifyContainment(t, {0}, {box}, o);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("options.margin must be >= 0"), std::string::npos);
  }
}

}  // namespace
}  // namespace clutterfly::planning
