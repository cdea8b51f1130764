#include "clutterfly/io/plan_record.h"

#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace clutterfly::io {

PlanRecordContext PlanRecordContextOf(std::string source, const planning::PlanSettings& settings) {
  PlanRecordContext context;
  context.source = std::move(source);
  context.formulation = planning::PipelineOptionsOf(settings).planner.formulation;
  context.tracking_margin = settings.tracking_margin;
  context.certificate_margin = settings.require_margin;
  context.regions_file = settings.regions_file;
  context.inflation = planning::PipelineOptionsOf(settings).inflation;
  return context;
}

nlohmann::ordered_json PlannerStatisticsJson(const planning::PipelineResult& result,
                                             const PlanRecordContext& context) {
  const planning::PlanResult& plan = result.plan;
  const planning::PlanStatistics& st = plan.stats;
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  j["status"] = planning::ToString(plan.status);
  j["formulation"] = planning::ToString(context.formulation);
  j["regions"] = st.num_regions;
  j["pieces"] = st.num_pieces;
  j["trajectory_cost"] = st.cost;
  j["assignment_binaries"] = st.assignment.binaries;
  j["assignment_nodes"] = st.assignment.nodes;
  j["assignment_cost"] = st.assignment.cost;
  j["assignment_lower_bound"] = st.assignment.lower_bound;
  j["assignment_root_bound"] = st.assignment.root_bound;
  j["assignment_gap"] = st.assignment.gap;
  j["polished"] = st.polish.polished;
  if (st.polish.polished) j["polish_cost"] = st.polish.cost;
  if (!st.polish.message.empty()) j["polish"] = st.polish.message;
  if (st.time_allocation.requested) {
    j["time_allocation"] = st.time_allocation.allocated;
    j["time_allocation_sdp_solves"] = st.time_allocation.sdp_solves;
    j["uniform_duration_s"] = st.time_allocation.uniform_duration;
    if (st.time_allocation.allocated) j["allocated_duration_s"] = st.time_allocation.duration;
    if (!st.time_allocation.message.empty()) j["time_allocation_note"] = st.time_allocation.message;
    j["time_allocation_s"] = st.time_allocation.seconds;
  }
  j["tracking_margin_m"] = context.tracking_margin;
  j["required_margin_m"] = context.certificate_margin;
  j["inflation"] = environment::ToString(context.inflation.method);
  if (context.inflation.method == environment::InflationMethod::kBevel) {
    j["inflation_tolerance"] = context.inflation.tolerance;
  }
  j["time_regions_s"] = result.inflation_seconds + result.segmentation_seconds;
  j["time_assignment_s"] = st.assignment.seconds;
  j["time_polish_s"] = st.polish.seconds;
  j["time_certificate_s"] = st.certificate_seconds;
  j["time_total_s"] = result.total_seconds;
  if (!context.regions_file.empty()) j["regions_file"] = context.regions_file;
  return j;
}

environment::InflationOptions InflationOfPlanner(const nlohmann::ordered_json& planner) {
  environment::InflationOptions inflation;
  const auto method = planner.find("inflation");
  if (method == planner.end()) {
    inflation.method = environment::InflationMethod::kFaces;
    return inflation;
  }
  if (!method->is_string()) {
    throw std::invalid_argument("planner.inflation: expected \"bevel\" or \"faces\"");
  }
  try {
    inflation.method = environment::ParseInflationMethod(method->get<std::string>());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("planner.inflation: ") + e.what());
  }
  const auto tolerance = planner.find("inflation_tolerance");
  if (tolerance != planner.end()) {
    if (!tolerance->is_number()) {
      throw std::invalid_argument("planner.inflation_tolerance: expected a number");
    }
    inflation.tolerance = tolerance->get<double>();
  }
  try {
    environment::ValidateInflationOptions(inflation);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("planner.inflation_tolerance: ") + e.what());
  }
  return inflation;
}

TrajectoryRecord PlanRecordOf(const planning::PipelineResult& result,
                              const environment::Environment& environment,
                              const PlanRecordContext& context) {
  TrajectoryRecord record;
  EnvironmentReference ref;
  ref.source = context.source;
  ref.name = environment.name;
  ref.vehicle_radius = environment.vehicle_radius;
  ref.start = environment.start;
  ref.goal = environment.goal;
  ref.waypoints = environment.waypoints;
  ref.bounds = environment.bounds;
  ref.load_options = environment.load_options;
  record.environment = std::move(ref);
  for (const regions::Region& reg : result.regions.regions()) {
    RegionRecord rec;
    rec.A = reg.polytope.A();
    rec.b = reg.polytope.b();
    rec.C = reg.ellipsoid.C();
    rec.d = reg.ellipsoid.d();
    rec.seed = reg.seed;
    rec.seed_kind = reg.seed_kind;
    record.regions.push_back(std::move(rec));
  }
  record.planner = PlannerStatisticsJson(result, context);
  const planning::PlanResult& plan = result.plan;
  const planning::CertificateReport& c = plan.certificate;
  CertificateRecord cert;
  const bool checked = c.pieces_checked > 0;
  cert.status = c.certified ? "certified" : (checked ? "failed" : "not_checked");
  cert.min_margin = checked ? c.min_face_slack : std::numeric_limits<double>::quiet_NaN();
  cert.pieces_checked = c.pieces_checked;
  cert.faces_checked = c.faces_checked;
  cert.message = c.summary;
  record.certificate = std::move(cert);
  if (c.certified && !plan.trajectory.empty()) {
    record.trajectory = plan.trajectory;
    record.piece_regions = plan.piece_regions;
  }
  return record;
}

LimitsRecord LimitsRecordOf(const planning::DynamicLimitsReport& r, const std::string& binding) {
  LimitsRecord rec;
  rec.max_speed = r.limits.max_speed;
  rec.max_acceleration = r.limits.max_acceleration;
  rec.min_thrust = r.limits.min_thrust;
  rec.max_thrust = r.limits.max_thrust;
  rec.max_tilt = r.limits.max_tilt;
  rec.binding = binding;
  rec.proven_max_speed = r.max_speed;
  rec.proven_max_acceleration = r.max_acceleration;
  rec.proven_min_thrust = r.min_thrust;
  rec.proven_max_thrust = r.max_thrust;
  rec.proven_max_tilt = r.max_tilt;
  rec.max_jerk = r.limits.max_jerk;
  rec.max_body_rate = r.limits.max_body_rate;
  rec.proven_max_jerk = r.max_jerk;
  rec.proven_max_body_rate = r.max_body_rate;
  return rec;
}

RestSplitChecks RestSplitChecksOf(const TrajectoryRecord& record, const environment::Environment& env) {
  if (record.regions.empty() || record.piece_regions.size() != static_cast<size_t>(record.trajectory.num_pieces())) {
    throw std::invalid_argument("the trajectory record has no regions or not one piece region per piece (" +
                                std::to_string(record.piece_regions.size()) + " for " +
                                std::to_string(record.trajectory.num_pieces()) + " pieces)");
  }
  RestSplitChecks c;
  c.piece_regions = record.piece_regions;
  for (const RegionRecord& r : record.regions) c.regions.emplace_back(r.A, r.b);
  auto number = [&record](const char* key) {
    const auto it = record.planner.find(key);
    return it != record.planner.end() && it->is_number() ? it->get<double>() : 0.0;
  };
  // The inflation the plan was certified with (face shifting for files written before the key).
  c.inflated_obstacles = environment::InflateObstacles(
      env.obstacles, env.vehicle_radius + number("tracking_margin_m"), InflationOfPlanner(record.planner));
  c.bounds = env.bounds;
  c.certificate_margin = number("required_margin_m");
  if (record.limits) {
    c.limits.max_speed = record.limits->max_speed;
    c.limits.max_acceleration = record.limits->max_acceleration;
    c.limits.min_thrust = record.limits->min_thrust;
    c.limits.max_thrust = record.limits->max_thrust;
    c.limits.max_tilt = record.limits->max_tilt;
    c.limits.max_jerk = record.limits->max_jerk;
    c.limits.max_body_rate = record.limits->max_body_rate;
  }
  return c;
}

simulation::PlanChecks PlanChecksOf(const TrajectoryRecord& record, const environment::Environment& env) {
  RestSplitChecks c = RestSplitChecksOf(record, env);
  simulation::PlanChecks out;
  out.piece_regions = std::move(c.piece_regions);
  out.regions = std::move(c.regions);
  out.inflated_obstacles = std::move(c.inflated_obstacles);
  out.bounds = c.bounds;
  out.certificate_margin = c.certificate_margin;
  if (record.environment) out.waypoints = record.environment->waypoints;
  return out;
}

environment::EnvironmentOverrides RecordedMission(const TrajectoryRecord& record) {
  environment::EnvironmentOverrides o;
  if (record.environment) {
    const EnvironmentReference& ref = *record.environment;
    o.start = ref.start;
    o.goal = ref.goal;
    o.waypoints = ref.waypoints;
    o.bounds = ref.bounds;
    o.vehicle_radius = ref.vehicle_radius;
  }
  return o;
}

}  // namespace clutterfly::io
