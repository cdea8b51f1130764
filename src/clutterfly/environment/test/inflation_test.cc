// Inflation against independent answers: the exact distance from a point to the obstacle
// (Wolfe's nearest point in the obstacle's hull, geometry/closest_point.h, which knows nothing of
// the inflation) decides which sampled points must lie inside the inflated polytope (within r)
// and bounds those that do (within r (1 + tolerance)).

#include "clutterfly/environment/inflation.h"
#include "clutterfly/environment/axis_aligned_box.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/environment/mission.h"
#include "clutterfly/environment/primitives.h"
#include "clutterfly/geometry/closest_point.h"

namespace clutterfly::environment {
namespace {

using ::testing::HasSubstr;

double Distance(const Obstacle& o, const Eigen::Vector3d& x) {
  return geometry::ClosestPointInHull(o.hull.vertices(), x).distance;
}

Eigen::Vector3d RandomUnitVector(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d u(n(rng), n(rng), n(rng));
  return u.normalized();
}

Eigen::Vector3d RandomRpy(std::mt19937& rng) {
  std::uniform_real_distribution<double> a(-3.0, 3.0);
  return Eigen::Vector3d(a(rng), a(rng), a(rng));
}

// Random convex obstacles of the kinds the courses and maps hold.
std::vector<Obstacle> Shapes(std::mt19937& rng) {
  std::vector<Obstacle> shapes;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 3; ++k) {  // random hulls, stretched and rotated
    Eigen::Matrix3Xd p(3, 14);
    const Eigen::Vector3d stretch(0.3, 0.1 + 0.1 * k, 0.03 + 0.05 * k);
    const Eigen::Matrix3d R = RotationFromRpy(RandomRpy(rng));
    for (int j = 0; j < p.cols(); ++j) p.col(j) = R * RandomUnitVector(rng).cwiseProduct(stretch);
    shapes.push_back(MakeObstacle("cloud_" + std::to_string(k), p));
  }
  shapes.push_back(MakeBox("thin_box", Eigen::Vector3d(0.2, -0.1, 0.3), Eigen::Vector3d(0.8, 0.03, 0.004),
                           RandomRpy(rng)));
  shapes.push_back(MakeBox("box", Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.3, 0.2, 0.4), RandomRpy(rng)));
  shapes.push_back(MakeCylinder("pole", Eigen::Vector3d(0, 0, -0.05),
                                Eigen::Vector3d(0.2 * u(rng), 0.2 * u(rng), 1.05), 0.017));
  shapes.push_back(MakeCylinder("string", Eigen::Vector3d(0.3, 0.0, 0.2 + 0.1 * u(rng)),
                                Eigen::Vector3d(0.8, 1.0, 0.85), 0.00125));
  shapes.push_back(MakeSphere("ball", Eigen::Vector3d(0.1, 0.2, 0.3), 0.1));
  Eigen::Matrix3Xd tetra(3, 4);
  tetra << 0, 0.2, 0, 0, 0, 0, 0.2, 0, 0, 0, 0, 0.2;
  shapes.push_back(MakeObstacle("tetra", tetra));
  return shapes;
}

struct Check {
  double worst_vertex_ratio{0.0};   // max over the inflated vertices of distance / r
  double least_vertex_ratio{1e9};   // min over them (>= 1: no vertex inside the exact offset)
  int within_r_outside{0};          // sampled points within r of the obstacle but outside Q
  int inside_beyond_bound{0};       // sampled points of Q farther than r (1 + tolerance)
  int inside{0};
  int within_r{0};
};

Check CheckInflation(const Obstacle& p, const Obstacle& q, double r, double factor, std::mt19937& rng) {
  Check c;
  for (int j = 0; j < q.hull.num_vertices(); ++j) {
    const double d = Distance(p, q.hull.vertices().col(j)) / r;
    c.worst_vertex_ratio = std::max(c.worst_vertex_ratio, d);
    c.least_vertex_ratio = std::min(c.least_vertex_ratio, d);
  }
  // Points at exactly distance r: a support vertex pushed out along its direction.
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d u = RandomUnitVector(rng);
    Eigen::Index k = 0;
    (p.hull.vertices().transpose() * u).maxCoeff(&k);
    const Eigen::Vector3d y = p.hull.vertices().col(k) + r * u;
    ++c.within_r;
    if (q.halfspaces.MaxViolation(y) > 1e-12) ++c.within_r_outside;
  }
  // Points uniform in a box around Q.
  const Eigen::AlignedBox3d box = q.hull.BoundingBox();
  std::uniform_real_distribution<double> t(0.0, 1.0);
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d s(t(rng), t(rng), t(rng));
    const Eigen::Vector3d x = box.min() - Eigen::Vector3d::Constant(0.1 * r) +
                              s.cwiseProduct(box.sizes() + Eigen::Vector3d::Constant(0.2 * r));
    const double d = Distance(p, x);
    if (d <= r) {
      ++c.within_r;
      if (q.halfspaces.MaxViolation(x) > 1e-12) ++c.within_r_outside;
      // The vertex form (the certificate's quick reject uses its box) holds it too.
      if (geometry::ClosestPointInHull(q.hull.vertices(), x).distance > 1e-9) ++c.within_r_outside;
    }
    if (q.halfspaces.Contains(x)) {
      ++c.inside;
      if (d > factor * r + 1e-12) ++c.inside_beyond_bound;
    }
  }
  return c;
}

TEST(BevelInflation, ConservativeAndWithinTheStatedFactorOnRandomShapes) {
  std::mt19937 rng(20261220);
  for (int round = 0; round < 2; ++round) {
    for (const Obstacle& p : Shapes(rng)) {
      for (double r : {0.06, 0.082}) {
        for (double tolerance : {0.15, 0.05}) {
          SCOPED_TRACE(p.name + " r " + std::to_string(r) + " tolerance " + std::to_string(tolerance));
          const InflationOptions bevel{InflationMethod::kBevel, tolerance};
          const Obstacle q = InflateObstacle(p, r, bevel);
          EXPECT_EQ(q.name, p.name);
          const Check c = CheckInflation(p, q, r, InflationFactor(bevel), rng);
          EXPECT_EQ(c.within_r_outside, 0) << "of " << c.within_r;
          EXPECT_EQ(c.inside_beyond_bound, 0) << "of " << c.inside;
          EXPECT_GT(c.inside, 0);
          EXPECT_LE(c.worst_vertex_ratio, 1.0 + tolerance + 1e-9);
          EXPECT_GE(c.least_vertex_ratio, 1.0 - 1e-9);
          // Bevel keeps every face plane at b + r: inside the paper's faces inflation.
          const Obstacle faces = InflateObstacle(p, r, InflationOptions{InflationMethod::kFaces});
          for (int j = 0; j < q.hull.num_vertices(); ++j) {
            EXPECT_LE(faces.halfspaces.MaxViolation(q.hull.vertices().col(j)), 1e-9);
          }
          // Every kept plane is a unit row, and the two forms agree.
          for (int j = 0; j < q.hull.num_vertices(); ++j) {
            EXPECT_LE(q.halfspaces.MaxViolation(q.hull.vertices().col(j)), 1e-9);
          }
        }
      }
    }
  }
}

TEST(BevelInflation, FacesBreaksTheBoundAtCornersSoTheCheckCanFail) {
  std::mt19937 rng(7);
  const Obstacle box = MakeBox("box", Eigen::Vector3d(0.5, 0.5, 0.5), Eigen::Vector3d(0.3, 0.2, 0.1),
                               Eigen::Vector3d(0.3, -0.4, 1.1));
  const double r = 0.06;
  const Obstacle faces = InflateObstacle(box, r, InflationOptions{InflationMethod::kFaces});
  const Check c = CheckInflation(box, faces, r, 1.15, rng);
  EXPECT_EQ(c.within_r_outside, 0);
  EXPECT_NEAR(c.worst_vertex_ratio, std::sqrt(3.0), 1e-9);  // the corner, r sqrt(3) out
  EXPECT_GT(c.inside_beyond_bound, 0);
}

TEST(BevelInflation, BoxGetsFaceEdgeAndCornerPlanes) {
  const Obstacle box = MakeBox("box", Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0.4, 0.3, 0.2),
                               Eigen::Vector3d(0.2, 0.7, -0.5));
  const double r = 0.07;
  const Obstacle q = InflateObstacle(box, r);
  EXPECT_EQ(q.halfspaces.num_faces(), 6 + 12 + 8);
  EXPECT_EQ(q.hull.num_vertices(), 48);
  // The farthest vertex, in a corner's frame: on the face plane x = r, the edge plane
  // (x + y) / sqrt 2 = r and the corner plane (x + y + z) / sqrt 3 = r.
  const double far = std::sqrt(1 + std::pow(std::sqrt(2.0) - 1, 2) + std::pow(std::sqrt(3.0) - std::sqrt(2.0), 2));
  double worst = 0.0;
  for (int j = 0; j < q.hull.num_vertices(); ++j) worst = std::max(worst, Distance(box, q.hull.vertices().col(j)));
  EXPECT_NEAR(worst / r, far, 1e-9);
  // Volume between the exact offset's (box + slabs + quarter cylinders + ball) and faces'.
  const Eigen::Vector3d s(0.4, 0.3, 0.2);
  const double pi = 3.14159265358979323846;
  const double exact = s.prod() + 2 * r * (s.x() * s.y() + s.y() * s.z() + s.z() * s.x()) +
                       pi * r * r * s.sum() + 4.0 / 3.0 * pi * r * r * r;
  const double faces = (s + Eigen::Vector3d::Constant(2 * r)).prod();
  EXPECT_GT(q.hull.Volume(), exact);
  EXPECT_LT(q.hull.Volume(), faces);
}

TEST(BevelInflation, IssueSixteenGoalNearARotatedBoxCorner) {
  // The goal 0.108 m out of a rotated box's corner along the corner's diagonal; radius 0.072 and
  // the CLI's 1 cm tracking margin: faces reaches 0.082 sqrt(3) = 0.142 m there, bevel 0.0925 m.
  const Eigen::Vector3d rpy(0.3, 0.5, 0.7);
  const Eigen::Vector3d center(0.8, 0.6, 0.5);
  const Eigen::Vector3d size(0.3, 0.2, 0.4);
  const Obstacle box = MakeBox("crate", center, size, rpy);
  const Eigen::Matrix3d R = RotationFromRpy(rpy);
  const Eigen::Vector3d corner = center + R * (0.5 * size);
  const Eigen::Vector3d goal = corner + 0.108 * (R * Eigen::Vector3d::Ones().normalized());
  EXPECT_NEAR(Distance(box, goal), 0.108, 1e-12);
  const double r = 0.072 + 0.01;
  EXPECT_LT(InflateObstacle(box, r, InflationOptions{InflationMethod::kFaces}).halfspaces.MaxViolation(goal), 0.0);
  EXPECT_GT(InflateObstacle(box, r).halfspaces.MaxViolation(goal), 0.01);
  // Validation measures the exact distance: the goal is valid with radius 0.072.
  Environment env;
  env.name = "issue16";
  env.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2, 2, 1.5));
  env.vehicle_radius = 0.072;
  env.start = Eigen::Vector3d(0.1, 0.1, 0.3);
  env.goal = goal;
  env.obstacles = {box};
  EXPECT_NO_THROW(ValidateEnvironment(env));
  env.vehicle_radius = 0.109;
  EXPECT_THAT([&] { ValidateEnvironment(env); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("is inside obstacle 'crate'")));
  // The clearance the summary prints follows the inflation.
  EXPECT_GT(InflatedClearance(box, r, goal), 0.01);
  EXPECT_LT(InflatedClearance(box, r, goal, InflationOptions{InflationMethod::kFaces}), 0.0);
}

// Every column of `a` equals some column of `b` to `tol`, and the counts agree.
bool SameColumns(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b, double tol) {
  if (a.cols() != b.cols()) return false;
  for (Eigen::Index i = 0; i < a.cols(); ++i) {
    bool found = false;
    for (Eigen::Index j = 0; j < b.cols() && !found; ++j) found = (a.col(i) - b.col(j)).norm() <= tol;
    if (!found) return false;
  }
  return true;
}

// Every column of `a` is within `tol` of some column of `b` and the other way round: the same
// point set to `tol` (the general construction may split a vertex where more than three planes
// meet into several a few ulps apart, as a ball's copies show).
bool SamePoints(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b, double tol) {
  auto within = [tol](const Eigen::Matrix3Xd& x, const Eigen::Matrix3Xd& y) {
    for (Eigen::Index i = 0; i < x.cols(); ++i) {
      bool found = false;
      for (Eigen::Index j = 0; j < y.cols() && !found; ++j) found = (x.col(i) - y.col(j)).norm() <= tol;
      if (!found) return false;
    }
    return true;
  };
  return a.cols() > 0 && b.cols() > 0 && within(a, b) && within(b, a);
}

Eigen::Matrix3Xd Planes(const geometry::HPolytope& h) {
  Eigen::Matrix3Xd p(3, h.num_faces());
  for (int k = 0; k < h.num_faces(); ++k) p.col(k) = h.A().row(k).transpose();
  return p;
}

// The shortcut for axis-aligned boxes (one inflated template box per call, moved corner by
// corner) gives the planes and vertices of the general construction, on boxes from 1 mm to 10 m
// on a side, with both tolerances' direction sets and radii from 1 cm to 0.5 m.
TEST(BevelInflation, AxisAlignedBoxShortcutMatchesTheGeneralConstruction) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> log_size(std::log(1e-3), std::log(10.0));
  std::uniform_real_distribution<double> centre(-50.0, 50.0);
  for (const double tolerance : {0.15, 0.05}) {
    for (const double radius : {0.01, 0.07, 0.5}) {
      for (int trial = 0; trial < 6; ++trial) {
        const Eigen::Vector3d size(std::exp(log_size(rng)), std::exp(log_size(rng)),
                                   std::exp(log_size(rng)));
        const Obstacle box =
            MakeBox("b", Eigen::Vector3d(centre(rng), centre(rng), centre(rng)), size, Eigen::Vector3d::Zero());
        InflationOptions bevel;
        bevel.tolerance = tolerance;
        const Obstacle fast = InflateObstacles({box}, radius, bevel)[0];
        const Obstacle general = InflateObstacle(box, radius, bevel);  // never the shortcut
        const double tol = 1e-9 * (1.0 + box.hull.vertices().cwiseAbs().maxCoeff());
        EXPECT_TRUE(SameColumns(fast.hull.vertices(), general.hull.vertices(), tol))
            << "tolerance " << tolerance << " radius " << radius << " size " << size.transpose()
            << ": " << fast.hull.num_vertices() << " vertices against " << general.hull.num_vertices();
        ASSERT_EQ(fast.halfspaces.num_faces(), general.halfspaces.num_faces());
        EXPECT_TRUE(SameColumns(Planes(fast.halfspaces), Planes(general.halfspaces), 1e-9));
        for (int k = 0; k < fast.halfspaces.num_faces(); ++k) {
          // The same plane has the same offset.
          for (int j = 0; j < general.halfspaces.num_faces(); ++j) {
            if ((fast.halfspaces.A().row(k) - general.halfspaces.A().row(j)).norm() <= 1e-9) {
              EXPECT_NEAR(fast.halfspaces.b()[k], general.halfspaces.b()[j], tol);
            }
          }
        }
        // Faces: the box grown by r, against the general hull of the shifted planes.
        InflationOptions faces;
        faces.method = InflationMethod::kFaces;
        const Obstacle grown = InflateObstacle(box, radius, faces);
        EXPECT_TRUE(SameColumns(grown.hull.vertices(),
                                box.halfspaces.Inflated(radius).ToVPolytope().vertices(), tol));
      }
    }
  }
  // A rotated box is not axis-aligned: the general construction (same answer as one at a time).
  const Obstacle turned = MakeBox("t", Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 2, 3),
                                  Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_TRUE(SameColumns(InflateObstacles({turned}, 0.1, {})[0].hull.vertices(),
                          InflateObstacle(turned, 0.1).hull.vertices(), 1e-12));
}

// Obstacles that share their face normals (vertical poles of any radius, height and place;
// copies of a sphere; boxes of one rotation) take their inflation from the first of them
// (NormalTemplate in inflation.cc, no hull computation): the planes and vertices of the general
// construction (qhull's dual hull, InflateObstacle()) to round-off, for both tolerances, radii
// from 1 cm to 0.2 m, octagonal and 16-sided poles. Obstacles with the same normals but another
// normal fan (an octahedron and a tetrahedron truncated by the same eight planes) get the general
// construction's answer as well.
TEST(BevelInflation, SharedNormalsTemplateMatchesTheGeneralConstruction) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Obstacle> field;
  for (int k = 0; k < 24; ++k) {
    const Eigen::Vector3d at(20.0 * u(rng), 6.0 * u(rng), -0.05 - 0.5 * u(rng));
    field.push_back(MakeCylinder("pole_" + std::to_string(k), at,
                                 at + Eigen::Vector3d(0, 0, 0.3 + 2.0 * u(rng)), 0.01 + 0.3 * u(rng)));
    field.push_back(MakeCylinder("pole16_" + std::to_string(k), at + Eigen::Vector3d(0, 7, 0),
                                 at + Eigen::Vector3d(0, 7, 1.1), 0.01 + 0.02 * u(rng), 16));
  }
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d at(3.0 * k, -5.0, 0.5);
    field.push_back(MakeSphere("ball_" + std::to_string(k), at, 0.1));
    field.push_back(MakeBox("crate_" + std::to_string(k), at + Eigen::Vector3d(0, -3, 0),
                            Eigen::Vector3d(0.1 + u(rng), 0.1 + u(rng), 0.1 + u(rng)),
                            Eigen::Vector3d(0.1, 0.2, 0.3)));
  }
  // The eight planes (+-1, +-1, +-1).x <= b: the octahedron (b = 1, four faces at each vertex) and
  // with b = 0.6 on four of them a truncated tetrahedron (three at each): one class, two fans.
  for (const double low : {1.0, 0.6, 1.0, 0.6}) {
    Eigen::MatrixX3d A(8, 3);
    Eigen::VectorXd b(8);
    for (int s = 0; s < 8; ++s) {
      const Eigen::Vector3d n((s & 1) ? -1 : 1, (s & 2) ? -1 : 1, (s & 4) ? -1 : 1);
      A.row(s) = n.transpose() / std::sqrt(3.0);
      b[s] = (((s & 1) + ((s >> 1) & 1) + ((s >> 2) & 1)) % 2 == 0 ? 1.0 : low) / std::sqrt(3.0);
    }
    const Eigen::Vector3d shift(4.0 * static_cast<double>(field.size() % 5), 12.0, 0.0);
    field.push_back(MakeObstacle("octa_" + std::to_string(field.size()),
                                 geometry::HPolytope(A, b).ToVPolytope().vertices().colwise() + shift));
  }
  for (const double tolerance : {0.15, 0.05}) {
    for (const double radius : {0.01, 0.05, 0.2}) {
      InflationOptions options;
      options.tolerance = tolerance;
      const std::vector<Obstacle> fast = InflateObstacles(field, radius, options);
      for (std::size_t i = 0; i < field.size(); ++i) {
        SCOPED_TRACE(field[i].name + ", tolerance " + std::to_string(tolerance) + ", radius " +
                     std::to_string(radius));
        const Obstacle general = InflateObstacle(field[i], radius, options);
        const double tol = 1e-9 * (1.0 + field[i].hull.vertices().cwiseAbs().maxCoeff());
        EXPECT_TRUE(SamePoints(fast[i].hull.vertices(), general.hull.vertices(), tol))
            << fast[i].hull.num_vertices() << " vertices against " << general.hull.num_vertices();
        ASSERT_EQ(fast[i].halfspaces.num_faces(), general.halfspaces.num_faces());
        EXPECT_TRUE(SameColumns(Planes(fast[i].halfspaces), Planes(general.halfspaces), 1e-9));
        for (int k = 0; k < fast[i].halfspaces.num_faces(); ++k) {
          for (int j = 0; j < general.halfspaces.num_faces(); ++j) {
            if ((fast[i].halfspaces.A().row(k) - general.halfspaces.A().row(j)).norm() <= 1e-9) {
              EXPECT_NEAR(fast[i].halfspaces.b()[k], general.halfspaces.b()[j], tol);
            }
          }
        }
        // Every vertex on its planes: the hull and the half-spaces are one polytope.
        for (int j = 0; j < fast[i].hull.num_vertices(); ++j) {
          EXPECT_LE(fast[i].halfspaces.MaxViolation(fast[i].hull.vertices().col(j)), tol);
        }
      }
    }
  }
}

TEST(BevelInflation, ObstaclesOnSeveralThreadsEqualOneAtATime) {
  // 12 rounds of the random shapes (hulls, rotated boxes, poles, strings, balls) moved apart,
  // with axis-aligned boxes (the template path) between them: every thread count gives, at
  // every index, exactly what one thread gives, and that is what InflateObstacle() gives for
  // the obstacle alone (to round-off).
  std::mt19937 rng(11);
  std::vector<Obstacle> field;
  for (int round = 0; round < 12; ++round) {
    const Eigen::Vector3d shift(3.0 * round, 0.5 * (round % 3), 0.0);
    for (Obstacle o : Shapes(rng)) {
      o = MakeObstacle(o.name + "_" + std::to_string(round), o.hull.vertices().colwise() + shift);
      field.push_back(std::move(o));
    }
    field.push_back(MakeBox("aabb_" + std::to_string(round), shift + Eigen::Vector3d(0, 2, 0),
                            Eigen::Vector3d(0.2, 0.3, 0.4), Eigen::Vector3d::Zero()));
  }
  const double radius = 0.05;
  for (const InflationMethod method : {InflationMethod::kBevel, InflationMethod::kFaces}) {
    InflationOptions options;
    options.method = method;
    // One thread, against the obstacle alone (the general construction; the box template for
    // axis-aligned boxes): the same polytope, to round-off where a class of equal normals (the
    // balls) takes its first member's template.
    options.num_threads = 1;
    const std::vector<Obstacle> alone = InflateObstacles(field, radius, options);
    for (std::size_t i = 0; i < field.size(); ++i) {
      const Obstacle single = AxisAlignedBoxOf(field[i]) && method == InflationMethod::kBevel
                                  ? InflateObstacles({field[i]}, radius, options)[0]
                                  : InflateObstacle(field[i], radius, options);
      const double tol = 1e-9 * (1.0 + field[i].hull.vertices().cwiseAbs().maxCoeff());
      EXPECT_TRUE(SamePoints(alone[i].hull.vertices(), single.hull.vertices(), tol)) << field[i].name;
      EXPECT_TRUE(SameColumns(Planes(alone[i].halfspaces), Planes(single.halfspaces), 1e-9)) << field[i].name;
    }
    for (const int threads : {1, 2, 8, 0}) {
      options.num_threads = threads;
      const std::vector<Obstacle> all = InflateObstacles(field, radius, options);
      ASSERT_EQ(all.size(), field.size());
      for (std::size_t i = 0; i < field.size(); ++i) {
        SCOPED_TRACE(field[i].name + ", " + std::to_string(threads) + " threads");
        EXPECT_EQ(all[i].name, field[i].name);
        EXPECT_EQ(all[i].hull.vertices(), alone[i].hull.vertices());
        EXPECT_EQ(all[i].halfspaces.A(), alone[i].halfspaces.A());
        EXPECT_EQ(all[i].halfspaces.b(), alone[i].halfspaces.b());
      }
    }
  }
  InflationOptions bad;
  bad.num_threads = -1;
  EXPECT_THAT([&] { (void)InflateObstacles(field, radius, bad); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("inflation num_threads is -1; expected >= 0")));
}

TEST(BevelInflation, DirectionsAreUnitAndStartWithTheFaceNormals) {
  const Obstacle box = MakeBox("box", Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0.1, 0.2, 0.3));
  const std::vector<Eigen::Vector3d> d = BevelDirections(box, std::acos(1 / 1.15));
  ASSERT_EQ(d.size(), 26u);
  for (int i = 0; i < box.halfspaces.num_faces(); ++i) {
    EXPECT_LT((d[static_cast<std::size_t>(i)] - box.halfspaces.A().row(i).transpose()).norm(), 1e-15);
  }
  for (const auto& u : d) EXPECT_NEAR(u.norm(), 1.0, 1e-15);
  // A finer tolerance needs more directions; a coarser one no more.
  EXPECT_GT(BevelDirections(box, std::acos(1 / 1.05)).size(), 26u);
  EXPECT_LE(BevelDirections(box, std::acos(1 / 1.5)).size(), 26u);
}

TEST(BevelInflation, BadOptions) {
  const Obstacle box = MakeBox("box", Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  EXPECT_EQ(ParseInflationMethod("bevel"), InflationMethod::kBevel);
  EXPECT_EQ(ParseInflationMethod("faces"), InflationMethod::kFaces);
  EXPECT_STREQ(ToString(InflationMethod::kFaces), "faces");
  EXPECT_THAT([&] { (void)ParseInflationMethod("ball"); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("inflation 'ball' is not a method; expected 'bevel' or 'faces'")));
  for (double t : {0.0, 0.005, 1.5, double(NAN)}) {
    EXPECT_THAT([&] { (void)InflateObstacle(box, 0.06, InflationOptions{InflationMethod::kBevel, t}); },
                ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("inflation tolerance is")));
  }
  EXPECT_THAT([&] { (void)BevelDirections(box, 2.0); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("max_angle is 2")));
  EXPECT_EQ(InflateObstacle(box, 0.0).hull.num_vertices(), 8);
}

}  // namespace
}  // namespace clutterfly::environment
