#include "clutterfly/io/trajectory_json.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "random_trajectory.h"

namespace clutterfly::io {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing::RandomTrajectory;
using testing::ScratchDir;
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
  ScratchDir dir;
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
  try {
    (void)ParseTrajectoryJson(text, "t.json");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(TrajectoryJsonTest, ErrorsNameTheFieldAndWhatWasExpected) {
  EXPECT_THAT(ParseMessage("{\"trajectory\": [1,\n 2,,]}"),
              HasSubstr("t.json: not valid JSON: parse error at line 2, column 4"));
  EXPECT_THAT(ParseMessage("[]"), HasSubstr("t.json: (top level): expected a JSON object"));
  EXPECT_THAT(ParseMessage("{}"), HasSubstr("t.json: trajectory: expected a value, but it is missing"));
  EXPECT_THAT(ParseMessage(R"({"format": "other", "trajectory": {}})"),
              HasSubstr("format: expected \"clutterfly.trajectory\", got \"other\""));
  EXPECT_THAT(ParseMessage(R"({"version": 9, "trajectory": {}})"),
              HasSubstr("version: expected 1 to 1 (a newer clutterfly wrote this file?), got 9"));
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
