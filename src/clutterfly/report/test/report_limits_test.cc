// The report's dynamic-limits panels: jerk and body rate are sampled when their limit is set,
// and the body rate is the flatness map's (checked against flatness::FlatStateAt's omega).
#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "clutterfly/report/report.h"
#include "clutterfly/report/report_builder.h"

namespace clutterfly::report {
namespace {

// Two degree-5 pieces in x, y, z and yaw that turn and climb (thrust well above zero).
io::TrajectoryRecord TurningPlan() {
  Eigen::MatrixXd a(6, 4), b(6, 4);
  a << 0.0, 0.0, 0.5, 0.0,
       0.1, 0.0, 0.5, 0.0,
       0.3, 0.05, 0.52, 0.2,
       0.5, 0.15, 0.55, 0.5,
       0.7, 0.3, 0.6, 0.7,
       0.9, 0.4, 0.62, 0.8;
  b.row(0) = a.row(5);
  b.row(1) = 2 * a.row(5) - a.row(4);  // C^1 at the joint (equal durations)
  b.row(2) << 1.2, 0.55, 0.6, 0.9;
  b.row(3) << 1.4, 0.6, 0.55, 1.0;
  b.row(4) << 1.5, 0.6, 0.5, 1.0;
  b.row(5) << 1.5, 0.6, 0.5, 1.0;
  io::TrajectoryRecord record;
  record.trajectory = trajectory::PiecewisePolynomial({1.5, 1.5}, {a, b});
  io::LimitsRecord l;
  l.max_speed = 2.0;
  l.proven_max_speed = 1.0;
  record.limits = l;
  return record;
}

environment::Environment Empty() {
  environment::Environment env;
  env.name = "empty";
  env.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(-1, -1, 0), Eigen::Vector3d(3, 2, 2));
  return env;
}

TEST(ReportLimits, JerkAndBodyRateAreDrawnOnlyWhenLimited) {
  const environment::Environment env = Empty();
  io::TrajectoryRecord plan = TurningPlan();
  ReportInputs in;
  in.environment = &env;
  in.plan = &plan;
  {
    const ReportData data = BuildReport(in);
    ASSERT_TRUE(data.limits);
    EXPECT_TRUE(data.limits->jerk.empty());
    EXPECT_TRUE(data.limits->body_rate.empty());
    const auto j = nlohmann::json::parse(ReportDataJson(data));
    EXPECT_TRUE(j["limits"]["jerk"].is_null());
    EXPECT_TRUE(j["limits"]["body_rate"].is_null());
    EXPECT_TRUE(j["limits"]["max_jerk"].is_null());
  }
  plan.limits->max_jerk = 40.0;
  plan.limits->proven_max_jerk = 12.5;
  plan.limits->max_body_rate = 6.0;
  plan.limits->proven_max_body_rate = std::numeric_limits<double>::infinity();  // unknown
  const ReportData data = BuildReport(in);
  const ReportLimits& l = *data.limits;
  ASSERT_EQ(l.jerk.size(), l.t.size());
  ASSERT_EQ(l.body_rate.size(), l.t.size());
  // Independent answers: the third derivative; and omega from central differences of the
  // attitude built here from the flat outputs (z_b along a + g e_z, x_b = y_c x z_b normalized
  // with y_c = (-sin psi, cos psi, 0): the flatness map's convention), omega = vee(R' dR/dt).
  const trajectory::PiecewisePolynomial& traj = plan.trajectory;
  auto attitude = [&traj](double t) {
    const Eigen::Vector3d z = (traj.Position(t, 2) + Eigen::Vector3d(0, 0, 9.81)).normalized();
    const double psi = traj.Evaluate(t)(3);
    const Eigen::Vector3d x = Eigen::Vector3d(-std::sin(psi), std::cos(psi), 0).cross(z).normalized();
    Eigen::Matrix3d R;
    R << x, z.cross(x), z;
    return R;
  };
  constexpr double kTol = 1e-9;  // the jerk: one quantity, in double precision
  constexpr double kStep = 1e-5;  // seconds; the difference's error is ~ kStep^2 * |d3R/dt3|
  constexpr double kRateTol = 1e-6;  // rad/s, above that truncation and the rounding ~ 1e-16 / kStep
  double largest = 0.0;
  int compared = 0;
  for (size_t i = 0; i < l.t.size(); ++i) {
    const double t = l.t[i];
    EXPECT_NEAR(l.jerk[i], traj.Position(t, 3).norm(), kTol) << t;
    // Away from the joint and the ends, where the attitude is smooth on both sides.
    if (t < 2 * kStep || std::abs(t - 1.5) < 2 * kStep || t > traj.total_duration() - 2 * kStep) continue;
    const Eigen::Matrix3d dR = (attitude(t + kStep) - attitude(t - kStep)) / (2 * kStep);
    const Eigen::Matrix3d W = attitude(t).transpose() * dR;
    const Eigen::Vector3d w(0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)), 0.5 * (W(1, 0) - W(0, 1)));
    EXPECT_NEAR(l.body_rate[i], w.norm(), kRateTol) << t;
    largest = std::max(largest, l.body_rate[i]);
    ++compared;
  }
  EXPECT_GT(compared, 200);
  EXPECT_GT(largest, 0.1) << "the test trajectory should turn";
  const auto j = nlohmann::json::parse(ReportDataJson(data));
  EXPECT_EQ(j["limits"]["jerk"].size(), l.t.size());
  EXPECT_EQ(j["limits"]["max_jerk"], 40.0);
  EXPECT_EQ(j["limits"]["proven_max_jerk"], 12.5);
  EXPECT_EQ(j["limits"]["max_body_rate"], 6.0);
  EXPECT_TRUE(j["limits"]["proven_max_body_rate"].is_null());
}

TEST(ReportLimits, MismatchedJerkSeriesIsRejected) {
  const environment::Environment env = Empty();
  io::TrajectoryRecord plan = TurningPlan();
  plan.limits->max_jerk = 40.0;
  ReportInputs in;
  in.environment = &env;
  in.plan = &plan;
  ReportData data = BuildReport(in);
  data.limits->jerk.pop_back();
  EXPECT_THAT([&] { (void)ReportDataJson(data); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("jerks")));
}

}  // namespace
}  // namespace clutterfly::report
