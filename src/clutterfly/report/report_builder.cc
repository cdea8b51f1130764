#include "clutterfly/report/report_builder.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

#include "clutterfly/environment/axis_aligned_box.h"
#include "clutterfly/environment/inflation.h"
#include "clutterfly/io/plan_record.h"
#include "clutterfly/flatness/flat_outputs.h"
#include "clutterfly/flatness/flatness.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/geometry/vpolytope.h"

namespace clutterfly::report {
namespace {

using Json = nlohmann::ordered_json;

std::string Seconds(double s) {
  if (!std::isfinite(s)) return "n/a";
  if (s == 0.0) return "0 s";
  if (std::abs(s) < 1e-3) return fmt::format("{:.0f} us", s * 1e6);
  if (std::abs(s) < 1.0) return fmt::format("{:.3g} ms", s * 1e3);
  return fmt::format("{:.3g} s", s);
}

std::string Metres(double m) {
  if (!std::isfinite(m)) return m > 0 ? "none" : "n/a";
  if (m == 0.0) return "0 m";
  if (std::abs(m) < 1e-4) return fmt::format("{:.3g} um", m * 1e6);
  if (std::abs(m) < 0.01) return fmt::format("{:.2f} mm", m * 1e3);
  if (std::abs(m) < 1.0) return fmt::format("{:.2f} cm", m * 1e2);
  return fmt::format("{:.3f} m", m);
}

std::string Vector(const Eigen::Vector3d& v) {
  return fmt::format("({:.3g}, {:.3g}, {:.3g})", v.x(), v.y(), v.z());
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// A planner statistic as text, with its unit from the key suffix.
std::string StatisticText(const std::string& key, const Json& value) {
  if (value.is_number()) {
    const double v = value.get<double>();
    if (EndsWith(key, "_s")) return Seconds(v);
    if (EndsWith(key, "_m")) return Metres(v);
    if (value.is_number_integer()) return fmt::format("{}", value.get<long long>());
    return fmt::format("{:.4g}", v);
  }
  if (value.is_string()) return value.get<std::string>();
  if (value.is_boolean()) return value.get<bool>() ? "yes" : "no";
  return value.dump();
}

std::string Label(std::string key) {
  for (const char* suffix : {"_s", "_m"}) {
    if (EndsWith(key, suffix)) key.resize(key.size() - 2);
  }
  std::replace(key.begin(), key.end(), '_', ' ');
  return key;
}

ReportBody BodyOf(const environment::Obstacle& o) {
  return {o.name, MeshFromPolytope(o.hull.vertices(), o.halfspaces.A(), o.halfspaces.b(), 1e-7)};
}

ReportTrack SampleTrack(const trajectory::PiecewisePolynomial& traj, double rate_hz) {
  ReportTrack t;
  t.name = "planned";
  const double T = traj.total_duration();
  const int n = std::max(2, static_cast<int>(std::ceil(T * rate_hz)) + 1);
  t.position.resize(3, n);
  for (int i = 0; i < n; ++i) {
    const double time = T * i / (n - 1);
    t.t.push_back(time);
    t.position.col(i) = traj.Position(time);
    t.speed.push_back(traj.Position(time, 1).norm());
  }
  return t;
}

/** The plan's speed, acceleration, thrust and tilt, sampled, beside its limits and proven
extremes (gravity 9.81 m/s^2, as planning::DynamicLimits' default); the jerk and the body rate
too where their limit is set (ReportLimits). */
ReportLimits LimitsOf(const trajectory::PiecewisePolynomial& traj, const io::LimitsRecord& l, double rate_hz,
                      const model::VehicleParameters& vehicle) {
  constexpr double kGravity = 9.81;
  constexpr double kDeg = 180.0 / M_PI;
  ReportLimits r;
  const bool jerk = std::isfinite(l.max_jerk);
  const bool body_rate = std::isfinite(l.max_body_rate);
  std::optional<flatness::FlatOutputSampler> sampler;
  if (body_rate) sampler.emplace(traj);
  const double T = traj.total_duration();
  const int n = std::max(2, static_cast<int>(std::ceil(T * rate_hz)) + 1);
  for (int i = 0; i < n; ++i) {
    const double time = T * i / (n - 1);
    const Eigen::Vector3d a = traj.Position(time, 2);
    const Eigen::Vector3d f = a + Eigen::Vector3d(0, 0, kGravity);
    r.t.push_back(time);
    r.speed.push_back(traj.Position(time, 1).norm());
    r.acceleration.push_back(a.norm());
    r.thrust.push_back(f.norm());
    r.tilt_deg.push_back(std::atan2(f.head<2>().norm(), f.z()) * kDeg);
    const Eigen::Vector3d j = traj.Position(time, 3);
    if (jerk) r.jerk.push_back(j.norm());
    if (body_rate) {
      // The body rate the attitude loop is commanded: the flatness map's omega_B. Where the map
      // is singular (an Euler-angle singularity), the roll and pitch rates alone,
      // |j - (j.z_b) z_b| / |f| (planning/dynamic_limits.h).
      try {
        r.body_rate.push_back(flatness::FlatStateAt(*sampler, time, vehicle).w_B.norm());
      } catch (const std::domain_error&) {
        const Eigen::Vector3d z_b = f.normalized();
        r.body_rate.push_back((j - j.dot(z_b) * z_b).norm() / f.norm());
      }
    }
  }
  r.max_speed = l.max_speed;
  r.max_acceleration = l.max_acceleration;
  r.min_thrust = l.min_thrust;
  r.max_thrust = l.max_thrust;
  r.max_tilt_deg = l.max_tilt * kDeg;
  r.proven_max_speed = l.proven_max_speed;
  r.proven_max_acceleration = l.proven_max_acceleration;
  r.proven_min_thrust = l.proven_min_thrust;
  r.proven_max_thrust = l.proven_max_thrust;
  r.proven_max_tilt_deg = l.proven_max_tilt * kDeg;
  r.max_jerk = l.max_jerk;
  r.max_body_rate = l.max_body_rate;
  r.proven_max_jerk = l.proven_max_jerk;
  r.proven_max_body_rate = l.proven_max_body_rate;
  r.binding = l.binding;
  return r;
}

}  // namespace

ReportData BuildReport(const ReportInputs& in) {
  if (in.environment == nullptr || in.plan == nullptr) {
    throw std::invalid_argument("BuildReport: environment and plan are required");
  }
  if (!(in.plan_rate_hz > 0.0) || !(in.flight_rate_hz > 0.0)) {
    throw std::invalid_argument("BuildReport: plan_rate_hz and flight_rate_hz must be positive");
  }
  const environment::Environment& env = *in.environment;
  const io::TrajectoryRecord& plan = *in.plan;
  const trajectory::PiecewisePolynomial& planned = plan.trajectory;
  const trajectory::PiecewisePolynomial& flown_traj =
      in.flown_trajectory.empty() ? planned : in.flown_trajectory;

  ReportData d;
  d.title = in.title;
  d.subtitle = in.subtitle;
  d.course = env.name;
  d.notes = in.notes;

  // Scene.
  ReportScene& s = d.scene;
  s.bounds = env.bounds;
  s.vehicle_radius = env.vehicle_radius;
  s.start = env.start;
  s.goal = env.goal;
  s.waypoints = env.waypoints;
  // Large scenes (occupancy maps): their axis-aligned boxes are drawn instanced.
  std::vector<environment::Obstacle> meshed;
  const bool instance_boxes = env.obstacles.size() >= kInstancedBoxesFrom;
  for (const auto& o : env.obstacles) {
    const std::optional<Eigen::AlignedBox3d> box =
        instance_boxes ? environment::AxisAlignedBoxOf(o) : std::nullopt;
    if (box) {
      s.obstacle_boxes.push_back(*box);
    } else {
      s.obstacles.push_back(BodyOf(o));
      if (instance_boxes) meshed.push_back(o);
    }
  }
  // Drawn with the inflation the plan recorded (face shifting for files older than the key).
  for (const auto& o : environment::InflateObstacles(instance_boxes ? meshed : env.obstacles,
                                                     env.vehicle_radius,
                                                     io::InflationOfPlanner(plan.planner))) {
    s.inflated_obstacles.push_back(BodyOf(o));
  }
  for (size_t i = 0; i < plan.regions.size(); ++i) {
    const io::RegionRecord& r = plan.regions[i];
    const geometry::HPolytope h(r.A, r.b);
    geometry::VPolytope v;
    try {
      v = h.ToVPolytope();
    } catch (const std::exception& e) {
      throw std::invalid_argument("BuildReport: region " + std::to_string(i) +
                                  " cannot be drawn: " + e.what());
    }
    const bool used = std::find(plan.piece_regions.begin(), plan.piece_regions.end(),
                                static_cast<int>(i)) != plan.piece_regions.end();
    s.regions.push_back({"region " + std::to_string(i), MeshFromPolytope(v.vertices(), h.A(), h.b(), 1e-7),
                         r.seed, r.seed_kind, used});
  }

  // Tracks.
  d.planned = SampleTrack(planned, in.plan_rate_hz);
  for (size_t k = 0; k < in.flights.size(); ++k) {
    const simulation::FlightLog& log = in.flights[k]->log;
    if (log.samples.empty()) continue;
    ReportTrack t;
    t.name = in.flights.size() == 1 ? "flown" : "run " + std::to_string(k + 1);
    const double step = 1.0 / in.flight_rate_hz;
    double next = -1.0;
    std::vector<int> keep;
    for (size_t i = 0; i < log.samples.size(); ++i) {
      if (log.samples[i].time >= next || i + 1 == log.samples.size()) {
        keep.push_back(static_cast<int>(i));
        next = log.samples[i].time + step - 1e-9;
      }
    }
    t.position.resize(3, static_cast<Eigen::Index>(keep.size()));
    for (size_t j = 0; j < keep.size(); ++j) {
      const simulation::FlightSample& f = log.samples[keep[j]];
      t.t.push_back(f.time);
      t.position.col(static_cast<Eigen::Index>(j)) = f.truth.position;
      t.speed.push_back(f.truth.velocity.norm());
      t.tracking_error.push_back((f.truth.position - flown_traj.Position(f.time)).norm());
    }
    d.flown.push_back(std::move(t));
  }

  // Rotor commands of the first flight against the limits and the flatness feed-forward.
  if (!in.flights.empty() && !in.flights[0]->log.samples.empty()) {
    const simulation::FlightLog& log = in.flights[0]->log;
    const flatness::FlatOutputSampler sampler(flown_traj);
    ReportRotors r;
    r.unit = "squared rotor speed [u^2]";
    r.min = in.vehicle.rotor.min_squared_speed;
    r.max = in.vehicle.rotor.max_squared_speed;
    const double step = 1.0 / in.flight_rate_hz;
    double next = -1.0;
    std::vector<int> keep;
    for (size_t i = 0; i < log.samples.size(); ++i) {
      if (log.samples[i].time >= next) {
        keep.push_back(static_cast<int>(i));
        next = log.samples[i].time + step - 1e-9;
      }
    }
    r.values.resize(4, static_cast<Eigen::Index>(keep.size()));
    r.planned.resize(4, static_cast<Eigen::Index>(keep.size()));
    bool planned_ok = true;
    for (size_t j = 0; j < keep.size(); ++j) {
      const simulation::FlightSample& f = log.samples[keep[j]];
      r.t.push_back(f.time);
      for (int k = 0; k < 4; ++k) r.values(k, static_cast<Eigen::Index>(j)) = f.squared_speed[k];
      if (planned_ok) {
        try {
          const auto flat = flatness::FlatStateAt(sampler, std::min(f.time, flown_traj.total_duration()),
                                                  in.vehicle);
          for (int k = 0; k < 4; ++k) r.planned(k, static_cast<Eigen::Index>(j)) = flat.squared_speeds[k];
        } catch (const std::domain_error&) {
          planned_ok = false;
        }
      }
    }
    if (!planned_ok) r.planned.resize(4, 0);
    d.rotors = std::move(r);
  }

  // Headline numbers.
  const Json& stats = plan.planner;
  auto stat = [&stats](const char* key) -> const Json* {
    const auto it = stats.find(key);
    return it == stats.end() ? nullptr : &*it;
  };
  if (const Json* t = stat("time_total_s"); t != nullptr && t->is_number()) {
    std::string detail;
    if (const Json* st = stat("status"); st != nullptr && st->is_string()) detail = st->get<std::string>();
    // "assignment_gap" since the statistics are labelled by program; "gap" in older files.
    const Json* gap = stat("assignment_gap");
    if (gap == nullptr) gap = stat("gap");
    if (gap != nullptr && gap->is_number()) {
      detail += fmt::format("{}proven gap {:.2g} %", detail.empty() ? "" : ", ", 100 * gap->get<double>());
    }
    d.key_numbers.push_back({"Planning time", Seconds(t->get<double>()), detail, "neutral"});
  }
  if (plan.certificate) {
    const io::CertificateRecord& c = *plan.certificate;
    std::string detail;
    if (std::isfinite(c.min_margin)) detail = "min margin " + Metres(c.min_margin);
    if (c.faces_checked > 0) {
      detail += fmt::format("{}{} faces", detail.empty() ? "" : ", ", c.faces_checked);
    }
    d.key_numbers.push_back({"Certificate", c.certified() ? "certified" : (c.status == "failed" ? "FAILED" : "not checked"),
                             detail, c.certified() ? "good" : (c.status == "failed" ? "bad" : "neutral")});
    d.badge = c.certified() ? "CERTIFIED" : (c.status == "failed" ? "CERTIFICATE FAILED" : "");
    d.badge_tone = c.certified() ? "good" : "bad";
  }
  d.key_numbers.push_back({"Flight time", fmt::format("{:.2f} s", flown_traj.total_duration()),
                           fmt::format("{} pieces, degree {}", planned.num_pieces(), planned.degree()),
                           "neutral"});
  d.key_numbers.push_back({"Peak speed", fmt::format("{:.2f} m/s", flown_traj.PeakSpeed()),
                           "planned, along the path", "neutral"});
  if (!in.flights.empty()) {
    double max_error = 0.0, rms = 0.0, min_clearance = std::numeric_limits<double>::infinity();
    double saturation = 0.0;
    std::string closest;
    int collisions = 0, diverged = 0;
    for (const auto* f : in.flights) {
      const simulation::TrackingMetrics& m = f->metrics;
      max_error = std::max(max_error, m.max_position_error);
      rms = std::max(rms, m.rms_position_error);
      if (m.min_clearance < min_clearance) {
        min_clearance = m.min_clearance;
        closest = m.closest_obstacle;
      }
      saturation = std::max(saturation, m.saturation_time);
      collisions += m.collision ? 1 : 0;
      diverged += f->status == simulation::SimulationStatus::kDiverged ? 1 : 0;
    }
    const bool error_ok = !std::isfinite(in.error_bound) || max_error <= in.error_bound;
    std::string runs = in.flights.size() > 1 ? fmt::format(" (worst of {} runs)", in.flights.size()) : "";
    d.key_numbers.push_back({"Max tracking error", Metres(max_error),
                             "RMS " + Metres(rms) +
                                 (std::isfinite(in.error_bound) ? ", bound " + Metres(in.error_bound) : "") + runs,
                             diverged > 0 || !error_ok ? "bad" : "good"});
    d.key_numbers.push_back({"Min clearance", Metres(min_clearance),
                             collisions > 0 ? fmt::format("collision in {} run(s)", collisions)
                                            : (closest.empty() ? "vehicle sphere to true obstacles"
                                                               : "to '" + closest + "'"),
                             collisions > 0 ? "bad" : "good"});
    d.key_numbers.push_back({"Rotor saturation", Seconds(saturation),
                             saturation > 0 ? "time with a rotor at its limit" : "never at a limit",
                             saturation > 0 ? "bad" : "good"});
  }

  // Statistics table.
  auto row = [&d](const std::string& section, const std::string& name, const std::string& value) {
    d.statistics.push_back({section, name, value});
  };
  row("Environment", "name", env.name);
  row("Environment", "obstacles", std::to_string(env.obstacles.size()));
  row("Environment", "vehicle radius", Metres(env.vehicle_radius));
  row("Environment", "bounds", Vector(env.bounds.min()) + " to " + Vector(env.bounds.max()));
  row("Environment", "start", Vector(env.start));
  row("Environment", "goal", Vector(env.goal));
  if (!env.waypoints.empty()) row("Environment", "waypoints", std::to_string(env.waypoints.size()));
  for (const auto& [key, value] : stats.items()) row("Planner", Label(key), StatisticText(key, value));
  if (!plan.regions.empty()) row("Planner", "regions drawn", std::to_string(plan.regions.size()));
  if (plan.certificate) {
    const io::CertificateRecord& c = *plan.certificate;
    row("Certificate", "status", c.status);
    if (std::isfinite(c.min_margin)) row("Certificate", "min margin", Metres(c.min_margin));
    row("Certificate", "pieces checked", std::to_string(c.pieces_checked));
    row("Certificate", "faces checked", std::to_string(c.faces_checked));
    if (!c.message.empty()) row("Certificate", "detail", c.message);
  }
  row("Trajectory", "pieces", std::to_string(planned.num_pieces()));
  row("Trajectory", "degree", std::to_string(planned.degree()));
  row("Trajectory", "planned duration", fmt::format("{:.3f} s", planned.total_duration()));
  row("Trajectory", "planned peak speed", fmt::format("{:.3f} m/s", planned.PeakSpeed()));
  if (!in.flown_trajectory.empty()) {
    row("Trajectory", "flown duration", fmt::format("{:.3f} s", flown_traj.total_duration()));
    row("Trajectory", "flown peak speed", fmt::format("{:.3f} m/s", flown_traj.PeakSpeed()));
  }
  for (size_t k = 0; k < in.flights.size(); ++k) {
    const auto* f = in.flights[k];
    const std::string section = in.flights.size() == 1 ? "Flight" : fmt::format("Flight, run {}", k + 1);
    const auto& m = f->metrics;
    row(section, "outcome", f->status == simulation::SimulationStatus::kCompleted ? "completed" : "diverged");
    row(section, "max error", Metres(m.max_position_error) + fmt::format(" at {:.2f} s", m.max_position_error_time));
    row(section, "RMS error", Metres(m.rms_position_error));
    row(section, "min clearance", Metres(m.min_clearance) +
                                      (m.closest_obstacle.empty() ? "" : " to '" + m.closest_obstacle + "'"));
    row(section, "peak speed", fmt::format("{:.3f} m/s", m.peak_speed));
    row(section, "rotor saturation", Seconds(m.saturation_time));
    if (k >= 4 && in.flights.size() > 6) {
      row("Flight", "more runs", fmt::format("{} not listed", in.flights.size() - k - 1));
      break;
    }
  }
  for (const auto& r : in.extra_statistics) d.statistics.push_back(r);
  if (plan.limits) d.limits = LimitsOf(planned, *plan.limits, in.plan_rate_hz, in.vehicle);
  return d;
}

}  // namespace clutterfly::report
