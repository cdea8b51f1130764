#pragma once
/** @file
Vehicle description files (YAML); the format is documented in docs/vehicle_format.md and
data/vehicles/crazyflie.yaml is the reference example. */

#include <string>

#include "clutterfly/model/vehicle.h"

namespace clutterfly::model {

/** Reads a vehicle file.
@throws std::invalid_argument if the file cannot be read, is not valid YAML, lacks a required key,
has an unknown key, a value that is not a number, a value out of range, or a name that is not
well-formed UTF-8 (YAML text cannot hold other bytes, so it would not write back); messages name
the file, the line (1-based) and the key. */
VehicleParameters LoadVehicle(const std::string& path);

/** As LoadVehicle(), from YAML text; `source` names it in messages. */
VehicleParameters ParseVehicle(const std::string& yaml_text, const std::string& source = "<string>");

/** YAML text that ParseVehicle() reads back to the same parameters (full precision; the name
double-quoted with escapes for quotes, backslashes, control and other invisible characters).
@throws std::invalid_argument if the name is not well-formed UTF-8. */
std::string VehicleToYaml(const VehicleParameters& params);

}  // namespace clutterfly::model
