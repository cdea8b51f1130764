#pragma once
/** @file
The trajectory JSON file: what `clutterfly plan` writes and `simulate`, `maxspeed`, `export` and
`report` read. It holds the trajectory in Bernstein form (the exact representation) and, for
other tools, the same pieces as monomial coefficients in seconds; the region assigned to each
piece, the certificate, planner statistics, the environment it was planned in (so a reader can
rebuild it) and optionally the regions themselves. Schema and example: docs/trajectory_json.md. */

#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "clutterfly/environment/load_options.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::io {

/** The `format` value of a trajectory file. */
inline constexpr const char* kTrajectoryFormat = "clutterfly.trajectory";
/** The schema version this code writes; readers accept this version and older. */
inline constexpr int kTrajectoryFormatVersion = 2;

/** Enough to rebuild the environment a trajectory was planned in: load `source` again and apply
the mission fields below as overrides. */
struct EnvironmentReference {
  /** What the user gave: a built-in course name or a YAML/URDF path. */
  std::string source;
  /** The environment's own name (for reports). */
  std::string name;
  /** Metres. */
  double vehicle_radius{0.0};
  /** Metres. */
  Eigen::Vector3d start{0, 0, 0};
  Eigen::Vector3d goal{0, 0, 0};
  std::vector<Eigen::Vector3d> waypoints;
  Eigen::AlignedBox3d bounds{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 0)};
  /** How the source was read ("load_options" in the file, written when not the defaults). */
  environment::LoadOptions load_options;
};

/** The certificate's outcome as recorded in the file. */
struct CertificateRecord {
  /** "certified", "failed" or "not_checked". */
  std::string status{"not_checked"};
  /** Smallest proven margin between a piece and a face of its region over all pieces and faces
  (metres; negative when a face is crossed); NaN if unknown. */
  double min_margin{std::numeric_limits<double>::quiet_NaN()};
  int pieces_checked{0};
  int faces_checked{0};
  /** Human-readable detail, e.g. which piece and face failed. */
  std::string message;

  bool certified() const { return status == "certified"; }
};

/** The dynamic limits a trajectory was timed under and its proven extremes (schema version 2;
absent in version 1 files). Limits are SI (m/s, m/s^2, rad); an infinite limit was not imposed
(null in the file). The proven values are rigorous bounds over all t of the trajectory as
written (planning::ProveDynamicLimits). */
struct LimitsRecord {
  double max_speed{std::numeric_limits<double>::infinity()};
  double max_acceleration{std::numeric_limits<double>::infinity()};
  double min_thrust{0.0};
  double max_thrust{std::numeric_limits<double>::infinity()};
  double max_tilt{std::numeric_limits<double>::infinity()};
  /** m/s^3 and rad/s (written since the jerk and body-rate limits; absent: none). */
  double max_jerk{std::numeric_limits<double>::infinity()};
  double max_body_rate{std::numeric_limits<double>::infinity()};
  /** The limit that set the timing ("max_speed", ...), or "" (e.g. a timing the user gave). */
  std::string binding;
  double proven_max_speed{0.0};
  double proven_max_acceleration{0.0};
  double proven_min_thrust{0.0};
  double proven_max_thrust{0.0};
  double proven_max_tilt{0.0};
  /** Proven maxima of the jerk and the body rate; +infinity when unknown (files written before
  them, null in the file). */
  double proven_max_jerk{std::numeric_limits<double>::infinity()};
  double proven_max_body_rate{std::numeric_limits<double>::infinity()};
};

/** One free-space region, as drawn by the report: {x : A x <= b} (metres, rows unit) and its
inscribed ellipsoid {C u + d : |u| <= 1} (C all zero if unknown). */
struct RegionRecord {
  Eigen::MatrixX3d A;
  Eigen::VectorXd b;
  Eigen::Matrix3d C{Eigen::Matrix3d::Zero()};
  Eigen::Vector3d d{0, 0, 0};
  Eigen::Vector3d seed{0, 0, 0};
  std::string seed_kind;
};

/** Everything a trajectory file holds. */
struct TrajectoryRecord {
  trajectory::PiecewisePolynomial trajectory;
  /** Index of the region each piece lies in (into `regions`, or into the planner's region set),
  one per piece; empty if unknown. */
  std::vector<int> piece_regions;
  std::optional<EnvironmentReference> environment;
  std::optional<CertificateRecord> certificate;
  /** Limits and proven extremes (version 2 files written by `plan`). */
  std::optional<LimitsRecord> limits;
  /** Planner statistics: a JSON object of scalars, strings and small arrays (status, times in
  seconds, nodes explored, gap, cost, ...), kept in insertion order. */
  nlohmann::ordered_json planner = nlohmann::ordered_json::object();
  /** The regions the trajectory was planned in (optional; may be empty). */
  std::vector<RegionRecord> regions;
  /** Program and version that wrote the file (set by the writer when empty). */
  std::string generator;
};

/** The record as JSON text (2-space indented, numbers in shortest round-trip form).
@throws std::invalid_argument if the trajectory is empty, piece_regions has a size other than 0
or num_pieces(), `planner` is not an object, or a region's A and b sizes disagree. */
std::string FormatTrajectoryJson(const TrajectoryRecord& record);

/** FormatTrajectoryJson() written atomically.
@throws as FormatTrajectoryJson() (nothing is written); FileError. */
void WriteTrajectoryJson(const std::string& path, const TrajectoryRecord& record);

/** Parses a trajectory file. Each piece needs `duration_s` and `control_points` (with the
top-level `basis` "bernstein") or `monomial_coefficients` (rows = ascending powers of local time
in seconds); when both are present they must agree. `source` names the file in messages.
@throws std::invalid_argument naming `source` and the JSON path of the offending field with what
was expected ("traj.json: trajectory.pieces[2].duration_s: expected a positive number, got -1"),
or the line and column of a syntax error, of a number too large for a double ("1e3080") or of
arrays and objects nested deeper than 64 levels; for an integer field outside the range of int;
for a piece that would not write back (its monomial coefficients in seconds overflow, e.g. a
duration of 1e-310 s); also for a `format` other than "clutterfly.trajectory" or a newer
`version`. */
TrajectoryRecord ParseTrajectoryJson(std::string_view text, std::string_view source);

/** Reads and parses `path`. @throws FileError; as ParseTrajectoryJson(). */
TrajectoryRecord ReadTrajectoryJson(const std::string& path);

}  // namespace clutterfly::io
