#include "clutterfly/sysid/test/synthetic_flight.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Geometry>

#include "clutterfly/control/attitude_controller.h"
#include "clutterfly/model/motor.h"
#include "clutterfly/model/rigid_body.h"
#include "clutterfly/model/rotation.h"

namespace clutterfly::sysid::testing {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Set points of the exciting schedule at time t: roll, pitch (rad), their rates, yaw-rate
// command, thrust factor. Incommensurate frequencies so that the channels are not collinear;
// a sustained yaw rate while rolling and pitching excites the gyroscopic coupling that
// separates I_zz from k_m.
struct Excitation {
  Eigen::Vector3d rpy{Eigen::Vector3d::Zero()};
  Eigen::Vector3d rates{Eigen::Vector3d::Zero()};
  double thrust_factor{1.0};
};

Excitation ExcitationAt(double t, double a) {
  Excitation e;
  const double f1 = 0.9, f2 = 2.3, f3 = 0.7, f4 = 2.9, f5 = 0.23, f6 = 1.3, f7 = 3.7;
  e.rpy(0) = a * (0.30 * std::sin(kTwoPi * f1 * t) + 0.12 * std::sin(kTwoPi * f2 * t + 1.0));
  e.rpy(1) = a * (0.30 * std::sin(kTwoPi * f3 * t + 0.5) + 0.12 * std::sin(kTwoPi * f4 * t));
  e.rates(0) = a * (0.30 * kTwoPi * f1 * std::cos(kTwoPi * f1 * t) +
                    0.12 * kTwoPi * f2 * std::cos(kTwoPi * f2 * t + 1.0));
  e.rates(1) = a * (0.30 * kTwoPi * f3 * std::cos(kTwoPi * f3 * t + 0.5) +
                    0.12 * kTwoPi * f4 * std::cos(kTwoPi * f4 * t));
  e.rates(2) = a * (1.5 + 3.0 * std::sin(kTwoPi * f5 * t));
  e.thrust_factor = 1.0 + a * (0.15 * std::sin(kTwoPi * f6 * t) + 0.08 * std::sin(kTwoPi * f7 * t));
  return e;
}

}  // namespace

FlightData SimulateExcitingFlight(const model::VehicleParameters& truth,
                                  const SyntheticFlightOptions& o) {
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  auto noise3 = [&](double sigma) {
    return Eigen::Vector3d(sigma * unit(rng), sigma * unit(rng), sigma * unit(rng));
  };

  FlightData data;
  data.source = "synthetic";
  const Eigen::Vector3d home(0.0, 0.0, 1.0);
  model::QuadrotorState x = model::HoverState(truth, home, 0.0);
  const int64_t end_us = static_cast<int64_t>(std::llround(o.duration * 1e6));
  int64_t t_us = 0;
  int64_t next_tel = 0;
  int64_t mocap_index = 0;
  auto mocap_time = [&](int64_t j) {
    return static_cast<int64_t>(std::llround(static_cast<double>(j) * 1e6 / o.mocap_rate_hz));
  };
  double yaw_des = 0.0;
  model::RotorArray steady{};
  const double hover = model::HoverSquaredSpeed(truth);
  steady.fill(hover);

  while (t_us <= end_us) {
    const double t = static_cast<double>(t_us) * 1e-6;
    FlightSample sample;
    sample.t = t;
    bool any = false;
    if (t_us == mocap_time(mocap_index)) {
      PoseMeasurement pose;
      pose.p_W = x.p_W + noise3(o.position_noise);
      const Eigen::Vector3d dtheta = noise3(o.attitude_noise);
      const Eigen::Quaterniond dq(Eigen::AngleAxisd(dtheta.norm(), dtheta.norm() > 0
                                                                        ? dtheta.normalized()
                                                                        : Eigen::Vector3d::UnitX()));
      pose.q_WB = (x.q_WB * dq).normalized();
      sample.pose = pose;
      ++mocap_index;
      any = true;
    }
    if (t_us == next_tel) {
      sample.gyro = x.w_B + o.gyro_bias + noise3(o.gyro_noise);
      // Outer loop (true state; stiff enough to stay near home).
      const Eigen::Vector3d a_des = 4.0 * (home - x.p_W) - 3.0 * x.v_W;
      const Eigen::Vector3d rpy = model::StateRpy(x);
      const double yaw = rpy(2);
      const Excitation e = ExcitationAt(t, o.excitation);
      const double bx = std::cos(yaw) * a_des.x() + std::sin(yaw) * a_des.y();
      const double by = -std::sin(yaw) * a_des.x() + std::cos(yaw) * a_des.y();
      control::AttitudeCommand c;
      c.rpy = Eigen::Vector3d(-by / truth.gravity + e.rpy(0), bx / truth.gravity + e.rpy(1),
                              yaw_des);
      c.w_B = e.rates;
      const double tilt = std::max(std::cos(rpy(0)) * std::cos(rpy(1)), 0.5);
      c.omega0_squared = truth.mass * (truth.gravity + a_des.z()) * e.thrust_factor /
                         (4.0 * truth.rotor.kf * tilt);
      c.omega0_squared = std::clamp(c.omega0_squared, truth.rotor.min_squared_speed,
                                    0.9 * truth.rotor.max_squared_speed);
      const double period = static_cast<double>(o.telemetry_period_us) * 1e-6;
      yaw_des = model::WrapAngle(yaw_des + e.rates(2) * period);
      const control::AttitudeControlOutput out =
          control::ComputeAttitudeDuty(truth, rpy, *sample.gyro - o.gyro_bias, c, o.voltage);
      MotorCommand mc;
      for (int i = 0; i < 4; ++i) {
        steady[static_cast<size_t>(i)] =
            model::SteadyStateSquaredSpeed(truth, out.duty[static_cast<size_t>(i)], o.voltage);
      }
      if (o.duty_commands) {
        mc.duty = out.duty;
        mc.battery_voltage = o.voltage;
      } else {
        mc.squared_speeds = steady;
      }
      sample.command = mc;
      next_tel += o.telemetry_period_us;
      any = true;
    }
    if (any) data.samples.push_back(sample);
    // Advance to the next event in physics steps.
    const int64_t next_event = std::min(next_tel, mocap_time(mocap_index));
    while (t_us < next_event) {
      const int64_t max_us = static_cast<int64_t>(std::llround(o.physics_step * 1e6));
      const int64_t h_us = std::min(max_us, next_event - t_us);
      x = model::StepQuadrotor(truth, x, steady, model::ExternalWrench{},
                               static_cast<double>(h_us) * 1e-6);
      t_us += h_us;
    }
  }
  return data;
}

model::VehicleParameters PerturbedTruth(const model::VehicleParameters& start) {
  model::VehicleParameters t = start;
  t.rotor.kf *= 1.2;
  t.rotor.km *= 0.8;
  t.inertia(0, 0) *= 1.2;
  t.inertia(1, 1) *= 0.8;
  t.inertia(2, 2) *= 1.2;
  t.rotor.time_constant *= 0.8;
  return t;
}

}  // namespace clutterfly::sysid::testing
