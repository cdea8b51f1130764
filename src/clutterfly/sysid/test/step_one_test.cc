#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/model/rigid_body.h"
#include "clutterfly/model/vehicle.h"
#include "clutterfly/sysid/step_one.h"
#include "clutterfly/testing/test_utils.h"

namespace clutterfly::sysid {
namespace {

using ::testing::HasSubstr;
using clutterfly::testing::ThrowMessage;

std::vector<ThrustStandSample> ScaleReadings(double kf, double offset, double noise,
                                             std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, noise);
  std::vector<ThrustStandSample> s;
  for (double w2 = 4.0; w2 <= 40.0; w2 += 4.0) {  // per rotor, all four equal
    s.push_back({4.0 * w2, kf * 4.0 * w2 + offset + n(rng)});
  }
  return s;
}

TEST(ThrustFit, StandardErrorMatchesTheSpreadOverRepeatedExperiments) {
  // Independent check of the reported standard error: the spread of k_f over many seeded
  // repetitions of the same experiment.
  constexpr double kKf = 0.006, kNoise = 2e-3;  // N of scale noise (0.2 g)
  std::mt19937 rng(11);
  const int runs = 400;
  double sum = 0.0, sum2 = 0.0, reported = 0.0;
  for (int k = 0; k < runs; ++k) {
    const ThrustFit f = FitThrustCoefficient(ScaleReadings(kKf, 0.0, kNoise, rng));
    sum += f.kf;
    sum2 += f.kf * f.kf;
    reported += f.kf_standard_error / runs;
  }
  const double mean = sum / runs;
  const double spread = std::sqrt(sum2 / runs - mean * mean);
  EXPECT_NEAR(mean, kKf, 3.0 * spread / std::sqrt(runs));
  // Both estimate the same standard deviation; 400 runs pin the spread to about 4 %.
  EXPECT_NEAR(reported / spread, 1.0, 0.15);
}

TEST(ThrustFit, OffsetOfAnUntaredScale) {
  std::mt19937 rng(2);
  const std::vector<ThrustStandSample> s = ScaleReadings(0.005, 0.03, 1e-4, rng);
  const ThrustFit plain = FitThrustCoefficient(s);
  ThrustFitOptions o;
  o.fit_offset = true;
  const ThrustFit tared = FitThrustCoefficient(s, o);
  EXPECT_NEAR(tared.kf, 0.005, 3.0 * tared.kf_standard_error);
  EXPECT_NEAR(tared.offset, 0.03, 3.0 * tared.offset_standard_error);
  // Without the offset the residuals show the misfit.
  EXPECT_GT(plain.residual_rms, 10.0 * tared.residual_rms);
  EXPECT_EQ(tared.count, 10);
}

TEST(ThrustFit, Errors) {
  EXPECT_THAT(ThrowMessage([] { FitThrustCoefficient({{4.0, 0.1}}); }),
              HasSubstr("1 samples: expected at least 2 (k_f)"));
  EXPECT_THAT(ThrowMessage([] { FitThrustCoefficient({{4.0, 0.1}, {-1.0, 0.2}}); }),
              HasSubstr("sample 1 (squared_speed_sum = -1"));
  EXPECT_THAT(ThrowMessage([] { FitThrustCoefficient({{0.0, 0.1}, {0.0, 0.2}}); }),
              HasSubstr("the commands do not determine k_f"));
  ThrustFitOptions o;
  o.fit_offset = true;
  EXPECT_THAT(
      ThrowMessage([&] { FitThrustCoefficient({{8.0, 0.1}, {8.0, 0.2}, {8.0, 0.15}}, o); }),
      HasSubstr("all equal so that k_f and the offset cannot be separated"));
}

TEST(ThrustStandCsv, ReadsGramsAndPerRotorCommands) {
  const std::vector<ThrustStandSample> s =
      ParseThrustStandCsv("# scale test\nw2,scale_g\n10,20\n20,41\n", "t.csv");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_DOUBLE_EQ(s[0].squared_speed_sum, 40.0);
  EXPECT_DOUBLE_EQ(s[1].thrust, 41e-3 * 9.80665);
  EXPECT_THAT(ThrowMessage([] { ParseThrustStandCsv("w2,w2_sum,thrust_n\n1,4,1\n", "t.csv"); }),
              HasSubstr("t.csv:1: expected exactly one command column"));
  EXPECT_THAT(ThrowMessage([] { ParseThrustStandCsv("w2\n1\n", "t.csv"); }),
              HasSubstr("expected exactly one force column"));
  EXPECT_THAT(ThrowMessage([] { ParseThrustStandCsv("w2,newtons\n1,1\n", "t.csv"); }),
              HasSubstr("t.csv:1: unknown column 'newtons'"));
  EXPECT_THAT(ThrowMessage([] { ParseThrustStandCsv("w2,thrust_n\n1,x\n", "t.csv"); }),
              HasSubstr("t.csv:2: field 2 = 'x': expected a finite number"));
  EXPECT_THAT(ThrowMessage([] { ParseThrustStandCsv("w2,thrust_n\n1\n", "t.csv"); }),
              HasSubstr("t.csv:2: expected 2 fields, got 1"));
  EXPECT_THAT(ThrowMessage([] { ParseThrustStandCsv("", "t.csv"); }), HasSubstr("no header line"));
}

// The opposite-pair test flown on the model module's plant (rigid body with motor lag): rotors 1
// and 3 ramp up slowly, 2 and 4 idle at zero. Roll and pitch moments cancel, so the vehicle
// spins about z only.
std::vector<YawTestSample> SimulatePairTest(const model::VehicleParameters& p, double noise,
                                            std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, noise);
  model::QuadrotorState x;
  x.rotor_speed = {0.0, 0.0, 0.0, 0.0};
  std::vector<YawTestSample> out;
  const double dt = 0.002;
  for (int k = 0; k <= 1000; ++k) {
    const double t = k * dt;
    const double w2 = 4.0 * t;  // 0 -> 8 u^2 over 2 s
    YawTestSample s;
    s.t = t;
    s.yaw_rate = x.w_B.z() + n(rng);
    s.squared_speeds = {w2, 0.0, w2, 0.0};
    out.push_back(s);
    for (int q = 0; q < 2; ++q) {
      x = model::StepQuadrotor(p, x, s.squared_speeds, model::ExternalWrench{}, dt / 2);
    }
  }
  return out;
}

TEST(YawMomentFit, RecoversKmFromASimulatedPairTest) {
  model::VehicleParameters p;
  p.rotor.km = 1.5e-5;
  std::mt19937 rng(5);
  const std::vector<YawTestSample> s = SimulatePairTest(p, 0.01, rng);
  YawMomentFitOptions o;
  o.izz = p.inertia(2, 2);
  o.izz_relative_standard_error = 0.02;
  o.motor_time_constant = p.rotor.time_constant;
  const YawMomentFit f = FitYawMomentCoefficient(s, o);
  // With the motor lag modelled the fit is limited by the gyro noise only: 5 standard errors of
  // the fit alone.
  const double fit_se = std::sqrt(std::pow(f.km_standard_error, 2) -
                                  std::pow(0.02 * f.km, 2));
  EXPECT_NEAR(f.km, p.rotor.km, 5.0 * fit_se + 1e-4 * p.rotor.km);
  EXPECT_NEAR(f.initial_rate, 0.0, 0.005);
  // The I_zz uncertainty dominates the reported standard error.
  EXPECT_NEAR(f.km_standard_error, 0.02 * f.km, 0.005 * f.km);
  EXPECT_NEAR(f.residual_rms, 0.01, 0.001);
  EXPECT_EQ(f.count, 1001);
  // Ignoring the lag: the ramp is seen tau = 20 ms early, and the residuals show it.
  o.motor_time_constant = 0.0;
  const YawMomentFit early = FitYawMomentCoefficient(s, o);
  EXPECT_GT(early.residual_rms, 1.3 * f.residual_rms);
}

TEST(YawMomentFit, DampingOption) {
  // r' = a s - d r integrated exactly for a constant s: r = (a s / d)(1 - exp(-d t)).
  const double a = 0.5, d = 0.8, s_cmd = 4.0;
  std::vector<YawTestSample> s;
  for (int k = 0; k <= 400; ++k) {
    const double t = 0.01 * k;
    s.push_back({t, a * s_cmd / d * (1.0 - std::exp(-d * t)), {s_cmd, 0.0, 0.0, 0.0}});
  }
  YawMomentFitOptions o;
  o.izz = 2.0;
  o.fit_damping = true;
  const YawMomentFit f = FitYawMomentCoefficient(s, o);
  // Trapezoid integration of r over 10 ms steps: second-order error, about 1e-5 relative.
  EXPECT_NEAR(f.km_over_izz, a, 1e-4);
  EXPECT_NEAR(f.damping, d, 1e-3);
  EXPECT_NEAR(f.km, 2.0 * f.km_over_izz, 1e-12);
}

TEST(YawMomentFit, Errors) {
  std::vector<YawTestSample> s = {{0.0, 0.0, {1, 0, 1, 0}}, {0.1, 0.1, {1, 0, 1, 0}},
                                  {0.2, 0.2, {1, 0, 1, 0}}};
  YawMomentFitOptions o;
  o.izz = 0.0;
  EXPECT_THAT(ThrowMessage([&] { FitYawMomentCoefficient(s, o); }),
              HasSubstr("YawMomentFitOptions.izz = 0: expected a finite value > 0"));
  o = {};
  o.izz_relative_standard_error = -1.0;
  EXPECT_THAT(ThrowMessage([&] { FitYawMomentCoefficient(s, o); }),
              HasSubstr("izz_relative_standard_error = -1"));
  o = {};
  o.motor_time_constant = -0.1;
  EXPECT_THAT(ThrowMessage([&] { FitYawMomentCoefficient(s, o); }),
              HasSubstr("YawMomentFitOptions.motor_time_constant = -0.1"));
  EXPECT_THAT(ThrowMessage([&] { FitYawMomentCoefficient({s[0], s[1]}); }),
              HasSubstr("2 samples: expected at least 3"));
  std::vector<YawTestSample> back = s;
  back[2].t = 0.1;
  EXPECT_THAT(ThrowMessage([&] { FitYawMomentCoefficient(back); }),
              HasSubstr("sample 2 at t = 0.1 s does not come after t = 0.1 s"));
  std::vector<YawTestSample> flat = s;
  for (auto& x : flat) x.squared_speeds = {1, 1, 1, 1};
  EXPECT_THAT(ThrowMessage([&] { FitYawMomentCoefficient(flat); }),
              HasSubstr("the yaw command w1^2 - w2^2 + w3^2 - w4^2 is zero throughout"));
  std::vector<YawTestSample> nan = s;
  nan[1].yaw_rate = NAN;
  EXPECT_THAT(ThrowMessage([&] { FitYawMomentCoefficient(nan); }),
              HasSubstr("sample 1 has a value that is not finite"));
  EXPECT_THAT(ThrowMessage([] { ParseYawTestCsv("t,gz,w2_1,w2_2,w2_3\n", "y.csv"); }),
              HasSubstr("y.csv:1: missing column 'w2_4'"));
  const std::vector<YawTestSample> read =
      ParseYawTestCsv("t,gz,w2_1,w2_2,w2_3,w2_4\n0,0.5,1,2,3,4\n", "y.csv");
  ASSERT_EQ(read.size(), 1u);
  EXPECT_DOUBLE_EQ(read[0].squared_speeds[3], 4.0);
  EXPECT_DOUBLE_EQ(read[0].yaw_rate, 0.5);
}

}  // namespace
}  // namespace clutterfly::sysid
