// Runs the built clutterfly binary and checks its documented behaviour: exit codes, one-line
// errors on stderr, --json on stdout, --quiet, no partial output files.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "clutterfly/environment/primitives.h"
#include "clutterfly/geometry/closest_point.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/io/crazyswarm_csv.h"
#include "clutterfly/io/trajectory_json.h"
#include "clutterfly/io/monomial_pieces.h"
#include "clutterfly/model/vehicle.h"
#include "clutterfly/planning/pipeline.h"
#include "run_cli.h"

namespace clutterfly::cli {
namespace {

using ::testing::HasSubstr;

// A gentle rest-to-rest move (x 0.2 -> 1.2 m at z 0.5 m, 3 s), written once per test binary as
// a Crazyswarm CSV by the io module.
std::string Move() {
  static const std::string path = [] {
    const std::string p = std::filesystem::temp_directory_path() / "clutterfly-cli-test-move.csv";
    Eigen::MatrixXd P = Eigen::MatrixXd::Zero(8, 4);
    for (int i = 0; i < 8; ++i) {
      P(i, 0) = i < 4 ? 0.2 : 1.2;
      P(i, 1) = 0.5;
      P(i, 2) = 0.5;
    }
    io::WriteCrazyswarmCsv(p, io::SplitPiecesInHalf(trajectory::PiecewisePolynomial({3.0}, {P})));
    return p;
  }();
  return path;
}

// An error is one line on stderr, prefixed with the command.
void ExpectOneLineError(const CliRun& run, const std::string& prefix) {
  ASSERT_FALSE(run.err.empty());
  EXPECT_EQ(run.err.find('\n'), run.err.size() - 1) << "more than one line: " << run.err;
  EXPECT_EQ(run.err.rfind(prefix, 0), 0u) << run.err;
}

/** Runs `args --quiet --out DIR/t.json`, expects exit `code` with a one-line error starting with
`prefix`, and no t.json left behind. */
CliRun ExpectFailureWritesNothing(const std::string& args, int code, const std::string& prefix,
                                  const TempDir& dir) {
  const CliRun run = RunCli(args + " --quiet --out " + dir.File("t.json"));
  EXPECT_EQ(run.exit_code, code) << args << ": " << run.err << run.out;
  ExpectOneLineError(run, prefix);
  EXPECT_FALSE(std::filesystem::exists(dir.File("t.json"))) << args;
  return run;
}

TEST(CliTest, HelpAndVersionSucceed) {
  const CliRun help = RunCli("--help");
  EXPECT_EQ(help.exit_code, 0);
  std::vector<std::string> commands = {"courses", "env", "regions", "simulate", "maxspeed", "export", "report"};
  if (CLUTTERFLY_HAVE_PLANNER) {
    for (const char* c : {"demo", "plan", "bench"}) commands.push_back(c);
  }
  for (const std::string& command : commands) {
    EXPECT_THAT(help.out, HasSubstr("  " + command)) << command;
  }
  commands.push_back("env show");
  for (const std::string& command : commands) {
    const CliRun sub = RunCli(command + " --help");
    EXPECT_EQ(sub.exit_code, 0) << command;
    EXPECT_THAT(sub.out, HasSubstr("Usage")) << command;
  }
  EXPECT_THAT(RunCli("--version").out, HasSubstr("clutterfly 0.1.0"));
}

TEST(CliTest, CoursesListsTheFourCoursesAsJson) {
  const CliRun run = RunCli("courses --json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto j = nlohmann::json::parse(run.out);
  std::vector<std::string> names;
  for (const auto& c : j["courses"]) names.push_back(c["name"]);
  EXPECT_EQ(names, (std::vector<std::string>{"forest", "walls", "poles11", "strings"}));
}

TEST(CliTest, EnvShowSummarizesAndAcceptsOverrides) {
  const CliRun run = RunCli("env show strings --radius 0.05 --start 0.1,0.5,0.5 --json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j["obstacles"], 26);
  EXPECT_EQ(j["vehicle_radius_m"], 0.05);
  EXPECT_EQ(j["valid"], true);
  EXPECT_EQ(j["start"][0], 0.1);
}

TEST(CliTest, BadInputExitsTwoWithOneLine) {
  // Unknown flag, missing argument, bad value, unknown course, missing file, start inside an
  // inflated obstacle, malformed numbers.
  for (const std::string& args :
       {std::string("env show strings --no-such-flag"), std::string("env show"),
        std::string("env show strings --radius -1"), std::string("env show nosuchcourse"),
        std::string("env show /nonexistent/file.yaml"), std::string("env show strings --start 0.5,0.5"),
        std::string("env show strings --start nan,0.5,0.5"),
        std::string("plan forest --branching nope"),
        std::string("simulate /nonexistent/t.json"), std::string("export /nonexistent/t.csv --csv x.csv"),
        std::string("nosuchcommand"), std::string("nosuchcommand --help"),
        std::string("nosuchcommand plan forest")}) {
    const CliRun run = RunCli(args);
    EXPECT_EQ(run.exit_code, 2) << args << ": " << run.err;
    ExpectOneLineError(run, "clutterfly");
  }
  EXPECT_THAT(RunCli("nosuchcommand --help").err, HasSubstr("unknown command 'nosuchcommand'"));
  const CliRun inside = RunCli("env show forest --start 0.5,0.5,0.5 --radius 0.3");
  EXPECT_EQ(inside.exit_code, 2);
  EXPECT_THAT(inside.err, HasSubstr("inside obstacle"));
}

TEST(CliTest, ExportWritesEveryFormatAndNothingOnFailure) {
  TempDir dir;
  const CliRun run = RunCli("export " + Move() + " --csv " + dir.File("t.csv") + " --poly4d " +
                            dir.File("t.bin") + " --samples " + dir.File("s.csv") + " --states " +
                            dir.File("st.csv") + " --lcm " + dir.File("t.lcmlog") + " --json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(nlohmann::json::parse(run.out)["written"].size(), 5u);
  EXPECT_EQ(Slurp(dir.File("t.bin")).size() % 132, 0u);
  EXPECT_THAT(Slurp(dir.File("t.csv")), HasSubstr("duration,x^0,"));
  // A failing export (negative retiming) writes no file at all.
  const CliRun bad = RunCli("export " + Move() + " --csv " + dir.File("u.csv") + " --duration -1");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir.File("u.csv")));
  // Unwritable output: bad input, and nothing half-written anywhere.
  const CliRun unwritable = RunCli("export " + Move() + " --csv /nonexistent/dir/t.csv");
  EXPECT_EQ(unwritable.exit_code, 2);
  ExpectOneLineError(unwritable, "clutterfly export: error: cannot write '/nonexistent/dir/t.csv'");
}

TEST(CliTest, SimulateFlightFailureExitsSix) {
  TempDir dir;
  const CliRun ok = RunCli("simulate " + Move() + " --ideal --json --csv " + dir.File("f.csv"));
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const auto j = nlohmann::json::parse(ok.out);
  EXPECT_EQ(j["passed"], true);
  EXPECT_LT(j["worst_max_error_m"].get<double>(), 0.05);
  EXPECT_THAT(Slurp(dir.File("f.csv")), HasSubstr("t [s],x [m]"));
  // An impossible tracking bound: the flight "fails", exit 6, one line.
  const CliRun fail = RunCli("simulate " + Move() + " --ideal --max-error 1e-6 --quiet");
  EXPECT_EQ(fail.exit_code, 6);
  ExpectOneLineError(fail, "clutterfly simulate: error: tracking error");
  // Too fast to fly: retimed to 40 m/s the rotors cannot follow.
  const CliRun fast = RunCli("simulate " + Move() + " --ideal --speed 40 --quiet");
  EXPECT_EQ(fast.exit_code, 6) << fast.err;
}

TEST(CliTest, QuietSilencesProgress) {
  const CliRun loud = RunCli("simulate " + Move() + " --ideal");
  EXPECT_THAT(loud.err, HasSubstr("simulating the flight"));
  const CliRun quiet = RunCli("simulate " + Move() + " --ideal --quiet");
  EXPECT_EQ(quiet.err, "");
  EXPECT_EQ(quiet.exit_code, 0);
}

#if CLUTTERFLY_HAVE_PLANNER
// A course closed by a wall across the whole bounds: the goal cannot be reached.
std::string WalledCourse(const TempDir& dir) {
  const std::string path = dir.File("walled.yaml");
  FILE* f = std::fopen(path.c_str(), "w");
  std::fputs("bounds: {min: [0, 0, 0], max: [2, 1, 1]}\n"
             "start: [0.2, 0.5, 0.5]\n"
             "goal: [1.8, 0.5, 0.5]\n"
             "obstacles:\n"
             "  - {name: wall, type: box, center: [1, 0.5, 0.5], size: [0.1, 1.4, 1.4]}\n",
             f);
  std::fclose(f);
  return path;
}

TEST(CliTest, PlanCertifiesAndWritesReadableFiles) {
  TempDir dir;
  const CliRun run = RunCli("plan forest --out " + dir.File("t.json") + " --csv " + dir.File("t.csv") +
                            " --speed 1.2 --json --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j["status"], "certified");
  EXPECT_NEAR(j["peak_speed_m_s"].get<double>(), 1.2, 1e-6);
  const auto record = io::ReadTrajectoryJson(dir.File("t.json"));
  ASSERT_TRUE(record.certificate);
  EXPECT_TRUE(record.certificate->certified());
  ASSERT_TRUE(record.environment);
  EXPECT_EQ(record.environment->source, "forest");
  EXPECT_EQ(record.piece_regions.size(), static_cast<size_t>(record.trajectory.num_pieces()));
  const auto csv = io::ReadCrazyswarmCsv(dir.File("t.csv"));
  EXPECT_LT((csv.Position(0.7) - record.trajectory.Position(0.7)).norm(), 1e-9);
  // What plan wrote, simulate reads back (with the recorded environment).
  const CliRun sim = RunCli("simulate " + dir.File("t.json") + " --ideal --json --quiet");
  EXPECT_EQ(sim.exit_code, 0) << sim.err;
  EXPECT_EQ(nlohmann::json::parse(sim.out)["collisions"], 0);
}

TEST(CliTest, PlanOverridesMissionFromTheCommandLine) {
  const CliRun run = RunCli("plan forest --start 0.1,0.5,0.3 --goal 1.4,0.5,0.7 --radius 0.05 --json --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(nlohmann::json::parse(run.out)["status"], "certified");
}

// The certificate's margin over the radius-only inflation is at least the tracking margin: the
// regions were grown, and the pieces certified, against obstacles inflated by radius + margin.
TEST(CliTest, TrackingMarginKeepsThePlanFartherFromTheObstacles) {
  TempDir dir;
  const CliRun run = RunCli("plan poles11 --tracking-margin 0.02 --quiet --out " + dir.File("t.json"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto record = io::ReadTrajectoryJson(dir.File("t.json"));
  EXPECT_NEAR(record.planner["tracking_margin_m"].get<double>(), 0.02, 1e-12);
  // Flown without noise, the sphere of the vehicle's radius keeps clear of the true obstacles
  // by most of the margin (tracking error at the default 1 m/s is below 1 cm).
  const CliRun sim = RunCli("simulate " + dir.File("t.json") + " --ideal --json --quiet");
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  EXPECT_GT(nlohmann::json::parse(sim.out)["min_clearance_m"].get<double>(), 0.01);
  const CliRun bad = RunCli("plan poles11 --tracking-margin -0.01 --quiet");
  EXPECT_EQ(bad.exit_code, 2);
  ExpectOneLineError(bad, "clutterfly plan: error: ");
  EXPECT_THAT(bad.err, HasSubstr("--tracking-margin"));
}

TEST(CliTest, UnreachableGoalExitsThreeAndWritesNothing) {
  TempDir dir;
  const CliRun run = ExpectFailureWritesNothing("plan " + WalledCourse(dir), 3, "clutterfly plan: error: ", dir);
  EXPECT_THAT(run.out, HasSubstr("infeasible"));
  // Exit 3 is proven: the wall closes the free space (the voxel grid of regions/).
  EXPECT_THAT(run.err, HasSubstr("proven: no free path joins route point 0 and route point 1"));
}

TEST(CliTest, TimeLimitWithoutTrajectoryExitsFour) {
  TempDir dir;
  ExpectFailureWritesNothing("plan strings --time-limit 1e-9", 4, "clutterfly plan: error: the time limit", dir);
}

TEST(CliTest, DefaultThrustRangeIsTheDefaultCrazyflies) {
  // planning::PlanSettings spells the default vehicle's range out (planning sits below model).
  const model::ThrustRange range = model::CollectiveThrustRange(model::VehicleParameters{});
  const planning::PlanSettings settings;
  EXPECT_NEAR(settings.vehicle_min_thrust, range.min, 1e-12 * range.min);
  EXPECT_NEAR(settings.vehicle_max_thrust, range.max, 1e-12 * range.max);
  EXPECT_EQ(settings.gravity, model::VehicleParameters{}.gravity);
}

TEST(CliTest, PlanIsTimedWithinProvenLimits) {
  TempDir dir;
  const CliRun slow = RunCli("plan forest --json --quiet --out " + dir.File("slow.json"));
  ASSERT_EQ(slow.exit_code, 0) << slow.err;
  const CliRun fast = RunCli("plan forest --max-speed 2 --json --quiet --out " + dir.File("fast.json"));
  ASSERT_EQ(fast.exit_code, 0) << fast.err;
  const auto s = nlohmann::json::parse(slow.out);
  const auto f = nlohmann::json::parse(fast.out);
  EXPECT_EQ(s["limits"]["binding"], "max_speed");
  EXPECT_LE(s["limits"]["proven_max_speed_m_s"].get<double>(), 1.0);
  EXPECT_LE(f["limits"]["proven_max_speed_m_s"].get<double>(), 2.0);
  EXPECT_LT(f["duration_s"].get<double>(), s["duration_s"].get<double>());
  // The file records the limits and the proven extremes (schema version 2).
  const auto file = nlohmann::json::parse(Slurp(dir.File("fast.json")));
  EXPECT_EQ(file["version"], 2);
  EXPECT_EQ(file["limits"]["max_speed_m_s"], 2.0);
  EXPECT_TRUE(file["limits"]["max_acceleration_m_s2"].is_null());
  EXPECT_GT(file["limits"]["proven"]["max_thrust_m_s2"].get<double>(), 9.81);
  // A tilt limit that binds sets the timing.
  const CliRun tilt = RunCli("plan forest --max-speed 10 --max-tilt 2 --json --quiet");
  ASSERT_EQ(tilt.exit_code, 0) << tilt.err;
  const auto t = nlohmann::json::parse(tilt.out);
  EXPECT_EQ(t["limits"]["binding"], "max_tilt");
  EXPECT_LE(t["limits"]["proven_max_tilt_rad"].get<double>(), 2.0 * M_PI / 180);
  // Bad limits are bad input naming the flag; a timing the limits forbid is infeasible.
  for (const std::string& bad : {std::string("--max-speed -1"), std::string("--max-speed nan"),
                                 std::string("--max-acceleration 0"), std::string("--max-tilt 120"),
                                 std::string("--thrust-margin 0.7")}) {
    const CliRun run = RunCli("plan forest --quiet " + bad);
    EXPECT_EQ(run.exit_code, 2) << bad << ": " << run.err;
    EXPECT_THAT(run.err, HasSubstr(bad.substr(0, bad.find(' ')))) << bad;
  }
  // Durations as decisions: faster than the uniform timing, within the same proven limits.
  const CliRun alloc = RunCli("plan forest --time-allocation --json --quiet");
  ASSERT_EQ(alloc.exit_code, 0) << alloc.err;
  const auto al = nlohmann::json::parse(alloc.out);
  EXPECT_TRUE(al["planner"]["time_allocation"].get<bool>());
  EXPECT_LT(al["duration_s"].get<double>(), s["duration_s"].get<double>());
  EXPECT_LE(al["limits"]["proven_max_speed_m_s"].get<double>(), 1.0);
  EXPECT_EQ(RunCli("plan forest --quiet --time-allocation --time-weight -1").exit_code, 2);
  const CliRun forced = RunCli("plan forest --quiet --speed 30 --out " + dir.File("x.json"));
  EXPECT_EQ(forced.exit_code, 3) << forced.err;
  EXPECT_THAT(forced.err, HasSubstr("outside the limits"));
  EXPECT_FALSE(std::filesystem::exists(dir.File("x.json")));
}

TEST(CliTest, CertificateFailureExitsFive) {
  TempDir dir;
  // Demanding 5 cm from every region face beyond the inflation: the plan touches its faces.
  const CliRun run = ExpectFailureWritesNothing("plan forest --require-margin 0.05", 5,
                                                "clutterfly plan: error: certificate failed: ", dir);
  EXPECT_THAT(run.err, HasSubstr("required margin 0.05 m"));
}
// A field of two staggered walls in a 3 x 1.3 x 1 m box, moved by `offset` metres along every
// axis, written as YAML with no mission (bounds, start and goal then come from the flags or
// from the obstacles).
std::string StaggeredWalls(const TempDir& dir, double offset, const std::string& name = "walls.yaml") {
  const std::string path = dir.File(name);
  auto at = [offset](double x, double y, double z) {
    return "[" + std::to_string(x + offset) + ", " + std::to_string(y + offset) + ", " +
           std::to_string(z + offset) + "]";
  };
  FILE* f = std::fopen(path.c_str(), "w");
  std::fputs(("obstacles:\n"
              "  - {name: a, type: box, center: " + at(1.0, 0.3, 0.5) + ", size: [0.1, 0.6, 1.0]}\n"
              "  - {name: b, type: box, center: " + at(2.0, 1.0, 0.5) + ", size: [0.1, 0.6, 1.0]}\n")
                 .c_str(),
             f);
  std::fclose(f);
  return path;
}

// Issue 18 item 4: with --env the mission recorded in the plan (radius, bounds, start, goal)
// is kept; a flag still overrides it.
TEST(CliTest, EnvKeepsThePlansMission) {
  TempDir dir;
  const std::string field = StaggeredWalls(dir, 0.0);
  const CliRun plan = RunCli("plan " + field + " --radius 0.07 --bounds 0,0,0,3,1.3,1 --start 0.3,0.65,0.5 "
                             "--goal 2.7,0.65,0.5 --quiet --out " + dir.File("t.json"));
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  auto expect_mission = [](const nlohmann::json& env, double radius, const std::string& what) {
    EXPECT_DOUBLE_EQ(env["vehicle_radius_m"].get<double>(), radius) << what;
    EXPECT_EQ(env["bounds"]["min"], nlohmann::json::array({0.0, 0.0, 0.0})) << what;
    EXPECT_EQ(env["bounds"]["max"], nlohmann::json::array({3.0, 1.3, 1.0})) << what;
    EXPECT_EQ(env["start"], nlohmann::json::array({0.3, 0.65, 0.5})) << what;
    EXPECT_EQ(env["goal"], nlohmann::json::array({2.7, 0.65, 0.5})) << what;
    EXPECT_DOUBLE_EQ(env["tracking_margin_m"].get<double>(), 0.01) << what;
  };
  const CliRun report = RunCli("report " + dir.File("t.json") + " --env " + field + " --no-sim --json --quiet -o " +
                               dir.File("r.html"));
  ASSERT_EQ(report.exit_code, 0) << report.err;
  expect_mission(nlohmann::json::parse(report.out)["environment"], 0.07, "report --env");
  const CliRun with_env = RunCli("simulate " + dir.File("t.json") + " --env " + field + " --ideal --json --quiet");
  ASSERT_EQ(with_env.exit_code, 0) << with_env.err;
  const auto sim = nlohmann::json::parse(with_env.out);
  expect_mission(sim["environment"], 0.07, "simulate --env");
  const CliRun maxspeed = RunCli("maxspeed " + dir.File("t.json") + " --env " + field + " --runs 1 --json --quiet");
  ASSERT_EQ(maxspeed.exit_code, 0) << maxspeed.err;
  expect_mission(nlohmann::json::parse(maxspeed.out)["environment"], 0.07, "maxspeed --env");
  // The same flight judged as without --env (the recorded environment): the same clearance.
  const CliRun without = RunCli("simulate " + dir.File("t.json") + " --ideal --json --quiet");
  ASSERT_EQ(without.exit_code, 0) << without.err;
  EXPECT_DOUBLE_EQ(sim["min_clearance_m"].get<double>(),
                   nlohmann::json::parse(without.out)["min_clearance_m"].get<double>());
  // A flag overrides the recorded value, and only that one.
  const CliRun radius = RunCli("simulate " + dir.File("t.json") + " --env " + field +
                               " --radius 0.05 --ideal --json --quiet");
  ASSERT_EQ(radius.exit_code, 0) << radius.err;
  const auto r = nlohmann::json::parse(radius.out);
  EXPECT_DOUBLE_EQ(r["environment"]["vehicle_radius_m"].get<double>(), 0.05);
  EXPECT_EQ(r["environment"]["start"], nlohmann::json::array({0.3, 0.65, 0.5}));
  EXPECT_NEAR(r["min_clearance_m"].get<double>(), sim["min_clearance_m"].get<double>() + 0.02, 1e-9);
}

// Issue 18 item 5: the same field 1 km from the origin plans, and gives the trajectory at the
// origin moved by the offset (to 1e-6 of the field's 3.4 m size).
TEST(CliTest, AFieldFarFromTheOriginPlansAsAtTheOrigin) {
  TempDir dir;
  std::vector<Eigen::MatrixXd> points[2];
  const double offsets[2] = {0.0, 1000.0};
  for (int k = 0; k < 2; ++k) {
    const double o = offsets[k];
    const std::string field = StaggeredWalls(dir, o, "walls" + std::to_string(k) + ".yaml");
    auto v = [o](double x, double y, double z) {
      return std::to_string(x + o) + "," + std::to_string(y + o) + "," + std::to_string(z + o);
    };
    const std::string out = dir.File("far" + std::to_string(k) + ".json");
    const CliRun run = RunCli("plan " + field + " --bounds " + v(0, 0, 0) + "," + v(3, 1.3, 1) + " --start " +
                              v(0.3, 0.65, 0.5) + " --goal " + v(2.7, 0.65, 0.5) + " --quiet --out " + out);
    ASSERT_EQ(run.exit_code, 0) << "offset " << o << ": " << run.err;
    const auto record = io::ReadTrajectoryJson(out);
    ASSERT_TRUE(record.certificate && record.certificate->certified());
    points[k] = record.trajectory.all_control_points();
  }
  ASSERT_EQ(points[0].size(), points[1].size());
  double worst = 0.0;
  for (size_t j = 0; j < points[0].size(); ++j) {
    worst = std::max(worst, (points[1][j].leftCols<3>().array() - 1000.0 - points[0][j].leftCols<3>().array())
                                .abs()
                                .maxCoeff());
  }
  EXPECT_LT(worst, 1e-6 * 3.4);
}

// Issue 18 item 3. A 40-piece plan record written by the test: a rest-to-rest move along x
// (x(u) = 0.3 + 1.9 (35u^4 - 84u^5 + 70u^6 - 20u^7), y, z fixed) cut into 40 pieces by Taylor
// shifts, in one box region clear of the field's only obstacle. `region_max_x` past 2.8 makes the
// region overlap the inflated obstacle, which the certificate must catch.
std::string LongPlan(const TempDir& dir, double region_max_x, const std::string& name) {
  const std::string field = dir.File("corner.yaml");
  FILE* f = std::fopen(field.c_str(), "w");
  std::fputs("bounds: {min: [0, 0, 0], max: [3, 1.3, 1]}\nstart: [0.3, 0.65, 0.5]\ngoal: [2.2, 0.65, 0.5]\n"
             "vehicle_radius: 0.07\nobstacles:\n"
             "  - {name: c, type: box, center: [2.9, 1.2, 0.9], size: [0.05, 0.05, 0.05]}\n",
             f);
  std::fclose(f);
  const int n = 40;
  const double total = 8.0;
  const double a[8] = {0, 0, 0, 0, 35, -84, 70, -20};  // in u = t / total
  std::vector<double> durations(n, total / n);
  std::vector<Eigen::MatrixXd> coefficients;
  for (int j = 0; j < n; ++j) {
    const double t0 = j * total / n;
    Eigen::MatrixXd c = Eigen::MatrixXd::Zero(8, 3);
    for (int m = 0; m < 8; ++m) {
      for (int k = 0; k <= m; ++k) {
        const double binomial = std::tgamma(m + 1) / (std::tgamma(k + 1) * std::tgamma(m - k + 1));
        c(k, 0) += 1.9 * a[m] * binomial * std::pow(t0, m - k) / std::pow(total, m);
      }
    }
    c(0, 0) += 0.3;
    c(0, 1) = 0.65;
    c(0, 2) = 0.5;
    coefficients.push_back(c);
  }
  io::TrajectoryRecord r;
  r.trajectory = trajectory::PiecewisePolynomial::FromMonomial(durations, coefficients);
  r.piece_regions.assign(n, 0);
  io::EnvironmentReference env;
  env.source = field;
  env.vehicle_radius = 0.07;
  env.start = Eigen::Vector3d(0.3, 0.65, 0.5);
  env.goal = Eigen::Vector3d(2.2, 0.65, 0.5);
  env.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(3, 1.3, 1));
  r.environment = env;
  const geometry::HPolytope box =
      geometry::HPolytope::FromBox(Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(region_max_x, 1.3, 1)));
  io::RegionRecord region;
  region.A = box.A();
  region.b = box.b();
  r.regions.push_back(region);
  io::CertificateRecord cert;
  cert.status = "certified";
  r.certificate = cert;
  io::LimitsRecord limits;
  limits.max_speed = 1.0;
  limits.min_thrust = 6.0;
  limits.max_thrust = 19.0;
  r.limits = limits;
  r.planner["tracking_margin_m"] = 0.01;
  r.planner["required_margin_m"] = 0.0;
  const std::string path = dir.File(name);
  io::WriteTrajectoryJson(path, r);
  return path;
}

TEST(CliTest, ExportsBeyondTheFirmwareMemory) {
  TempDir dir;
  const std::string plan = LongPlan(dir, 2.5, "t.json");
  const auto record = io::ReadTrajectoryJson(plan);
  // Above 31 pieces a CSV is refused, with the reason and the remedy, and nothing is written.
  const CliRun refused = RunCli("export " + plan + " --csv " + dir.File("t.csv") + " --poly4d " + dir.File("u.poly4d"));
  EXPECT_EQ(refused.exit_code, 2) << refused.err;
  ExpectOneLineError(refused, "clutterfly export: error: --csv: the trajectory has 40 pieces, but the Crazyflie's "
                              "trajectory memory holds at most 31");
  EXPECT_THAT(refused.err, HasSubstr("--csv-split"));
  EXPECT_FALSE(std::filesystem::exists(dir.File("t.csv")));
  EXPECT_FALSE(std::filesystem::exists(dir.File("u.poly4d")));
  // Split: parts of 31 and 9 pieces, at rest where they meet, certified and within the limits.
  const CliRun split = RunCli("export " + plan + " --csv " + dir.File("t.csv") + " --csv-split --poly4d " +
                              dir.File("t.poly4d") + " --poly4d-split --compressed " + dir.File("t.cmp") + " --json");
  ASSERT_EQ(split.exit_code, 0) << split.err;
  EXPECT_FALSE(std::filesystem::exists(dir.File("t.csv")));
  const auto part1 = io::ReadCrazyswarmCsv(dir.File("t.part1.csv"));
  const auto part2 = io::ReadCrazyswarmCsv(dir.File("t.part2.csv"));
  ASSERT_EQ(part1.num_pieces(), 31);
  ASSERT_EQ(part2.num_pieces(), 9);
  EXPECT_FALSE(std::filesystem::exists(dir.File("t.part3.csv")));
  const Eigen::Vector3d knot = record.trajectory.EvaluatePiece(31, 0.0).head<3>();
  EXPECT_LT((part1.Position(part1.total_duration()) - knot).norm(), 1e-9);
  EXPECT_LT((part2.Position(0.0) - knot).norm(), 1e-9);
  for (int order = 1; order <= 3; ++order) {
    EXPECT_LT(part1.Position(part1.total_duration(), order).norm(), 1e-6) << order;
    EXPECT_LT(part2.Position(0.0, order).norm(), 1e-6) << order;
  }
  // Away from the boundary the parts are the plan: the same point at the same time.
  EXPECT_LT((part1.Position(2.0) - record.trajectory.Position(2.0)).norm(), 1e-9);
  // Within the speed limit by sampling, both parts.
  for (const auto* part : {&part1, &part2}) {
    for (int i = 0; i <= 2000; ++i) {
      EXPECT_LE(part->Position(part->total_duration() * i / 2000.0, 1).norm(), 1.0 + 1e-6);
    }
  }
  EXPECT_EQ(Slurp(dir.File("t.part1.poly4d")).size(), 31u * 132u);
  EXPECT_EQ(Slurp(dir.File("t.part2.poly4d")).size(), 9u * 132u);
  // Compressed: the whole plan in one file: a 3-byte header a piece, 14 bytes for x where it
  // moves by more than the rounding (all but the slowest pieces at the two ends), none for y, z.
  const size_t compressed = Slurp(dir.File("t.cmp")).size();
  EXPECT_EQ((compressed - 8 - 40 * 3) % 14, 0u);
  EXPECT_LE(compressed, 8u + 40u * 17u);
  EXPECT_GE(compressed, 8u + 40u * 3u + 30u * 14u);
  // A region that overlaps the inflated obstacle: the split's certificate fails, exit 5, and no
  // part is written.
  const std::string bad = LongPlan(dir, 3.0, "bad.json");
  const CliRun failed = RunCli("export " + bad + " --csv " + dir.File("b.csv") + " --csv-split --quiet");
  EXPECT_EQ(failed.exit_code, 5) << failed.err;
  ExpectOneLineError(failed, "clutterfly export: error: splitting the trajectory into parts that end at rest failed");
  EXPECT_FALSE(std::filesystem::exists(dir.File("b.part1.csv")));
  // A Crazyswarm CSV input has no regions to prove a split with: bad input.
  const CliRun csv_input = RunCli("export " + dir.File("t.part1.csv") + " --compressed " + dir.File("c.cmp") + " --quiet");
  EXPECT_EQ(csv_input.exit_code, 2) << csv_input.err;
}

// Issue 18 item 1: the report compares the controllers on the same runs; each row is what
// `simulate --controller` reports for that controller on its own.
TEST(CliTest, ReportComparesTheControllersOnTheSameRuns) {
  TempDir dir;
  ASSERT_EQ(RunCli("plan forest --quiet --out " + dir.File("t.json")).exit_code, 0);
  const CliRun report = RunCli("report " + dir.File("t.json") + " --json --quiet -o " + dir.File("r.html"));
  if (report.exit_code == 2 && report.err.find("assets") != std::string::npos) {
    GTEST_SKIP() << "no report assets: " << report.err;
  }
  ASSERT_EQ(report.exit_code, 0) << report.err;
  const auto j = nlohmann::json::parse(report.out);
  ASSERT_EQ(j["controllers"].size(), 3u);
  const char* names[] = {"tvlqr", "mellinger", "pid"};
  for (int i = 0; i < 3; ++i) {
    const auto& row = j["controllers"][i];
    EXPECT_EQ(row["controller"], names[i]);
    ASSERT_EQ(row["flown"], true);
    const CliRun sim = RunCli("simulate " + dir.File("t.json") + " --json --quiet --controller " + names[i]);
    ASSERT_EQ(sim.exit_code, 0) << names[i] << ": " << sim.err;
    EXPECT_EQ(row["worst_max_error_m"], nlohmann::json::parse(sim.out)["worst_max_error_m"]) << names[i];
  }
  EXPECT_EQ(j["controllers"][0]["worst_max_error_m"], j["flight"]["worst_max_error_m"]);
  EXPECT_THAT(Slurp(dir.File("r.html")), HasSubstr("Controllers compared"));
}

#endif

TEST(CliTest, InternalErrorsExitOne) {
  // The documented self-test hook makes a command throw an exception nobody expects.
  const CliRun run = RunCli("courses", "", "CLUTTERFLY_TEST_INTERNAL_ERROR=1");
  EXPECT_EQ(run.exit_code, 1);
  ExpectOneLineError(run, "clutterfly courses: internal error: ");
}

// Issue 18 item 1: --controller picks who tracks; the default is today's TVLQR.
TEST(CliTest, ControllerFlagFliesOnBoardAndRejectsUnknownNames) {
  for (const char* name : {"mellinger", "pid"}) {
    const CliRun run = RunCli("simulate " + Move() + " --ideal --json --quiet --controller " + name);
    ASSERT_EQ(run.exit_code, 0) << name << ": " << run.err;
    const auto j = nlohmann::json::parse(run.out);
    EXPECT_EQ(j["controller"], name);
    EXPECT_EQ(j["diverged"], 0);
    EXPECT_LT(j["worst_max_error_m"].get<double>(), 0.5) << name;  // PID lags by about v / 2
  }
  const CliRun tvlqr = RunCli("simulate " + Move() + " --ideal --json --quiet");
  ASSERT_EQ(tvlqr.exit_code, 0);
  EXPECT_FALSE(nlohmann::json::parse(tvlqr.out).contains("controller"));
  for (const std::string& args : {std::string("simulate ") + Move() + " --controller lqr",
                                  std::string("maxspeed ") + Move() + " --controller lqr"}) {
    const CliRun bad = RunCli(args);
    EXPECT_EQ(bad.exit_code, 2) << args << ": " << bad.err;
    ExpectOneLineError(bad, "clutterfly");
  }
}

// Issue 16 item 6: a goal 0.108 m out of a rotated box's corner, radius 0.072 m and the default
// 1 cm tracking margin. Face shifting reaches 0.082 sqrt 3 = 0.142 m there and refuses the goal;
// the default bevel inflation (within 1.15 x 0.082 = 0.094 m) plans, and the plan keeps the
// vehicle sphere off the true box by the exact distance (Wolfe), sampled along the trajectory.
TEST(CliTest, BevelInflationPlansToAGoalNearARotatedBoxCorner) {
#if CLUTTERFLY_HAVE_PLANNER
  TempDir dir;
  const Eigen::Vector3d rpy(0.3, 0.5, 0.7);
  const Eigen::Vector3d center(0.8, 0.6, 0.5);
  const Eigen::Vector3d size(0.3, 0.2, 0.4);
  const environment::Obstacle box = environment::MakeBox("crate", center, size, rpy);
  const Eigen::Matrix3d R = environment::RotationFromRpy(rpy);
  const Eigen::Vector3d goal =
      center + R * (0.5 * size) + 0.108 * (R * Eigen::Vector3d::Ones().normalized());
  ASSERT_NEAR(geometry::ClosestPointInHull(box.hull.vertices(), goal).distance, 0.108, 1e-9);
  char yaml[800];
  std::snprintf(yaml, sizeof(yaml),
                "vehicle_radius: 0.072\nbounds: {min: [0, 0, 0], max: [1.6, 1.4, 1.3]}\n"
                "start: [0.15, 0.15, 0.3]\ngoal: [%.17g, %.17g, %.17g]\nobstacles:\n"
                "  - {name: crate, type: box, center: [0.8, 0.6, 0.5], size: [0.3, 0.2, 0.4], "
                "rpy: [0.3, 0.5, 0.7]}\n",
                goal.x(), goal.y(), goal.z());
  {
    std::ofstream(dir.File("field.yaml")) << yaml;
  }
  const CliRun faces = RunCli("plan " + dir.File("field.yaml") + " --inflation faces --quiet --out " + dir.File("f.json"));
  EXPECT_EQ(faces.exit_code, 2) << faces.err;
  EXPECT_THAT(faces.err, HasSubstr("lies inside inflated obstacle 'crate'"));
  EXPECT_THAT(faces.err, HasSubstr("'--inflation bevel' keeps more room at edges and corners"));
  EXPECT_FALSE(std::filesystem::exists(dir.File("f.json")));
  const CliRun bevel = RunCli("plan " + dir.File("field.yaml") + " --threads 1 --quiet --out " + dir.File("b.json"));
  ASSERT_EQ(bevel.exit_code, 0) << bevel.err;
  const io::TrajectoryRecord record = io::ReadTrajectoryJson(dir.File("b.json"));
  EXPECT_EQ(record.planner.at("inflation"), "bevel");
  EXPECT_EQ(record.planner.at("inflation_tolerance"), 0.15);
  const trajectory::PiecewisePolynomial& t = record.trajectory;
  double closest = 1e9;
  for (int i = 0; i <= 4000; ++i) {
    const Eigen::Vector3d p = t.Evaluate(t.total_duration() * i / 4000.0).head<3>();
    closest = std::min(closest, geometry::ClosestPointInHull(box.hull.vertices(), p).distance);
  }
  EXPECT_GE(closest, 0.072);
  EXPECT_LE((t.Evaluate(t.total_duration()).head<3>() - goal).norm(), 1e-9);
  // Bad values name the flag, exit 2.
  const CliRun tolerance = RunCli("plan " + dir.File("field.yaml") + " --inflation-tolerance 5 --quiet");
  EXPECT_EQ(tolerance.exit_code, 2);
  EXPECT_THAT(tolerance.err, HasSubstr("--inflation-tolerance"));
  const CliRun method = RunCli("plan " + dir.File("field.yaml") + " --inflation ball --quiet");
  EXPECT_EQ(method.exit_code, 2);
  EXPECT_THAT(method.err, HasSubstr("--inflation"));
#else
  GTEST_SKIP() << "built without the planner";
#endif
}

// Issue 14: the default body-rate limit. Without it the time allocation on walls makes a first
// piece of 38 ms with a proven jerk of 929 m/s^3 (body rate 147 rad/s), which the simulated
// vehicle does not follow (all runs diverged); with it the same command's plan is proven within
// 10 rad/s and flies. `--max-body-rate inf` lifts the limit.
TEST(CliTest, DefaultBodyRateLimitKeepsTimeAllocatedPlansFlyable) {
#if CLUTTERFLY_HAVE_PLANNER
  TempDir dir;
  const CliRun plan = RunCli("plan walls --time-allocation --json --quiet --out " + dir.File("a.json"));
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  const auto p = nlohmann::json::parse(plan.out);
  EXPECT_EQ(p["limits"]["max_body_rate_rad_s"].get<double>(), 10.0);
  EXPECT_LE(p["limits"]["proven_max_body_rate_rad_s"].get<double>(), 10.0);
  EXPECT_TRUE(p["planner"]["time_allocation"].get<bool>());
  const CliRun fly = RunCli("simulate " + dir.File("a.json") + " --runs 2 --json --quiet");
  EXPECT_EQ(fly.exit_code, 0) << fly.err;
  const auto s = nlohmann::json::parse(fly.out);
  EXPECT_EQ(s["diverged"], 0);
  EXPECT_EQ(s["collisions"], 0);
  EXPECT_LT(s["worst_max_error_m"].get<double>(), 0.02);
  const CliRun free = RunCli("plan walls --max-body-rate inf --json --quiet");
  ASSERT_EQ(free.exit_code, 0) << free.err;
  EXPECT_TRUE(nlohmann::json::parse(free.out)["limits"]["max_body_rate_rad_s"].is_null());
#else
  GTEST_SKIP() << "built without the planner";
#endif
}

// Issue 14 item 2: jerk and body-rate limits, proven and recorded; bad values name the flag; a
// timing they forbid is infeasible naming the limit.
TEST(CliTest, JerkAndBodyRateLimitsAreProvenAndRecorded) {
  TempDir dir;
  const CliRun free = RunCli("plan forest --json --quiet");
  ASSERT_EQ(free.exit_code, 0) << free.err;
  const auto f = nlohmann::json::parse(free.out);
  const double free_jerk = f["limits"]["proven_max_jerk_m_s3"].get<double>();
  ASSERT_GT(free_jerk, 0.0);
  const std::string limit_text = std::to_string(free_jerk / 8);
  const double limit = std::stod(limit_text);
  const CliRun jerk = RunCli("plan forest --max-jerk " + limit_text + " --json --quiet --out " + dir.File("j.json"));
  ASSERT_EQ(jerk.exit_code, 0) << jerk.err;
  const auto j = nlohmann::json::parse(jerk.out);
  EXPECT_EQ(j["limits"]["binding"], "max_jerk");
  EXPECT_LE(j["limits"]["proven_max_jerk_m_s3"].get<double>(), limit);
  EXPECT_GT(j["duration_s"].get<double>(), f["duration_s"].get<double>());
  // The file records the limit and its proof; the trajectory read back is within it (proven
  // again here) and its sampled jerk is below it.
  const io::TrajectoryRecord rec = io::ReadTrajectoryJson(dir.File("j.json"));
  ASSERT_TRUE(rec.limits);
  EXPECT_DOUBLE_EQ(rec.limits->max_jerk, limit);
  planning::DynamicLimits l;
  l.max_jerk = limit;
  EXPECT_TRUE(planning::ProveDynamicLimits(rec.trajectory, l, 1e-9).within);
  const CliRun rate = RunCli("plan forest --max-body-rate 0.5 --json --quiet");
  ASSERT_EQ(rate.exit_code, 0) << rate.err;
  const auto r = nlohmann::json::parse(rate.out);
  EXPECT_EQ(r["limits"]["binding"], "max_body_rate");
  EXPECT_LE(r["limits"]["proven_max_body_rate_rad_s"].get<double>(), 0.5);
  for (const std::string& bad : {std::string("--max-jerk -1"), std::string("--max-jerk nan"),
                                 std::string("--max-body-rate 0"), std::string("--max-body-rate nan")}) {
    const CliRun run = RunCli("plan forest --quiet " + bad);
    EXPECT_EQ(run.exit_code, 2) << bad << ": " << run.err;
    EXPECT_THAT(run.err, HasSubstr(bad.substr(0, bad.find(' ')))) << bad;
    const CliRun ms = RunCli("maxspeed " + Move() + " --quiet " + bad);
    EXPECT_EQ(ms.exit_code, 2) << bad << ": " << ms.err;
    EXPECT_THAT(ms.err, HasSubstr(bad.substr(0, bad.find(' ')))) << bad;
  }
  // A thrust floor that cannot hold hover: the vehicle named, exit 2.
  const CliRun hover = RunCli("maxspeed " + Move() + " --quiet --thrust-margin 0.49");
  EXPECT_EQ(hover.exit_code, 2) << hover.err;
  EXPECT_THAT(hover.err, HasSubstr("could not hold hover"));
  const CliRun forced = RunCli("plan forest --quiet --max-speed 10 --duration 2 --max-jerk 0.5 --out " + dir.File("x.json"));
  EXPECT_EQ(forced.exit_code, 3) << forced.err;
  EXPECT_THAT(forced.err, HasSubstr("max_jerk"));
  EXPECT_FALSE(std::filesystem::exists(dir.File("x.json")));
}

// Issue 14 item 4: maxspeed searches the limits (time-optimal plans of the same assignment under
// scaled limits, certified, flown) beside the uniform retime, and writes the faster one.
TEST(CliTest, MaxSpeedSearchesTheLimitsAndBeatsTheUniformRetime) {
  TempDir dir;
  const std::string field = StaggeredWalls(dir, 0.0);
  const CliRun plan = RunCli("plan " + field + " --radius 0.07 --bounds 0,0,0,3,1.3,1 --start 0.3,0.65,0.5 "
                             "--goal 2.7,0.65,0.5 --quiet --out " + dir.File("t.json"));
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  const CliRun run = RunCli("maxspeed " + dir.File("t.json") + " --runs 1 --ideal --tolerance 0.1 --json --quiet --out " +
                            dir.File("fast.json"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto j = nlohmann::json::parse(run.out);
  const auto& ls = j["limits_search"];
  ASSERT_TRUE(ls["run"].get<bool>()) << ls.dump();
  ASSERT_TRUE(ls["found"].get<bool>()) << ls.dump();
  const double best = ls["duration_s"].get<double>();
  // The answer is the shortest passing candidate; every failing one was faster still.
  for (const auto& c : ls["candidates"]) {
    if (c["passed"].get<bool>()) {
      EXPECT_GE(c["duration_s"].get<double>(), best * (1 - 1e-12));
    }
  }
  ASSERT_GT(j["duration_s"].get<double>(), 0.0);
  EXPECT_NEAR(ls["time_saved_s"].get<double>(), j["duration_s"].get<double>() - best, 1e-9);
  EXPECT_LT(best, j["duration_s"].get<double>()) << "the limits search found nothing faster than the uniform retime";
  EXPECT_EQ(j["best"], "limits");
  // The plan written: certified and within its recorded limits (proven again here), of the
  // same route, and it flies as the search said (simulate, the same seed and noise).
  const io::TrajectoryRecord rec = io::ReadTrajectoryJson(dir.File("fast.json"));
  ASSERT_TRUE(rec.certificate && rec.certificate->certified());
  ASSERT_TRUE(rec.limits);
  planning::DynamicLimits l;
  l.max_speed = rec.limits->max_speed;
  l.max_acceleration = rec.limits->max_acceleration;
  l.min_thrust = rec.limits->min_thrust;
  l.max_thrust = rec.limits->max_thrust;
  l.max_tilt = rec.limits->max_tilt;
  l.max_jerk = rec.limits->max_jerk;
  l.max_body_rate = rec.limits->max_body_rate;
  EXPECT_TRUE(planning::ProveDynamicLimits(rec.trajectory, l, 1e-9).within);
  EXPECT_NEAR(rec.trajectory.total_duration(), best, 1e-9);
  const io::TrajectoryRecord original = io::ReadTrajectoryJson(dir.File("t.json"));
  EXPECT_EQ(rec.piece_regions, original.piece_regions);
  EXPECT_LT((rec.trajectory.Evaluate(rec.trajectory.total_duration()) - original.trajectory.Evaluate(
                 original.trajectory.total_duration())).head<3>().norm(), 1e-6);
  const CliRun fly = RunCli("simulate " + dir.File("fast.json") + " --ideal --max-error 0.05 --json --quiet");
  EXPECT_EQ(fly.exit_code, 0) << fly.err;
  EXPECT_NEAR(nlohmann::json::parse(fly.out)["worst_max_error_m"].get<double>(), ls["worst_max_error_m"].get<double>(),
              1e-9);
  // --search uniform is today's search alone; a CSV has no regions: the limits search says why.
  const CliRun uniform = RunCli("maxspeed " + dir.File("t.json") +
                                " --runs 1 --ideal --tolerance 0.1 --search uniform --json --quiet");
  ASSERT_EQ(uniform.exit_code, 0) << uniform.err;
  const auto u = nlohmann::json::parse(uniform.out);
  EXPECT_FALSE(u["limits_search"]["run"].get<bool>());
  EXPECT_DOUBLE_EQ(u["duration_s"].get<double>(), j["duration_s"].get<double>());
  const CliRun csv = RunCli("maxspeed " + Move() + " --runs 1 --ideal --json --quiet");
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  EXPECT_FALSE(nlohmann::json::parse(csv.out)["limits_search"]["run"].get<bool>());
}

// The allocation over split pieces: twice the pieces, each recorded in its piece's region,
// certified, within the proven limits, and on walls faster than without the split (one piece per
// region is what held walls back, bench/results/limits.md). Measured with face shifting, which
// the test pins: with the bevel inflation's regions the whole pieces already reach 2.83 s on
// walls (2.94 s with faces) and the split gains nothing there.
TEST(CliTest, TimeAllocationSplitDoublesThePiecesAndIsFasterOnWalls) {
  TempDir dir;
  const CliRun whole = RunCli("plan walls --inflation faces --time-allocation --json --quiet");
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  const CliRun split = RunCli("plan walls --inflation faces --time-allocation --time-allocation-split --json --quiet --out " +
                              dir.File("s.json"));
  ASSERT_EQ(split.exit_code, 0) << split.err;
  const auto w = nlohmann::json::parse(whole.out);
  const auto s = nlohmann::json::parse(split.out);
  EXPECT_EQ(s["pieces"].get<int>(), 2 * w["pieces"].get<int>());
  EXPECT_EQ(s["certificate"]["status"], "certified");
  EXPECT_LT(s["duration_s"].get<double>(), w["duration_s"].get<double>());
  EXPECT_LE(s["limits"]["proven_max_speed_m_s"].get<double>(), 1.0);
  const auto& wr = w["piece_regions"];
  const auto& sr = s["piece_regions"];
  ASSERT_EQ(sr.size(), 2 * wr.size());
  for (size_t j = 0; j < sr.size(); ++j) EXPECT_EQ(sr[j], wr[j / 2]) << j;
  // The file reads back and its pieces fly (the certificate is checked again by export's split
  // machinery elsewhere; here the record's own consistency).
  const io::TrajectoryRecord rec = io::ReadTrajectoryJson(dir.File("s.json"));
  EXPECT_EQ(static_cast<int>(rec.piece_regions.size()), rec.trajectory.num_pieces());
}

TEST(CliTest, TimeAllocationDegreeRaisesTheDegreeAndIsProvenOnForest) {
  // --time-allocation-degree 2: degree-7 pieces, certified, proven within the speed limit, the
  // file read back with its degree; shorter than the quintic allocation on forest (measured
  // 1.64 s against 1.77 s); a degree out of 0..4 is exit 2 naming the flag.
  TempDir dir;
  const CliRun quintic = RunCli("plan forest --time-allocation --json --quiet");
  ASSERT_EQ(quintic.exit_code, 0) << quintic.err;
  const CliRun raised = RunCli("plan forest --time-allocation --time-allocation-degree 2 --json --quiet --out " +
                               dir.File("d.json"));
  ASSERT_EQ(raised.exit_code, 0) << raised.err;
  const auto q = nlohmann::json::parse(quintic.out);
  const auto r = nlohmann::json::parse(raised.out);
  EXPECT_EQ(q["degree"].get<int>(), 5);
  EXPECT_EQ(r["degree"].get<int>(), 7);
  EXPECT_EQ(r["certificate"]["status"], "certified");
  EXPECT_TRUE(r["planner"]["time_allocation"].get<bool>());
  EXPECT_LE(r["limits"]["proven_max_speed_m_s"].get<double>(), 1.0);
  EXPECT_LT(r["duration_s"].get<double>(), q["duration_s"].get<double>());
  const io::TrajectoryRecord rec = io::ReadTrajectoryJson(dir.File("d.json"));
  EXPECT_EQ(rec.trajectory.degree(), 7);
  const CliRun bad = RunCli("plan forest --time-allocation --time-allocation-degree 5 --quiet");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, ::testing::HasSubstr("--time-allocation-degree"));
}

}  // namespace
}  // namespace clutterfly::cli
