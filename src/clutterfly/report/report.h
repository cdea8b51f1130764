#pragma once
/** @file
The offline HTML report: one self-contained file (three.js scene, plotly.js plots, tables; the
libraries inlined from report_assets/node_modules) that opens from disk without a network.
This header holds the plain data the page shows and the renderer; report_builder.h fills the
data from the pipeline's results. The page and its embedded JSON: docs/report.md. */

#include <optional>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/report/polytope_mesh.h"

namespace clutterfly::report {

/** One drawn convex body. */
struct ReportBody {
  std::string name;
  TriangleMesh mesh;
};

/** A free-space region: its mesh and where IRIS was seeded. */
struct ReportRegion {
  std::string name;
  TriangleMesh mesh;
  Eigen::Vector3d seed{0, 0, 0};
  std::string seed_kind;
  /** True if a piece of the planned trajectory lies in it (drawn by default). */
  bool used{false};
};

/** The 3-D scene (metres, world frame, z up). */
struct ReportScene {
  Eigen::AlignedBox3d bounds{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1)};
  double vehicle_radius{0.0};
  std::vector<ReportBody> obstacles;
  /** The same obstacles inflated by the vehicle radius (what the planner avoids). */
  std::vector<ReportBody> inflated_obstacles;
  /** Axis-aligned box obstacles of large scenes (maps: 10^3 to 10^6 boxes), drawn as one
  instanced mesh instead of one mesh each; not in `obstacles`. Inflated, each is the box grown
  by vehicle_radius on every side (face shifting of a box, as the planner inflates it). */
  std::vector<Eigen::AlignedBox3d> obstacle_boxes;
  std::vector<ReportRegion> regions;
  Eigen::Vector3d start{0, 0, 0};
  Eigen::Vector3d goal{0, 0, 0};
  std::vector<Eigen::Vector3d> waypoints;
};

/** A sampled path: times (s), positions (m, one column per sample), speed (m/s) and, for a flown
path, the distance to the plan at the same time (m; empty for the plan itself). */
struct ReportTrack {
  std::string name;
  std::vector<double> t;
  Eigen::Matrix3Xd position;
  std::vector<double> speed;
  std::vector<double> tracking_error;
};

/** Rotor commands against their limits over time. */
struct ReportRotors {
  std::vector<double> t;
  /** One row per rotor (4), one column per sample, in `unit`. */
  Eigen::Matrix4Xd values;
  double min{0.0};
  double max{0.0};
  /** Unit of `values`, `min`, `max` (e.g. "rad^2/s^2", squared rotor speed). */
  std::string unit;
  /** Optional planned (feed-forward) commands, same shape; empty if none. */
  Eigen::Matrix4Xd planned;
};

/** The planned trajectory's speed, acceleration, mass-normalized collective thrust |a + g e_z|
and tilt over time against the dynamic limits it was timed under, with their proven extremes
(trajectory JSON version 2 `limits`, issue 14). Infinite limits are not drawn. The jerk |j| and
the body rate |omega_B| (the flatness map's, flatness::FlatStateAt()) are sampled, and drawn,
only when their limit is set (finite); their series are empty otherwise. */
struct ReportLimits {
  std::vector<double> t;
  /** m/s, m/s^2, m/s^2, degrees; one per time. */
  std::vector<double> speed;
  std::vector<double> acceleration;
  std::vector<double> thrust;
  std::vector<double> tilt_deg;
  /** m/s^3 and rad/s; one per time, or empty when the limit is not set. */
  std::vector<double> jerk;
  std::vector<double> body_rate;
  double max_speed{0.0};
  double max_acceleration{0.0};
  double min_thrust{0.0};
  double max_thrust{0.0};
  double max_tilt_deg{0.0};
  double proven_max_speed{0.0};
  double proven_max_acceleration{0.0};
  double proven_min_thrust{0.0};
  double proven_max_thrust{0.0};
  double proven_max_tilt_deg{0.0};
  /** Jerk (m/s^3) and body-rate (rad/s) limits and their proven maxima; infinity: none (not
  drawn) or unknown (no proven mark). */
  double max_jerk{std::numeric_limits<double>::infinity()};
  double max_body_rate{std::numeric_limits<double>::infinity()};
  double proven_max_jerk{std::numeric_limits<double>::infinity()};
  double proven_max_body_rate{std::numeric_limits<double>::infinity()};
  /** The limit that set the timing ("max_speed", ...; "" for a timing the user gave). */
  std::string binding;
};

/** A headline number shown as a card at the top. `tone` is "good", "bad" or "neutral". */
struct KeyNumber {
  std::string label;
  std::string value;
  std::string detail;
  std::string tone{"neutral"};
};

/** One row of the statistics table, grouped by `section`. */
struct StatisticRow {
  std::string section;
  std::string name;
  std::string value;
};

/** Everything the page shows. */
struct ReportData {
  /** Page title, e.g. "Strings course: planned, certified, flown". */
  std::string title;
  /** Course or environment name. */
  std::string course;
  /** One line under the title (what was done, when). */
  std::string subtitle;
  /** Badge next to the title, e.g. "CERTIFIED"; empty for none. */
  std::string badge;
  /** "good" or "bad" (badge colour). */
  std::string badge_tone{"good"};
  std::vector<KeyNumber> key_numbers;
  ReportScene scene;
  std::optional<ReportTrack> planned;
  /** Simulated flights; the first is drawn most prominently. */
  std::vector<ReportTrack> flown;
  std::optional<ReportRotors> rotors;
  std::vector<StatisticRow> statistics;
  /** Free-form remarks shown under the statistics (e.g. a failed check explained). */
  std::vector<std::string> notes;
  /** "clutterfly 0.1.0". */
  std::string generator{"clutterfly 0.1.0"};
  /** The plan against its dynamic limits (none for a file without them). */
  std::optional<ReportLimits> limits;
};

/** Where the npm packages are: $CLUTTERFLY_ASSETS_DIR if set, else report_assets/node_modules in
the source tree this program was built from.
@throws std::runtime_error if the folder lacks three or plotly.js-dist-min, with the message
"... run scripts/setup.sh ...". */
std::string FindReportAssets();

/** The page as one HTML string, with three.js (module build), its OrbitControls and
plotly.js read from `assets_dir` and inlined, and `data` embedded as a JSON blob
(`<script type="application/json" id="clutterfly-data">`).
@throws std::runtime_error if an asset file cannot be read (naming it and suggesting
scripts/setup.sh). */
std::string RenderReportHtml(const ReportData& data, const std::string& assets_dir);

/** The embedded JSON alone (what the page's scripts read), for tests and tools. */
std::string ReportDataJson(const ReportData& data);

/** RenderReportHtml() written atomically to `path` (a failure leaves no file).
@throws as RenderReportHtml(); io::FileError if the file cannot be written. */
void WriteReport(const std::string& path, const ReportData& data, const std::string& assets_dir);

}  // namespace clutterfly::report
