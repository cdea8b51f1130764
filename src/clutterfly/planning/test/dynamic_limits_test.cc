#include "clutterfly/planning/dynamic_limits.h"

#include <algorithm>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace clutterfly::planning {
namespace {

/** Extremes by dense sampling of the trajectory's own derivatives: lower bounds of the maxima
(upper bound of the thrust floor), independent of the subdivision. */
struct Sampled {
  double speed{0}, acceleration{0}, max_thrust{0}, min_thrust{1e300}, tilt{0};
};
Sampled Sample(const trajectory::PiecewisePolynomial& t, double g, int n = 20000) {
  Sampled s;
  for (int j = 0; j < t.num_pieces(); ++j) {
  for (int k = 0; k <= n; ++k) {  // both ends of every piece: derivatives jump at breakpoints
    const Eigen::Vector3d v = t.EvaluatePiece(j, static_cast<double>(k) / n, 1).head<3>();
    const Eigen::Vector3d a = t.EvaluatePiece(j, static_cast<double>(k) / n, 2).head<3>();
    const Eigen::Vector3d f = a + Eigen::Vector3d(0, 0, g);
    s.speed = std::max(s.speed, v.norm());
    s.acceleration = std::max(s.acceleration, a.norm());
    s.max_thrust = std::max(s.max_thrust, f.norm());
    s.min_thrust = std::min(s.min_thrust, f.norm());
    s.tilt = std::max(s.tilt, std::atan2(f.head<2>().norm(), f.z()));
  }
  }
  return s;
}

trajectory::PiecewisePolynomial RandomChain(std::mt19937& rng, int pieces, int degree, double scale) {
  std::normal_distribution<double> n(0.0, scale);
  std::uniform_real_distribution<double> dur(0.5, 2.0);
  std::vector<double> durations;
  std::vector<Eigen::MatrixXd> cps;
  for (int j = 0; j < pieces; ++j) {
    Eigen::MatrixXd P(degree + 1, 3);
    for (int i = 0; i < P.size(); ++i) P.data()[i] = n(rng);
    cps.push_back(P);
    durations.push_back(dur(rng));
  }
  return trajectory::PiecewisePolynomial(durations, cps);
}

TEST(DynamicLimitsTest, ProvenExtremesBracketDenseSamplesOnRandomChains) {
  std::mt19937 rng(5);
  DynamicLimits none;
  for (int trial = 0; trial < 20; ++trial) {
    const auto t = RandomChain(rng, 1 + trial % 4, 3 + trial % 5, 0.3);
    const DynamicLimitsReport r = ProveDynamicLimits(t, none, 1e-7);
    const Sampled s = Sample(t, none.gravity);
    // Proven bounds hold against every sample, and come within the tolerance plus what the
    // samples can miss between them.
    EXPECT_GE(r.max_speed, s.speed - 1e-12) << trial;
    EXPECT_GE(r.max_acceleration, s.acceleration - 1e-12) << trial;
    EXPECT_GE(r.max_thrust, s.max_thrust - 1e-12) << trial;
    EXPECT_LE(r.min_thrust, s.min_thrust + 1e-12) << trial;
    EXPECT_GE(r.max_tilt, s.tilt - 1e-12) << trial;
    EXPECT_NEAR(r.max_speed, s.speed, 1e-4 * std::max(1.0, s.speed)) << trial;
    EXPECT_NEAR(r.max_acceleration, s.acceleration, 1e-4 * std::max(1.0, s.acceleration)) << trial;
    EXPECT_NEAR(r.max_thrust, s.max_thrust, 1e-4 * s.max_thrust) << trial;
    EXPECT_NEAR(r.min_thrust, s.min_thrust, 1e-4 * s.max_thrust) << trial;
    if (s.tilt < M_PI / 2 - 0.1) {
      EXPECT_NEAR(r.max_tilt, s.tilt, 1e-4) << trial;
    }
    EXPECT_TRUE(r.within);
  }
}

/** Upper bounds of the maxima from the control points of the derivatives, written here from the
definition (d (P_{i+1} - P_i) / T and d (d-1) (P_{i+2} - 2 P_{i+1} + P_i) / T^2: the curve of each
derivative lies in their hull, and a norm's maximum over a hull is at a vertex), apart from the
library's subdivision. */
Sampled HullBounds(const trajectory::PiecewisePolynomial& t, double g) {
  Sampled s;
  for (int j = 0; j < t.num_pieces(); ++j) {
    const Eigen::MatrixXd& P = t.control_points(j);
    const int d = static_cast<int>(P.rows()) - 1;
    const double T = t.durations()[j];
    for (int i = 0; i + 1 <= d; ++i) {
      const Eigen::Vector3d v = d * (P.row(i + 1) - P.row(i)).head<3>().transpose() / T;
      s.speed = std::max(s.speed, v.norm());
    }
    for (int i = 0; i + 2 <= d; ++i) {
      const Eigen::Vector3d a =
          d * (d - 1) * (P.row(i + 2) - 2 * P.row(i + 1) + P.row(i)).head<3>().transpose() / (T * T);
      s.acceleration = std::max(s.acceleration, a.norm());
      s.max_thrust = std::max(s.max_thrust, (a + Eigen::Vector3d(0, 0, g)).norm());
    }
  }
  return s;
}

TEST(DynamicLimitsTest, ProvenMaximaLieBetweenDenseSamplesAndTheControlPointHull) {
  // Two independent answers bracket each proven maximum: dense samples from below, the
  // derivative control points' largest norm from above (issue 14: the certificate's maxima).
  std::mt19937 rng(11);
  DynamicLimits none;
  int hull_strictly_looser = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const auto t = RandomChain(rng, 1 + trial % 5, 3 + trial % 6, 0.4);
    const DynamicLimitsReport r = ProveDynamicLimits(t, none, 1e-9);
    const Sampled s = Sample(t, none.gravity, 4000);
    const Sampled h = HullBounds(t, none.gravity);
    const double slack = 1e-9;
    EXPECT_GE(r.max_speed, s.speed - 1e-12) << trial;
    EXPECT_LE(r.max_speed, h.speed * (1 + slack)) << trial;
    EXPECT_GE(r.max_acceleration, s.acceleration - 1e-12) << trial;
    EXPECT_LE(r.max_acceleration, h.acceleration * (1 + slack)) << trial;
    EXPECT_GE(r.max_thrust, s.max_thrust - 1e-12) << trial;
    EXPECT_LE(r.max_thrust, h.max_thrust * (1 + slack)) << trial;
    if (h.speed > r.max_speed * 1.01) ++hull_strictly_looser;
  }
  // The subdivision earns its keep: on most chains the hull alone is more than 1 % loose.
  EXPECT_GT(hull_strictly_looser, 15);
}

TEST(DynamicLimitsTest, ClosedFormsOfAStraightLineAndAConstantPush) {
  // x(t) = t^2 / 2 on [0, 2]: speed 2 at the end, acceleration 1 throughout, thrust
  // sqrt(1 + g^2), tilt atan(1 / g).
  Eigen::MatrixXd P(3, 3);
  P << 0, 0, 0, 0, 0, 0, 2, 0, 0;  // Bernstein of 2 s^2 on s in [0, 1], t = 2 s
  const trajectory::PiecewisePolynomial t({2.0}, {P});
  DynamicLimits l;
  const DynamicLimitsReport r = ProveDynamicLimits(t, l, 1e-9);
  EXPECT_NEAR(r.max_speed, 2.0, 1e-8);
  EXPECT_NEAR(r.max_acceleration, 1.0, 1e-8);
  EXPECT_NEAR(r.max_thrust, std::hypot(1.0, l.gravity), 1e-8);
  EXPECT_NEAR(r.min_thrust, std::hypot(1.0, l.gravity), 1e-8);
  EXPECT_NEAR(r.max_tilt, std::atan(1.0 / l.gravity), 1e-8);
  // Every limit binds in turn, and the summary names it.
  DynamicLimits speed;
  speed.max_speed = 1.9;
  EXPECT_FALSE(ProveDynamicLimits(t, speed).within);
  EXPECT_NE(ProveDynamicLimits(t, speed).summary.find("max_speed"), std::string::npos);
  DynamicLimits acc;
  acc.max_acceleration = 0.99;
  EXPECT_NE(ProveDynamicLimits(t, acc).summary.find("max_acceleration"), std::string::npos);
  DynamicLimits tilt;
  tilt.max_tilt = 0.1;  // atan(1 / 9.81) = 0.1016
  EXPECT_NE(ProveDynamicLimits(t, tilt).summary.find("max_tilt"), std::string::npos);
  tilt.max_tilt = 0.102;
  EXPECT_TRUE(ProveDynamicLimits(t, tilt).within);
  // Falling with z(t) = -t^2 / 2: the thrust is g - 1 throughout, below a floor of 9.
  Eigen::MatrixXd Q(3, 3);
  Q << 0, 0, 0, 0, 0, 0, 0, 0, -2;
  const trajectory::PiecewisePolynomial fall({2.0}, {Q});
  DynamicLimits floor;
  floor.min_thrust = 9.0;
  const DynamicLimitsReport below = ProveDynamicLimits(fall, floor, 1e-9);
  EXPECT_NEAR(below.min_thrust, l.gravity - 1.0, 1e-8);
  EXPECT_NE(below.summary.find("min_thrust"), std::string::npos);
  floor.min_thrust = 8.8;
  EXPECT_TRUE(ProveDynamicLimits(fall, floor).within);
}

TEST(DynamicLimitsTest, FastestUniformRetimeMeetsTheBindingLimitExactly) {
  // x(s) = 2 s^2 on one unit piece: speed 4 s, acceleration 4 at unit time; at time scale k the
  // speed peaks at 4 / k and the acceleration is 4 / k^2.
  Eigen::MatrixXd P(3, 3);
  P << 0, 0, 0, 0, 0, 0, 2, 0, 0;
  const trajectory::PiecewisePolynomial unit({1.0}, {P});
  DynamicLimits speed;
  speed.max_speed = 2.0;
  const UniformRetime a = FastestUniformRetime(unit, speed);
  EXPECT_EQ(a.binding, "max_speed");
  EXPECT_NEAR(a.scale, 2.0, 1e-8);
  EXPECT_TRUE(a.report.within);
  EXPECT_LE(a.report.max_speed, 2.0);
  DynamicLimits acc = speed;
  acc.max_acceleration = 0.25;  // 4 / k^2 <= 0.25: k = 4, slower than the speed's k = 2
  const UniformRetime b = FastestUniformRetime(unit, acc);
  EXPECT_EQ(b.binding, "max_acceleration");
  EXPECT_NEAR(b.scale, 4.0, 1e-8);
  // Tilt atan(4 / k^2 / g) <= 0.05 rad: k = sqrt(4 / (g tan 0.05)), found by bisection.
  DynamicLimits tilt;
  tilt.max_tilt = 0.05;
  const UniformRetime c = FastestUniformRetime(unit, tilt);
  EXPECT_EQ(c.binding, "max_tilt");
  EXPECT_NEAR(c.scale, std::sqrt(4.0 / (tilt.gravity * std::tan(0.05))), 1e-5 * c.scale);
  EXPECT_TRUE(c.report.within);
  EXPECT_NEAR(c.trajectory.total_duration(), c.scale, 1e-12);
  // No finite limit: unchanged.
  const UniformRetime d = FastestUniformRetime(unit, DynamicLimits());
  EXPECT_EQ(d.binding, "");
  EXPECT_EQ(d.scale, 1.0);
}

TEST(DynamicLimitsTest, BadLimitsNameTheField) {
  auto message = [](const DynamicLimits& l) {
    try {
      ValidateDynamicLimits(l);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no exception)");
  };
  DynamicLimits l;
  l.max_speed = -1;
  EXPECT_NE(message(l).find("max_speed"), std::string::npos);
  l = DynamicLimits();
  l.max_acceleration = std::nan("");
  EXPECT_NE(message(l).find("max_acceleration"), std::string::npos);
  l = DynamicLimits();
  l.min_thrust = 10.0;
  EXPECT_NE(message(l).find("could not hold hover"), std::string::npos);
  l = DynamicLimits();
  l.max_thrust = 9.0;
  EXPECT_NE(message(l).find("max_thrust"), std::string::npos);
  l = DynamicLimits();
  l.max_tilt = 2.0;
  EXPECT_NE(message(l).find("max_tilt"), std::string::npos);
  EXPECT_EQ(message(DynamicLimits()), "(no exception)");
}

/** The jerk and the body rate by dense sampling, the body rate without the library's formula:
the rate at which the thrust axis z_b = f / |f| turns, by central differences of z_b in time
(|dz_b/dt| = |omega x z_b|, the roll and pitch rates), and the yaw output's rate likewise. */
struct SampledRates {
  double jerk{0}, axis_rate{0}, yaw_rate{0};
};
SampledRates SampleRates(const trajectory::PiecewisePolynomial& t, double g, int n = 4000) {
  SampledRates s;
  auto axis = [&](int j, double u) {
    const Eigen::Vector3d f = t.EvaluatePiece(j, u, 2).head<3>() + Eigen::Vector3d(0, 0, g);
    return Eigen::Vector3d(f / f.norm());
  };
  for (int j = 0; j < t.num_pieces(); ++j) {
    const double T = t.duration(j);
    const double h = 1e-5;
    for (int k = 0; k <= n; ++k) {
      const double u = static_cast<double>(k) / n;
      s.jerk = std::max(s.jerk, t.EvaluatePiece(j, u, 3).head<3>().norm());
      const double lo = std::max(0.0, u - h), hi = std::min(1.0, u + h);
      s.axis_rate = std::max(s.axis_rate, (axis(j, hi) - axis(j, lo)).norm() / ((hi - lo) * T));
      if (t.dim() >= 4) s.yaw_rate = std::max(s.yaw_rate, std::abs(t.EvaluatePiece(j, u, 1)(3)));
    }
  }
  return s;
}

/** |omega_B| by dense sampling, without the library's formula: the attitude of the flatness
map's heading convention (z_b = f / |f|, x_b along y_c x z_b, y_c = (-sin psi, cos psi, 0),
y_b = z_b x x_b) written here, and omega from R^T dR/dt by central differences. */
double SampledBodyRate(const trajectory::PiecewisePolynomial& t, double g, int n = 4000) {
  auto attitude = [&](int j, double u) {
    const Eigen::VectorXd p2 = t.EvaluatePiece(j, u, 2);
    const Eigen::Vector3d f = p2.head<3>() + Eigen::Vector3d(0, 0, g);
    const double psi = t.dim() >= 4 ? t.EvaluatePiece(j, u, 0)(3) : 0.0;
    const Eigen::Vector3d zb = f.normalized();
    const Eigen::Vector3d yc(-std::sin(psi), std::cos(psi), 0.0);
    const Eigen::Vector3d xb = yc.cross(zb).normalized();
    Eigen::Matrix3d R;
    R << xb, zb.cross(xb), zb;
    return R;
  };
  double best = 0.0;
  for (int j = 0; j < t.num_pieces(); ++j) {
    const double T = t.duration(j);
    const double h = 1e-5;
    for (int k = 0; k <= n; ++k) {
      const double u = static_cast<double>(k) / n;
      const double lo = std::max(0.0, u - h), hi = std::min(1.0, u + h);
      const Eigen::Matrix3d W =
          attitude(j, u).transpose() * (attitude(j, hi) - attitude(j, lo)) / ((hi - lo) * T);
      const Eigen::Vector3d omega(0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)),
                                  0.5 * (W(1, 0) - W(0, 1)));
      best = std::max(best, omega.norm());
    }
  }
  return best;
}

TEST(DynamicLimitsTest, ProvenJerkAndBodyRateBoundDenseSamplesAndTheTurningOfTheThrustAxis) {
  // Issue 14 item 2: the proven jerk maximum brackets dense samples (from below) and the third
  // derivative's control points (from above); the proven body rate bounds the rate at which the
  // sampled thrust axis turns (finite differences, no flatness formula), with a yaw output too.
  std::mt19937 rng(23);
  DynamicLimits none;
  for (int trial = 0; trial < 24; ++trial) {
    auto t = RandomChain(rng, 1 + trial % 4, 3 + trial % 5, 0.1);
    if (trial % 2 == 1) {
      // A yaw output: a random polynomial of the same degree.
      std::vector<Eigen::MatrixXd> cps = t.all_control_points();
      std::normal_distribution<double> n(0.0, 0.5);
      for (auto& P : cps) {
        Eigen::MatrixXd Q(P.rows(), 4);
        Q.leftCols(3) = P;
        for (int i = 0; i < Q.rows(); ++i) Q(i, 3) = n(rng);
        P = Q;
      }
      t = trajectory::PiecewisePolynomial(t.durations(), cps);
    }
    const DynamicLimitsReport r = ProveDynamicLimits(t, none, 1e-9);
    const SampledRates s = SampleRates(t, none.gravity);
    // Hull of the jerk's control points: d (d-1) (d-2) times the third differences over T^3.
    double hull = 0.0;
    for (int j = 0; j < t.num_pieces(); ++j) {
      const Eigen::MatrixXd& P = t.control_points(j);
      const int d = static_cast<int>(P.rows()) - 1;
      const double T = t.duration(j);
      for (int i = 0; i + 3 <= d; ++i) {
        const Eigen::Vector3d third =
            (P.row(i + 3) - 3 * P.row(i + 2) + 3 * P.row(i + 1) - P.row(i)).head<3>().transpose();
        hull = std::max(hull, d * (d - 1) * (d - 2) * third.norm() / (T * T * T));
      }
    }
    EXPECT_GE(r.max_jerk, s.jerk - 1e-12) << trial;
    EXPECT_LE(r.max_jerk, hull * (1 + 1e-9) + 1e-12) << trial;
    EXPECT_NEAR(r.max_jerk, s.jerk, 1e-3 * std::max(1.0, s.jerk)) << trial;
    ASSERT_GT(r.min_thrust, 0.0) << trial;
    EXPECT_GE(r.max_body_rate, s.axis_rate * (1 - 1e-6)) << trial;
    EXPECT_GE(r.max_body_rate, s.yaw_rate * (1 - 1e-6)) << trial;
    EXPECT_GE(r.max_yaw_rate, s.yaw_rate - 1e-12) << trial;
    if (r.max_tilt < M_PI / 2) {
      const double w = r.max_jerk / r.min_thrust;
      EXPECT_NEAR(r.max_body_rate,
                  std::hypot(w, r.max_yaw_rate / std::cos(r.max_tilt) + w * std::tan(r.max_tilt)),
                  1e-12 * r.max_body_rate)
          << trial;
      EXPECT_GE(r.max_body_rate, SampledBodyRate(t, none.gravity) * (1 - 1e-6)) << trial;
    } else {
      EXPECT_TRUE(std::isinf(r.max_body_rate)) << trial;
    }
  }
}

TEST(DynamicLimitsTest, BodyRateBoundHoldsForARolledVehicleThatPitches) {
  // a = (2 (t - 1/2), g, 0) on t in [0, 1], yaw 0: rolled by about 45 degrees (a_y = g) while
  // the pitch turns at a constant jerk (2, 0, 0). At t = 1/2 the thrust axis turns at exactly
  // W = max|j| / min|f| = 2 / (sqrt(2) g), and in the flatness map's heading convention the
  // body also yaws at r = W tan(roll) = W, so |omega| = sqrt(2) W there: a bound of W alone (the
  // body's yaw rate taken as psi' (z_w . z_b) = 0) would be broken by 41 %.
  const double g = DynamicLimits().gravity;
  // Monomials of the cubic p(t) = (2 (t - 1/2)^3 / 6, g t^2 / 2, 0) in t, to Bernstein form.
  const Eigen::Vector4d px(-1.0 / 24, 0.25, -0.5, 1.0 / 3);  // (t - 1/2)^3 / 3
  const Eigen::Vector4d py(0, 0, g / 2, 0);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(4, 3);
  const double binom[4][4] = {{1, 0, 0, 0}, {1, 1, 0, 0}, {1, 2, 1, 0}, {1, 3, 3, 1}};
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k <= i; ++k) {
      P(i, 0) += binom[i][k] / binom[3][k] * px(k);
      P(i, 1) += binom[i][k] / binom[3][k] * py(k);
    }
  }
  const trajectory::PiecewisePolynomial t({1.0}, {P});
  ASSERT_NEAR(t.EvaluatePiece(0, 0.5, 2)(1), g, 1e-12);
  ASSERT_NEAR(t.EvaluatePiece(0, 0.5, 3)(0), 2.0, 1e-12);
  const DynamicLimitsReport r = ProveDynamicLimits(t, DynamicLimits(), 1e-9);
  const double w = r.max_jerk / r.min_thrust;
  EXPECT_NEAR(w, 2.0 / (std::sqrt(2.0) * g), 1e-6);
  const double sampled = SampledBodyRate(t, g);
  EXPECT_GT(sampled, 1.4 * w);  // the yaw part is real
  EXPECT_GE(r.max_body_rate, sampled * (1 - 1e-6));
  EXPECT_LE(r.max_body_rate, 1.05 * sampled);  // and the bound is close here
}

TEST(DynamicLimitsTest, JerkAndBodyRateLimitsBindAndTimeTheRetime) {
  // x(s) = s^3 on one unit piece (jerk 6 at unit time; 6 / k^3 at time scale k), at rest at
  // the start. A jerk limit of 0.75 gives k = 2 exactly; a body-rate limit is met by bisection
  // and the retimed trajectory's turning thrust axis (sampled) stays below it.
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(4, 3);
  P(3, 0) = 1.0;
  const trajectory::PiecewisePolynomial unit({1.0}, {P});
  DynamicLimits jerk;
  jerk.max_jerk = 0.75;
  const DynamicLimitsReport at_unit = ProveDynamicLimits(unit, jerk, 1e-9);
  EXPECT_NEAR(at_unit.max_jerk, 6.0, 1e-8);
  EXPECT_FALSE(at_unit.within);
  EXPECT_NE(at_unit.summary.find("max_jerk"), std::string::npos);
  const UniformRetime a = FastestUniformRetime(unit, jerk);
  EXPECT_EQ(a.binding, "max_jerk");
  EXPECT_NEAR(a.scale, 2.0, 1e-8);
  EXPECT_TRUE(a.report.within);
  DynamicLimits rate;
  rate.min_thrust = 5.0;
  rate.max_body_rate = 0.05;
  EXPECT_NE(ProveDynamicLimits(unit, rate).summary.find("max_body_rate"), std::string::npos);
  const UniformRetime b = FastestUniformRetime(unit, rate);
  EXPECT_EQ(b.binding, "max_body_rate");
  EXPECT_TRUE(b.report.within);
  EXPECT_LE(b.report.max_body_rate, 0.05);
  EXPECT_LE(SampleRates(b.trajectory, rate.gravity).axis_rate, 0.05);
  // The rate at 1 % faster breaks the limit: the bisection found the binding scale.
  std::vector<Eigen::MatrixXd> cps = b.trajectory.all_control_points();
  const trajectory::PiecewisePolynomial faster({b.trajectory.total_duration() * 0.99}, cps);
  EXPECT_FALSE(ProveDynamicLimits(faster, rate).within);
}

TEST(DynamicLimitsTest, BadJerkAndBodyRateLimitsNameTheField) {
  auto message = [](const DynamicLimits& l) {
    try {
      ValidateDynamicLimits(l);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no exception)");
  };
  DynamicLimits l;
  l.max_jerk = 0.0;
  EXPECT_NE(message(l).find("max_jerk"), std::string::npos);
  l = DynamicLimits();
  l.max_jerk = std::nan("");
  EXPECT_NE(message(l).find("max_jerk"), std::string::npos);
  l = DynamicLimits();
  l.min_thrust = 5.0;
  l.max_body_rate = -1.0;
  EXPECT_NE(message(l).find("max_body_rate"), std::string::npos);
  l = DynamicLimits();
  l.max_body_rate = 3.0;  // no thrust floor: the rate cannot be bounded through the jerk
  EXPECT_NE(message(l).find("needs min_thrust > 0"), std::string::npos);
  l.min_thrust = 5.0;
  EXPECT_EQ(message(l), "(no exception)");
}

}  // namespace
}  // namespace clutterfly::planning
