#pragma once
/** @file
The reference vehicle for tests: data/vehicles/crazyflie.yaml. Header-only; a test that includes
it links clutterfly::model (for LoadVehicle()). */

#include <string>

#include "clutterfly/model/vehicle.h"
#include "clutterfly/model/vehicle_yaml.h"

#ifndef CLUTTERFLY_DATA_DIR
#error "CLUTTERFLY_DATA_DIR must name the data folder (clutterfly_add_test() defines it)"
#endif

namespace clutterfly::testing {

/** Path of the reference Crazyflie 2.1 vehicle file, data/vehicles/crazyflie.yaml. */
inline const std::string kCrazyflieYaml = std::string(CLUTTERFLY_DATA_DIR) + "/vehicles/crazyflie.yaml";

/** The parameters read from kCrazyflieYaml by model::LoadVehicle() (throws as that does). */
inline model::VehicleParameters LoadCrazyflie() { return model::LoadVehicle(kCrazyflieYaml); }

}  // namespace clutterfly::testing
