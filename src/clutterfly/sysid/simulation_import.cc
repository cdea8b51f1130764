#include "clutterfly/sysid/simulation_import.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "clutterfly/model/rotation.h"

namespace clutterfly::sysid {

FlightData FlightDataFromFlightLog(const simulation::FlightLog& log,
                                   const SimulationImportOptions& o) {
  auto check = [](const char* name, double v, bool ok) {
    if (!ok) {
      throw std::invalid_argument(std::string("SimulationImportOptions.") + name + " = " +
                                  std::to_string(v) + ": expected " +
                                  (std::string(name) == "pose_rate_hz" ? "> 0" : ">= 0"));
    }
  };
  check("pose_rate_hz", o.pose_rate_hz, std::isfinite(o.pose_rate_hz) && o.pose_rate_hz > 0.0);
  check("position_noise", o.position_noise, o.position_noise >= 0.0);
  check("attitude_noise", o.attitude_noise, o.attitude_noise >= 0.0);
  check("gyro_noise", o.gyro_noise, o.gyro_noise >= 0.0);
  FlightData data;
  data.source = "simulation:" + log.vehicle;
  const auto& s = log.samples;
  for (size_t i = 1; i < s.size(); ++i) {
    if (!(s[i].time > s[i - 1].time)) {
      throw std::invalid_argument("FlightDataFromFlightLog: sample " + std::to_string(i) +
                                  " at t = " + std::to_string(s[i].time) +
                                  " s does not come after the previous one");
    }
  }
  size_t every = 1;
  if (s.size() >= 2) {
    const double period = (s.back().time - s.front().time) / static_cast<double>(s.size() - 1);
    every = std::max<size_t>(1, static_cast<size_t>(std::llround(1.0 / (o.pose_rate_hz * period))));
  }
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  auto noise = [&](double sigma) {
    if (sigma <= 0.0) return Eigen::Vector3d::Zero().eval();
    return Eigen::Vector3d(sigma * unit(rng), sigma * unit(rng), sigma * unit(rng));
  };
  for (size_t i = 0; i < s.size(); ++i) {
    const simulation::FlightSample& x = s[i];
    FlightSample f;
    f.t = x.time;
    if (i % every == 0) {
      PoseMeasurement pose;
      pose.p_W = x.truth.position + noise(o.position_noise);
      const Eigen::Quaterniond q(
          model::RotationFromRpy(x.truth.rpy(0), x.truth.rpy(1), x.truth.rpy(2)));
      const Eigen::Vector3d d = noise(o.attitude_noise);
      const double angle = d.norm();
      pose.q_WB = angle > 0.0 ? (q * Eigen::Quaterniond(Eigen::AngleAxisd(angle, d / angle))).normalized()
                              : q;
      f.pose = pose;
    }
    f.gyro = x.truth.w_B + noise(o.gyro_noise);
    MotorCommand c;
    c.squared_speeds = x.commanded_squared_speed;
    c.battery_voltage = x.battery_voltage;
    f.command = c;
    data.samples.push_back(f);
  }
  return data;
}

}  // namespace clutterfly::sysid
