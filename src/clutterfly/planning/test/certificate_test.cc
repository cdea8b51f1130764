#include "clutterfly/planning/certificate.h"

#include <algorithm>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "clutterfly/environment/environment.h"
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
  planning::BreakpointConstraint c0, c1;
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

const Eigen::AlignedBox3d kWide(Eigen::Vector3d::Constant(-10), Eigen::Vector3d::Constant(10));

/** Smallest b - a.p(s) over the faces of `region` on a dense grid of s: an upper bound on the
true minimum, independent of the certificate's subdivision. */
double SampledMinSlack(const trajectory::PiecewisePolynomial& t, int piece,
                       const geometry::HPolytope& region, int* face = nullptr) {
  constexpr int kSamples = 20001;
  double lo = std::numeric_limits<double>::infinity();
  for (int k = 0; k < kSamples; ++k) {
    const Eigen::Vector3d x = t.EvaluatePiece(piece, k / (kSamples - 1.0)).head<3>();
    const Eigen::VectorXd slack = region.b() - region.A() * x;
    int f = 0;
    if (slack.minCoeff(&f) < lo) {
      lo = slack[f];
      if (face != nullptr) *face = f;
    }
  }
  return lo;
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
    const CertificateReport ok = CertifyTrajectory(traj, r.assignment, p.regions, {}, kWide);
    EXPECT_TRUE(ok.certified) << ok.summary;
    // The proven slack is a lower bound of the sampled one, the exact one lies between.
    double sampled = std::numeric_limits<double>::infinity();
    int piece = 0;
    for (int j = 0; j < traj.num_pieces(); ++j) {
      const double m = SampledMinSlack(traj, j, p.regions[r.assignment[j]]);
      if (m < sampled) {
        sampled = m;
        piece = j;
      }
    }
    EXPECT_LE(ok.proven_min_face_slack, ok.min_face_slack + 1e-12);
    EXPECT_LE(ok.min_face_slack, sampled + 1e-12);
    EXPECT_NEAR(ok.min_face_slack, sampled, 1e-6);
    // Push the piece closest to a face 1 mm through that face (along its normal).
    const geometry::HPolytope& region = p.regions[r.assignment[piece]];
    int face = 0;
    const double best = SampledMinSlack(traj, piece, region, &face);
    const Eigen::Vector3d n = region.A().row(face).transpose();
    std::vector<Eigen::MatrixXd> cps = r.control_points;
    const double push = best + 1e-3;
    for (int i = 0; i < cps[piece].rows(); ++i) cps[piece].row(i) += push * n.transpose();
    const trajectory::PiecewisePolynomial bad(std::vector<double>(p.spec.num_pieces, 1.0), cps);
    const CertificateReport rej = CertifyTrajectory(bad, r.assignment, p.regions, {}, kWide);
    EXPECT_FALSE(rej.certified);
    ASSERT_FALSE(rej.violations.empty());
    EXPECT_EQ(rej.violations[0].kind, CertificateViolation::Kind::kPieceFace);
    EXPECT_EQ(rej.violations[0].piece, piece);
    EXPECT_LT(rej.min_face_slack, -0.9e-3);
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
  const CertificateReport rep = CertifyTrajectory(t, {0}, {box}, {}, kWide);
  EXPECT_TRUE(rep.certified) << rep.summary;
  EXPECT_NEAR(rep.min_face_slack, 0.35 - 0.3, 1e-12);
  EXPECT_NEAR(rep.proven_min_face_slack, 0.35 - 0.3, 1e-3);
  EXPECT_LE(rep.proven_min_face_slack, rep.min_face_slack);
  // The margin is an option: 4 cm is proven, 6 cm is refuted with the worst point at s = 1/2.
  CertificateOptions four;
  four.margin = 0.04;
  EXPECT_TRUE(CertifyTrajectory(t, {0}, {box}, {}, kWide, four).certified);
  CertificateOptions six;
  six.margin = 0.06;
  const CertificateReport no = CertifyTrajectory(t, {0}, {box}, {}, kWide, six);
  EXPECT_FALSE(no.certified);
  ASSERT_EQ(no.violations.size(), 1u);
  EXPECT_NEAR(no.violations[0].s, 0.5, 1e-9);
  EXPECT_NEAR(no.violations[0].amount, 0.01, 1e-9);
  EXPECT_NE(no.summary.find("required margin 0.06 m"), std::string::npos) << no.summary;
}

TEST(CertificateTest, RejectsATrajectoryPushedOneMillimetreThroughAFace) {
  // One region, the unit box; a straight piece along x at y = 0.5 stays inside. Push one
  // interior control point 1 mm past the face y <= 1.
  const geometry::HPolytope box = geometry::HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()));
  Eigen::MatrixXd P(6, 3);
  for (int i = 0; i < 6; ++i) P.row(i) = Eigen::Vector3d(0.1 + 0.16 * i, 0.5, 0.5).transpose();
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(2));
  const trajectory::PiecewisePolynomial inside({1.0}, {P});
  EXPECT_TRUE(CertifyTrajectory(inside, {0}, {box}, {}, bounds).certified);
  // Peak of the bump at s = 1/2 reaches y = 1 + 1 mm exactly: Bernstein basis values at 1/2
  // for i = 2, 3 of degree 5 are 10/32 each, so raising both by h lifts the peak by 20h/32.
  Eigen::MatrixXd Q = P;
  const double h = (0.5 + 1e-3) * 32.0 / 20.0;
  Q(2, 1) += h;
  Q(3, 1) += h;
  const trajectory::PiecewisePolynomial pushed({1.0}, {Q});
  EXPECT_NEAR(pushed.Position(0.5).y(), 1.0 + 1e-3, 1e-12);
  const CertificateReport report = CertifyTrajectory(pushed, {0}, {box}, {}, bounds);
  EXPECT_FALSE(report.certified);
  ASSERT_FALSE(report.violations.empty());
  EXPECT_EQ(report.violations[0].kind, CertificateViolation::Kind::kPieceFace);
  EXPECT_NEAR(report.violations[0].amount, 1e-3, 1e-9);
  EXPECT_NEAR(report.violations[0].s, 0.5, 1e-6);
  // A region that meets an inflated obstacle is rejected too.
  const environment::Obstacle cube = environment::MakeObstacle(
      "cube", (Eigen::Matrix3Xd(3, 8) << 0.4, 0.6, 0.4, 0.6, 0.4, 0.6, 0.4, 0.6, 0.4, 0.4, 0.6,
               0.6, 0.4, 0.4, 0.6, 0.6, 0.9, 0.9, 0.9, 0.9, 1.1, 1.1, 1.1, 1.1)
                  .finished());
  const CertificateReport overlap = CertifyTrajectory(inside, {0}, {box}, {cube}, bounds);
  EXPECT_FALSE(overlap.certified);
  EXPECT_EQ(overlap.violations[0].kind, CertificateViolation::Kind::kRegionObstacle);
  EXPECT_EQ(overlap.violations[0].obstacle, "cube");
  // Moved 1 mm beyond the region's face y <= 1 (a face separates them): certified; 1 um inside
  // the face: the LP finds the overlap.
  for (const double gap : {1e-3, -1e-6}) {
    Eigen::Matrix3Xd V = cube.hull.vertices();
    V.row(1).array() += 1.0 + gap - V.row(1).minCoeff();
    const CertificateReport r =
        CertifyTrajectory(inside, {0}, {box}, {environment::MakeObstacle("moved", V)}, bounds);
    EXPECT_EQ(r.certified, gap > 0) << "gap " << gap;
  }
  // A region that leaves the bounds as well.
  const Eigen::AlignedBox3d small(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.9, 1, 1));
  const CertificateReport out = CertifyTrajectory(inside, {0}, {box}, {}, small);
  EXPECT_FALSE(out.certified);
  EXPECT_EQ(out.violations[0].kind, CertificateViolation::Kind::kRegionBounds);
  EXPECT_NEAR(out.violations[0].amount, 0.1, 1e-12);
}

TEST(CertificateTest, ThrowsOnBadInput) {
  const geometry::HPolytope box = geometry::HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1)));
  const trajectory::PiecewisePolynomial t({1.0}, {Eigen::MatrixXd::Zero(4, 3)});
  try {
    (void)CertifyTrajectory(t, {0, 0}, {box}, {}, kWide);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected one region per piece (1), got 2"),
              std::string::npos) << e.what();
  }
  try {
    (void)CertifyTrajectory(t, {3}, {box}, {}, kWide);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("piece 0 uses region 3; expected an index in [0, 1)"),
              std::string::npos) << e.what();
  }
  CertificateOptions o;
  o.margin = -1;
  try {
    (void)CertifyTrajectory(t, {0}, {box}, {}, kWide, o);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("options.margin must be a finite distance >= 0"),
              std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace clutterfly::planning
