#pragma once
/** @file
What RunSysid() writes: the fitted vehicle file, a machine-readable fit report, and the
measured-against-predicted samples for the report's plots. Formats: docs/sysid.md. */

#include <string>

#include "clutterfly/sysid/sysid.h"

namespace clutterfly::sysid {

/** The fitted vehicle as a vehicle file (model::ParseVehicle() reads it), preceded by comment
lines giving each fitted value with its standard error, the residuals and the status. */
std::string FittedVehicleYaml(const SysidResult& result);

/** The fit report as YAML: status, message, per-parameter start / value / standard error /
relative change, gyro bias per log, residuals per channel, correlation matrix, issues. */
std::string SysidReportYaml(const SysidResult& result);

/** Measured against predicted samples as CSV: log, segment, t, then measured and predicted
position (m), roll-pitch-yaw (rad) and gyro (rad/s); empty fields where a sample has no such
measurement. */
std::string PredictionsCsv(const SysidResult& result);

}  // namespace clutterfly::sysid
