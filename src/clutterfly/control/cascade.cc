#include "clutterfly/control/cascade.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <unsupported/Eigen/AutoDiff>

#include "clutterfly/control/attitude_controller.h"
#include "clutterfly/model/rigid_body.h"

namespace clutterfly::control {
namespace {

void Check(const model::VehicleParameters& params, const InputVector& u, double voltage) {
  if (!(std::isfinite(voltage) && voltage > 0.0)) {
    throw std::invalid_argument("cascade model: voltage = " + std::to_string(voltage) +
                                ": expected > 0");
  }
  if (!(u(6) >= params.duty_map.beta)) {
    throw std::invalid_argument("cascade model: omega0_squared = " + std::to_string(u(6)) +
                                ": expected >= duty_map.beta = " +
                                std::to_string(params.duty_map.beta));
  }
}

}  // namespace

StateVector CascadeDerivative(const model::VehicleParameters& params, const StateVector& x,
                              const InputVector& u, double voltage) {
  Check(params, u, voltage);
  const Eigen::Vector4d w2 = CascadeSquaredSpeeds<double>(params, x, u, voltage);
  return model::EulerStateDerivative<double>(params, x, w2);
}

CascadeLinearization LinearizeCascade(const model::VehicleParameters& params, const StateVector& x,
                                      const InputVector& u, double voltage) {
  Check(params, u, voltage);
  using Derivatives = Eigen::Matrix<double, 19, 1>;
  using AD = Eigen::AutoDiffScalar<Derivatives>;
  Eigen::Matrix<AD, 12, 1> xa;
  Eigen::Matrix<AD, 7, 1> ua;
  for (int i = 0; i < 12; ++i) xa(i) = AD(x(i), 19, i);
  for (int i = 0; i < 7; ++i) ua(i) = AD(u(i), 19, 12 + i);
  const Eigen::Matrix<AD, 4, 1> w2 = CascadeSquaredSpeeds<AD>(params, xa, ua, voltage);
  const Eigen::Matrix<AD, 12, 1> fa = model::EulerStateDerivative<AD>(params, xa, w2);
  CascadeLinearization lin;
  for (int i = 0; i < 12; ++i) {
    lin.f(i) = fa(i).value();
    const Derivatives& d = fa(i).derivatives();
    lin.A.row(i) = d.head<12>().transpose();
    lin.B.row(i) = d.tail<7>().transpose();
  }
  return lin;
}

}  // namespace clutterfly::control
