#pragma once
/** @file
The physical parameters that system identification estimates, by name, and how they map onto
model::VehicleParameters. */

#include <array>
#include <string>

#include "clutterfly/model/vehicle.h"

namespace clutterfly::sysid {

/** One identified parameter (Landry et al. section III, eq. (1)-(5), plus the motor lag). */
enum class Parameter : int {
  kThrustCoefficient = 0,  ///< rotor.kf, N per u^2 (eq. (1))
  kMomentCoefficient,      ///< rotor.km, N m per u^2 (eq. (2))
  kInertiaXx,              ///< inertia(0, 0), kg m^2
  kInertiaYy,              ///< inertia(1, 1), kg m^2
  kInertiaZz,              ///< inertia(2, 2), kg m^2
  kMotorTimeConstant,      ///< rotor.time_constant, seconds
  kMass,                   ///< mass, kg
};
inline constexpr int kNumParameters = 7;

/** Every parameter, in enum order. */
inline constexpr std::array<Parameter, kNumParameters> kAllParameters = {
    Parameter::kThrustCoefficient, Parameter::kMomentCoefficient, Parameter::kInertiaXx,
    Parameter::kInertiaYy,         Parameter::kInertiaZz,         Parameter::kMotorTimeConstant,
    Parameter::kMass};

/** Short name used in messages, reports and command-line flags: "kf", "km", "ixx", "iyy",
"izz", "motor_time_constant", "mass". */
const char* ParameterName(Parameter parameter);

/** Unit of the parameter's value ("N/u^2", "N m/u^2", "kg m^2", "s", "kg"). */
const char* ParameterUnit(Parameter parameter);

/** The parameter named `name` (as ParameterName()).
@throws std::invalid_argument naming `name` and listing the valid names. */
Parameter ParseParameterName(const std::string& name);

/** The parameter's value in `params`. */
double GetParameter(const model::VehicleParameters& params, Parameter parameter);

/** Sets the parameter's value in `params` (no validation). */
void SetParameter(model::VehicleParameters& params, Parameter parameter, double value);

}  // namespace clutterfly::sysid
