#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/control/attitude_controller.h"
#include "clutterfly/control/cascade.h"
#include "clutterfly/control/lqr.h"
#include "clutterfly/control/tvlqr.h"
#include "clutterfly/flatness/flatness.h"
#include "clutterfly/model/motor.h"
#include "clutterfly/model/rigid_body.h"
#include "clutterfly/model/rotation.h"
#include "clutterfly/model/vehicle.h"
#include "clutterfly/testing/test_utils.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::control {
namespace {

using ::testing::HasSubstr;
using clutterfly::testing::RandomMatrix;
using clutterfly::testing::ThrowMessage;
using trajectory::PiecewisePolynomial;

PiecewisePolynomial Hover(const Eigen::Vector3d& p, double yaw, double duration) {
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(6, 4);
  C.row(0) << p.transpose(), yaw;
  return PiecewisePolynomial::FromMonomial({duration}, {C});
}

TEST(Care, ScalarMatchesClosedForm) {
  // a s + s a - s^2 b^2 / r + q = 0 -> s = r (a + sqrt(a^2 + b^2 q / r)) / b^2.
  for (double a : {-2.0, 0.0, 3.0}) {
    const double b = 1.5, q = 2.0, r = 0.7;
    const CareResult c = SolveContinuousAlgebraicRiccati(Eigen::MatrixXd::Constant(1, 1, a),
                                                         Eigen::MatrixXd::Constant(1, 1, b),
                                                         Eigen::MatrixXd::Constant(1, 1, q),
                                                         Eigen::MatrixXd::Constant(1, 1, r));
    ASSERT_TRUE(c.converged);
    EXPECT_NEAR(c.S(0, 0), r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b), 1e-12);
  }
}

TEST(Care, DoubleIntegratorMatchesClosedForm) {
  Eigen::MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const LqrResult l = LinearQuadraticRegulator(A, B, Eigen::MatrixXd::Identity(2, 2),
                                               Eigen::MatrixXd::Identity(1, 1));
  ASSERT_TRUE(l.converged);
  Eigen::MatrixXd S(2, 2);
  S << std::sqrt(3.0), 1, 1, std::sqrt(3.0);
  EXPECT_TRUE(l.S.isApprox(S, 1e-12));
  EXPECT_TRUE(l.K.isApprox(Eigen::RowVector2d(1, std::sqrt(3.0)), 1e-12));
}

TEST(Care, RandomSystemsSolveToRoundOffAndStabilize) {
  std::mt19937 rng(42);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 2 + trial % 11, m = 1 + trial % 4;
    const Eigen::MatrixXd A = RandomMatrix(rng, n, n, 1.5);
    const Eigen::MatrixXd B = RandomMatrix(rng, n, m);
    const Eigen::MatrixXd Lq = RandomMatrix(rng, n, n);
    const Eigen::MatrixXd Q = Lq * Lq.transpose() + 1e-3 * Eigen::MatrixXd::Identity(n, n);
    const Eigen::MatrixXd Lr = RandomMatrix(rng, m, m);
    const Eigen::MatrixXd R = Lr * Lr.transpose() + 0.1 * Eigen::MatrixXd::Identity(m, m);
    const CareResult c = SolveContinuousAlgebraicRiccati(A, B, Q, R);
    ASSERT_TRUE(c.converged) << trial << " residual " << c.residual;
    EXPECT_LT(c.residual, 1e-11) << trial;
    EXPECT_LT(c.closed_loop_max_real, 0.0);
    EXPECT_TRUE(c.S.isApprox(c.S.transpose(), 1e-12));
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(c.S).eigenvalues()(0), 0.0);
    // Independent check: the LQR cost of the closed loop solves the closed-loop Lyapunov equation.
    const Eigen::MatrixXd K = R.llt().solve(B.transpose() * c.S);
    const Eigen::MatrixXd P = SolveContinuousLyapunov(A - B * K, Q + K.transpose() * R * K);
    EXPECT_TRUE(P.isApprox(c.S, 1e-8)) << trial;
  }
}

TEST(Care, UnstabilizableIsAValueNotAThrow) {
  Eigen::MatrixXd A(2, 2), B(2, 1);
  A << 1, 0, 0, 2;  // second mode unstable and unreachable
  B << 1, 0;
  const CareResult c = SolveContinuousAlgebraicRiccati(A, B, Eigen::MatrixXd::Identity(2, 2),
                                                       Eigen::MatrixXd::Identity(1, 1));
  EXPECT_FALSE(c.converged);
}

TEST(Care, BadInputsThrowWithMessages) {
  const Eigen::MatrixXd I2 = Eigen::MatrixXd::Identity(2, 2), I1 = Eigen::MatrixXd::Identity(1, 1);
  const Eigen::MatrixXd B = Eigen::MatrixXd::Ones(2, 1);
  EXPECT_THAT(ThrowMessage([&] { SolveContinuousAlgebraicRiccati(Eigen::MatrixXd::Zero(2, 3), B, I2, I1); }),
              HasSubstr("A must be square"));
  EXPECT_THAT(ThrowMessage([&] { SolveContinuousAlgebraicRiccati(I2, Eigen::MatrixXd::Ones(3, 1), I2, I1); }),
              HasSubstr("B must be 2 x m, got 3 x 1"));
  EXPECT_THAT(ThrowMessage([&] { SolveContinuousAlgebraicRiccati(I2, B, I1, I1); }),
              HasSubstr("Q must be 2 x 2, got 1 x 1"));
  EXPECT_THAT(ThrowMessage([&] { SolveContinuousAlgebraicRiccati(I2, B, I2, I2); }),
              HasSubstr("R must be 1 x 1, got 2 x 2"));
  Eigen::MatrixXd Qn = I2;
  Qn(1, 1) = -1;
  EXPECT_THAT(ThrowMessage([&] { SolveContinuousAlgebraicRiccati(I2, B, Qn, I1); }),
              HasSubstr("Q is not positive semidefinite"));
  Eigen::MatrixXd Qa = I2;
  Qa(0, 1) = 0.5;
  EXPECT_THAT(ThrowMessage([&] { SolveContinuousAlgebraicRiccati(I2, B, Qa, I1); }),
              HasSubstr("Q is not symmetric"));
  EXPECT_THAT(ThrowMessage([&] { SolveContinuousAlgebraicRiccati(I2, B, I2, -I1); }),
              HasSubstr("R is not positive definite"));
  Eigen::MatrixXd An = I2;
  An(0, 0) = std::nan("");
  EXPECT_THAT(ThrowMessage([&] { SolveContinuousAlgebraicRiccati(An, B, I2, I1); }),
              HasSubstr("not finite"));
  CareOptions o;
  o.max_sign_iterations = 0;
  EXPECT_THAT(ThrowMessage([&] { SolveContinuousAlgebraicRiccati(I2, B, I2, I1, o); }),
              HasSubstr("max_sign_iterations = 0"));
  EXPECT_THAT(ThrowMessage([&] { SolveContinuousLyapunov(I2, I1); }), HasSubstr("n x n"));
  EXPECT_THAT(ThrowMessage([&] {
                SolveContinuousLyapunov(Eigen::MatrixXd::Identity(41, 41),
                                        Eigen::MatrixXd::Identity(41, 41));
              }),
              HasSubstr("n = 41"));
}

TEST(AttitudeController, GainSignsFollowThePlusMixing) {
  const model::VehicleParameters p;
  const Eigen::Matrix4d M = model::MixerMatrix(p);
  const Eigen::Matrix<double, 4, 6> K = AttitudeGainMatrix(p);
  // A positive error on each axis must produce an opposing moment (small duty changes act on
  // squared speeds with the same sign).
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::Matrix<double, 6, 1> e = Eigen::Matrix<double, 6, 1>::Zero();
    e(axis) = 1.0;
    const Eigen::Vector4d wrench = M * (-(K * e));
    EXPECT_LT(wrench(1 + axis), 0.0) << axis;
    EXPECT_NEAR(wrench(0), 0.0, 1e-15) << axis;  // no collective change
    for (int other = 0; other < 3; ++other) {
      if (other != axis) {
        EXPECT_NEAR(wrench(1 + other), 0.0, 1e-15);
      }
    }
  }
}

TEST(AttitudeController, NominalCommandReproducesFlatnessSpeeds) {
  const model::VehicleParameters p;
  flatness::FlatOutputs o = flatness::HoverOutputs({0, 0, 1}, 0.3);
  o.velocity = {1.0, -0.5, 0.2};
  o.acceleration = {2.0, 1.0, -1.0};
  o.jerk = {5.0, -3.0, 2.0};
  o.snap = {-20.0, 30.0, 10.0};
  o.yaw_rate = 0.5;
  o.yaw_acceleration = -2.0;
  const flatness::FlatState s = flatness::ComputeFlatState(o, p);
  for (double v : {3.7, 4.2}) {
    const AttitudeCommand u = NominalAttitudeCommand(p, s, v);
    const Eigen::Vector4d w2 = CascadeSquaredSpeeds<double>(p, s.StateVector(), u.ToVector(), v);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(w2(i), s.squared_speeds[i], 1e-10) << v;
    // The on-board law, at the nominal state and the same measured voltage, gives duties whose
    // steady state is the same.
    const AttitudeControlOutput out = ComputeAttitudeDuty(p, s.rpy, s.w_B, u, v);
    for (int i = 0; i < 4; ++i) {
      EXPECT_FALSE(out.saturated[i]);
      EXPECT_NEAR(model::SteadyStateSquaredSpeed(p, out.duty[i], v), s.squared_speeds[i], 1e-10);
    }
  }
  model::VehicleParameters no_d = p;
  no_d.attitude.kd_yaw = 0.0;
  EXPECT_THAT(ThrowMessage([&] { NominalAttitudeCommand(no_d, s, 4.0); }), HasSubstr("kd_yaw"));
  EXPECT_THAT(ThrowMessage([&] { NominalAttitudeCommand(p, s, 0.0); }), HasSubstr("voltage = 0"));
  EXPECT_THAT(ThrowMessage([&] { ComputeAttitudeDuty(p, s.rpy, s.w_B, AttitudeCommand{}, -1.0); }),
              HasSubstr("measured_voltage = -1"));
}

TEST(AttitudeController, ClampsAndFlagsSaturation) {
  const model::VehicleParameters p;
  AttitudeCommand u;
  u.omega0_squared = model::HoverSquaredSpeed(p);
  u.rpy = {1.5, 0, 0};  // huge roll demand
  const AttitudeControlOutput out = ComputeAttitudeDuty(p, Eigen::Vector3d::Zero(),
                                                        Eigen::Vector3d::Zero(), u, 4.0);
  EXPECT_TRUE(out.saturated[1] || out.saturated[3]);
  for (double d : out.duty) {
    EXPECT_LE(d, 1.0);
    EXPECT_GE(d, model::DutyFromSquaredSpeed(p, p.rotor.min_squared_speed, 4.0) - 1e-15);
  }
  // Angle errors are wrapped: 2 pi away is no error.
  u.rpy = {0, 0, 2 * std::numbers::pi};
  const AttitudeControlOutput wrapped = ComputeAttitudeDuty(p, Eigen::Vector3d::Zero(),
                                                            Eigen::Vector3d::Zero(), u, 4.0);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(wrapped.duty[i], wrapped.duty[0], 1e-12);
}

TEST(Cascade, LinearizationMatchesFiniteDifferences) {
  const model::VehicleParameters p;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u01(-1.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    StateVector x;
    for (int i = 0; i < 12; ++i) x(i) = u01(rng);
    x.segment<3>(3) *= 0.6;  // angles away from the Euler singularity
    InputVector u;
    for (int i = 0; i < 6; ++i) u(i) = 0.5 * u01(rng);
    u(6) = 16.0 + 4.0 * u01(rng);
    const double v = 3.8 + 0.3 * u01(rng);
    const CascadeLinearization lin = LinearizeCascade(p, x, u, v);
    EXPECT_TRUE(lin.f.isApprox(CascadeDerivative(p, x, u, v), 1e-14));
    constexpr double h = 1e-6;
    // Central differences: truncation O(h^2) ~ 1e-12 relative to the second derivative's size,
    // rounding ~1e-16 |f| / h: 1e-6 absolute on entries up to ~1e3.
    for (int j = 0; j < 12; ++j) {
      StateVector xp = x, xm = x;
      xp(j) += h;
      xm(j) -= h;
      const StateVector col = (CascadeDerivative(p, xp, u, v) - CascadeDerivative(p, xm, u, v)) / (2 * h);
      EXPECT_LT((col - lin.A.col(j)).cwiseAbs().maxCoeff(), 1e-6 * (1 + lin.A.col(j).cwiseAbs().maxCoeff()))
          << "A column " << j;
    }
    for (int j = 0; j < 7; ++j) {
      InputVector up = u, um = u;
      up(j) += h;
      um(j) -= h;
      const StateVector col = (CascadeDerivative(p, x, up, v) - CascadeDerivative(p, x, um, v)) / (2 * h);
      EXPECT_LT((col - lin.B.col(j)).cwiseAbs().maxCoeff(), 1e-6 * (1 + lin.B.col(j).cwiseAbs().maxCoeff()))
          << "B column " << j;
    }
  }
  InputVector low = InputVector::Zero();
  EXPECT_THAT(ThrowMessage([&] { LinearizeCascade(p, StateVector::Zero(), low, 4.0); }),
              HasSubstr("omega0_squared = 0"));
  low(6) = 16.0;
  EXPECT_THAT(ThrowMessage([&] { LinearizeCascade(p, StateVector::Zero(), low, 0.0); }),
              HasSubstr("voltage = 0"));
}

TEST(Tvlqr, HoverConvergesToInfiniteHorizonLqr) {
  const model::VehicleParameters p;
  TvlqrOptions o;
  o.terminal_cost = Eigen::MatrixXd::Zero(12, 12);  // start the Riccati sweep from S = 0
  o.step = 0.005;
  const TvlqrController c = TvlqrController::Synthesize(Hover({0.5, -0.2, 1.0}, 0.4, 20.0), p, o);
  ASSERT_TRUE(c.final_lqr().converged);
  EXPECT_LT(c.final_lqr().residual, 1e-10);
  const Eigen::MatrixXd K_inf = c.final_lqr().K;
  // Far from the end, K(t) has forgotten the terminal cost.
  const double rel0 = (c.GainAt(0.0) - K_inf).norm() / K_inf.norm();
  EXPECT_LT(rel0, 1e-6);
  EXPECT_LT((c.CostToGoAt(0.0) - c.final_lqr().S).norm() / c.final_lqr().S.norm(), 1e-6);
  // Near the end it has not (the test would be vacuous otherwise).
  EXPECT_GT((c.GainAt(19.99) - K_inf).norm() / K_inf.norm(), 0.1);
  // Starting from the infinite-horizon S, the gain is constant throughout.
  const TvlqrController d = TvlqrController::Synthesize(Hover({0.5, -0.2, 1.0}, 0.4, 3.0), p);
  for (double t : {0.0, 1.3, 3.0}) EXPECT_LT((d.GainAt(t) - K_inf).norm() / K_inf.norm(), 1e-9);
  // The nominal at hover is the hover command.
  const TvlqrNominal n = d.NominalAt(1.0);
  EXPECT_NEAR(n.u.omega0_squared, model::HoverSquaredSpeed(p), 1e-10);
  EXPECT_LT(n.u.w_B.norm(), 1e-12);
  // The hover LQR closed loop of the linear model is stable.
  EXPECT_LT(c.final_lqr().closed_loop_max_real, 0.0);
}

TEST(Tvlqr, RiccatiGridConvergesWithStep) {
  const model::VehicleParameters p;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(8, 4);
  C(0, 2) = 1.0;
  C(4, 0) = 1.0;
  C(5, 0) = -0.4;   // smooth x motion with nonzero snap
  C(4, 1) = -0.6;
  C(5, 1) = 0.25;
  C(3, 3) = 0.3;
  const PiecewisePolynomial traj = PiecewisePolynomial::FromMonomial({2.0}, {C});
  TvlqrOptions coarse, fine;
  coarse.step = 0.004;
  fine.step = 0.001;
  const TvlqrController a = TvlqrController::Synthesize(traj, p, coarse);
  const TvlqrController b = TvlqrController::Synthesize(traj, p, fine);
  for (double t : {0.0, 0.5, 1.0, 1.5}) {
    const double rel = (a.GainAt(t) - b.GainAt(t)).norm() / b.GainAt(t).norm();
    // RK4: error ~ (4 ms)^4 scaled by the fastest Riccati modes; linear interpolation of K
    // between grid points adds O(h^2) ~ 1e-5 relative.
    EXPECT_LT(rel, 1e-3) << t;
  }
  // The gains really vary along this trajectory.
  EXPECT_GT((b.GainAt(0.0) - b.GainAt(1.0)).norm() / b.GainAt(1.0).norm(), 1e-3);
  // A 50 ms grid is far too coarse for RK4 here (closed-loop rate modes of several hundred rad/s
  // make |h lambda| > 2.8); substeps rescue it: the same gains to interpolation accuracy.
  TvlqrOptions huge;
  huge.step = 0.05;
  const TvlqrController e = TvlqrController::Synthesize(traj, p, huge);
  EXPECT_GT(e.riccati_splits(), 0);
  EXPECT_EQ(b.riccati_splits(), 0);
  for (double t : {0.0, 1.0}) {
    EXPECT_LT((e.GainAt(t) - b.GainAt(t)).norm() / b.GainAt(t).norm(), 1e-2) << t;
  }
}

TEST(Tvlqr, HopelesslyAggressiveTrajectoryThrowsRuntimeError) {
  const model::VehicleParameters p;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(8, 4);
  C(0, 2) = 1.0;
  C(4, 0) = 1.0;
  C(5, 0) = -0.4;
  C(4, 1) = -0.6;
  C(5, 1) = 0.25;
  // The same path in 0.12 s: accelerations of hundreds of g, body rates of thousands of rad/s.
  const PiecewisePolynomial fast = PiecewisePolynomial::FromMonomial({2.0}, {C}).ScaledToDuration(0.12);
  TvlqrOptions o;
  o.flatness.min_euler_cosine = 1e-9;
  std::string what = "(no exception)";
  try {
    TvlqrController::Synthesize(fast, p, o);
  } catch (const std::domain_error& e) {
    what = std::string("domain_error: ") + e.what();
  } catch (const std::runtime_error& e) {
    what = std::string("runtime_error: ") + e.what();
  }
  EXPECT_THAT(what, HasSubstr("runtime_error: TvlqrController::Synthesize: Riccati integration diverged"));
}

TEST(Tvlqr, UndetectableWeightsFailTheFinalLqr) {
  // Q = 0: nothing penalizes position, the hover's integrators are undetectable.
  TvlqrOptions o;
  o.q_diagonal.setZero();
  EXPECT_THAT(ThrowMessage([&] { TvlqrController::Synthesize(Hover({0, 0, 1}, 0.0, 1.0), model::VehicleParameters{}, o); }),
              HasSubstr("infinite-horizon LQR at the final hover did not converge"));
}

TEST(Tvlqr, CommandIsNominalOnTheNominalAndCorrectsErrors) {
  const model::VehicleParameters p;
  const TvlqrController c = TvlqrController::Synthesize(Hover({0, 0, 1}, 0.0, 2.0), p);
  const TvlqrNominal n = c.NominalAt(1.0);
  const AttitudeCommand on = c.Command(1.0, n.x);
  EXPECT_TRUE(on.ToVector().isApprox(n.u.ToVector(), 1e-14));
  // Too low: more collective thrust. Displaced +x: pitch command towards -x, i.e. negative
  // pitch (Z-Y-X pitch tilts thrust towards +x when positive).
  StateVector low = n.x;
  low(2) -= 0.1;
  EXPECT_GT(c.Command(1.0, low).omega0_squared, n.u.omega0_squared);
  StateVector ahead = n.x;
  ahead(0) += 0.1;
  EXPECT_LT(c.Command(1.0, ahead).rpy(1), -1e-3);
  // Yaw errors are wrapped: a full turn is no error.
  StateVector turned = n.x;
  turned(5) += 2 * std::numbers::pi;
  EXPECT_TRUE(c.Command(1.0, turned).ToVector().isApprox(on.ToVector(), 1e-12));
}

TEST(Tvlqr, InvalidOptionsThrowWithMessages) {
  const model::VehicleParameters p;
  const PiecewisePolynomial h = Hover({0, 0, 1}, 0.0, 1.0);
  TvlqrOptions o;
  o.r_diagonal(6) = 0.0;
  EXPECT_THAT(ThrowMessage([&] { TvlqrController::Synthesize(h, p, o); }),
              HasSubstr("r_diagonal(6) = 0"));
  o = {};
  o.q_diagonal(2) = -1.0;
  EXPECT_THAT(ThrowMessage([&] { TvlqrController::Synthesize(h, p, o); }),
              HasSubstr("q_diagonal(2) = -1"));
  o = {};
  o.step = 0.0;
  EXPECT_THAT(ThrowMessage([&] { TvlqrController::Synthesize(h, p, o); }), HasSubstr("step = 0"));
  o = {};
  o.model_voltage = -1.0;
  EXPECT_THAT(ThrowMessage([&] { TvlqrController::Synthesize(h, p, o); }),
              HasSubstr("model_voltage = -1"));
  o = {};
  o.terminal_cost = Eigen::MatrixXd::Identity(3, 3);
  EXPECT_THAT(ThrowMessage([&] { TvlqrController::Synthesize(h, p, o); }),
              HasSubstr("expected 12 x 12, got 3 x 3"));
  o.terminal_cost = Eigen::MatrixXd::Identity(12, 12);
  o.terminal_cost(0, 1) = 1.0;
  EXPECT_THAT(ThrowMessage([&] { TvlqrController::Synthesize(h, p, o); }), HasSubstr("symmetric"));
  // Zero PD gains: the cascade cannot be stabilized through the attitude inputs.
  model::VehicleParameters dead = p;
  dead.attitude.kp_roll_pitch = dead.attitude.kd_roll_pitch = 0.0;
  EXPECT_THAT(ThrowMessage([&] { TvlqrController::Synthesize(h, dead); }),
              HasSubstr("kd_roll_pitch"));
  // Free fall: flatness singularity, with the time.
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(3, 3);
  C(0, 2) = 5.0;
  C(2, 2) = -0.5 * p.gravity;
  EXPECT_THROW(TvlqrController::Synthesize(PiecewisePolynomial::FromMonomial({1.0}, {C}), p),
               std::domain_error);
}

// The on-board PD law alone (no TVLQR) on the full plant with motor lag: recovers a 20 degree
// roll disturbance at hover.
TEST(AttitudeController, HoverRecoversFromTwentyDegrees) {
  const model::VehicleParameters p;
  model::QuadrotorState x = model::HoverState(p, {0, 0, 1});
  const double roll0 = 20.0 * std::numbers::pi / 180.0;
  x.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(roll0, Eigen::Vector3d::UnitX()));
  AttitudeCommand u;
  u.omega0_squared = model::HoverSquaredSpeed(p);
  const double v = p.duty_map.nominal_voltage;
  AttitudeControlOutput out;
  double worst_late = 0.0;
  for (int k = 0; k < 1500; ++k) {  // 1.5 s at 1 kHz, PD at 500 Hz
    if (k % 2 == 0) out = ComputeAttitudeDuty(p, model::StateRpy(x), x.w_B, u, v);
    model::RotorArray steady;
    for (int i = 0; i < 4; ++i) steady[i] = model::SteadyStateSquaredSpeed(p, out.duty[i], v);
    x = model::StepQuadrotor(p, x, steady, {}, 1e-3);
    if (k > 1000) worst_late = std::max(worst_late, model::StateRpy(x).head<2>().norm());
  }
  EXPECT_LT(worst_late, 1e-3);  // under 0.06 degrees after 1 s
  EXPECT_LT(x.w_B.norm(), 1e-2);
}

}  // namespace
}  // namespace clutterfly::control
