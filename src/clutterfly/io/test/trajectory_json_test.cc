#include "clutterfly/io/trajectory_json.h"
#include "clutterfly/io/atomic_file.h"

#include <cmath>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/testing/test_utils.h"
#include "random_trajectory.h"

namespace clutterfly::io {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using clutterfly::testing::TempDirectory;
using clutterfly::testing::ThrowMessage;
using testing::RandomTrajectory;
using Json = nlohmann::ordered_json;

TrajectoryRecord FullRecord() {
  TrajectoryRecord r;
  r.trajectory = RandomTrajectory(3, 5, 4, 51);
  r.piece_regions = {0, 1, 1};
  EnvironmentReference env;
  env.source = "strings";
  env.name = "strings";
  env.vehicle_radius = 0.06;
  env.start = {0.1, 0.2, 0.3};
  env.goal = {0.9, 0.8, 0.7};
  env.waypoints = {{0.5, 0.5, 0.5}};
  env.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1.2));
  r.environment = env;
  CertificateRecord cert;
  cert.status = "certified";
  cert.min_margin = 0.0012;
  cert.pieces_checked = 3;
  cert.faces_checked = 40;
  r.certificate = cert;
  r.planner["status"] = "optimal";
  r.planner["nodes"] = 17;
  r.planner["gap"] = 0.0;
  RegionRecord a;
  a.A = Eigen::MatrixX3d::Identity(3, 3);
  a.b = Eigen::Vector3d(1, 2, 3);
  a.C = Eigen::Matrix3d::Identity() * 0.1;
  a.d = {0.2, 0.2, 0.2};
  a.seed = {0.2, 0.2, 0.2};
  a.seed_kind = "start";
  r.regions = {a, a};
  return r;
}

TEST(TrajectoryJsonTest, RoundTripsEveryField) {
  TempDirectory dir;
  const TrajectoryRecord r = FullRecord();
  WriteTrajectoryJson(dir.File("t.json"), r);
  const TrajectoryRecord b = ReadTrajectoryJson(dir.File("t.json"));
  ASSERT_EQ(b.trajectory.num_pieces(), 3);
  for (int j = 0; j < 3; ++j) {
    EXPECT_EQ(b.trajectory.control_points(j), r.trajectory.control_points(j));  // bit-exact
    EXPECT_EQ(b.trajectory.duration(j), r.trajectory.duration(j));
  }
  EXPECT_THAT(b.piece_regions, ElementsAre(0, 1, 1));
  ASSERT_TRUE(b.environment);
  EXPECT_EQ(b.environment->source, "strings");
  EXPECT_EQ(b.environment->vehicle_radius, 0.06);
  EXPECT_EQ(b.environment->start, r.environment->start);
  EXPECT_EQ(b.environment->waypoints.size(), 1u);
  EXPECT_EQ(b.environment->bounds.max(), r.environment->bounds.max());
  ASSERT_TRUE(b.certificate);
  EXPECT_TRUE(b.certificate->certified());
  EXPECT_EQ(b.certificate->min_margin, 0.0012);
  EXPECT_EQ(b.certificate->faces_checked, 40);
  EXPECT_EQ(b.planner["status"], "optimal");
  EXPECT_EQ(b.planner["nodes"], 17);
  ASSERT_EQ(b.regions.size(), 2u);
  EXPECT_EQ(b.regions[1].b, r.regions[1].b);
  EXPECT_EQ(b.regions[1].C, r.regions[1].C);
  EXPECT_EQ(b.regions[0].seed_kind, "start");
  EXPECT_FALSE(b.limits);  // none written, none read
}

TEST(TrajectoryJsonTest, LoadOptionsRoundTripAndDefaultsAreNotWritten) {
  TempDirectory dir;
  TrajectoryRecord r = FullRecord();
  WriteTrajectoryJson(dir.File("default.json"), r);
  EXPECT_EQ(ReadFile(dir.File("default.json")).find("load_options"), std::string::npos);
  EXPECT_TRUE(environment::IsDefault(ReadTrajectoryJson(dir.File("default.json")).environment->load_options));

  environment::LoadOptions& lo = r.environment->load_options;
  lo.package_paths = {"/opt/ros/share", "models"};
  lo.mesh_scale = 0.001;
  lo.decomposition_tolerance = 0.005;
  lo.voxel_size = 0.05;
  lo.unknown = environment::UnknownSpace::kFree;
  WriteTrajectoryJson(dir.File("t.json"), r);
  const environment::LoadOptions b = ReadTrajectoryJson(dir.File("t.json")).environment->load_options;
  EXPECT_THAT(b.package_paths, ElementsAre("/opt/ros/share", "models"));
  EXPECT_EQ(b.mesh_scale, 0.001);
  EXPECT_EQ(b.decomposition_tolerance, 0.005);
  EXPECT_EQ(b.voxel_size, 0.05);
  EXPECT_EQ(b.unknown, environment::UnknownSpace::kFree);

  // A bad value in the file is named with its path.
  std::string text = ReadFile(dir.File("t.json"));
  const size_t at = text.find("\"free\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 6, "\"maybe\"");
  EXPECT_THAT(ThrowMessage<std::invalid_argument>([&] { (void)ParseTrajectoryJson(text, "t.json"); }),
              HasSubstr("environment.load_options.unknown"));
}

TEST(TrajectoryJsonTest, LimitsRoundTripAndVersionOneFilesStillRead) {
  TempDirectory dir;
  TrajectoryRecord r = FullRecord();
  LimitsRecord l;
  l.max_speed = 2.0;
  l.min_thrust = 6.1;
  l.max_thrust = 19.6;
  l.max_tilt = 0.5;
  l.binding = "max_thrust";
  l.proven_max_speed = 1.5;
  l.proven_max_acceleration = 9.2;
  l.proven_min_thrust = 7.0;
  l.proven_max_thrust = 19.59;
  l.proven_max_tilt = 0.45;
  r.limits = l;
  WriteTrajectoryJson(dir.File("t.json"), r);
  const Json j = Json::parse(ReadFile(dir.File("t.json")));
  EXPECT_EQ(j["version"], 2);
  EXPECT_TRUE(j["limits"]["max_acceleration_m_s2"].is_null());  // no limit: null
  const TrajectoryRecord b = ReadTrajectoryJson(dir.File("t.json"));
  ASSERT_TRUE(b.limits);
  EXPECT_EQ(b.limits->max_speed, 2.0);
  EXPECT_TRUE(std::isinf(b.limits->max_acceleration));
  EXPECT_EQ(b.limits->max_tilt, 0.5);
  EXPECT_EQ(b.limits->binding, "max_thrust");
  EXPECT_EQ(b.limits->proven_max_thrust, 19.59);
  EXPECT_EQ(b.limits->proven_min_thrust, 7.0);
  // A version 1 file (no limits) is read as before.
  Json old = j;
  old["version"] = 1;
  old.erase("limits");
  const TrajectoryRecord c = ParseTrajectoryJson(old.dump(), "old.json");
  EXPECT_FALSE(c.limits);
  EXPECT_EQ(c.trajectory.num_pieces(), 3);
}

TEST(TrajectoryJsonTest, MonomialCoefficientsAreInSeconds) {
  const TrajectoryRecord r = FullRecord();
  const Json j = Json::parse(FormatTrajectoryJson(r));
  const auto& piece = j["trajectory"]["pieces"][1];
  EXPECT_EQ(piece["duration_s"], r.trajectory.duration(1));
  EXPECT_EQ(j["trajectory"]["basis"], "bernstein");
  EXPECT_EQ(j["format"], kTrajectoryFormat);
  // Evaluate the monomial rows by hand at tau = 0.7 T and compare with the trajectory.
  const double T = r.trajectory.duration(1);
  const double tau = 0.7 * T;
  for (int c = 0; c < 4; ++c) {
    double v = 0.0;
    for (int k = 5; k >= 0; --k) v = v * tau + piece["monomial_coefficients"][k][c].get<double>();
    EXPECT_NEAR(v, r.trajectory.Evaluate(r.trajectory.start_time(1) + tau)[c], 1e-10);
  }
}

TEST(TrajectoryJsonTest, HandWrittenMonomialOnlyFileIsRead) {
  const std::string text = R"({
    "trajectory": {"pieces": [
      {"duration_s": 2.0, "monomial_coefficients": [[0, 0, 1], [1, 0, 0], [0, 0.5, 0]]}
    ]}})";
  const TrajectoryRecord r = ParseTrajectoryJson(text, "hand.json");
  EXPECT_EQ(r.trajectory.degree(), 2);
  EXPECT_EQ(r.trajectory.dim(), 3);
  // x = tau, y = 0.5 tau^2, z = 1.
  EXPECT_NEAR(r.trajectory.Position(1.5).x(), 1.5, 1e-12);
  EXPECT_NEAR(r.trajectory.Position(1.5).y(), 0.5 * 2.25, 1e-12);
  EXPECT_NEAR(r.trajectory.Position(1.5).z(), 1.0, 1e-12);
  EXPECT_FALSE(r.certificate);
  EXPECT_TRUE(r.piece_regions.empty());
}

std::string ParseMessage(const std::string& text) {
  return ThrowMessage<std::invalid_argument>([&] { (void)ParseTrajectoryJson(text, "t.json"); });
}

TEST(TrajectoryJsonTest, ErrorsNameTheFieldAndWhatWasExpected) {
  EXPECT_THAT(ParseMessage("{\"trajectory\": [1,\n 2,,]}"),
              HasSubstr("t.json: not valid JSON: parse error at line 2, column 4"));
  EXPECT_THAT(ParseMessage("[]"), HasSubstr("t.json: (top level): expected a JSON object"));
  EXPECT_THAT(ParseMessage("{}"), HasSubstr("t.json: trajectory: expected a value, but it is missing"));
  EXPECT_THAT(ParseMessage(R"({"format": "other", "trajectory": {}})"),
              HasSubstr("format: expected \"clutterfly.trajectory\", got \"other\""));
  EXPECT_THAT(ParseMessage(R"({"version": 9, "trajectory": {}})"),
              HasSubstr("version: expected 1 to 2 (a newer clutterfly wrote this file?), got 9"));
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"pieces": []}})"),
              HasSubstr("trajectory.pieces: expected a non-empty array of pieces, got []"));
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"basis": "legendre", "pieces": [{}]}})"),
              HasSubstr("trajectory.basis: expected \"bernstein\""));
  EXPECT_THAT(
      ParseMessage(R"({"trajectory": {"pieces": [{"duration_s": -1, "control_points": [[0]]}]}})"),
      HasSubstr("trajectory.pieces[0].duration_s: expected a positive number of seconds, got -1"));
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"pieces": [{"duration_s": 1}]}})"),
              HasSubstr("trajectory.pieces[0].control_points: expected control points"));
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"pieces": [
                 {"duration_s": 1, "control_points": [[0, 0], [1, 1]]},
                 {"duration_s": 1, "control_points": [[0, 0], [1, "x"]]}]}})"),
              HasSubstr("trajectory.pieces[1].control_points[1][1]: expected a number, got \"x\""));
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"degree": 1, "pieces": [
                 {"duration_s": 1, "control_points": [[0, 0], [1, 1], [2, 2]]}]}})"),
              HasSubstr("trajectory.pieces[0].control_points: expected an array of 2 rows"));
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"pieces": [
                 {"duration_s": 1, "control_points": [[0, 0], [1, 1]],
                  "monomial_coefficients": [[0, 0], [5, 1]]}]}})"),
              HasSubstr("monomial_coefficients: expected the same polynomial as control_points"));
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"pieces": [
                 {"duration_s": 1, "control_points": [[0, 0, 0]]}]},
                 "environment": {"vehicle_radius_m": 0.1, "start": [0, 0], "goal": [1, 1, 1]}})"),
              HasSubstr("environment.start: expected an array of 3 numbers [x, y, z], got [0,0]"));
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"pieces": [
                 {"duration_s": 1, "control_points": [[0, 0, 0]]}]},
                 "certificate": {"status": "maybe"}})"),
              HasSubstr("certificate.status: expected \"certified\", \"failed\" or \"not_checked\""));
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"pieces": [
                 {"duration_s": 1, "control_points": [[0, 0, 0]], "region": 4}]},
                 "regions": [{"A": [[1, 0, 0]], "b": [1]}]})"),
              HasSubstr("trajectory.pieces[0].region: expected a region index in [0, 1), got 4"));
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"pieces": [
                 {"duration_s": 1, "control_points": [[0, 0, 0]]}]},
                 "regions": [{"A": [[1, 0, 0]], "b": [1, 2]}]})"),
              HasSubstr("regions[0].b: expected an array of 1 numbers"));
}

TEST(TrajectoryJsonTest, NumberBeyondADoubleIsRejectedWithItsPosition) {
  // nlohmann::json throws out_of_range (not parse_error) for these; they must still be
  // std::invalid_argument, with the line and column of the number.
  EXPECT_THAT(ParseMessage("{\"trajectory\": {\"pieces\": [\n  {\"duration_s\": 1e3080}]}}"),
              HasSubstr("t.json: not valid JSON: number out of range at line 2, column 18: 1e3080 "
                        "does not fit in a double"));
  EXPECT_THAT(ParseMessage("[-2.5e400]"),
              HasSubstr("number out of range at line 1, column 2: -2.5e400 does not fit"));
  // Beyond 64-bit integers but within a double: read as a double (and then rejected as a
  // version, which must be an integer).
  EXPECT_THAT(ParseMessage(R"({"version": 123456789012345678901234567890, "trajectory": {}})"),
              HasSubstr("version: expected an integer, got 1.2345678901234568e+29"));
}

TEST(TrajectoryJsonTest, DeepNestingIsRejectedBeforeItIsCopied) {
  // nlohmann::json copies and writes values recursively: a million levels overflow the stack.
  const std::string piece =
      R"({"trajectory": {"pieces": [{"duration_s": 1, "control_points": [[0]]}]}, )";
  const std::string deep = std::string(1000000, '[') + std::string(1000000, ']');
  EXPECT_THAT(ParseMessage(piece + "\"planner\": {\"a\": " + deep + "}}"),
              HasSubstr("t.json: arrays and objects nested deeper than 64 levels at line 1, "
                        "column 153"));
  EXPECT_THAT(ParseMessage(piece + "\n\"environment\": " + deep + "}"),
              HasSubstr("nested deeper than 64 levels at line 2, column 79"));
  // Brackets in strings do not count, nor do escaped quotes end a string; 64 levels are fine
  // (the planner object is level 2).
  const std::string in_string = "\"\\\"" + std::string(100, '[') + "\"";
  const std::string levels = std::string(62, '[') + std::string(62, ']');
  const TrajectoryRecord r = ParseTrajectoryJson(
      piece + "\"planner\": {\"s\": " + in_string + ", \"a\": " + levels + "}}", "ok.json");
  EXPECT_EQ(r.planner["s"], "\"" + std::string(100, '['));
}

TEST(TrajectoryJsonTest, IntegersOutsideIntAreRejectedNotWrapped) {
  // get<int>() would read 4294967297 as 1 and 4294967296 as 0.
  EXPECT_THAT(ParseMessage(R"({"version": 4294967297, "trajectory": {}})"),
              HasSubstr("version: expected an integer in [-2147483648, 2147483647], got "
                        "4294967297"));
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"pieces": [
                 {"duration_s": 1, "control_points": [[0, 0, 0]], "region": 4294967296}]},
                 "regions": [{"A": [[1, 0, 0]], "b": [1]}]})"),
              HasSubstr("trajectory.pieces[0].region: expected an integer in"));
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"pieces": [
                 {"duration_s": 1, "control_points": [[0, 0, 0]]}]},
                 "certificate": {"pieces_checked": -9223372036854775808}})"),
              HasSubstr("certificate.pieces_checked: expected an integer in"));
  // degree + 1 must not overflow.
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"degree": 2147483647, "pieces": [
                 {"duration_s": 1, "control_points": [[0]]}]}})"),
              HasSubstr("trajectory.degree: expected an integer in [-2147483648, 2147483646]"));
}

TEST(TrajectoryJsonTest, PiecesThatWouldNotWriteBackAreRejected) {
  // Monomial coefficients are the control point differences over duration^k: 1 / 1e-310 is inf,
  // which the writer cannot store (JSON has no inf; nlohmann writes null).
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"pieces": [
                 {"duration_s": 1e-310, "control_points": [[0], [1]]}]}})"),
              HasSubstr("trajectory.pieces[0].duration_s: expected a duration for which the "
                        "piece's monomial coefficients in seconds"));
  // A coefficient times duration^2 beyond a double.
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"pieces": [
                 {"duration_s": 1e200, "monomial_coefficients": [[0], [0], [1]]}]}})"),
              HasSubstr("trajectory.pieces[0].monomial_coefficients: expected coefficients whose "
                        "values over the piece"));
  // Control points alone, but so long a piece that duration^2 overflows on the way back.
  EXPECT_THAT(ParseMessage(R"({"trajectory": {"pieces": [
                 {"duration_s": 1e200, "control_points": [[0], [0.5], [1]]}]}})"),
              HasSubstr("trajectory.pieces[0].duration_s: expected a duration for which"));
}

// The fuzz target's property as a test: whatever is accepted writes back to a file that reads to
// the same durations and control points, bit for bit, and does so again (pieces of extreme
// durations and magnitudes, where the monomial conversion overflows or loses everything).
TEST(TrajectoryJsonTest, AcceptedExtremePiecesWriteBackExactly) {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> exponent(-320.0, 310.0);
  std::uniform_real_distribution<double> duration_exponent(-320.0, 308.0);
  std::uniform_int_distribution<int> degree_of(0, 7);
  int accepted = 0;
  int rejected = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int degree = degree_of(rng);
    const bool monomial = trial % 2 == 1;
    const double duration =
        std::pow(10.0, trial % 4 == 0 ? duration_exponent(rng) / 8 : duration_exponent(rng));
    Json rows = Json::array();
    for (int i = 0; i <= degree; ++i) {
      const double magnitude = std::pow(10.0, trial % 3 == 0 ? exponent(rng) / 20 : exponent(rng));
      rows.push_back(Json::array({rng() % 3 == 0 ? 0.0 : (rng() % 2 ? 1 : -1) * magnitude}));
    }
    Json piece = {{"duration_s", duration}};
    piece[monomial ? "monomial_coefficients" : "control_points"] = rows;
    const Json file = {{"trajectory", {{"pieces", Json::array({piece})}}}};
    TrajectoryRecord first;
    try {
      first = ParseTrajectoryJson(file.dump(), "extreme.json");
    } catch (const std::invalid_argument&) {
      ++rejected;
      continue;
    }
    ++accepted;
    TrajectoryRecord second;
    ASSERT_NO_THROW(second = ParseTrajectoryJson(FormatTrajectoryJson(first), "w1.json"))
        << file.dump();
    EXPECT_EQ(second.trajectory.durations(), first.trajectory.durations());
    EXPECT_EQ(second.trajectory.all_control_points(), first.trajectory.all_control_points());
    TrajectoryRecord third;
    ASSERT_NO_THROW(third = ParseTrajectoryJson(FormatTrajectoryJson(second), "w2.json"));
    EXPECT_EQ(third.trajectory.all_control_points(), first.trajectory.all_control_points());
  }
  // Both outcomes occur, so the test exercises the check rather than one side of it.
  EXPECT_GT(accepted, 40);
  EXPECT_GT(rejected, 40);
}

TEST(TrajectoryJsonTest, WriterRejectsInconsistentRecords) {
  TrajectoryRecord r;
  EXPECT_THROW((void)FormatTrajectoryJson(r), std::invalid_argument);
  r = FullRecord();
  r.planner = Json::array();
  try {
    (void)FormatTrajectoryJson(r);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("planner statistics must be a JSON object"));
  }
  r = FullRecord();
  r.regions[0].b = Eigen::VectorXd::Zero(2);
  EXPECT_THROW((void)FormatTrajectoryJson(r), std::invalid_argument);
  r = FullRecord();
  r.piece_regions = {1};
  try {
    (void)FormatTrajectoryJson(r);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("piece_regions has 1 entries, expected 3"));
  }
}

}  // namespace
}  // namespace clutterfly::io
