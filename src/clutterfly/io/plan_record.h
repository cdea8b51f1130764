#pragma once
/** @file
The trajectory-file record of a planning run (docs/trajectory_json.md): the environment it was
planned in, the regions, the certificate and the planner's statistics, each statistic labelled
with the program it belongs to (assignment, polish) so that costs and bounds of different
programs are never read against each other. The one place where planner statistics become
JSON. */

#include <string>

#include "clutterfly/environment/environment.h"
#include "clutterfly/environment/inflation.h"
#include "clutterfly/environment/mission.h"
#include "clutterfly/io/firmware_parts.h"
#include "clutterfly/io/trajectory_json.h"
#include "clutterfly/planning/pipeline.h"
#include "clutterfly/simulation/limits_search.h"

namespace clutterfly::io {

/** What the record needs beyond the pipeline's result. */
struct PlanRecordContext {
  /** What the user named: a course or a file (EnvironmentReference::source). */
  std::string source;
  /** The formulation and margins the planner ran with. */
  planning::Formulation formulation{planning::Formulation::kTight};
  double tracking_margin{0.0};
  double certificate_margin{0.0};
  /** The obstacle inflation the plan was made and certified with. */
  environment::InflationOptions inflation{};
  /** Regions file the plan reused, if any. */
  std::string regions_file;
};

/** The context of a plan made with `settings` (formulation from settings.mode, the tracking and
required margins, the regions file); `source` is what the user named.
@throws planning::PlanSettingsError as planning::PipelineOptionsOf(). */
[[nodiscard]] PlanRecordContext PlanRecordContextOf(std::string source,
                                                    const planning::PlanSettings& settings);

/** The planner-statistics object of a trajectory file: "status", "formulation", "regions",
"pieces", "trajectory_cost"; "assignment_binaries", "assignment_nodes", "assignment_cost",
"assignment_lower_bound", "assignment_root_bound", "assignment_gap"; "polished", "polish_cost",
"polish" (why not polished, when not); "tracking_margin_m", "required_margin_m"; "inflation"
("bevel" or "faces") and, for bevel, "inflation_tolerance"; and the wall
times "time_regions_s", "time_assignment_s", "time_polish_s", "time_certificate_s",
"time_total_s". */
[[nodiscard]] nlohmann::ordered_json PlannerStatisticsJson(const planning::PipelineResult& result,
                                                           const PlanRecordContext& context);

/** The record of `result`: environment reference, regions, certificate record, statistics, and
(only when the plan is certified) the pieces and piece regions, with the planner's unit-time
trajectory as it is (the caller retimes it). */
[[nodiscard]] TrajectoryRecord PlanRecordOf(const planning::PipelineResult& result,
                                            const environment::Environment& environment,
                                            const PlanRecordContext& context);

/** The inflation a trajectory file's planner object records ("inflation", "inflation_tolerance"):
files written before the field were planned with face shifting, so a missing "inflation" reads
as faces. @throws std::invalid_argument naming the key if it is present but not one of the
names or not a tolerance in range. */
[[nodiscard]] environment::InflationOptions InflationOfPlanner(const nlohmann::ordered_json& planner);

/** The record of a timing's limits and their proof (`binding`: the limit that set it, or ""). */
[[nodiscard]] LimitsRecord LimitsRecordOf(const planning::DynamicLimitsReport& proof,
                                          const std::string& binding);

/** What proves a re-timing or a split of the plan in `record` safe (RestSplitChecks): its regions
and piece regions, the obstacles of `environment` inflated by its radius plus the tracking margin
the file records (with the inflation it records), the margin its certificate required, and the
recorded limits (none if the file records none). The one reading of a plan's checks, for the
CLI's splits and maxspeed and for Python.
@throws std::invalid_argument if the record has no regions or not one piece region per piece;
as InflationOfPlanner(). */
[[nodiscard]] RestSplitChecks RestSplitChecksOf(const TrajectoryRecord& record,
                                                const environment::Environment& environment);

/** The mission a trajectory file records (start, goal, via points, bounds, vehicle radius) as
overrides for loading its environment again (environment::LoadValidEnvironment()); none when
the file records no environment. Seeds are not recorded. */
[[nodiscard]] environment::EnvironmentOverrides RecordedMission(const TrajectoryRecord& record);

/** RestSplitChecksOf() with the via points the file records: what simulation::SearchLimits()
certifies every re-timing with (`clutterfly maxspeed`, clutterfly.max_speed in Python).
@throws as RestSplitChecksOf(). */
[[nodiscard]] simulation::PlanChecks PlanChecksOf(const TrajectoryRecord& record,
                                                  const environment::Environment& environment);

}  // namespace clutterfly::io
