#include <cmath>

#include <gtest/gtest.h>

#include "clutterfly/model/motor.h"
#include "clutterfly/model/rigid_body.h"
#include "clutterfly/model/vehicle.h"
#include "clutterfly/simulation/plant.h"
#include "clutterfly/simulation/simulator.h"

namespace clutterfly::simulation {
namespace {

// A level hover in a steady wind: the only horizontal force is the drag c (w - v), so
// m v' = c (w - v) gives v(t) = w (1 - exp(-t / tau)) and p(t) = w (t - tau (1 - exp(-t / tau)))
// with tau = m / c, while thrust balances gravity and the attitude stays level. The shared
// plant stepper (wind process, drag, rotor lag, RK4) must reproduce that closed form.
TEST(Plant, SteadyWindDriftMatchesTheClosedForm) {
  const model::VehicleParameters nominal;
  SimulationOptions o = SimulationOptions::Ideal();  // no thrust noise, rotor drag or sag
  o.mismatch.extra_linear_drag = 0.02;              // kg/s
  o.wind.enabled = true;
  o.wind.gust_std = 0.0;  // the gust process stays at its mean: no draws
  o.wind.mean = Eigen::Vector3d(0.8, -0.4, 0.0);
  model::QuadrotorState start;
  const double hover_w2 = nominal.mass * nominal.gravity / (4.0 * nominal.rotor.kf);
  start.rotor_speed.fill(std::sqrt(hover_w2));
  Plant plant(nominal, o, start);
  EXPECT_EQ(plant.parameters().linear_drag, 0.02);

  model::RotorArray duty;
  duty.fill(model::DutyFromSquaredSpeed(plant.parameters(), hover_w2,
                                        nominal.duty_map.nominal_voltage));
  NoiseSource noise(1);
  constexpr double kH = 1e-3;  // s
  constexpr int kSteps = 2000;
  for (int k = 0; k < kSteps; ++k) {
    const MotorDrive drive = plant.Drive(duty);
    for (double w2 : drive.steady_squared_speed) ASSERT_NEAR(w2, hover_w2, 1e-9 * hover_w2);
    plant.Step(drive, kH, noise);
  }

  const double t = kSteps * kH, tau = nominal.mass / 0.02;
  const Eigen::Vector3d v = o.wind.mean * (1.0 - std::exp(-t / tau));
  const Eigen::Vector3d p = o.wind.mean * (t - tau * (1.0 - std::exp(-t / tau)));
  // RK4 at 1 ms on a 1.7 s time constant is exact to ~1e-13; the duty round trip leaves the
  // thrust within 1e-9 of the weight, which moves z by ~1e-8 m over 2 s.
  constexpr double kTol = 1e-7;  // m, m/s
  const model::QuadrotorState& x = plant.state();
  EXPECT_NEAR(x.p_W.x(), p.x(), kTol);
  EXPECT_NEAR(x.p_W.y(), p.y(), kTol);
  EXPECT_NEAR(x.p_W.z(), 0.0, kTol);
  EXPECT_NEAR(x.v_W.x(), v.x(), kTol);
  EXPECT_NEAR(x.v_W.y(), v.y(), kTol);
  EXPECT_NEAR(x.v_W.z(), 0.0, kTol);
  EXPECT_NEAR(x.q_WB.angularDistance(Eigen::Quaterniond::Identity()), 0.0, 1e-9);
  EXPECT_EQ(plant.wind_force(), plant.parameters().linear_drag * o.wind.mean);
  EXPECT_EQ(plant.measured_voltage(), nominal.duty_map.nominal_voltage);  // no sag
}

}  // namespace
}  // namespace clutterfly::simulation
