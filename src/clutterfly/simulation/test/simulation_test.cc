#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/control/tvlqr.h"
#include "clutterfly/environment/environment.h"
#include "clutterfly/geometry/vpolytope.h"
#include "clutterfly/model/vehicle.h"
#include "clutterfly/simulation/estimator.h"
#include "clutterfly/simulation/max_speed.h"
#include "clutterfly/simulation/metrics.h"
#include "clutterfly/simulation/simulator.h"
#include "clutterfly/simulation/test/test_trajectories.h"

namespace clutterfly::simulation {
namespace {

using ::testing::HasSubstr;
using trajectory::PiecewisePolynomial;

template <typename F>
std::string ThrowMessage(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

PiecewisePolynomial Hover(const Eigen::Vector3d& p, double duration) {
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(6, 4);
  C.row(0) << p.transpose(), 0.0;
  return PiecewisePolynomial::FromMonomial({duration}, {C});
}

environment::Obstacle Box(const std::string& name, const Eigen::Vector3d& lo,
                          const Eigen::Vector3d& hi) {
  Eigen::Matrix3Xd pts(3, 8);
  for (int i = 0; i < 8; ++i) {
    pts.col(i) << ((i & 1) ? hi.x() : lo.x()), ((i & 2) ? hi.y() : lo.y()),
        ((i & 4) ? hi.z() : lo.z());
  }
  environment::Obstacle o;
  o.name = name;
  o.hull = geometry::VPolytope(pts);
  o.halfspaces = geometry::HPolytope::FromBox(Eigen::AlignedBox3d(lo, hi));
  return o;
}

// Independent point-to-box distance: clamp.
double BoxDistance(const Eigen::Vector3d& x, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const Eigen::Vector3d c = x.cwiseMax(lo).cwiseMin(hi);
  const double d = (x - c).norm();
  if (d > 0.0) return d;
  return -(x - lo).cwiseMin(hi - x).minCoeff();  // inside: minus the depth
}

TEST(Estimator, KalmanFilterTracksConstantAcceleration) {
  PositionFilterOptions o;
  o.measurement_noise = 1e-3;
  o.acceleration_noise = 1e-3;  // the acceleration input is exact here
  PositionVelocityFilter kf(o, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.0);
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1e-3);
  const Eigen::Vector3d a(0.5, -0.2, 0.1), v0(1.0, 0.0, -0.5);
  for (int k = 1; k <= 300; ++k) {
    const double t = 0.01 * k;
    const Eigen::Vector3d p = v0 * t + 0.5 * a * t * t;
    kf.Update(p + Eigen::Vector3d(g(rng), g(rng), g(rng)), t, a);
  }
  const double t = 3.0;
  // Noise-limited: sqrt(P) bounds the error; 5 sigma.
  EXPECT_LT((kf.velocity() - (v0 + a * t)).norm(), 5 * std::sqrt(3 * kf.covariance()(1, 1)));
  EXPECT_LT((kf.position() - (v0 * t + 0.5 * a * t * t)).norm(),
            5 * std::sqrt(3 * kf.covariance()(0, 0)));
  Eigen::Vector3d p, v;
  kf.PredictAt(t + 0.1, a, &p, &v);
  EXPECT_LT((v - (v0 + a * (t + 0.1))).norm(), 0.01);
  EXPECT_TRUE(v.isApprox(kf.velocity() + 0.1 * a, 1e-14));
  EXPECT_TRUE(p.isApprox(kf.position() + 0.1 * kf.velocity() + 0.005 * a, 1e-14));
  EXPECT_THAT(ThrowMessage([] {
                PositionVelocityFilter f(PositionFilterOptions{0.0, 1e-3}, Eigen::Vector3d::Zero(),
                                         Eigen::Vector3d::Zero(), 0.0);
              }),
              HasSubstr("acceleration_noise = 0"));
}

TEST(Estimator, OrientationFilterLearnsBiasFromDelayedReferences) {
  OrientationFilterOptions o;
  o.kp = 5.0;
  o.ki = 2.0;
  const Eigen::Vector3d w(0.8, -0.3, 1.5), bias(0.02, -0.01, 0.015);
  Eigen::Quaterniond truth = Eigen::Quaterniond::Identity();
  OrientationFilter f(o, truth, 0.0);
  std::vector<Eigen::Quaterniond> history{truth};
  const double dt = 0.002, latency = 0.01;
  const int lag = static_cast<int>(std::round(latency / dt));
  for (int k = 1; k <= 5000; ++k) {  // 10 s
    truth = (truth * QuaternionExp(w * dt)).normalized();
    history.push_back(truth);
    f.Propagate(w + bias, k * dt);
    if (k % 4 == 0 && k >= lag) {  // 125 Hz references, 10 ms old
      f.Correct(history[k - lag], (k - lag) * dt, 4 * dt);
    }
  }
  EXPECT_LT((f.bias() - bias).norm(), 1e-3);
  EXPECT_LT(QuaternionLog(f.attitude().conjugate() * truth).norm(), 1e-3);
  EXPECT_THAT(ThrowMessage([] {
                OrientationFilter g(OrientationFilterOptions{-1.0, 0.0, 0.1},
                                    Eigen::Quaterniond::Identity(), 0.0);
              }),
              HasSubstr("kp = -1"));
}

TEST(Metrics, ClearanceMatchesBoxDistanceAndSkipsFarObstacles) {
  const Eigen::Vector3d lo1(0, 0, 0), hi1(0.2, 0.3, 1.0), lo2(1.0, -0.5, 0), hi2(1.1, 0.5, 2.0);
  const ObstacleClearance clearance({Box("a", lo1, hi1), Box("b", lo2, hi2)}, 0.05);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-0.5, 1.5);
  int skipped = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3d x(u(rng), u(rng), u(rng));
    const double da = BoxDistance(x, lo1, hi1), db = BoxDistance(x, lo2, hi2);
    const ObstacleClearance::Query q = clearance.At(x);
    EXPECT_NEAR(q.clearance, std::min(da, db) - 0.05, 1e-9) << x.transpose();
    EXPECT_EQ(q.obstacle, da <= db ? 0 : 1);
    // With a bound below the truth: either skipped (+infinity) or an exact value above it.
    const double bound = std::min(da, db) - 0.05 - 1e-3;
    const ObstacleClearance::Query bounded = clearance.At(x, bound);
    EXPECT_TRUE(bounded.obstacle == -1 || bounded.clearance >= bound);
    if (bounded.obstacle == -1) {
      EXPECT_EQ(bounded.clearance, std::numeric_limits<double>::infinity());
      ++skipped;
    }
  }
  EXPECT_GT(skipped, 30);  // the lower bounds do prune
  EXPECT_THAT(ThrowMessage([] { ObstacleClearance c({}, -0.1); }), HasSubstr("radius = -0.1"));
  environment::Obstacle hollow;
  hollow.name = "hollow";
  EXPECT_THAT(ThrowMessage([&] { ObstacleClearance c({hollow}, 0.1); }),
              HasSubstr("obstacle 'hollow' has no vertex"));
}

TEST(Metrics, ComputedFromALogMatchHandValues) {
  FlightLog log;
  for (int i = 0; i <= 10; ++i) {
    FlightSample s;
    s.time = 0.1 * i;
    s.reference.position = Eigen::Vector3d(0.1 * i, 0, 1);
    s.truth.position = s.reference.position + Eigen::Vector3d(0, 0.01, 0);  // 1 cm off
    if (i == 7) s.truth.position.y() = 0.03;
    s.truth.velocity = Eigen::Vector3d(1.0, 0, 0);
    s.saturated[2] = (i == 4 || i == 5);
    log.samples.push_back(s);
  }
  const ObstacleClearance clearance({Box("wall", {0.5, 0.06, 0}, {0.6, 0.5, 2})}, 0.02);
  const TrackingMetrics m = ComputeMetrics(log, &clearance);
  EXPECT_NEAR(m.max_position_error, 0.03, 1e-12);
  EXPECT_NEAR(m.max_position_error_time, 0.7, 1e-12);
  // Time-weighted RMS: each sample covers the 0.1 s before it; one of ten intervals at 3 cm.
  EXPECT_NEAR(m.rms_position_error, std::sqrt((9 * 1e-4 + 9e-4) / 10), 1e-12);
  EXPECT_NEAR(m.saturation_time, 0.2, 1e-12);
  // Closest: y = 0.01 at x = 0.5 or 0.6: 5 cm to the wall minus 2 cm radius.
  EXPECT_NEAR(m.min_clearance, 0.03, 1e-9);
  EXPECT_EQ(m.closest_obstacle, "wall");
  EXPECT_FALSE(m.collision);
  EXPECT_NEAR(m.peak_speed, 1.0, 1e-12);
  log.samples[5].truth.position = Eigen::Vector3d(0.55, 0.1, 1.0);  // inside the wall
  EXPECT_TRUE(ComputeMetrics(log, &clearance).collision);
  log.samples[3].time = 0.05;
  log.samples[4].time = 0.05;
  EXPECT_THAT(ThrowMessage([&] { ComputeMetrics(log); }), HasSubstr("does not increase"));
}

TEST(Simulator, IdealLoopTracksAlmostExactly) {
  const model::VehicleParameters p;
  const control::TvlqrController c =
      control::TvlqrController::Synthesize(testing::Circle(0.5, 1.0, 1.0), p);
  SimulationOptions o = SimulationOptions::Ideal();
  const SimulationResult r = Simulate(c, o);
  EXPECT_EQ(r.status, SimulationStatus::kCompleted);
  // Left: 500 Hz zero-order hold, 120 Hz commands, motor lag the TVLQR does not model.
  EXPECT_LT(r.metrics.max_position_error, 3e-3);
  EXPECT_EQ(r.metrics.saturation_time, 0.0);
  EXPECT_NEAR(r.end_time, c.duration() + o.hold_time, 1.0 / o.physics_rate_hz);
  EXPECT_NEAR(r.metrics.peak_speed, 1.0, 0.02);
  // The log holds what it says.
  ASSERT_GT(r.log.samples.size(), 100u);
  const FlightSample& s = r.log.samples[r.log.samples.size() / 2];
  EXPECT_LT((s.truth.position - s.reference.position).norm(), 3e-3);
  EXPECT_LT((s.estimate.position - s.truth.position).norm(), 0.01);
  EXPECT_NEAR(s.battery_voltage, p.duty_map.nominal_voltage, 1e-12);
  EXPECT_NEAR(r.log.samples[1].time - r.log.samples[0].time, 1.0 / o.log_rate_hz, 1e-9);
  const TrackingMetrics from_log = ComputeMetrics(r.log);
  EXPECT_NEAR(from_log.max_position_error, r.metrics.max_position_error, 1e-3);
}

TEST(Simulator, SameSeedSameFlightDifferentSeedDifferentNoise) {
  const model::VehicleParameters p;
  const control::TvlqrController c =
      control::TvlqrController::Synthesize(Hover({0, 0, 1}, 1.0), p);
  SimulationOptions o;
  o.hold_time = 0.2;
  o.seed = 7;
  const SimulationResult a = Simulate(c, o), b = Simulate(c, o);
  ASSERT_EQ(a.log.samples.size(), b.log.samples.size());
  for (size_t i = 0; i < a.log.samples.size(); ++i) {
    ASSERT_EQ(a.log.samples[i].truth.position, b.log.samples[i].truth.position);
  }
  o.seed = 8;
  const SimulationResult d = Simulate(c, o);
  EXPECT_NE(a.log.samples.back().truth.position, d.log.samples.back().truth.position);
}

void ExpectTrackedWithin2cmRms(const PiecewisePolynomial& traj, const char* what) {
  const model::VehicleParameters p;
  const control::TvlqrController c = control::TvlqrController::Synthesize(traj, p);
  for (unsigned seed : {1u, 2u}) {
    SimulationOptions o;  // default noise, latency, dropouts, drag, battery
    o.seed = seed;
    o.log_rate_hz = 0.0;
    const SimulationResult r = Simulate(c, o);
    EXPECT_EQ(r.status, SimulationStatus::kCompleted) << what;
    EXPECT_LT(r.metrics.rms_position_error, 0.02) << what << " seed " << seed;
    EXPECT_LT(r.metrics.max_position_error, 0.05) << what << " seed " << seed;
    EXPECT_GT(r.metrics.rms_position_error, 1e-4) << what;  // noise is really on
    EXPECT_NEAR(r.metrics.peak_speed, traj.PeakSpeed(), 0.1) << what;
  }
}

TEST(Simulator, CircleAtOneMetrePerSecondWithin2cmRms) {
  ExpectTrackedWithin2cmRms(testing::Circle(0.5, 1.0, 1.5), "circle");
}

TEST(Simulator, FigureEightAtOneMetrePerSecondWithin2cmRms) {
  const PiecewisePolynomial eight = testing::FigureEight(0.8, 1.0, 1.0);
  ExpectTrackedWithin2cmRms(eight.ScaledToPeakSpeed(1.0), "figure eight");
}

// The real Crazyswarm file from shared/ (the fresh-clone CI keeps shared/ beside the checkout;
// a clone elsewhere skips, as io's reader test does).
TEST(Simulator, CrazyswarmFigureEightFileWithin2cmRms) {
  const std::string path =
      std::string(CLUTTERFLY_SOURCE_DIR) + "/../shared/data/crazyswarm/figure8.csv";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  const PiecewisePolynomial eight = testing::ReadCrazyswarmCsv(path, Eigen::Vector3d(0, 0, 1));
  ASSERT_EQ(eight.num_pieces(), 10);
  ExpectTrackedWithin2cmRms(eight.ScaledToPeakSpeed(1.0), "crazyswarm figure8.csv");
}

TEST(Simulator, RecoversFromTwentyDegreesAtHover) {
  const model::VehicleParameters p;
  const control::TvlqrController c =
      control::TvlqrController::Synthesize(Hover({0, 0, 1}, 0.5), p);
  SimulationOptions o;
  o.hold_time = 3.0;
  o.initial_rpy_error = Eigen::Vector3d(20.0 * std::numbers::pi / 180.0, 0, 0);
  const SimulationResult r = Simulate(c, o);
  ASSERT_EQ(r.status, SimulationStatus::kCompleted);
  const FlightSample& last = r.log.samples.back();
  EXPECT_LT((last.truth.position - Eigen::Vector3d(0, 0, 1)).norm(), 0.01);
  EXPECT_LT(std::abs(last.truth.rpy.x()), 0.02);
  EXPECT_GT(r.metrics.max_position_error, 0.005);  // the disturbance did push it away
}

TEST(Simulator, FlagsCollisionWithTrueObstacle) {
  const model::VehicleParameters p;
  const control::TvlqrController c =
      control::TvlqrController::Synthesize(testing::Circle(0.5, 1.0, 1.0), p);
  // A pole on the circle's path at (0, 0.5).
  const ObstacleClearance poles({Box("pole", {-0.02, 0.48, 0}, {0.02, 0.52, 2})}, 0.05);
  SimulationOptions o = SimulationOptions::Ideal();
  const SimulationResult r = Simulate(c, o, &poles);
  EXPECT_TRUE(r.metrics.collision);
  EXPECT_LT(r.metrics.min_clearance, -0.05);
  EXPECT_EQ(r.metrics.closest_obstacle, "pole");
  const ObstacleClearance far({Box("far", {3, 3, 0}, {3.1, 3.1, 2})}, 0.05);
  const SimulationResult s = Simulate(c, o, &far);
  EXPECT_FALSE(s.metrics.collision);
  EXPECT_GT(s.metrics.min_clearance, 2.0);
}

TEST(Simulator, MismatchAndWindDegradeButDoNotBreakTracking) {
  const model::VehicleParameters p;
  const control::TvlqrController c =
      control::TvlqrController::Synthesize(testing::Circle(0.5, 1.0, 1.0), p);
  SimulationOptions o;
  o.log_rate_hz = 0.0;
  const double nominal = Simulate(c, o).metrics.rms_position_error;
  o.mismatch.mass_scale = 1.1;
  o.mismatch.kf_scale = 0.92;
  o.mismatch.inertia_scale = 1.3;
  o.wind.enabled = true;
  const SimulationResult r = Simulate(c, o);
  EXPECT_EQ(r.status, SimulationStatus::kCompleted);
  EXPECT_GT(r.metrics.rms_position_error, nominal);
  EXPECT_LT(r.metrics.max_position_error, 0.1);
  const model::VehicleParameters plant = ApplyMismatch(p, o.mismatch);
  EXPECT_NEAR(plant.mass, 1.1 * p.mass, 1e-15);
  EXPECT_NEAR(plant.rotor.kf, 0.92 * p.rotor.kf, 1e-15);
}

TEST(Simulator, ProgressAndOptionErrors) {
  const model::VehicleParameters p;
  const control::TvlqrController c = control::TvlqrController::Synthesize(Hover({0, 0, 1}, 0.5), p);
  SimulationOptions o;
  o.hold_time = 0.5;
  std::vector<double> seen;
  Simulate(c, o, nullptr, [&](double t, double total) {
    EXPECT_NEAR(total, 1.0, 1e-12);
    seen.push_back(t);
  });
  ASSERT_GE(seen.size(), 10u);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_NEAR(seen.back(), 1.0, 1e-9);
  auto msg = [&](auto mutate) {
    SimulationOptions bad;
    mutate(bad);
    return ThrowMessage([&] { Simulate(c, bad); });
  };
  EXPECT_THAT(msg([](SimulationOptions& b) { b.physics_rate_hz = 400; }),
              HasSubstr("physics_rate_hz = 400"));
  EXPECT_THAT(msg([](SimulationOptions& b) { b.control_rate_hz = 0; }),
              HasSubstr("control_rate_hz = 0"));
  EXPECT_THAT(msg([](SimulationOptions& b) { b.mocap.dropout_probability = 1.0; }),
              HasSubstr("mocap.dropout_probability = 1"));
  EXPECT_THAT(msg([](SimulationOptions& b) { b.radio.latency = -0.1; }),
              HasSubstr("radio.latency = -0.1"));
  EXPECT_THAT(msg([](SimulationOptions& b) { b.aerodynamics.thrust_noise_time_constant = 0; }),
              HasSubstr("aerodynamics.thrust_noise_time_constant = 0"));
  EXPECT_THAT(msg([](SimulationOptions& b) { b.mismatch.mass_scale = 0; }),
              HasSubstr("mismatch.mass_scale = 0"));
  EXPECT_THAT(msg([](SimulationOptions& b) { b.divergence_distance = 0; }),
              HasSubstr("divergence_distance = 0"));
}

TEST(Simulator, ReportsDivergence) {
  model::VehicleParameters p;
  const control::TvlqrController c = control::TvlqrController::Synthesize(Hover({0, 0, 1}, 0.5), p);
  SimulationOptions o = SimulationOptions::Ideal();
  o.mismatch.kf_scale = 0.4;  // cannot even hover
  o.hold_time = 2.0;
  const SimulationResult r = Simulate(c, o);
  EXPECT_EQ(r.status, SimulationStatus::kDiverged);
  EXPECT_LT(r.end_time, 2.5);
}

TEST(MaxSpeed, BracketsTheShortestPassingDurationIndependentOfThreads) {
  const model::VehicleParameters p;
  const PiecewisePolynomial circle = testing::Circle(0.5, 1.0, 1.0);
  MaxSpeedOptions o;
  o.runs = 2;
  o.relative_tolerance = 0.1;
  o.max_error = 0.02;
  o.simulation.hold_time = 0.3;
  o.threads = 1;
  const MaxSpeedResult a = FindMaxSpeed(circle, p, o);
  ASSERT_EQ(a.status, MaxSpeedStatus::kFound);
  EXPECT_TRUE(a.best.passed);
  EXPECT_GT(a.failing_duration, 0.0);
  EXPECT_LT(a.failing_duration, a.duration);
  EXPECT_LE((a.duration - a.failing_duration) / a.duration, o.relative_tolerance);
  EXPECT_NEAR(a.peak_speed, circle.ScaledToDuration(a.duration).PeakSpeed(), 1e-9);
  EXPECT_GT(a.peak_speed, 1.0);  // faster than the 1 m/s it was planned at
  // An independent re-evaluation at the answer passes, just below it fails.
  EXPECT_TRUE(EvaluateDuration(circle, p, a.duration, o).passed);
  EXPECT_FALSE(EvaluateDuration(circle, p, a.failing_duration, o).passed);
  o.threads = 2;
  const MaxSpeedResult b = FindMaxSpeed(circle, p, o);
  ASSERT_EQ(a.candidates.size(), b.candidates.size());
  for (size_t i = 0; i < a.candidates.size(); ++i) {
    EXPECT_EQ(a.candidates[i].duration, b.candidates[i].duration);
    EXPECT_EQ(a.candidates[i].worst_max_error, b.candidates[i].worst_max_error);
  }
  EXPECT_NE(RunSeed(1, 0), RunSeed(1, 1));
  EXPECT_NE(RunSeed(1, 0), RunSeed(2, 0));
  MaxSpeedOptions bad;
  bad.runs = 0;
  EXPECT_THAT(ThrowMessage([&] { FindMaxSpeed(circle, p, bad); }), HasSubstr("runs = 0"));
  bad = {};
  bad.relative_tolerance = 1.0;
  EXPECT_THAT(ThrowMessage([&] { FindMaxSpeed(circle, p, bad); }),
              HasSubstr("relative_tolerance = 1"));
  EXPECT_THAT(ThrowMessage([&] { FindMaxSpeed(PiecewisePolynomial(), p); }), HasSubstr("empty"));
}

}  // namespace
}  // namespace clutterfly::simulation
