#pragma once
/** @file
Fills ReportData from the pipeline's results: the environment, the trajectory file record
(trajectory, regions, certificate, planner statistics) and simulated flights. */

#include <limits>
#include <string>
#include <vector>

#include "clutterfly/environment/environment.h"
#include "clutterfly/io/trajectory_json.h"
#include "clutterfly/model/vehicle.h"
#include "clutterfly/report/report.h"
#include "clutterfly/simulation/simulator.h"

namespace clutterfly::report {

/** From this many obstacles on, BuildReport() puts the axis-aligned boxes among them into
ReportScene::obstacle_boxes (one instanced mesh in the page, 6 numbers each in the file) instead
of a triangle mesh each; smaller scenes keep a named mesh per obstacle. */
inline constexpr std::size_t kInstancedBoxesFrom = 1000;

/** What a report is made from. Pointers are not owned and must outlive BuildReport(). */
struct ReportInputs {
  std::string title;
  std::string subtitle;
  /** Required: obstacles (drawn true and inflated by its vehicle radius), bounds, mission. */
  const environment::Environment* environment{nullptr};
  /** Required: the planned trajectory with its regions, certificate and statistics. */
  const io::TrajectoryRecord* plan{nullptr};
  /** Flights of `flown_trajectory` (possibly retimed from the plan); the first is the one whose
  rotor commands are plotted. */
  std::vector<const simulation::SimulationResult*> flights;
  /** The trajectory the flights followed (empty: the plan's). */
  trajectory::PiecewisePolynomial flown_trajectory;
  /** Vehicle of the flights (rotor limits). */
  model::VehicleParameters vehicle;
  /** Tracking-error bound the flights are judged against (metres; NaN: none). */
  double error_bound{std::numeric_limits<double>::quiet_NaN()};
  /** Samples per second of the drawn plan and of the drawn flights; > 0. */
  double plan_rate_hz{100.0};
  double flight_rate_hz{100.0};
  /** Appended to the statistics table. */
  std::vector<StatisticRow> extra_statistics;
  std::vector<std::string> notes;
};

/** Builds the page's data: scene meshes (obstacles, inflated obstacles, regions from their
half-spaces), the sampled plan and flights (tracking error against the flown trajectory at the
same time), rotor commands with the vehicle's limits and the planned feed-forward, headline
numbers and the statistics table (planner statistics as recorded, with units from their key
suffixes: _s seconds, _m metres).
@throws std::invalid_argument if environment or plan is null, a rate is not positive, or a
region cannot be meshed (unbounded or empty). */
ReportData BuildReport(const ReportInputs& inputs);

}  // namespace clutterfly::report
