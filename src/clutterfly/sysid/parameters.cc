#include "clutterfly/sysid/parameters.h"

#include <stdexcept>

namespace clutterfly::sysid {

const char* ParameterName(Parameter parameter) {
  switch (parameter) {
    case Parameter::kThrustCoefficient: return "kf";
    case Parameter::kMomentCoefficient: return "km";
    case Parameter::kInertiaXx: return "ixx";
    case Parameter::kInertiaYy: return "iyy";
    case Parameter::kInertiaZz: return "izz";
    case Parameter::kMotorTimeConstant: return "motor_time_constant";
    case Parameter::kMass: return "mass";
  }
  return "?";
}

const char* ParameterUnit(Parameter parameter) {
  switch (parameter) {
    case Parameter::kThrustCoefficient: return "N/u^2";
    case Parameter::kMomentCoefficient: return "N m/u^2";
    case Parameter::kInertiaXx:
    case Parameter::kInertiaYy:
    case Parameter::kInertiaZz: return "kg m^2";
    case Parameter::kMotorTimeConstant: return "s";
    case Parameter::kMass: return "kg";
  }
  return "?";
}

Parameter ParseParameterName(const std::string& name) {
  std::string valid;
  for (Parameter p : kAllParameters) {
    if (name == ParameterName(p)) return p;
    valid += valid.empty() ? "" : ", ";
    valid += ParameterName(p);
  }
  throw std::invalid_argument("unknown parameter name '" + name + "': expected one of " + valid);
}

double GetParameter(const model::VehicleParameters& params, Parameter parameter) {
  switch (parameter) {
    case Parameter::kThrustCoefficient: return params.rotor.kf;
    case Parameter::kMomentCoefficient: return params.rotor.km;
    case Parameter::kInertiaXx: return params.inertia(0, 0);
    case Parameter::kInertiaYy: return params.inertia(1, 1);
    case Parameter::kInertiaZz: return params.inertia(2, 2);
    case Parameter::kMotorTimeConstant: return params.rotor.time_constant;
    case Parameter::kMass: return params.mass;
  }
  return 0.0;
}

void SetParameter(model::VehicleParameters& params, Parameter parameter, double value) {
  switch (parameter) {
    case Parameter::kThrustCoefficient: params.rotor.kf = value; return;
    case Parameter::kMomentCoefficient: params.rotor.km = value; return;
    case Parameter::kInertiaXx: params.inertia(0, 0) = value; return;
    case Parameter::kInertiaYy: params.inertia(1, 1) = value; return;
    case Parameter::kInertiaZz: params.inertia(2, 2) = value; return;
    case Parameter::kMotorTimeConstant: params.rotor.time_constant = value; return;
    case Parameter::kMass: params.mass = value; return;
  }
}

}  // namespace clutterfly::sysid
