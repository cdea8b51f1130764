// Long run (ctest label "long"): are the reported standard errors calibrated? Over independent
// seeded flights, the normalized errors z = (estimate - truth) / standard error of every fitted
// parameter should have a mean square near 1 (a chi-square with one degree of freedom).

#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "clutterfly/sysid/sysid.h"
#include "clutterfly/sysid/test/synthetic_flight.h"
#include "clutterfly/testing/crazyflie.h"

namespace clutterfly::sysid {
namespace {

TEST(SysidLong, StandardErrorsAreCalibrated) {
  const model::VehicleParameters start = clutterfly::testing::LoadCrazyflie();
  const model::VehicleParameters truth = testing::PerturbedTruth(start);
  constexpr int kRuns = 16;
  std::array<double, kNumParameters> sum_z2{};
  int fitted_runs = 0;
  for (int run = 0; run < kRuns; ++run) {
    testing::SyntheticFlightOptions fo;
    fo.duration = 4.0;
    fo.seed = 1000 + static_cast<uint32_t>(run);
    const SysidResult r = RunSysid({testing::SimulateExcitingFlight(truth, fo)}, start);
    ASSERT_EQ(r.status, SysidStatus::kConverged) << r.message;
    ++fitted_runs;
    for (const ParameterEstimate& e : r.estimates) {
      if (!e.fitted) continue;
      const double z = (e.value - GetParameter(truth, e.parameter)) / e.standard_error;
      sum_z2[static_cast<size_t>(e.parameter)] += z * z;
    }
  }
  for (Parameter p : kAllParameters) {
    if (p == Parameter::kMass) continue;
    const double mean_z2 = sum_z2[static_cast<size_t>(p)] / fitted_runs;
    std::printf("  %-20s mean z^2 %.2f over %d flights\n", ParameterName(p), mean_z2, fitted_runs);
    // 16 draws of chi-square(1): the mean lies in [0.35, 2.0] with probability > 98 %. A model
    // bias (the noise-driven closed loop, RK4) shows as a larger value.
    EXPECT_GT(mean_z2, 0.35) << ParameterName(p) << ": standard errors too large";
    EXPECT_LT(mean_z2, 2.0) << ParameterName(p) << ": standard errors too small or biased";
  }
}

}  // namespace
}  // namespace clutterfly::sysid
