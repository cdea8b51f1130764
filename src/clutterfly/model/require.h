#pragma once
/** @file
The one check behind every option and parameter validation of the simulation and station
modules: a caller's mistake throws a message that names the field, its value and what was
expected. */

#include <string>
#include <string_view>

namespace clutterfly::model {

/** Does nothing if `ok`; otherwise throws std::invalid_argument with the message
"<field> = <value>: expected <expected>", `value` written as an std::ostream writes a double by
default (6 significant digits). `field` carries the owner, e.g. "SimulationOptions::hold_time". */
void Require(bool ok, std::string_view field, double value, std::string_view expected);

/** Require() for the fields of one struct: `FieldCheck require("SimulationOptions::");` then
`require(ok, "hold_time", value, ">= 0")` names the field "SimulationOptions::hold_time". */
class FieldCheck {
 public:
  explicit FieldCheck(std::string_view owner) : owner_(owner) {}
  /** Require(ok, owner + field, value, expected). */
  void operator()(bool ok, std::string_view field, double value, std::string_view expected) const;

 private:
  std::string owner_;
};

}  // namespace clutterfly::model
