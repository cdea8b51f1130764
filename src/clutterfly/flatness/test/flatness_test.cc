#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/flatness/flat_outputs.h"
#include "clutterfly/flatness/flatness.h"
#include "clutterfly/model/rigid_body.h"
#include "clutterfly/model/rotation.h"
#include "clutterfly/model/vehicle.h"
#include "clutterfly/testing/test_utils.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::flatness {
namespace {

using ::testing::HasSubstr;
using clutterfly::testing::ThrowMessage;
using trajectory::PiecewisePolynomial;

// A smooth, moderately aggressive 4-output trajectory: one degree-7 piece of 2 s with seeded
// coefficients on top of a hover at 1 m.
PiecewisePolynomial RandomTrajectory(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> coef(-1.0, 1.0);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(8, 4);
  for (int k = 1; k < 8; ++k) {
    for (int d = 0; d < 4; ++d) C(k, d) = 0.6 * coef(rng) / std::pow(2.0, k);
  }
  C(0, 2) = 1.0;
  return PiecewisePolynomial::FromMonomial({2.0}, {C});
}

TEST(FlatOutputSampler, MatchesTrajectoryEvaluate) {
  const PiecewisePolynomial traj = RandomTrajectory(3);
  const PiecewisePolynomial two = PiecewisePolynomial::FromMonomial(
      {2.0, 1.0}, {traj.MonomialCoefficients(0), traj.MonomialCoefficients(0)});
  const FlatOutputSampler sampler(two);
  for (double t : {0.0, 0.37, 1.2, 1.999, 2.0, 2.5, 3.0}) {
    const FlatOutputs f = sampler.At(t);
    constexpr double kTol = 1e-12;
    EXPECT_TRUE(f.position.isApprox(two.Position(t, 0), kTol)) << t;
    EXPECT_TRUE(f.velocity.isApprox(two.Position(t, 1), kTol)) << t;
    EXPECT_TRUE(f.acceleration.isApprox(two.Position(t, 2), kTol)) << t;
    EXPECT_TRUE(f.jerk.isApprox(two.Position(t, 3), kTol)) << t;
    EXPECT_TRUE(f.snap.isApprox(two.Position(t, 4), kTol)) << t;
    EXPECT_NEAR(f.yaw, two.Yaw(t, 0), kTol);
    EXPECT_NEAR(f.yaw_rate, two.Yaw(t, 1), kTol);
    EXPECT_NEAR(f.yaw_acceleration, two.Yaw(t, 2), kTol);
  }
  // Outside the trajectory: held end points, zero derivatives.
  const FlatOutputs after = sampler.At(10.0);
  EXPECT_TRUE(after.position.isApprox(two.Position(3.0), 1e-12));
  EXPECT_EQ(after.velocity.norm(), 0.0);
  EXPECT_EQ(sampler.At(-1.0).acceleration.norm(), 0.0);
  EXPECT_THAT(ThrowMessage([] { FlatOutputSampler s{PiecewisePolynomial()}; }),
              HasSubstr("empty trajectory"));
  const PiecewisePolynomial planar =
      PiecewisePolynomial::FromMonomial({1.0}, {Eigen::MatrixXd::Zero(4, 2)});
  EXPECT_THAT(ThrowMessage([&] { FlatOutputSampler s{planar}; }),
              HasSubstr("has 2 outputs, expected 3"));
}

TEST(Flatness, HoverAndSpinInPlace) {
  const model::VehicleParameters p;
  FlatOutputs f = HoverOutputs({0, 0, 1}, 0.4);
  FlatState s = ComputeFlatState(f, p);
  for (double w2 : s.squared_speeds) EXPECT_NEAR(w2, model::HoverSquaredSpeed(p), 1e-12);
  EXPECT_NEAR(s.rpy(2), 0.4, 1e-15);
  EXPECT_LT(s.rpy.head<2>().norm(), 1e-15);
  EXPECT_NEAR(s.thrust, p.mass * p.gravity, 1e-15);
  // Constant yaw rate: body rate about z only, no moment.
  f.yaw_rate = 2.0;
  s = ComputeFlatState(f, p);
  EXPECT_TRUE(s.w_B.isApprox(Eigen::Vector3d(0, 0, 2.0), 1e-14));
  EXPECT_LT(s.moment_B.norm(), 1e-15);
  // Yaw acceleration: moment about z only, I_zz psi''.
  f.yaw_acceleration = 3.0;
  s = ComputeFlatState(f, p);
  EXPECT_NEAR(s.moment_B.z(), p.inertia(2, 2) * 3.0, 1e-15);
  EXPECT_LT(s.moment_B.head<2>().norm(), 1e-15);
}

TEST(Flatness, DerivativesAgreeWithFiniteDifferences) {
  const model::VehicleParameters p;
  const FlatOutputSampler sampler(RandomTrajectory(11));
  constexpr double h = 1e-5;
  for (double t : {0.3, 0.9, 1.6}) {
    const FlatState s = FlatStateAt(sampler, t, p);
    const FlatState sp = FlatStateAt(sampler, t + h, p);
    const FlatState sm = FlatStateAt(sampler, t - h, p);
    const Eigen::Matrix3d Rdot = (sp.R_WB - sm.R_WB) / (2 * h);
    // Central differences: O(h^2) ~ 1e-10 truncation, 1e-11 / h rounding.
    constexpr double kFdTol = 1e-6;
    EXPECT_TRUE((s.R_WB.transpose() * Rdot).isApprox(model::Hat(s.w_B), kFdTol)) << t;
    EXPECT_LT(((sp.w_B - sm.w_B) / (2 * h) - s.w_dot_B).norm(), kFdTol * (1 + s.w_dot_B.norm()));
    EXPECT_LT(((sp.rpy - sm.rpy) / (2 * h) - s.rpy_rates).norm(), kFdTol);
    // The 12-state model with the flat inputs gives the flat state's derivative.
    const Eigen::Vector4d w2(s.squared_speeds[0], s.squared_speeds[1], s.squared_speeds[2],
                             s.squared_speeds[3]);
    const Eigen::Matrix<double, 12, 1> xd = model::EulerStateDerivative<double>(p, s.StateVector(), w2);
    Eigen::Matrix<double, 12, 1> expected;
    expected << s.velocity, s.rpy_rates, s.acceleration, s.w_dot_B;
    EXPECT_LT((xd - expected).norm(), 1e-10 * (1 + expected.norm())) << t;
    // R is a rotation and rpy describes it.
    EXPECT_TRUE((s.R_WB.transpose() * s.R_WB).isIdentity(1e-13));
    EXPECT_TRUE(model::RotationFromRpy(s.rpy(0), s.rpy(1), s.rpy(2)).isApprox(s.R_WB, 1e-13));
  }
}

// Open loop: the rigid body driven by the flatness squared speeds follows the flat state.
void CheckOpenLoop(const model::VehicleParameters& p, unsigned seed) {
  const FlatOutputSampler sampler(RandomTrajectory(seed));
  const double t0 = 0.25, horizon = 0.4, dt = 1e-4;
  const FlatState s0 = FlatStateAt(sampler, t0, p);
  model::QuadrotorState x;
  x.p_W = s0.position;
  x.v_W = s0.velocity;
  x.q_WB = Eigen::Quaterniond(s0.R_WB);
  x.w_B = s0.w_B;
  auto inputs = [&](double t) { return FlatStateAt(sampler, t, p).squared_speeds; };
  const int steps = static_cast<int>(std::round(horizon / dt));
  for (int i = 0; i < steps; ++i) x = model::StepRigidBody(p, x, inputs, t0 + i * dt, {}, dt);
  const FlatState s1 = FlatStateAt(sampler, t0 + horizon, p);
  // RK4 at 0.1 ms on a smooth input: global error ~1e-12; the open-loop plant amplifies it
  // over 0.4 s, so 1e-8 m and 1e-7 rad are tight but robust bounds.
  EXPECT_LT((x.p_W - s1.position).norm(), 1e-8);
  EXPECT_LT((x.v_W - s1.velocity).norm(), 1e-7);
  EXPECT_LT(Eigen::AngleAxisd(x.q_WB.toRotationMatrix().transpose() * s1.R_WB).angle(), 1e-7);
  EXPECT_LT((x.w_B - s1.w_B).norm(), 1e-6);
  // Non-trivial: the motion is real.
  EXPECT_GT((s1.position - s0.position).norm(), 0.02);
  EXPECT_GT(Eigen::AngleAxisd(s0.R_WB.transpose() * s1.R_WB).angle(), 0.02);
}

TEST(Flatness, ReproducesOpenLoopForwardSimulation) {
  const model::VehicleParameters p;
  for (unsigned seed : {1u, 2u, 5u}) CheckOpenLoop(p, seed);
}

TEST(Flatness, ReproducesOpenLoopForwardSimulationWithDrag) {
  model::VehicleParameters p;
  p.linear_drag = 0.02;
  CheckOpenLoop(p, 4);
}

TEST(Flatness, SingularitiesThrowWithValues) {
  const model::VehicleParameters p;
  FlatOutputs f = HoverOutputs({0, 0, 1});
  f.acceleration = Eigen::Vector3d(0, 0, -p.gravity + 0.1);
  std::string msg = ThrowMessage([&] { ComputeFlatState(f, p); });
  EXPECT_THAT(msg, HasSubstr("thrust singularity"));
  EXPECT_THAT(msg, HasSubstr("0.1"));
  EXPECT_THAT(msg, HasSubstr("min_specific_thrust = 0.5"));
  EXPECT_THROW(ComputeFlatState(f, p), std::domain_error);
  // Sideways thrust along the lateral heading axis: roll of 90 degrees.
  f.acceleration = Eigen::Vector3d(0, 5.0, -p.gravity);
  msg = ThrowMessage([&] { ComputeFlatState(f, p); });
  EXPECT_THAT(msg, HasSubstr("Euler-angle singularity: |cos(roll)|"));
  f.acceleration = Eigen::Vector3d(5.0, 0, -p.gravity);
  msg = ThrowMessage([&] { ComputeFlatState(f, p); });
  EXPECT_THAT(msg, HasSubstr("Euler-angle singularity: |cos(pitch)|"));
  // Free fall in a trajectory: the time is named.
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(3, 3);
  C(0, 2) = 2.0;
  C(2, 2) = -0.5 * p.gravity;
  const FlatOutputSampler sampler(PiecewisePolynomial::FromMonomial({1.0}, {C}));
  msg = ThrowMessage([&] { FlatStateAt(sampler, 0.5, p); });
  EXPECT_THAT(msg, HasSubstr("at t = 0.5 s: thrust singularity"));
  FlatnessOptions bad;
  bad.min_specific_thrust = 0.0;
  EXPECT_THAT(ThrowMessage([&] { ComputeFlatState(HoverOutputs({0, 0, 0}), p, bad); }),
              HasSubstr("min_specific_thrust = 0"));
  bad = {};
  bad.min_euler_cosine = 1.0;
  EXPECT_THAT(ThrowMessage([&] { ComputeFlatState(HoverOutputs({0, 0, 0}), p, bad); }),
              HasSubstr("min_euler_cosine = 1"));
}

// Vertical motion z = 1 + k t^4 on [0, 1]: per-rotor squared speed m (g + 12 k t^2) / (4 kf),
// no moments, so the limit crossing time is known in closed form.
TEST(AnalyzeTrajectory, FindsRotorLimitIntervalsOfVerticalMotion) {
  const model::VehicleParameters p;
  const double a_max = 4.0 * p.rotor.kf * p.rotor.max_squared_speed / p.mass - p.gravity;
  const double t_star = 0.6;
  const double k = a_max / (12.0 * t_star * t_star);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(5, 3);
  C(0, 2) = 1.0;
  C(4, 2) = k;
  FeasibilityOptions o;
  o.sample_step = 1e-3;
  const FeasibilityReport up = AnalyzeTrajectory(PiecewisePolynomial::FromMonomial({1.0}, {C}), p, o);
  ASSERT_EQ(up.status, FeasibilityStatus::kRotorLimitsExceeded);
  ASSERT_EQ(up.violations.size(), 1u);
  EXPECT_NEAR(up.violations[0].start_time, t_star, 1.001 * o.sample_step);  // one sample
  EXPECT_NEAR(up.violations[0].end_time, 1.0, 1e-12);
  const double frac_end = p.mass * (p.gravity + 12.0 * k) / (4.0 * p.rotor.kf) / p.rotor.max_squared_speed;
  EXPECT_NEAR(up.max_fraction, frac_end, 1e-9);
  EXPECT_NEAR(up.max_fraction_time, 1.0, 1e-12);
  EXPECT_NEAR(up.max_thrust_to_weight, (p.gravity + 12.0 * k) / p.gravity, 1e-9);
  EXPECT_LT(up.max_tilt, 1e-9);
  // Slower (stretched in time by 2): a_z / 4, within limits.
  const FeasibilityReport slow = AnalyzeTrajectory(
      PiecewisePolynomial::FromMonomial({1.0}, {C}).ScaledToDuration(2.0), p, o);
  EXPECT_EQ(slow.status, FeasibilityStatus::kFeasible);
  EXPECT_TRUE(slow.violations.empty());
  EXPECT_LT(slow.max_fraction, 1.0);
  // Downward: below the idle floor after the crossing time.
  const double a_min = 4.0 * p.rotor.kf * p.rotor.min_squared_speed / p.mass - p.gravity;  // < 0
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(5, 3);
  D(0, 2) = 1.0;
  D(4, 2) = a_min / (12.0 * 0.5 * 0.5);
  const FeasibilityReport down = AnalyzeTrajectory(PiecewisePolynomial::FromMonomial({0.52}, {D}), p, o);
  ASSERT_EQ(down.status, FeasibilityStatus::kRotorLimitsExceeded);
  EXPECT_NEAR(down.violations.at(0).start_time, 0.5, 1.001 * o.sample_step);  // one sample
  EXPECT_LT(down.min_fraction, 1.0);
  EXPECT_LT(down.violations[0].min_fraction, 1.0);
}

TEST(AnalyzeTrajectory, ReportsSingularityAsStatus) {
  const model::VehicleParameters p;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(3, 3);
  C(0, 2) = 5.0;
  C(1, 2) = 1.0;
  C(2, 2) = -0.5 * p.gravity;  // free fall from the start
  const FeasibilityReport r = AnalyzeTrajectory(PiecewisePolynomial::FromMonomial({1.0}, {C}), p);
  EXPECT_EQ(r.status, FeasibilityStatus::kSingular);
  EXPECT_EQ(r.first_singular_time, 0.0);
  EXPECT_THAT(r.singular_reason, HasSubstr("thrust singularity"));
  FeasibilityOptions bad;
  bad.sample_step = 0.0;
  EXPECT_THAT(ThrowMessage([&] { AnalyzeTrajectory(RandomTrajectory(1), p, bad); }),
              HasSubstr("sample_step = 0"));
  bad = {};
  bad.max_squared_speed = -1.0;
  EXPECT_THAT(ThrowMessage([&] { AnalyzeTrajectory(RandomTrajectory(1), p, bad); }),
              HasSubstr("max_squared_speed = -1"));
}

}  // namespace
}  // namespace clutterfly::flatness
