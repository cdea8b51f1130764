// Tests of SolveMvie(): closed-form answers (boxes, simplices through affine maps), agreement
// with DSDP (an independent SDP solver) on random, thin and degenerate polytopes, strict
// feasibility of every iterate, statuses and errors.
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <gtest/gtest.h>

#include "clutterfly/geometry/vpolytope.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/regions/mvie.h"
#include "clutterfly/testing/test_utils.h"
#include "test/dsdp_mvie.h"

namespace clutterfly::regions {
namespace {

using Eigen::Matrix3d;
using Eigen::MatrixX3d;
using Eigen::Vector3d;
using Eigen::VectorXd;
using clutterfly::testing::ExpectThrowsWith;

// Agreement asked of the two solvers: 1e-6 in relative volume. DSDP is run to a gap of 1e-10
// on its objective (det C)^(1/3), and SolveMvie() to a log-det gap of 1e-8 (the default).
constexpr double kVolumeTol = 1e-6;
// Closed-form cases: both the answer and ours are exact up to the solver tolerance (1e-8).
constexpr double kExactTol = 1e-7;

struct Polytope {
  MatrixX3d A;
  VectorXd b;
};

Vector3d RandomUnit(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Vector3d v;
  do v = Vector3d(n(rng), n(rng), n(rng));
  while (v.norm() < 1e-3);
  return v.normalized();
}

Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

// Tangent planes of spheres of radius 1 to 1.5 in random directions, with a cube of half-side
// 3 so that every one is bounded.
Polytope RandomPolytope(std::mt19937& rng, int m) {
  std::uniform_real_distribution<double> offset(1.0, 1.5);
  Polytope p{MatrixX3d(m + 6, 3), VectorXd(m + 6)};
  for (int i = 0; i < m; ++i) {
    p.A.row(i) = RandomUnit(rng).transpose();
    p.b(i) = offset(rng);
  }
  p.A.bottomRows(6) << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  p.b.tail(6).setConstant(3.0);
  return p;
}

// The hull of random points (qhull facets).
Polytope RandomHull(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Matrix3Xd V(3, n);
  for (int j = 0; j < n; ++j) V.col(j) = Vector3d(u(rng), u(rng), u(rng));
  const geometry::HPolytope h = geometry::VPolytope(V).ToHPolytope();
  return {h.A(), h.b()};
}

// The image of p under x -> M x + c.
Polytope Map(const Polytope& p, const Matrix3d& M, const Vector3d& c) {
  // a.x <= b with x = M y + c  <=>  (M^T a).y <= b - a.c.
  Polytope q{p.A * M, p.b - p.A * c};
  return q;
}

double MaxViolation(const Polytope& p, const MvieResult& r) {
  double worst = -INFINITY;
  for (int i = 0; i < p.A.rows(); ++i) {
    const Vector3d a = p.A.row(i).transpose().normalized();
    const double b = p.b(i) / p.A.row(i).norm();
    worst = std::max(worst, (r.C * a).norm() + a.dot(r.d) - b);
  }
  return worst;
}

double RelativeVolumeError(double log_det, double reference_log_det) {
  return std::abs(std::expm1(log_det - reference_log_det));
}

// Checks SolveMvie() on p against DSDP on `reference` (p itself, or a preimage of p under an
// affine map with log|det M| = log_det_shift: MVIE(M P + c) = M MVIE(P) + c).
void ExpectAgreesWithDsdp(const Polytope& p, const Polytope& reference, double log_det_shift,
                          const std::string& what) {
  const MvieResult mine = SolveMvie(p.A, p.b);
  ASSERT_EQ(mine.status, MvieStatus::kOptimal) << what;
  EXPECT_LT(MaxViolation(p, mine), 0.0) << what << ": the ellipsoid leaves the polytope";
  const testing::DsdpMvieResult dsdp = testing::SolveMvieWithDsdp(reference.A, reference.b);
  ASSERT_TRUE(dsdp.ok) << what << ": " << dsdp.message;
  EXPECT_LT(RelativeVolumeError(mine.log_det, dsdp.log_det + log_det_shift), kVolumeTol)
      << what << ": ours " << mine.log_det << ", DSDP " << dsdp.log_det + log_det_shift;
}

TEST(SolveMvieTest, BoxGivesTheAxisAlignedEllipsoid) {
  Polytope p{MatrixX3d(6, 3), VectorXd(6)};
  p.A << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  // Box [-1, 3] x [0, 4] x [2, 8]: half-sides 2, 2, 3 around (1, 2, 5).
  p.b << 3, 1, 4, 0, 8, -2;
  const MvieResult r = SolveMvie(p.A, p.b);
  ASSERT_EQ(r.status, MvieStatus::kOptimal);
  EXPECT_LT((r.C - Vector3d(2, 2, 3).asDiagonal().toDenseMatrix()).norm(), kExactTol * 10);
  EXPECT_LT((r.d - Vector3d(1, 2, 5)).norm(), kExactTol * 10);
  EXPECT_LT(RelativeVolumeError(r.log_det, std::log(12.0)), kExactTol);
  EXPECT_NEAR(r.volume, 4.0 / 3.0 * M_PI * 12.0, 1e-6);
  EXPECT_LE(r.duality_gap, MvieOptions{}.tolerance);
  EXPECT_FALSE(r.warm_started);
}

TEST(SolveMvieTest, AffineImagesOfBoxesAndSimplicesHaveTheirClosedFormVolume) {
  // MVIE(M P + c) = M MVIE(P) + c. The regular simplex's MVIE is its inscribed ball (by
  // symmetry): radius 1/3 for the simplex with vertices at distance 1 from its centre.
  std::mt19937 rng(11);
  const Vector3d v[4] = {Vector3d(1, 1, 1), Vector3d(1, -1, -1), Vector3d(-1, 1, -1),
                         Vector3d(-1, -1, 1)};
  Polytope simplex{MatrixX3d(4, 3), VectorXd(4)};
  for (int i = 0; i < 4; ++i) {
    simplex.A.row(i) = -v[i].transpose() / std::sqrt(3.0);  // face opposite vertex i
    simplex.b(i) = std::sqrt(3.0) / 3.0;                      // at distance |v_i| / 3
  }
  // Vertices at distance sqrt(3): the inscribed ball has radius sqrt(3) / 3.
  const double simplex_log_det = 3 * std::log(std::sqrt(3.0) / 3.0);
  Polytope box{MatrixX3d(6, 3), VectorXd(6)};
  box.A << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  box.b.setOnes();
  for (int trial = 0; trial < 20; ++trial) {
    const double thin = std::pow(10.0, -trial % 7);  // aspect 1 to 1e-6
    const Matrix3d M = RandomRotation(rng) * Vector3d(1.0, 0.3, thin).asDiagonal() *
                       RandomRotation(rng);
    const Vector3d c(0.1 * trial, -0.2, 0.05);
    const double shift = std::log(std::abs(M.determinant()));
    const MvieResult rs = SolveMvie(Map(simplex, M.inverse(), -M.inverse() * c).A,
                                    Map(simplex, M.inverse(), -M.inverse() * c).b);
    ASSERT_EQ(rs.status, MvieStatus::kOptimal) << "simplex, aspect " << thin;
    EXPECT_LT(RelativeVolumeError(rs.log_det, simplex_log_det + shift), kExactTol)
        << "simplex, aspect " << thin;
    EXPECT_LT((rs.d - c).norm(), 1e-6) << "simplex centre";
    const Polytope mapped = Map(box, M.inverse(), -M.inverse() * c);
    const MvieResult rb = SolveMvie(mapped.A, mapped.b);
    ASSERT_EQ(rb.status, MvieStatus::kOptimal) << "box, aspect " << thin;
    EXPECT_LT(RelativeVolumeError(rb.log_det, shift), kExactTol) << "box, aspect " << thin;
    EXPECT_LT(MaxViolation(mapped, rb), 0.0);
  }
}

TEST(SolveMvieTest, AgreesWithDsdpOnRandomPolytopes) {
  std::mt19937 rng(1);
  int cases = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int m = 4 + trial * 3;  // 4 to 121 random faces plus the cube
    const Polytope p = RandomPolytope(rng, m);
    ExpectAgreesWithDsdp(p, p, 0.0, "random polytope with " + std::to_string(m) + " faces");
    ++cases;
  }
  for (int trial = 0; trial < 25; ++trial) {
    const Polytope p = RandomHull(rng, 5 + 2 * trial);
    ExpectAgreesWithDsdp(p, p, 0.0, "hull of " + std::to_string(5 + 2 * trial) + " points");
    ++cases;
  }
  EXPECT_GE(cases, 65);
}

TEST(SolveMvieTest, AgreesWithDsdpOnThinPolytopes) {
  // Thin images M P of round polytopes P, aspect 1e-1 to 1e-6 (DSDP solves P; an SDP solver's
  // absolute accuracy would not resolve 1e-6 relative volume on the thin image itself), and
  // moderately thin ones (aspect 1e-2) given to DSDP directly.
  std::mt19937 rng(2);
  for (int trial = 0; trial < 24; ++trial) {
    const Polytope round = RandomPolytope(rng, 10 + trial);
    const double thin = std::pow(10.0, -1 - trial % 6);
    const Matrix3d M = RandomRotation(rng) * Vector3d(2.0, 0.5, thin).asDiagonal() *
                       RandomRotation(rng);
    const Vector3d c(1, 2, 3);
    const Polytope p = Map(round, M.inverse(), -M.inverse() * c);
    ExpectAgreesWithDsdp(p, round, std::log(std::abs(M.determinant())),
                         "thin image, aspect " + std::to_string(thin));
  }
  for (int trial = 0; trial < 8; ++trial) {
    const Polytope round = RandomPolytope(rng, 12);
    const Matrix3d M = RandomRotation(rng) * Vector3d(1.0, 1.0, 1e-2).asDiagonal();
    const Polytope p = Map(round, M.inverse(), Vector3d::Zero());
    ExpectAgreesWithDsdp(p, p, 0.0, "slab-like polytope given to DSDP directly");
  }
}

TEST(SolveMvieTest, AgreesWithDsdpOnDegeneratePolytopes) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 10; ++trial) {
    // Every face duplicated (some scaled), plus redundant faces far outside.
    const Polytope base = RandomPolytope(rng, 8 + trial);
    const int m = static_cast<int>(base.A.rows());
    Polytope p{MatrixX3d(2 * m + 5, 3), VectorXd(2 * m + 5)};
    p.A.topRows(m) = base.A;
    p.b.head(m) = base.b;
    p.A.middleRows(m, m) = 3.0 * base.A;
    p.b.segment(m, m) = 3.0 * base.b;
    for (int k = 0; k < 5; ++k) {
      p.A.row(2 * m + k) = RandomUnit(rng).transpose();
      p.b(2 * m + k) = 50.0;
    }
    ExpectAgreesWithDsdp(p, base, 0.0, "duplicated and redundant faces");
  }
  for (int trial = 0; trial < 6; ++trial) {
    // A pyramid whose many side faces all pass through the apex (a degenerate vertex).
    const int sides = 4 + 4 * trial;
    Polytope p{MatrixX3d(sides + 1, 3), VectorXd(sides + 1)};
    for (int k = 0; k < sides; ++k) {
      const double phi = 2 * M_PI * k / sides;
      p.A.row(k) = Vector3d(std::cos(phi), std::sin(phi), 0.5).normalized().transpose();
      p.b(k) = p.A(k, 2) * 1.0;  // through the apex (0, 0, 1)
    }
    p.A.row(sides) = Vector3d(0, 0, -1).transpose();
    p.b(sides) = 0.0;
    ExpectAgreesWithDsdp(p, p, 0.0, "pyramid with " + std::to_string(sides) + " sides");
  }
  for (int trial = 0; trial < 6; ++trial) {
    // Nearly parallel faces: the cube with each face tilted by up to 1e-6 rad, twice.
    Polytope p{MatrixX3d(12, 3), VectorXd(12)};
    std::normal_distribution<double> tilt(0.0, 1e-6);
    for (int k = 0; k < 12; ++k) {
      Vector3d a = Vector3d::Zero();
      a(k / 4) = (k / 2) % 2 == 0 ? 1.0 : -1.0;
      a += Vector3d(tilt(rng), tilt(rng), tilt(rng));
      p.A.row(k) = a.transpose();
      p.b(k) = 1.0 + 1e-7 * k;
    }
    ExpectAgreesWithDsdp(p, p, 0.0, "nearly parallel faces");
  }
}

TEST(SolveMvieTest, ManyFaces) {
  std::mt19937 rng(4);
  for (int m : {256, 1024}) {
    const Polytope p = RandomPolytope(rng, m);
    if (m == 256) {
      ExpectAgreesWithDsdp(p, p, 0.0, "256 faces");
    } else {
      // 1024 faces: the ellipsoid of a random polytope with 1018 faces around the unit sphere is
      // nearly the ball of radius 1 (all offsets >= 1); compare with the 1024-face answer warm
      // started from a different start (a second, self-consistent path).
      const MvieResult cold = SolveMvie(p.A, p.b);
      ASSERT_EQ(cold.status, MvieStatus::kOptimal);
      EXPECT_LT(MaxViolation(p, cold), 0.0);
      const MvieResult warm =
          SolveMvie(p.A, p.b, 0.1 * Matrix3d::Identity(), Vector3d(0.2, 0.1, 0));
      ASSERT_EQ(warm.status, MvieStatus::kOptimal);
      EXPECT_TRUE(warm.warm_started);
      EXPECT_LT(RelativeVolumeError(cold.log_det, warm.log_det), 1e-7);
      EXPECT_GT(cold.log_det, 3 * std::log(0.99));  // the unit ball is almost feasible
    }
  }
}

TEST(SolveMvieTest, WarmStartReachesTheSameEllipsoid) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const Polytope p = RandomPolytope(rng, 20);
    const MvieResult cold = SolveMvie(p.A, p.b);
    // From a shrunken, shifted, skewed copy of the answer.
    const Matrix3d C0 = 0.3 * cold.C + 0.01 * Matrix3d::Identity();
    const MvieResult warm = SolveMvie(p.A, p.b, C0, cold.d + 0.05 * RandomUnit(rng));
    ASSERT_EQ(warm.status, MvieStatus::kOptimal);
    EXPECT_TRUE(warm.warm_started);
    EXPECT_LT(RelativeVolumeError(warm.log_det, cold.log_det), 2e-8);
    EXPECT_LT((warm.d - cold.d).norm(), 1e-3);
  }
  // A warm start whose centre is outside falls back to the cold start.
  const Polytope p = RandomPolytope(rng, 10);
  const MvieResult r = SolveMvie(p.A, p.b, Matrix3d::Identity(), Vector3d(10, 0, 0));
  EXPECT_FALSE(r.warm_started);
  EXPECT_EQ(r.status, MvieStatus::kOptimal);
}

TEST(SolveMvieTest, EveryIterateIsInside) {
  // Each iteration cap returns the iterate reached so far: all of them must be strictly inside.
  std::mt19937 rng(6);
  for (int trial = 0; trial < 5; ++trial) {
    const Polytope p = RandomPolytope(rng, 30);
    for (int cap = 1; cap < 12; ++cap) {
      MvieOptions options;
      options.max_iterations = cap;
      const MvieResult r =
          SolveMvie(p.A, p.b, 0.01 * Matrix3d::Identity(), Vector3d::Zero(), options);
      ASSERT_TRUE(r.status == MvieStatus::kIterationLimit || r.status == MvieStatus::kOptimal);
      EXPECT_LT(MaxViolation(p, r), 0.0) << "cap " << cap;
      EXPECT_GT(r.C.llt().matrixL().toDenseMatrix().diagonal().minCoeff(), 0.0);
    }
  }
}

TEST(SolveMvieTest, StatusesForEmptyFlatAndUnboundedPolytopes) {
  MatrixX3d A(6, 3);
  A << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  VectorXd b(6);
  b << 1, 1, 1, 1, -1, 2;  // z <= -1 and z >= -2... non-empty: check first
  EXPECT_EQ(SolveMvie(A, b).status, MvieStatus::kOptimal);
  b << 1, 1, 1, 1, -1, 0.5;  // z <= -1 and z >= -0.5: empty
  EXPECT_EQ(SolveMvie(A, b).status, MvieStatus::kEmpty);
  b << 1, 1, 1, 1, 0, 0;  // z = 0: flat
  EXPECT_EQ(SolveMvie(A, b).status, MvieStatus::kEmpty);
  // Unbounded: no faces, a slab, an open box, two faces.
  EXPECT_EQ(SolveMvie(MatrixX3d(0, 3), VectorXd(0)).status, MvieStatus::kUnbounded);
  MatrixX3d slab(2, 3);
  slab << 0, 0, 1, 0, 0, -1;
  EXPECT_EQ(SolveMvie(slab, VectorXd::Ones(2)).status, MvieStatus::kUnbounded);
  const MatrixX3d open = A.topRows(5);
  EXPECT_EQ(SolveMvie(open, VectorXd::Ones(5)).status, MvieStatus::kUnbounded);
  // An unbounded cone-like set whose normals span R^3.
  MatrixX3d cone(3, 3);
  cone << 1, 0, 0, 0, 1, 0, 0, 0, 1;
  EXPECT_EQ(SolveMvie(cone, VectorXd::Ones(3)).status, MvieStatus::kUnbounded);
  EXPECT_STREQ(ToString(MvieStatus::kOptimal), "optimal");
  EXPECT_STREQ(ToString(MvieStatus::kIterationLimit), "iteration limit");
  EXPECT_STREQ(ToString(MvieStatus::kEmpty), "empty");
  EXPECT_STREQ(ToString(MvieStatus::kUnbounded), "unbounded");
  EXPECT_STREQ(ToString(MvieStatus::kNumericalFailure), "numerical failure");
}

TEST(SolveMvieTest, ErrorsNameTheProblem) {
  MatrixX3d A(6, 3);
  A << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  const VectorXd b = VectorXd::Ones(6);
  ExpectThrowsWith([&] { (void)SolveMvie(A, VectorXd::Ones(5)); },
                   "A has 6 rows but b has 5 entries");
  MatrixX3d bad = A;
  bad(2, 1) = NAN;
  ExpectThrowsWith([&] { (void)SolveMvie(bad, b); }, "row 2 of A or b is not finite");
  VectorXd bad_b = b;
  bad_b(4) = INFINITY;
  ExpectThrowsWith([&] { (void)SolveMvie(A, bad_b); }, "row 4 of A or b is not finite");
  bad = A;
  bad.row(3).setZero();
  ExpectThrowsWith([&] { (void)SolveMvie(bad, b); }, "row 3 of A has norm below 1e-12");
  auto with = [&](auto change, const std::string& text) {
    MvieOptions o;
    change(o);
    ExpectThrowsWith([&] { (void)SolveMvie(A, b, o); }, text);
  };
  with([](MvieOptions& o) { o.tolerance = 0; }, "option tolerance");
  with([](MvieOptions& o) { o.tolerance = 0.5; }, "option tolerance");
  with([](MvieOptions& o) { o.max_iterations = 0; }, "option max_iterations");
  with([](MvieOptions& o) { o.step_fraction = 1.0; }, "option step_fraction");
  with([](MvieOptions& o) { o.warm_start_shrink = 0.0; }, "option warm_start_shrink");
  with([](MvieOptions& o) { o.min_radius = -1; }, "option min_radius");
  with([](MvieOptions& o) { o.max_radius = 1e-13; }, "option max_radius");
  Matrix3d C0 = Matrix3d::Identity();
  C0(0, 1) = 0.5;  // not symmetric
  ExpectThrowsWith([&] { (void)SolveMvie(A, b, C0, Vector3d::Zero()); },
                   "warm start C0 is not symmetric positive definite");
  C0 = -Matrix3d::Identity();
  ExpectThrowsWith([&] { (void)SolveMvie(A, b, C0, Vector3d::Zero()); },
                   "warm start C0 is not symmetric positive definite");
  ExpectThrowsWith([&] { (void)SolveMvie(A, b, Matrix3d::Identity(), Vector3d(NAN, 0, 0)); },
                   "warm start C0 or d0 is not finite");
}

}  // namespace
}  // namespace clutterfly::regions
