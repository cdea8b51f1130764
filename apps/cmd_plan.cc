// `clutterfly plan`, `clutterfly demo` and `clutterfly bench`: the commands that run the planner.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include <fmt/format.h>

#include "cli.h"
#include "clutterfly/environment/loaders.h"
#include "clutterfly/io/atomic_file.h"
#include "clutterfly/io/crazyswarm_csv.h"
#include "clutterfly/io/flight_export.h"
#include "clutterfly/io/monomial_pieces.h"
#include "clutterfly/io/poly4d.h"
#include "clutterfly/io/sampled_csv.h"
#include "clutterfly/regions/region_set_io.h"
#include "clutterfly/report/report_builder.h"
#include "clutterfly/simulation/max_speed.h"
#include "commands.h"
#include "planning_glue.h"
#include "workflow.h"

namespace clutterfly::cli {
namespace {

using Json = nlohmann::ordered_json;

Json OutcomeJson(const PlanOutcome& o) {
  Json j;
  j["status"] = o.certified() ? "certified" : planning::ToString(o.status);
  j["message"] = o.message.empty() ? Json(nullptr) : Json(o.message);
  j["regions"] = o.regions.size();
  j["timing_s"] = {{"regions", o.regions_seconds}, {"plan", o.plan_seconds},
                   {"certificate", o.certificate_seconds}, {"total", o.total_seconds}};
  const auto& t = o.record.trajectory;
  if (!t.empty()) {
    j["pieces"] = t.num_pieces();
    j["degree"] = t.degree();
    j["duration_s"] = t.total_duration();
    j["peak_speed_m_s"] = t.PeakSpeed();
    j["piece_regions"] = o.record.piece_regions;
  }
  if (o.record.certificate) {
    const auto& c = *o.record.certificate;
    j["certificate"] = {{"status", c.status},
                        {"min_margin_m", std::isfinite(c.min_margin) ? Json(c.min_margin) : Json(nullptr)},
                        {"pieces_checked", c.pieces_checked}, {"faces_checked", c.faces_checked}};
  }
  if (o.record.limits) {
    const io::LimitsRecord& l = *o.record.limits;
    auto num = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
    j["limits"] = {{"binding", l.binding},
                   {"max_speed_m_s", num(l.max_speed)}, {"proven_max_speed_m_s", l.proven_max_speed},
                   {"max_acceleration_m_s2", num(l.max_acceleration)},
                   {"proven_max_acceleration_m_s2", l.proven_max_acceleration},
                   {"min_thrust_m_s2", l.min_thrust}, {"proven_min_thrust_m_s2", l.proven_min_thrust},
                   {"max_thrust_m_s2", num(l.max_thrust)}, {"proven_max_thrust_m_s2", l.proven_max_thrust},
                   {"max_tilt_rad", num(l.max_tilt)}, {"proven_max_tilt_rad", l.proven_max_tilt},
                   {"max_jerk_m_s3", num(l.max_jerk)}, {"proven_max_jerk_m_s3", num(l.proven_max_jerk)},
                   {"max_body_rate_rad_s", num(l.max_body_rate)},
                   {"proven_max_body_rate_rad_s", num(l.proven_max_body_rate)}};
  }
  j["planner"] = o.record.planner;
  return j;
}

void PrintOutcome(const PlanOutcome& o, const environment::Environment& env) {
  std::printf("%s: %s\n", env.name.c_str(), o.certified() ? "certified" : planning::ToString(o.status).c_str());
  if (!o.message.empty()) std::printf("  %s\n", o.message.c_str());
  std::printf("  regions         %d in %s\n", o.regions.size(), Seconds(o.regions_seconds).c_str());
  const auto& t = o.record.trajectory;
  if (!t.empty()) {
    std::printf("  trajectory      %d pieces of degree %d, %.2f s, peak speed %.2f m/s\n",
                t.num_pieces(), t.degree(), t.total_duration(), t.PeakSpeed());
  }
  std::printf("  planning        %s, %s", Seconds(o.plan_seconds).c_str(), planning::ToString(o.status).c_str());
  if (o.stats.assignment.nodes > 0) {
    std::printf(", assignment gap %.2g %%, %d nodes", 100 * o.stats.assignment.gap, o.stats.assignment.nodes);
  }
  std::printf("\n");
  const planning::TimeAllocationStatistics& ta = o.stats.time_allocation;
  if (ta.requested) {
    // The allocation runs after the polish; its time is part of the total, not of "planning".
    if (ta.allocated) {
      std::printf("  allocation      %s, %.3g s against %.3g s uniform (%.2f)\n", Seconds(ta.seconds).c_str(),
                  ta.duration, ta.uniform_duration, ta.duration / ta.uniform_duration);
    } else {
      std::printf("  allocation      %s, not kept: %s\n", Seconds(ta.seconds).c_str(), ta.message.c_str());
    }
  }
  if (o.record.limits) {
    const io::LimitsRecord& l = *o.record.limits;
    auto limit = [](double v, const char* unit) {
      return std::isfinite(v) ? fmt::format(" (limit {:.4g}{})", v, unit) : std::string();
    };
    std::printf("  limits          speed <= %.4g m/s%s, acceleration <= %.4g m/s^2%s, thrust in [%.4g, %.4g] "
                "m/s^2 (limits [%.4g, %.4g]), tilt <= %.1f deg%s; proven for all t%s\n",
                l.proven_max_speed, limit(l.max_speed, "").c_str(), l.proven_max_acceleration,
                limit(l.max_acceleration, "").c_str(), l.proven_min_thrust, l.proven_max_thrust,
                l.min_thrust, l.max_thrust, l.proven_max_tilt * 180 / M_PI,
                limit(l.max_tilt * 180 / M_PI, " deg").c_str(),
                l.binding.empty() ? "" : (", timed by " + l.binding).c_str());
    std::printf("                  jerk <= %.4g m/s^3%s, body rate <= %.4g rad/s%s; proven for all t\n",
                l.proven_max_jerk, limit(l.max_jerk, "").c_str(), l.proven_max_body_rate,
                limit(l.max_body_rate, "").c_str());
  }
  if (o.record.certificate) {
    const auto& c = *o.record.certificate;
    std::printf("  certificate     %s", c.status.c_str());
    if (std::isfinite(c.min_margin)) std::printf(", min margin %s", Metres(c.min_margin).c_str());
    std::printf(" (%d pieces, %d faces) in %s\n", c.pieces_checked, c.faces_checked,
                Seconds(o.certificate_seconds).c_str());
  }
  std::printf("  total           %s\n", Seconds(o.total_seconds).c_str());
}

}  // namespace

void AddPlanCommand(CLI::App& root, std::vector<Command>* commands) {
  auto* cmd = root.add_subcommand(
      "plan", "Plan a certified trajectory: IRIS regions, mixed-integer assignment of pieces to "
              "regions, polish, independent certificate; writes nothing unless certified");
  struct Args {
    CommonFlags common;
    EnvironmentFlags env;
    PlanFlags plan;
    std::string spec;
    std::string out;
    std::string csv;
    bool csv_split{false};
    std::string poly4d;
    std::string compressed;
    std::string regions_out;
    std::string report;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("ENV", a->spec, "Course name (see 'clutterfly courses'), YAML or URDF file")->required();
  AddEnvironmentFlags(cmd, &a->env);
  AddPlanFlags(cmd, &a->plan);
  cmd->add_option("-o,--out", a->out, "Trajectory JSON (docs/trajectory_json.md)");
  cmd->add_option("--csv", a->csv, "Also a Crazyswarm CSV (docs/crazyswarm_csv.md)");
  cmd->add_flag("--csv-split", a->csv_split,
                "Above 31 pieces (the Crazyflie's memory), write the CSV as parts NAME.part1.csv, ... "
                "that each end at rest, certified and within the limits (without it: refused)");
  cmd->add_option("--poly4d", a->poly4d,
                  "Also the firmware's poly4d binary (above 31 pieces: parts that each end at rest)");
  cmd->add_option("--compressed", a->compressed,
                  "Also the firmware's compressed trajectory (Bezier, int16 mm, ms; about 90 pieces "
                  "in the memory), certified and proven again as rounded");
  cmd->add_option("--regions-out", a->regions_out, "Also the regions (JSON, reusable with --regions)");
  cmd->add_option("--report", a->report, "Also an HTML report of the plan (no flight; see 'report')");
  AddCommonFlags(cmd, &a->common);
  commands->push_back({"plan", cmd, [a]() {
    Progress progress(a->common.quiet);
    const environment::Environment env = LoadEnvironmentWithFlags(a->spec, a->env);
    if (!a->report.empty()) (void)ReportAssetsOrThrow();  // fail before the long work
    const PlanOutcome o = RunPlan(env, a->spec, a->plan, progress);
    std::vector<std::string> written;
    std::vector<std::string> notes;
    if (o.certified()) {
      // Encode everything first: a bad value (degree above 7 for the CSV, ...) writes nothing.
      std::vector<std::pair<std::string, std::string>> files;
      if (!a->out.empty()) files.emplace_back(a->out, io::FormatTrajectoryJson(o.record));
      FirmwareFiles firmware;
      firmware.csv = a->csv;
      firmware.csv_split = a->csv_split;
      firmware.poly4d = a->poly4d;
      firmware.poly4d_split = true;
      firmware.compressed = a->compressed;
      notes = EncodeFirmwareFiles(o.record.trajectory, firmware,
                                  [&] { return SplitChecksOf(o.record, env); }, &files);
      if (!a->regions_out.empty()) files.emplace_back(a->regions_out, regions::RegionSetToJson(o.regions));
      for (const auto& [path, bytes] : files) {
        io::WriteFileAtomically(path, bytes);
        written.push_back(path);
      }
      if (!a->report.empty()) {
        report::ReportInputs in;
        in.title = env.name + ": planned";
        in.subtitle = "clutterfly plan " + a->spec;
        in.environment = &env;
        in.plan = &o.record;
        report::WriteReport(a->report, report::BuildReport(in), ReportAssetsOrThrow());
        written.push_back(a->report);
      }
    }
    if (a->common.json) {
      Json j = OutcomeJson(o);
      j["environment"] = env.name;
      j["written"] = written;
      if (!notes.empty()) j["notes"] = notes;
      PrintJson(j);
    } else {
      PrintOutcome(o, env);
      for (const auto& n : notes) std::printf("  %s\n", n.c_str());
      for (const auto& w : written) std::printf("  wrote %s\n", w.c_str());
      if (written.empty() && o.certified()) {
        std::printf("  (nothing written: give --out traj.json and/or --csv traj.csv)\n");
      }
    }
    if (!o.certified()) throw CommandError(ExitCodeOf(o.status), o.message);
    return kSuccess;
  }});
}

void AddDemoCommand(CLI::App& root, std::vector<Command>* commands) {
  auto* cmd = root.add_subcommand(
      "demo", "The main job in one command: plan the built-in strings course, certify it, fly it "
              "in the simulator, export it for the Crazyflie and write the HTML report");
  struct Args {
    CommonFlags common;
    PlanFlags plan;
    FlightFlags flight;
    std::string course{"strings"};
    std::string out{"clutterfly-demo"};
    bool no_report{false};
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--course", a->course, "Course (or YAML/URDF file) to fly")->capture_default_str();
  cmd->add_option("-o,--out", a->out, "Output folder (created)")->capture_default_str();
  cmd->add_flag("--no-report", a->no_report, "Skip the HTML report");
  cmd->add_option("--runs", a->flight.runs, "Monte-Carlo flights")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--sim-seed", a->flight.seed, "Seed of the first flight's noise")->capture_default_str();
  cmd->add_flag("--ideal", a->flight.ideal, "Fly without sensor noise, latency or battery sag");
  cmd->add_option("--time-limit", a->plan.time_limit, "Planner time limit (s)")->capture_default_str();
  AddCommonFlags(cmd, &a->common);
  commands->push_back({"demo", cmd, [a]() {
    Progress progress(a->common.quiet);
    const auto t0 = std::chrono::steady_clock::now();
    std::string assets;
    if (!a->no_report) assets = ReportAssetsOrThrow();
    const environment::Environment env = environment::LoadValidEnvironment(a->course);
    progress.Stage(fmt::format("demo: {} ({} obstacles, vehicle radius {})", env.name,
                               env.obstacles.size(), Metres(env.vehicle_radius)));
    const PlanOutcome o = RunPlan(env, a->course, a->plan, progress);
    if (!o.certified()) throw CommandError(ExitCodeOf(o.status), o.message);
    const auto& traj = o.record.trajectory;
    const model::VehicleParameters vehicle;
    const Flights flights = Fly(traj, &env, vehicle, a->flight, progress);

    progress.Stage("writing the outputs");
    std::error_code ec;
    std::filesystem::create_directories(a->out, ec);
    if (ec) throw CommandError(kBadInput, "cannot create the output folder '" + a->out + "': " + ec.message());
    const std::filesystem::path dir(a->out);
    auto path = [&dir](const char* name) { return (dir / name).string(); };
    std::vector<std::pair<std::string, std::string>> files;
    files.emplace_back(path("trajectory.json"), io::FormatTrajectoryJson(o.record));
    if (traj.degree() <= 7) {
      // Above the Crazyflie's 31 pieces both come as parts that end at rest (certified again).
      FirmwareFiles firmware;
      firmware.csv = path("trajectory.csv");
      firmware.csv_split = true;
      firmware.poly4d = path("trajectory.poly4d");
      firmware.poly4d_split = true;
      (void)EncodeFirmwareFiles(traj, firmware, [&] { return SplitChecksOf(o.record, env); }, &files);
    }
    files.emplace_back(path("regions.json"), regions::RegionSetToJson(o.regions));
    files.emplace_back(path("planned_states.csv"),
                       io::FormatTimeSeriesCsv(io::SampleFlatStates(traj, vehicle, 100.0)));
    files.emplace_back(path("flight.csv"), io::FormatTimeSeriesCsv(io::FlightLogSeries(flights.runs[0].log)));
    for (const auto& [p, bytes] : files) io::WriteFileAtomically(p, bytes);
    io::FlightLcmLogOptions lcm_options;
    lcm_options.piece_regions = o.record.piece_regions;
    lcm_options.certified = o.record.certificate && o.record.certificate->certified();
    io::WriteFlightLcmLog(path("flight.lcmlog"), flights.runs[0].log, traj, lcm_options);
    std::vector<std::string> written;
    for (const auto& f : files) written.push_back(f.first);
    written.push_back(path("flight.lcmlog"));
    std::string report_path;
    if (!a->no_report) {
      report_path = path("report.html");
      report::ReportInputs in;
      in.title = env.name + " course: planned, certified, flown";
      in.subtitle = fmt::format("{} pieces in {} regions, planned in {}, flown {} time(s) in the closed-loop "
                                "Crazyflie simulation",
                                traj.num_pieces(), o.regions.size(), Seconds(o.total_seconds),
                                flights.runs.size());
      in.environment = &env;
      in.plan = &o.record;
      in.vehicle = vehicle;
      for (const auto& r : flights.runs) in.flights.push_back(&r);
      in.extra_statistics.push_back({"Simulation", "noise", a->flight.ideal ? "ideal (none)" : "Vicon room defaults"});
      in.extra_statistics.push_back({"Simulation", "TVLQR synthesis", Seconds(flights.synthesis_time)});
      report::WriteReport(report_path, report::BuildReport(in), assets);
      written.push_back(report_path);
    }
    const std::string problem = FlightProblem(flights, a->flight);
    const double total = SecondsSince(t0);
    if (a->common.json) {
      Json j = {{"course", env.name}, {"plan", OutcomeJson(o)}, {"flight", FlightsJson(flights)},
                {"passed", problem.empty()}, {"problem", problem.empty() ? Json(nullptr) : Json(problem)},
                {"report", report_path.empty() ? Json(nullptr) : Json(report_path)},
                {"written", written}, {"total_time_s", total}};
      PrintJson(j);
    } else {
      PrintOutcome(o, env);
      std::printf("  flight          max error %s, RMS %s, min clearance %s, saturation %s%s\n",
                  Metres(flights.worst_max_error).c_str(), Metres(flights.worst_rms_error).c_str(),
                  Metres(flights.min_clearance).c_str(), Seconds(flights.worst_saturation_time).c_str(),
                  problem.empty() ? "" : (" -- " + problem).c_str());
      std::printf("outputs in %s/:\n", a->out.c_str());
      for (const auto& w : written) std::printf("  %s\n", w.c_str());
      if (!report_path.empty()) {
        std::printf("report: %s (open it in a browser; it works offline)\n",
                    std::filesystem::absolute(report_path).string().c_str());
      }
    }
    if (!problem.empty()) throw CommandError(kFlightFailed, problem);
    return kSuccess;
  }});
}

void AddBenchCommand(CLI::App& root, std::vector<Command>* commands) {
  auto* cmd = root.add_subcommand(
      "bench",
      "The paper's table on the built-in courses: regions, planning time by stage, proven gap, "
      "duration and peak speed, closed-loop tracking error, clearance and maximum speed");
  struct Args {
    CommonFlags common;
    PlanFlags plan;
    std::vector<std::string> courses;
    int repeat{3};
    bool no_fly{false};
    bool no_maxspeed{false};
    int runs{4};
    double max_error{0.05};
    unsigned seed{1};
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--course", a->courses, "Course or file to time (repeat; default: the four courses)")
      ->allow_extra_args(false);
  cmd->add_option("--repeat", a->repeat, "Planning runs per course (the median time is reported)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--time-limit", a->plan.time_limit, "Planner time limit per run (s)")->capture_default_str();
  cmd->add_option("--mode", a->plan.mode, "Formulation: 'tight' or 'paper'")
      ->capture_default_str()->check(CLI::IsMember({"tight", "paper"}));
  cmd->add_option("--branching", a->plan.branching, "Tight mode's branching: 'spread' or 'most-ambiguous'")
      ->capture_default_str()->check(CLI::IsMember({"spread", "most-ambiguous"}));
  cmd->add_option("--speed", a->plan.speed, "Peak speed the plan is flown at (m/s; default 1)");
  cmd->add_option("--threads", a->plan.threads, "Threads for the inflation, growing regions and the branch-and-bound (0: all cores); results do not depend on it")->capture_default_str();
  cmd->add_option("--tracking-margin", a->plan.tracking_margin,
                  "Obstacles inflated by the radius plus this (m) for planning")->capture_default_str();
  cmd->add_flag("--no-fly", a->no_fly, "Skip the closed-loop flights (and the maximum speed)");
  cmd->add_flag("--no-maxspeed", a->no_maxspeed, "Skip the maximum-speed search");
  cmd->add_option("--runs", a->runs, "Seeded closed-loop runs per course and per maxspeed candidate")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--max-error", a->max_error, "Tracking error bound of the maximum-speed search (m)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--sim-seed", a->seed, "Base seed of the closed-loop runs")->capture_default_str();
  AddCommonFlags(cmd, &a->common);
  commands->push_back({"bench", cmd, [a]() {
    std::vector<std::string> courses = a->courses;
    if (courses.empty()) {
      for (const auto& c : environment::ListCourses()) courses.push_back(c.name);
    }
    Progress progress(a->common.quiet);
    Progress silent(true);
    const model::VehicleParameters vehicle = LoadVehicleFlag("");
    Json rows = Json::array();
    struct Row {
      std::string course, status;
      int obstacles{0}, regions{0}, pieces{0}, nodes{0};
      double t_regions{0}, t_assign{0}, t_polish{0}, t_cert{0}, t_total{0}, gap{NAN};
      double duration{NAN}, peak{NAN}, max_err{NAN}, rms_err{NAN}, clearance{NAN}, max_speed{NAN};
    };
    std::vector<Row> table;
    int worst = kSuccess;
    std::string failures;
    for (const auto& course : courses) {
      const environment::Environment env = environment::LoadValidEnvironment(course);
      progress.Stage(fmt::format("bench: {} ({} planning runs)", env.name, a->repeat));
      std::vector<PlanOutcome> runs;
      for (int r = 0; r < a->repeat; ++r) {
        runs.push_back(RunPlan(env, course, a->plan, silent));
        progress.Fraction(r + 1, a->repeat, fmt::format("run {}: {}", r + 1, Seconds(runs.back().total_seconds)));
      }
      progress.Finish();
      auto median = [&runs](auto get) {
        std::vector<double> v;
        for (const auto& o : runs) v.push_back(get(o));
        std::sort(v.begin(), v.end());
        return v[v.size() / 2];
      };
      const PlanOutcome& last = runs.back();
      Row row;
      row.course = env.name;
      row.status = last.certified() ? "certified" : planning::ToString(last.status);
      row.obstacles = static_cast<int>(env.obstacles.size());
      row.regions = last.regions.size();
      row.pieces = last.record.trajectory.empty() ? 0 : last.record.trajectory.num_pieces();
      row.nodes = last.stats.assignment.nodes;
      row.gap = last.stats.assignment.gap;
      row.t_regions = median([](const PlanOutcome& o) { return o.regions_seconds; });
      row.t_assign = median([](const PlanOutcome& o) { return o.stats.assignment.seconds; });
      row.t_polish = median([](const PlanOutcome& o) { return o.stats.polish.seconds; });
      row.t_cert = median([](const PlanOutcome& o) { return o.certificate_seconds; });
      row.t_total = median([](const PlanOutcome& o) { return o.total_seconds; });
      if (!last.certified()) {
        worst = ExitCodeOf(last.status);
        failures += fmt::format(" {}: {};", env.name, last.message);
      } else {
        const auto& traj = last.record.trajectory;
        row.duration = traj.total_duration();
        row.peak = traj.PeakSpeed();
        if (!a->no_fly) {
          FlightFlags ff;
          ff.runs = a->runs;
          ff.seed = a->seed;
          progress.Stage(fmt::format("bench: {}: {} closed-loop flights", env.name, a->runs));
          const Flights flights = Fly(traj, &env, vehicle, ff, progress);
          progress.Finish();
          row.max_err = flights.worst_max_error;
          row.rms_err = flights.worst_rms_error;
          row.clearance = flights.min_clearance;
          const std::string problem = FlightProblem(flights, ff);
          if (!problem.empty()) {
            if (worst == kSuccess) worst = kFlightFailed;
            failures += fmt::format(" {}: {};", env.name, problem);
          }
          if (!a->no_maxspeed) {
            progress.Stage(fmt::format("bench: {}: maximum speed ({} runs per candidate)", env.name, a->runs));
            const simulation::ObstacleClearance clearance(env.obstacles, env.vehicle_radius);
            simulation::MaxSpeedOptions mo;
            mo.runs = a->runs;
            mo.seed = a->seed;
            mo.max_error = a->max_error;
            mo.threads = a->plan.threads;
            const auto ms = simulation::FindMaxSpeed(
                traj, vehicle, mo, &clearance,
                [&](int, double, int done, int total) { progress.Fraction(done, total, "runs"); });
            progress.Finish();
            if (ms.duration > 0.0) row.max_speed = ms.peak_speed;
          }
        }
      }
      auto num = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
      rows.push_back({{"course", row.course}, {"status", row.status}, {"obstacles", row.obstacles},
                      {"regions", row.regions}, {"pieces", row.pieces}, {"nodes", row.nodes},
                      {"gap", num(row.gap)}, {"runs", a->repeat},
                      {"median_s", {{"regions", row.t_regions}, {"assignment", num(row.t_assign)},
                                    {"polish", num(row.t_polish)}, {"certificate", row.t_cert},
                                    {"total", row.t_total}}},
                      {"duration_s", num(row.duration)}, {"peak_speed_m_s", num(row.peak)},
                      {"max_error_m", num(row.max_err)}, {"rms_error_m", num(row.rms_err)},
                      {"min_clearance_m", num(row.clearance)}, {"max_speed_m_s", num(row.max_speed)}});
      table.push_back(row);
    }
    if (a->common.json) {
      PrintJson({{"repeat", a->repeat}, {"flight_runs", a->no_fly ? 0 : a->runs},
                 {"max_error_m", a->max_error}, {"mode", a->plan.mode}, {"courses", rows}});
    } else {
      auto ms = [](double s) { return std::isfinite(s) ? fmt::format("{:.1f}", 1e3 * s) : std::string("-"); };
      auto mm = [](double m) { return std::isfinite(m) ? fmt::format("{:.1f}", 1e3 * m) : std::string("-"); };
      auto f2 = [](double v) { return std::isfinite(v) ? fmt::format("{:.2f}", v) : std::string("-"); };
      std::printf("| course | status | obstacles | regions | pieces | nodes | gap %% | regions ms | "
                  "assignment ms | polish ms | certificate ms | total ms | duration s | peak m/s | "
                  "max err mm | RMS err mm | clearance mm | max speed m/s |\n");
      std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
      for (const Row& r : table) {
        std::printf("| %s | %s | %d | %d | %d | %d | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n",
                    r.course.c_str(), r.status.c_str(), r.obstacles, r.regions, r.pieces, r.nodes,
                    std::isfinite(r.gap) ? fmt::format("{:.2g}", 100 * r.gap).c_str() : "-",
                    ms(r.t_regions).c_str(), ms(r.t_assign).c_str(), ms(r.t_polish).c_str(),
                    ms(r.t_cert).c_str(), ms(r.t_total).c_str(), f2(r.duration).c_str(),
                    f2(r.peak).c_str(), mm(r.max_err).c_str(), mm(r.rms_err).c_str(),
                    mm(r.clearance).c_str(), f2(r.max_speed).c_str());
      }
    }
    if (worst != kSuccess) {
      throw CommandError(worst, "not every course was planned, certified and flown:" + failures);
    }
    return kSuccess;
  }});
}

}  // namespace clutterfly::cli
