#include <algorithm>
#include <cstdio>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <yaml-cpp/yaml.h>
#include <gtest/gtest.h>

#include "clutterfly/model/rigid_body.h"
#include "clutterfly/model/vehicle.h"
#include "clutterfly/model/vehicle_yaml.h"
#include "clutterfly/sysid/prediction.h"
#include "clutterfly/sysid/sysid.h"
#include "clutterfly/sysid/sysid_report.h"
#include "clutterfly/sysid/test/synthetic_flight.h"
#include "clutterfly/testing/crazyflie.h"
#include "clutterfly/testing/test_utils.h"

namespace clutterfly::sysid {
namespace {

using ::testing::HasSubstr;
using clutterfly::testing::LoadCrazyflie;
using clutterfly::testing::ThrowMessage;
using testing::PerturbedTruth;

void PrintEstimates(const SysidResult& r, const model::VehicleParameters& truth) {
  for (const ParameterEstimate& e : r.estimates) {
    const double want = GetParameter(truth, e.parameter);
    std::printf("  %-20s start %-12.6g fit %-12.6g +- %-10.3g true %-12.6g error %+.3f %%\n",
                ParameterName(e.parameter), e.start, e.value, e.standard_error, want,
                100.0 * (e.value - want) / want);
  }
  for (const ChannelResidual& c : r.residuals) {
    std::printf("  residual %-9s start %.4g fit %.4g %s (%d)\n", c.channel.c_str(), c.rms_start,
                c.rms_fit, c.unit.c_str(), c.count);
  }
  std::printf("  %d segments, %d residuals, %d iterations, chi2 %.3f, solve %.2f s, cov %.2f s\n",
              r.num_segments, r.num_residuals, r.iterations, r.reduced_chi_square,
              r.solve_seconds, r.covariance_seconds);
}

TEST(Prediction, MatchesModelPlantIntegration) {
  const model::VehicleParameters p = LoadCrazyflie();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  model::QuadrotorState x = model::HoverState(p, Eigen::Vector3d(0.1, -0.2, 1.0), 0.3);
  x.v_W = Eigen::Vector3d(0.5, -0.3, 0.2);
  x.w_B = Eigen::Vector3d(2.0, -1.5, 3.0);
  x.q_WB = (x.q_WB * Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 0.5).normalized())))
               .normalized();
  const double hover = model::HoverSquaredSpeed(p);
  // Rotor speeds start at a warm-up command held long enough to settle.
  PredictionPlan plan;
  plan.warmup_initial_command = Eigen::Vector4d::Constant(hover);
  for (int i = 0; i < 4; ++i) x.rotor_speed[static_cast<size_t>(i)] = std::sqrt(hover);
  BodyState<double> s0;
  s0.p_W = x.p_W;
  s0.v_W = x.v_W;
  s0.w_B = x.w_B;
  s0.q_WB = Eigen::Vector4d(x.q_WB.w(), x.q_WB.x(), x.q_WB.y(), x.q_WB.z());
  const double dt = 1e-3;
  const int steps = 200;
  std::vector<model::QuadrotorState> reference;
  for (int k = 0; k < steps; ++k) {
    Eigen::Vector4d c;
    for (int i = 0; i < 4; ++i) c(i) = hover * (1.0 + 0.4 * u(rng));
    plan.steps.push_back(PredictionStep{dt, c, k + 1});
    model::RotorArray a{c(0), c(1), c(2), c(3)};
    x = model::StepQuadrotor(p, x, a, model::ExternalWrench{}, dt);
    reference.push_back(x);
  }
  plan.num_nodes = steps + 1;
  double max_p = 0.0, max_w = 0.0;
  PredictSegment(plan, p, CoefficientsOf(p), s0, [&](int node, const BodyState<double>& s) {
    if (node == 0) return;
    const model::QuadrotorState& r = reference[static_cast<size_t>(node - 1)];
    max_p = std::max(max_p, (s.p_W - r.p_W).norm());
    max_w = std::max(max_w, (s.w_B - r.w_B).norm());
  });
  // The two integrate the motor lag differently (exact exponential here, RK4 there): they agree
  // to RK4's truncation error of the lag, (dt / tau)^5 / 120 relative per step.
  constexpr double kPositionTol = 1e-7;  // m over 0.2 s
  constexpr double kRateTol = 1e-5;      // rad/s
  EXPECT_LT(max_p, kPositionTol);
  EXPECT_LT(max_w, kRateTol);
}

TEST(Sysid, RecoversParametersPerturbedTwentyPercent) {
  const model::VehicleParameters start = LoadCrazyflie();
  const model::VehicleParameters truth = PerturbedTruth(start);
  testing::SyntheticFlightOptions fo;
  const FlightData log = testing::SimulateExcitingFlight(truth, fo);
  const SysidResult r = RunSysid({log}, start);
  ASSERT_EQ(r.status, SysidStatus::kConverged) << r.message;
  PrintEstimates(r, truth);
  for (Parameter p : kAllParameters) {
    const ParameterEstimate& e = r.estimates[static_cast<size_t>(p)];
    const double want = GetParameter(truth, p);
    const double rel = std::abs(e.value - want) / std::abs(want);
    EXPECT_LT(rel, 0.02) << ParameterName(p) << " = " << e.value << " +- " << e.standard_error
                         << ", true " << want << ", start " << e.start;
    if (e.fitted) {
      // Consistent uncertainty: within 4 standard errors of the truth.
      EXPECT_LT(std::abs(e.value - want), 4.0 * e.standard_error + 1e-3 * std::abs(want))
          << ParameterName(p);
    }
  }
  EXPECT_NEAR(r.gyro_bias[0].x(), fo.gyro_bias.x(), 1e-3);
  EXPECT_NEAR(r.gyro_bias[0].y(), fo.gyro_bias.y(), 1e-3);
  EXPECT_NEAR(r.gyro_bias[0].z(), fo.gyro_bias.z(), 1e-3);
  ASSERT_EQ(r.residuals.size(), 3u);
  // The fitted model predicts at the noise level; the starting one does not.
  EXPECT_NEAR(r.residuals[0].rms_fit, fo.position_noise, 0.3 * fo.position_noise);
  EXPECT_NEAR(r.residuals[2].rms_fit, fo.gyro_noise, 0.3 * fo.gyro_noise);
  EXPECT_GT(r.residuals[2].rms_start, 3.0 * r.residuals[2].rms_fit);
}


// Every fitted parameter within `tol` (relative) of the truth.
void ExpectRecovered(const SysidResult& r, const model::VehicleParameters& truth, double tol) {
  for (Parameter p : kAllParameters) {
    const ParameterEstimate& e = r.estimates[static_cast<size_t>(p)];
    const double want = GetParameter(truth, p);
    EXPECT_LT(std::abs(e.value - want) / std::abs(want), tol)
        << ParameterName(p) << " = " << e.value << " +- " << e.standard_error << ", true "
        << want;
  }
}

bool HasIssue(const SysidResult& r, IssueKind kind, const std::string& channel = "") {
  return std::any_of(r.issues.begin(), r.issues.end(), [&](const DataIssue& i) {
    return i.kind == kind && (channel.empty() || i.channel == channel);
  });
}

// A shorter flight shared by the data-problem tests.
const FlightData& BaseLog() {
  static const FlightData log = [] {
    testing::SyntheticFlightOptions fo;
    fo.duration = 6.0;
    fo.seed = 21;
    return testing::SimulateExcitingFlight(PerturbedTruth(LoadCrazyflie()), fo);
  }();
  return log;
}

TEST(Sysid, ThrustCoefficientAnchorFitsTheMass) {
  // Anchor on k_f (say, from the thrust stand) and fit the mass of a heavier marker set.
  const model::VehicleParameters start = LoadCrazyflie();
  model::VehicleParameters truth = PerturbedTruth(start);
  truth.rotor.kf = start.rotor.kf;
  truth.mass = 1.2 * start.mass;
  testing::SyntheticFlightOptions fo;
  fo.duration = 6.0;
  fo.seed = 4;
  fo.duty_commands = true;  // and log duty + voltage, as a real Crazyflie does
  const FlightData log = testing::SimulateExcitingFlight(truth, fo);
  SysidOptions o;
  o.fit[static_cast<int>(Parameter::kThrustCoefficient)] = false;
  o.fit[static_cast<int>(Parameter::kMass)] = true;
  const SysidResult r = RunSysid({log}, start, o);
  ASSERT_EQ(r.status, SysidStatus::kConverged) << r.message;
  PrintEstimates(r, truth);
  ExpectRecovered(r, truth, 0.02);
  EXPECT_FALSE(r.estimates[0].fitted);
  EXPECT_EQ(r.estimates[0].standard_error, 0.0);
}

TEST(Sysid, MissingSamplesFlagTheFitWhichStaysRight) {
  // Lost telemetry: 3 % of the command samples at random and a 0.3 s radio drop-out.
  const model::VehicleParameters start = LoadCrazyflie();
  FlightData log = BaseLog();
  std::mt19937 rng(8);
  std::bernoulli_distribution lose(0.03);
  std::vector<FlightSample> kept;
  for (FlightSample s : log.samples) {
    if (s.command && (lose(rng) || (s.t > 2.0 && s.t < 2.3))) {
      s.command.reset();
      s.gyro.reset();
      if (!s.pose) continue;
    }
    kept.push_back(s);
  }
  log.samples = kept;
  const SysidResult r = RunSysid({log}, start);
  ASSERT_EQ(r.status, SysidStatus::kFlagged) << r.message;
  EXPECT_TRUE(HasIssue(r, IssueKind::kTimeGap, "command"));
  EXPECT_TRUE(HasIssue(r, IssueKind::kDropout, "command"));
  PrintEstimates(r, PerturbedTruth(start));
  ExpectRecovered(r, PerturbedTruth(start), 0.02);
  // Bridging the single lost samples biases the motor time constant most (holding the previous
  // command for 2 ms is what it is sensitive to), still well inside 2 %.
}

TEST(Sysid, StuckGyroIsLeftOutAndFlagged) {
  const model::VehicleParameters start = LoadCrazyflie();
  FlightData log = BaseLog();
  for (FlightSample& s : log.samples) {
    if (s.gyro && s.t > 1.0 && s.t < 2.5) (*s.gyro)(0) = 0.5;
  }
  const SysidResult r = RunSysid({log}, start);
  ASSERT_EQ(r.status, SysidStatus::kFlagged) << r.message;
  EXPECT_TRUE(HasIssue(r, IssueKind::kStuckSensor, "gyro.x"));
  PrintEstimates(r, PerturbedTruth(start));
  ExpectRecovered(r, PerturbedTruth(start), 0.02);
}

TEST(Sysid, SensorStuckThroughoutRejectsTheLog) {
  const model::VehicleParameters start = LoadCrazyflie();
  FlightData log = BaseLog();
  for (FlightSample& s : log.samples) {
    if (s.gyro) (*s.gyro)(2) = 0.0;
  }
  const SysidResult r = RunSysid({log}, start);
  EXPECT_EQ(r.status, SysidStatus::kRejected);
  EXPECT_THAT(r.message, HasSubstr("gyro.z repeats one value exactly"));
  EXPECT_THAT(r.message, HasSubstr("the sensor is not usable"));
}

TEST(Sysid, HoverAloneIsFlaggedAsPoorlyExcited) {
  const model::VehicleParameters start = LoadCrazyflie();
  testing::SyntheticFlightOptions fo;
  fo.duration = 3.0;
  fo.excitation = 0.0;  // hover: the attitude loop only fights noise
  const FlightData log = testing::SimulateExcitingFlight(PerturbedTruth(start), fo);
  const SysidResult r = RunSysid({log}, start);
  ASSERT_NE(r.status, SysidStatus::kConverged);
  EXPECT_TRUE(HasIssue(r, IssueKind::kPoorlyDetermined) ||
              HasIssue(r, IssueKind::kNotIdentifiable))
      << r.message;
  // I_zz is separated from k_m only by motion that yaws while pitching: a hover cannot.
  EXPECT_TRUE(HasIssue(r, IssueKind::kPoorlyDetermined, "izz") ||
              HasIssue(r, IssueKind::kNotIdentifiable));
}

TEST(Sysid, TwoLogsWithTheirOwnGyroBias) {
  const model::VehicleParameters start = LoadCrazyflie();
  const model::VehicleParameters truth = PerturbedTruth(start);
  testing::SyntheticFlightOptions a, b;
  a.duration = b.duration = 3.0;
  a.seed = 31;
  b.seed = 32;
  b.gyro_bias = Eigen::Vector3d(-0.03, 0.01, 0.02);
  const SysidResult r = RunSysid(
      {testing::SimulateExcitingFlight(truth, a), testing::SimulateExcitingFlight(truth, b)},
      start);
  ASSERT_EQ(r.status, SysidStatus::kConverged) << r.message;
  ExpectRecovered(r, truth, 0.02);
  ASSERT_EQ(r.gyro_bias.size(), 2u);
  EXPECT_LT((r.gyro_bias[0] - a.gyro_bias).norm(), 2e-3);
  EXPECT_LT((r.gyro_bias[1] - b.gyro_bias).norm(), 2e-3);
  EXPECT_LT(r.gyro_bias_standard_error[1].maxCoeff(), 2e-3);
}

TEST(Sysid, OutputsReadBack) {
  const model::VehicleParameters start = LoadCrazyflie();
  testing::SyntheticFlightOptions fo;
  fo.duration = 1.5;
  const FlightData log = testing::SimulateExcitingFlight(PerturbedTruth(start), fo);
  SysidOptions o;
  o.max_relative_standard_error = 1.0;  // a short log: accept loose errors here
  const SysidResult r = RunSysid({log}, start, o);
  ASSERT_EQ(r.status, SysidStatus::kConverged) << r.message;
  // The fitted vehicle file reads back to the fitted values.
  const model::VehicleParameters back = model::ParseVehicle(FittedVehicleYaml(r), "fitted");
  for (Parameter p : kAllParameters) {
    EXPECT_DOUBLE_EQ(GetParameter(back, p), GetParameter(r.fitted, p)) << ParameterName(p);
  }
  // The report is YAML with every parameter.
  const YAML::Node report = YAML::Load(SysidReportYaml(r));
  EXPECT_EQ(report["status"].as<std::string>(), "converged");
  EXPECT_DOUBLE_EQ(report["parameters"]["kf"]["value"].as<double>(), r.fitted.rotor.kf);
  EXPECT_FALSE(report["parameters"]["mass"]["fitted"].as<bool>());
  EXPECT_EQ(report["correlation"]["matrix"].size(), r.fitted_parameters.size());
  // One prediction row per measured sample.
  const std::string csv = PredictionsCsv(r);
  EXPECT_EQ(static_cast<size_t>(std::count(csv.begin(), csv.end(), '\n')),
            r.predictions.size() + 1);
  EXPECT_FALSE(r.predictions.empty());
}

TEST(Sysid, CallerErrors) {
  const model::VehicleParameters start = LoadCrazyflie();
  testing::SyntheticFlightOptions fo;
  fo.duration = 0.3;
  const std::vector<FlightData> logs = {testing::SimulateExcitingFlight(start, fo)};
  EXPECT_THAT(ThrowMessage([&] { RunSysid({}, start); }), HasSubstr("no flight logs given"));
  SysidOptions o;
  o.fit.fill(false);
  EXPECT_THAT(ThrowMessage([&] { RunSysid(logs, start, o); }),
              HasSubstr("no parameter is fitted"));
  o = {};
  o.fit[static_cast<int>(Parameter::kMass)] = true;
  EXPECT_THAT(ThrowMessage([&] { RunSysid(logs, start, o); }),
              HasSubstr("kf and mass are both fitted"));
  o = {};
  model::VehicleParameters no_lag = start;
  no_lag.rotor.time_constant = 0.0;
  EXPECT_THAT(ThrowMessage([&] { RunSysid(logs, no_lag, o); }),
              HasSubstr("parameter motor_time_constant starts at 0"));
  model::VehicleParameters bad = start;
  bad.mass = -1.0;
  EXPECT_THAT(ThrowMessage([&] { RunSysid(logs, bad, o); }), HasSubstr("mass = -1"));
  auto option = [&](auto set, const std::string& text) {
    SysidOptions x;
    set(x);
    EXPECT_THAT(ThrowMessage([&] { RunSysid(logs, start, x); }), HasSubstr(text));
  };
  option([](SysidOptions& x) { x.segment_duration = 0.0; },
         "SysidOptions.segment_duration = 0: expected a finite value > 0");
  option([](SysidOptions& x) { x.motor_warmup = -1.0; }, "SysidOptions.motor_warmup = -1");
  option([](SysidOptions& x) { x.max_step = 0.0; }, "SysidOptions.max_step = 0");
  option([](SysidOptions& x) { x.min_poses_per_segment = 1; },
         "SysidOptions.min_poses_per_segment = 1");
  option([](SysidOptions& x) { x.position_sigma = 0.0; }, "SysidOptions.position_sigma = 0");
  option([](SysidOptions& x) { x.attitude_sigma = -1.0; }, "SysidOptions.attitude_sigma = -1");
  option([](SysidOptions& x) { x.gyro_sigma = 0.0; }, "SysidOptions.gyro_sigma = 0");
  option([](SysidOptions& x) { x.reweighting_passes = -1; },
         "SysidOptions.reweighting_passes = -1");
  option([](SysidOptions& x) { x.max_relative_standard_error = 0.0; },
         "SysidOptions.max_relative_standard_error = 0");
  option([](SysidOptions& x) { x.max_iterations = 0; }, "SysidOptions.max_iterations = 0");
  option([](SysidOptions& x) { x.function_tolerance = 0.0; },
         "SysidOptions.function_tolerance = 0");
  option([](SysidOptions& x) { x.num_threads = 0; }, "SysidOptions.num_threads = 0");
  EXPECT_THAT(ThrowMessage([] { ParseParameterName("inertia"); }),
              HasSubstr("unknown parameter name 'inertia': expected one of kf, km, ixx"));
  EXPECT_EQ(ParseParameterName("izz"), Parameter::kInertiaZz);
}

TEST(Sysid, TooShortALogIsRejected) {
  const model::VehicleParameters start = LoadCrazyflie();
  testing::SyntheticFlightOptions fo;
  fo.duration = 0.1;  // shorter than the motor warm-up
  const SysidResult r = RunSysid({testing::SimulateExcitingFlight(start, fo)}, start);
  EXPECT_EQ(r.status, SysidStatus::kRejected);
  EXPECT_THAT(r.message, HasSubstr("no usable prediction segment"));
}

TEST(Sysid, ReportsProgress) {
  const model::VehicleParameters start = LoadCrazyflie();
  testing::SyntheticFlightOptions fo;
  fo.duration = 1.0;
  SysidOptions o;
  int calls = 0, last_pass = -1;
  o.progress = [&](const SysidProgress& p) {
    ++calls;
    EXPECT_GE(p.pass, last_pass);
    last_pass = p.pass;
  };
  const SysidResult r = RunSysid({testing::SimulateExcitingFlight(start, fo)}, start, o);
  EXPECT_GT(calls, 3);
  EXPECT_EQ(last_pass, 2);
  EXPECT_EQ(calls, r.iterations);
}

}  // namespace
}  // namespace clutterfly::sysid
