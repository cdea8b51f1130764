#pragma once
/** @file
The planning pipeline as the CLI drives it: environment -> regions -> plan -> certificate, with
progress, and the outcome as a trajectory-file record plus a status that maps to an exit code. */

#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli.h"
#include "clutterfly/environment/environment.h"
#include "clutterfly/io/trajectory_json.h"
#include "clutterfly/planning/pipeline.h"
#include "clutterfly/planning/planner.h"
#include "clutterfly/regions/region_set.h"

namespace clutterfly::cli {

/** Planner flags shared by plan, demo and bench: the library's plain settings, with its
defaults (the flag of member `time_limit` is --time-limit), and the vehicle file whose rotors
set the thrust range. */
struct PlanFlags : planning::PlanSettings {
  std::string vehicle_file;
};

/** Adds --duration/--speed, --max-speed, --max-acceleration, --max-tilt, --thrust-margin,
--vehicle, --pieces, --mode, --branching, --time-limit, --gap, --max-regions, --coverage,
--regions, --threads, --require-margin, --tracking-margin, --inflation, --inflation-tolerance. */
void AddPlanFlags(CLI::App* command, PlanFlags* flags);

/** Adds --inflation (bevel|faces) and --inflation-tolerance (planning::PlanSettings's inflation
and inflation_tolerance), for every command that inflates obstacles. */
void AddInflationFlags(CLI::App* command, std::string* method, double* tolerance);

/** What planning produced. */
struct PlanOutcome {
  /** The planner's status (certified exactly when optimal or feasible). */
  planning::PlanStatus status{planning::PlanStatus::kInfeasible};
  bool certified() const {
    return status == planning::PlanStatus::kOptimal || status == planning::PlanStatus::kFeasible;
  }
  /** Why it is not certified (one line; empty when certified). */
  std::string message;
  /** Trajectory (retimed as the flags ask), regions, certificate, planner statistics, and the
  environment reference; the trajectory is empty when there is none. */
  io::TrajectoryRecord record;
  regions::RegionSet regions;
  /** The planner's statistics, typed. */
  planning::PlanStatistics stats;
  /** Wall-clock seconds per stage and in total. */
  double regions_seconds{0.0};
  double plan_seconds{0.0};
  double certificate_seconds{0.0};
  double total_seconds{0.0};
};

/** Runs the pipeline on a validated environment. `source` is what the user named (course or
file), recorded in the trajectory file. @throws std::invalid_argument on bad flags;
std::runtime_error when the solvers fail without a solution (an internal error). */
PlanOutcome RunPlan(const environment::Environment& env, const std::string& source,
                    const PlanFlags& flags, Progress& progress);

/** The exit code of a plan status (docs/cli.md): 0 optimal or feasible, 3 infeasible, 4 time
limit, 5 certificate failed, 1 numerical error (a solver failure is a bug to report). */
int ExitCodeOf(planning::PlanStatus status);

}  // namespace clutterfly::cli
