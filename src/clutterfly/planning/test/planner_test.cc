// End-to-end tests of the planner: the pipeline on the four courses (every returned piece passes
// the certificate, and an independent dense sampling finds no point inside an inflated
// obstacle), an unreachable goal reported as infeasible with the disconnected part named, and the tight and
// paper formulations agreeing on the optimum of the same program.
#include <algorithm>
#include <cstdio>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/random_fields.h"
#include "clutterfly/planning/certificate.h"
#include "clutterfly/planning/dynamic_limits.h"
#include "clutterfly/planning/pipeline.h"
#include "clutterfly/planning/planner.h"
#include "clutterfly/planning/test/box_world.h"

namespace clutterfly::planning {
namespace {

using Eigen::Vector3d;

TEST(PipelineTest, CoursesArePlannedAndCertified) {
  for (const std::string course : {"forest", "walls", "poles11", "strings"}) {
    const environment::Environment env = environment::LoadEnvironment(course);
    const PipelineResult r = PlanThroughEnvironment(env);
    ASSERT_TRUE(r.plan.status == PlanStatus::kOptimal || r.plan.status == PlanStatus::kFeasible)
        << course << ": " << r.plan.message;
    EXPECT_TRUE(r.plan.certificate.certified) << r.plan.certificate.summary;
    const trajectory::PiecewisePolynomial& traj = r.plan.trajectory;
    ASSERT_FALSE(traj.empty());
    EXPECT_LT((traj.Position(0.0) - env.start).norm(), 1e-6) << course;
    EXPECT_LT((traj.Position(traj.total_duration()) - env.goal).norm(), 1e-6) << course;
    EXPECT_LT(traj.ContinuityError(3), 1e-6) << course;
    // Independent of the certificate: dense samples stay out of every inflated obstacle.
    for (int i = 0; i <= 4000; ++i) {
      const Vector3d p = traj.Position(traj.total_duration() * i / 4000.0);
      for (const auto& o : r.inflated_obstacles) {
        ASSERT_GT(o.halfspaces.MaxViolation(p), 0.0) << course << " inside " << o.name;
      }
      EXPECT_TRUE(env.bounds.contains(p));
    }
  }
}

TEST(PipelineTest, RegionsThatDoNotConnectTheRouteAreNamedInTheMessage) {
  // Two regions only (the start's and the goal's) on a course where they do not overlap, no
  // route connection: route_not_connected (not proven infeasible), and the message points at
  // the segmentation.
  const environment::Environment env = environment::LoadEnvironment("walls");
  PipelineOptions o;
  o.segmentation.max_regions = 2;
  o.segmentation.connect_route = false;
  const PipelineResult r = PlanThroughEnvironment(env, o);
  // Not proven infeasible: a free path exists, the regions grown just do not follow it.
  ASSERT_EQ(r.plan.status, PlanStatus::kRouteNotConnected) << r.plan.message;
  EXPECT_FALSE(r.segmentation.route_connected);
  EXPECT_FALSE(r.segmentation.route_proven_disconnected);
  EXPECT_EQ(r.segmentation.explicit_regions, 2);
  EXPECT_NE(r.plan.message.find("did not connect the route: 2 regions (cap 2"), std::string::npos)
      << r.plan.message;
  EXPECT_NE(r.plan.message.find("not proven disconnected"), std::string::npos) << r.plan.message;
  EXPECT_EQ(ToString(r.plan.status), "route_not_connected");
  // With the course's default segmentation the report says the route is connected.
  const PipelineResult ok = PlanThroughEnvironment(env);
  EXPECT_TRUE(ok.segmentation.route_connected);
  EXPECT_EQ(ok.segmentation.explicit_regions + ok.segmentation.repair_regions +
                ok.segmentation.heuristic_regions,
            ok.regions.size());
}

// The environment moved by `offset` (metres), built by the test itself: obstacles rebuilt from
// their moved vertices (qhull), bounds, mission and seeds moved.
environment::Environment Moved(const environment::Environment& e, const Vector3d& offset) {
  environment::Environment m = e;
  m.obstacles.clear();
  for (const auto& o : e.obstacles) {
    m.obstacles.push_back(environment::MakeObstacle(o.name, o.hull.vertices().colwise() + offset));
  }
  m.bounds = Eigen::AlignedBox3d(e.bounds.min() + offset, e.bounds.max() + offset);
  m.start += offset;
  m.goal += offset;
  for (auto& w : m.waypoints) w += offset;
  for (auto& s : m.seeds) s += offset;
  return m;
}

TEST(PipelineTest, FarFromTheOriginTheSameFieldGivesTheSameTrajectoryUpToTheOffset) {
  // A random forest and a course, at 0, 1 km and 100 km: the planner works in the local frame, so
  // all three are the same problem up to the rounding of the translation (ulp(1e5) = 1.5e-11 m).
  // The trajectories must agree up to the offset to 1e-6 of the field's size; the result is the
  // world-frame certificate's, and dense samples of the world trajectory stay out of every
  // obstacle the test moved and inflated itself.
  environment::RandomForestOptions fo;
  fo.num_poles = 12;
  fo.region = Eigen::AlignedBox3d(Vector3d(0, -1, 0), Vector3d(3, 1, 1.5));
  fo.seed = 7;
  const std::vector<std::pair<std::string, environment::Environment>> fields = {
      {"random forest", environment::GenerateRandomForest(fo)},
      {"forest", environment::LoadEnvironment("forest")}};
  for (const auto& [name, field] : fields) {
    const double size = field.bounds.diagonal().norm();
    const PipelineResult at_origin = PlanThroughEnvironment(field);
    ASSERT_TRUE(at_origin.plan.certificate.certified) << name << ": " << at_origin.plan.message;
    for (const double d : {1e3, 1e5}) {
      const Vector3d offset(d, -0.5 * d, 0.25 * d);
      const environment::Environment moved = Moved(field, offset);
      const PipelineResult far = PlanThroughEnvironment(moved);
      ASSERT_TRUE(far.plan.status == PlanStatus::kOptimal || far.plan.status == PlanStatus::kFeasible)
          << name << " at " << d << " m: " << far.plan.message;
      EXPECT_TRUE(far.plan.certificate.certified) << far.plan.certificate.summary;
      EXPECT_EQ(far.plan.piece_regions, at_origin.plan.piece_regions) << name << " at " << d;
      const auto& a = at_origin.plan.trajectory;
      const auto& b = far.plan.trajectory;
      ASSERT_EQ(a.num_pieces(), b.num_pieces()) << name << " at " << d;
      double worst = 0.0;
      for (int j = 0; j < a.num_pieces(); ++j) {
        EXPECT_EQ(a.duration(j), b.duration(j));
        const Eigen::MatrixXd diff =
            (b.control_points(j).leftCols<3>().rowwise() - offset.transpose()) - a.control_points(j).leftCols<3>();
        worst = std::max(worst, diff.cwiseAbs().maxCoeff());
      }
      EXPECT_LT(worst, 1e-6 * size) << name << " at " << d << " m";
      char measured[32];
      std::snprintf(measured, sizeof(measured), "%.3e", worst);
      RecordProperty(name + " at " + std::to_string(static_cast<long>(d)) + " m, largest control point difference",
                     measured);
      // The world-frame proof, run here on the world values: the moved trajectory in the world
      // regions, against the obstacles inflated in the world frame.
      std::vector<geometry::HPolytope> polytopes;
      for (const auto& r : far.regions.regions()) polytopes.push_back(r.polytope);
      const auto inflated = environment::InflateObstacles(moved.obstacles, moved.vehicle_radius);
      EXPECT_TRUE(CertifyTrajectory(b, far.plan.piece_regions, polytopes, inflated, moved.bounds).certified);
      EXPECT_LT((b.Position(0.0) - moved.start).norm(), 1e-9 * d);
      EXPECT_LT((b.Position(b.total_duration()) - moved.goal).norm(), 1e-9 * d);
      for (int i = 0; i <= 2000; ++i) {
        const Vector3d p = b.Position(b.total_duration() * i / 2000.0);
        for (const auto& o : inflated) ASSERT_GT(o.halfspaces.MaxViolation(p), 0.0) << name << " inside " << o.name;
        EXPECT_TRUE(moved.bounds.contains(p));
      }
    }
  }
}

TEST(PipelineTest, FarFromTheOriginBadSeedsAreNamedInWorldCoordinates) {
  environment::Environment field = Moved(environment::LoadEnvironment("forest"), Vector3d(1000, 0, 0));
  field.waypoints = {Vector3d(1000.4, 0.12, 0.5)};  // the axis of pole_1
  try {
    (void)PlanThroughEnvironment(field);
    ADD_FAILURE() << "expected a seed inside an obstacle";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("at (1000.4, 0.12, 0.5) lies inside inflated obstacle 'pole_1'"),
              std::string::npos)
        << e.what();
  }
}

TEST(PlannerTest, TimeAllocationIsFasterThanTheUniformTimingAndStaysWithinItsLimits) {
  const environment::Environment env = environment::LoadEnvironment("forest");
  PlanSettings settings;  // the CLI's defaults: 1 m/s, the Crazyflie's thrust range
  const PipelineResult uniform = PlanThroughEnvironment(env, PipelineOptionsOf(settings));
  ASSERT_TRUE(uniform.plan.certificate.certified);
  const TimedPlan a = TimePlan(uniform.plan.trajectory, settings);
  ASSERT_TRUE(a.within);
  settings.time_allocation = true;
  const PipelineResult allocated = PlanThroughEnvironment(env, PipelineOptionsOf(settings));
  ASSERT_TRUE(allocated.plan.certificate.certified) << allocated.plan.certificate.summary;
  const TimeAllocationStatistics& ta = allocated.plan.stats.time_allocation;
  ASSERT_TRUE(ta.allocated) << ta.message;
  // The durations are the allocation's, and they are not all equal.
  const auto& d = allocated.plan.trajectory.durations();
  EXPECT_NEAR(allocated.plan.trajectory.total_duration(), ta.duration, 1e-9);
  EXPECT_GT(*std::max_element(d.begin(), d.end()), 1.05 * *std::min_element(d.begin(), d.end()));
  // Within the limits for all t, proven independently of the polish's constraints.
  const DynamicLimitsReport proof = ProveDynamicLimits(allocated.plan.trajectory, DynamicLimitsOf(settings));
  EXPECT_TRUE(proof.within) << proof.summary;
  // Faster than the uniform timing of the unit-time plan.
  EXPECT_LT(ta.duration, a.trajectory.total_duration());
  const TimedPlan b = TimePlan(allocated.plan.trajectory, settings);
  ASSERT_TRUE(b.within);
  EXPECT_LE(b.trajectory.total_duration(), ta.duration * (1 + 1e-6));
}

TEST(PlannerTest, UnreachableGoalIsInfeasibleNotATimeOut) {
  // Two disjoint boxes: the start in one, the goal in the other.
  std::vector<regions::Region> rs(2);
  rs[0].polytope = geometry::HPolytope::FromBox(
      Eigen::AlignedBox3d(Vector3d(0, 0, 0), Vector3d(1, 1, 1)));
  rs[1].polytope = geometry::HPolytope::FromBox(
      Eigen::AlignedBox3d(Vector3d(2, 0, 0), Vector3d(3, 1, 1)));
  const regions::RegionSet set(rs);
  PlanningProblem problem;
  problem.start = Vector3d(0.5, 0.5, 0.5);
  problem.goal = Vector3d(2.5, 0.5, 0.5);
  problem.regions = &set;
  problem.bounds = Eigen::AlignedBox3d(Vector3d(0, 0, 0), Vector3d(3, 1, 1));
  const PlanResult r = PlanTrajectory(problem);
  EXPECT_EQ(r.status, PlanStatus::kInfeasible);
  EXPECT_EQ(r.disconnection, Disconnection::kDisconnected);
  EXPECT_TRUE(r.trajectory.empty());
  problem.goal = Vector3d(1.5, 0.5, 0.5);  // in no region
  const PlanResult outside = PlanTrajectory(problem);
  EXPECT_EQ(outside.status, PlanStatus::kInfeasible);
  EXPECT_EQ(outside.disconnection, Disconnection::kGoalOutsideRegions);
  EXPECT_FALSE(outside.message.empty());
  problem.regions = nullptr;
  EXPECT_THROW((void)PlanTrajectory(problem), std::invalid_argument);
}

// Regions from boxes, for the piece-count tests below.
regions::RegionSet BoxRegions(const std::vector<Eigen::AlignedBox3d>& boxes,
                              double min_overlap_depth) {
  std::vector<regions::Region> rs;
  for (const auto& b : boxes) {
    regions::Region r;
    r.polytope = geometry::HPolytope::FromBox(b);
    rs.push_back(r);
  }
  return regions::RegionSet(rs, min_overlap_depth);
}

TEST(PlannerTest, NoChainOverAConnectedRegionGraphIsRouteNotConnected) {
  // Two boxes overlapping by 2 mm in x: adjacent for a graph built with an overlap depth of
  // 0.5 mm, but no point lies in both with a 1 cm control-point margin, so no chain of pieces
  // exists for any piece count (by hand: a junction must satisfy x <= 1.002 - 0.01 and
  // x >= 1 + 0.01). The planner cannot prove that from its search, so it must not answer
  // "infeasible" (exit 3 means proven): it tries more pieces, then says route_not_connected.
  const regions::RegionSet set = BoxRegions(
      {Eigen::AlignedBox3d(Vector3d(0, 0, 0), Vector3d(1.002, 1, 1)),
       Eigen::AlignedBox3d(Vector3d(1, 0, 0), Vector3d(2, 1, 1))},
      5e-4);
  ASSERT_TRUE(set.Overlap(0, 1));
  PlanningProblem problem;
  problem.start = Vector3d(0.5, 0.5, 0.5);
  problem.goal = Vector3d(1.5, 0.5, 0.5);
  problem.regions = &set;
  problem.bounds = Eigen::AlignedBox3d(Vector3d(0, 0, 0), Vector3d(2, 1, 1));
  PlannerOptions o;
  o.polish = false;
  o.margin = 0.01;
  const PlanResult r = PlanTrajectory(problem, o);
  EXPECT_EQ(r.status, PlanStatus::kRouteNotConnected) << r.message;
  EXPECT_EQ(r.disconnection, Disconnection::kNone);
  EXPECT_EQ(r.stats.assignment.piece_retries, o.extra_piece_retries);
  EXPECT_TRUE(r.trajectory.empty());
  // Pieces 3, 4, 6 and 10 (a shortest region path of 2, plus 1, 2, 4 and 8 extra): all named.
  EXPECT_NE(r.message.find("tried 3, 4, 6, 10 pieces"), std::string::npos) << r.message;
  // Without retries: the same status (still no proof).
  o.extra_piece_retries = 0;
  EXPECT_EQ(PlanTrajectory(problem, o).status, PlanStatus::kRouteNotConnected);
  // With the piece count given, "no assignment" is a proof for that count: infeasible.
  o.num_pieces = 4;
  EXPECT_EQ(PlanTrajectory(problem, o).status, PlanStatus::kInfeasible);
}

TEST(PlannerTest, MorePiecesBendThroughAHairpin) {
  // A hairpin corridor of three 0.1 m boxes: out along y, across, and back. Four pieces (the
  // shortest region path of 3 plus 1) have no Bernstein chain through the turn; the retry with
  // two extra pieces per leg plans it. Checked independently: the trajectory stays in the union
  // of the boxes at dense samples and ends at the goal.
  const double w = 0.1, len = 2.0;
  const std::vector<Eigen::AlignedBox3d> boxes = {
      Eigen::AlignedBox3d(Vector3d(0, 0, 0), Vector3d(len + w, w, w)),
      Eigen::AlignedBox3d(Vector3d(len, 0, 0), Vector3d(len + w, 3 * w, w)),
      Eigen::AlignedBox3d(Vector3d(0, 2 * w, 0), Vector3d(len + w, 3 * w, w))};
  const regions::RegionSet set = BoxRegions(boxes, 1e-6);
  PlanningProblem problem;
  problem.start = Vector3d(0.5 * w, 0.5 * w, 0.5 * w);
  problem.goal = Vector3d(0.5 * w, 2.5 * w, 0.5 * w);
  problem.regions = &set;
  problem.bounds = Eigen::AlignedBox3d(Vector3d(0, 0, 0), Vector3d(len + w, 3 * w, w));
  PlannerOptions o;
  o.polish = false;
  o.extra_piece_retries = 0;
  const PlanResult first = PlanTrajectory(problem, o);
  ASSERT_EQ(first.status, PlanStatus::kRouteNotConnected) << first.message;
  EXPECT_EQ(first.stats.num_pieces, 4);
  o.extra_piece_retries = 3;
  const PlanResult r = PlanTrajectory(problem, o);
  ASSERT_EQ(r.status, PlanStatus::kOptimal) << r.message;
  EXPECT_GE(r.stats.assignment.piece_retries, 1);
  EXPECT_GT(r.stats.num_pieces, 4);
  EXPECT_TRUE(r.certificate.certified) << r.certificate.summary;
  const trajectory::PiecewisePolynomial& traj = r.trajectory;
  EXPECT_LT((traj.Position(traj.total_duration()) - problem.goal).norm(), 1e-6);
  for (int i = 0; i <= 4000; ++i) {
    const Vector3d p = traj.Position(traj.total_duration() * i / 4000.0);
    bool inside = false;
    for (const auto& b : boxes) inside = inside || b.exteriorDistance(p) <= 1e-9;
    ASSERT_TRUE(inside) << "sample " << i << " at " << p.transpose();
  }
}

TEST(PlannerTest, PaperModeAgreesOnTheForestCourse) {
  const environment::Environment env = environment::LoadEnvironment("forest");
  PipelineOptions tight;
  const PipelineResult a = PlanThroughEnvironment(env, tight);
  ASSERT_TRUE(a.plan.certificate.certified) << a.plan.message;
  PipelineOptions paper;
  paper.regions = &a.regions;
  paper.planner.formulation = Formulation::kPaper;
  paper.planner.time_limit = 60.0;
  // Paper mode's own default of three extra pieces per leg (cubic C2 pieces need them).
  const PipelineResult b = PlanThroughEnvironment(env, paper);
  ASSERT_TRUE(b.plan.status == PlanStatus::kOptimal || b.plan.status == PlanStatus::kFeasible)
      << b.plan.message;
  EXPECT_TRUE(b.plan.certificate.certified) << b.plan.certificate.summary;
}

// The tight formulation at degree 3 and the paper's big-M program with Bernstein containment
// are two mixed-integer models of the same problem (cubic pieces, C2, minimum jerk, every control
// point in the piece's region), so their optima must agree. The paper's SOS containment is exact
// for a cubic, a superset of the Bernstein condition, so its optimum can only be lower or equal.
TEST(PlannerTest, TightAndPaperModesAgreeOnTheOptimum) {
  std::mt19937 rng(7);
  for (int instance = 0; instance < 6; ++instance) {
    const testing::BoxWorld w = testing::RandomMaze(rng, 3, 3 + instance % 2, 0.7);
    Eigen::AlignedBox3d bounds;
    bounds.setEmpty();
    for (const auto& b : w.boxes) bounds.extend(b);
    const regions::RegionSet set = BoxRegions(w.boxes, 1e-6);
    PlanningProblem problem;
    problem.start = w.start;
    problem.goal = w.goal;
    problem.regions = &set;
    problem.bounds = bounds;
    const int hops = HopDistances(w.graph, {0}).back();
    PlannerOptions o;
    o.polish = false;
    o.num_pieces = hops + 3;
    o.relative_gap = 1e-5;
    o.time_limit = 120.0;
    o.assignment_degree = 3;
    const PlanResult tight = PlanTrajectory(problem, o);
    o.formulation = Formulation::kPaper;
    o.paper_containment = planning::MisocpContainment::kBernstein;
    const PlanResult bernstein = PlanTrajectory(problem, o);
    o.paper_containment = planning::MisocpContainment::kSumOfSquares;
    const PlanResult sos_paper = PlanTrajectory(problem, o);
    ASSERT_EQ(tight.status, PlanStatus::kOptimal) << "instance " << instance << ": " << tight.message;
    ASSERT_EQ(bernstein.status, PlanStatus::kOptimal) << "instance " << instance << ": "
                                                      << bernstein.message;
    ASSERT_EQ(sos_paper.status, PlanStatus::kOptimal) << "instance " << instance << ": "
                                                      << sos_paper.message;
    const double c = tight.stats.assignment.cost;
    ASSERT_GT(c, 0.0) << "instance " << instance;
    EXPECT_NEAR(bernstein.stats.assignment.cost, c, 1e-4 * c + 1e-9) << "instance " << instance;
    EXPECT_LE(sos_paper.stats.assignment.cost, c * (1 + 1e-4) + 1e-9) << "instance " << instance;
  }
}

}  // namespace
}  // namespace clutterfly::planning
