#pragma once
/** @file
The one check behind every option and parameter validation of the simulation and station
modules: a caller's mistake throws a message that names the field, its value and what was
expected. */

#include <string_view>

namespace clutterfly::model {

/** Does nothing if `ok`; otherwise throws std::invalid_argument with the message
"<field> = <value>: expected <expected>", `value` written as an std::ostream writes a double by
default (6 significant digits). `field` carries the owner, e.g. "SimulationOptions::hold_time". */
void Require(bool ok, std::string_view field, double value, std::string_view expected);

}  // namespace clutterfly::model
