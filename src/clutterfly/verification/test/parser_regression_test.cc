// Regression tests for the crashes the fuzzers found (docs/fuzzing.md). Each input is the one
// libFuzzer wrote (or a minimal form of it), inline. They test the parsers' documented
// contract: bad input is rejected with std::invalid_argument only, and an accepted file writes
// back to one that reads again.
//
// The parsers belong to other modules (io, model, regions); these tests are DISABLED_ until their owners
// fix the bugs (reported to the lead with the inputs). Run them with
//   verification_parser_regression_test --gtest_also_run_disabled_tests
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clutterfly/io/crazyswarm_csv.h"
#include "clutterfly/io/lcm_messages.h"
#include "clutterfly/io/trajectory_json.h"
#include "clutterfly/model/vehicle_yaml.h"
#include "clutterfly/regions/region_set_io.h"

namespace clutterfly::verification {
namespace {

// fuzz_trajectory_json: a number too large for a double makes nlohmann::json throw
// out_of_range (406), which escapes ParseTrajectoryJson instead of std::invalid_argument.
TEST(ParserRegressionTest, DISABLED_TrajectoryJsonNumberOverflowIsInvalidArgument) {
  const std::string text = R"({"trajectory": {"pieces": [{"duration_s": 1e3080}]}})";
  EXPECT_THROW((void)io::ParseTrajectoryJson(text, "overflow.json"), std::invalid_argument);
}

// fuzz_lcm_trajectory: 23 bytes whose string length field is huge: lcm-gen's decode calls
// std::string::assign with it and std::length_error escapes DecodeLcm.
TEST(ParserRegressionTest, DISABLED_LcmTrajectoryHugeStringLengthIsInvalidArgument) {
  const std::string bytes("};\xaa""\x1e""\x0b""\xbe""AG\xff""%\x00""\x00""C\x00""\x00""\x00""\x00""\x00""\x00""\x00""\x00""\xec""]", 23);
  EXPECT_THROW((void)io::DecodeLcm<clutterfly_lcm::trajectory_t>(bytes, "fuzz.lcm"),
               std::invalid_argument);
}

// fuzz_vehicle_yaml: a plain scalar name with a backslash ("cr\zyflie") is accepted, but
// VehicleToYaml writes it in double quotes without escaping, which does not parse back.
TEST(ParserRegressionTest, DISABLED_VehicleYamlNameWithBackslashRoundTrips) {
  std::string text = model::VehicleToYaml(model::ParseVehicle(
      model::VehicleToYaml(model::VehicleParameters{}), "default.yaml"));
  const std::string key = "name: ";
  const size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  const size_t end = text.find('\n', at);
  text.replace(at, end - at, "name: cr\\zyflie");
  const model::VehicleParameters params = model::ParseVehicle(text, "backslash.yaml");
  EXPECT_NO_THROW((void)model::ParseVehicle(model::VehicleToYaml(params), "roundtrip.yaml"));
}

// fuzz_crazyswarm_csv: coefficients near the double range (x^0 = 1e308) are accepted, but the
// trajectory formats back to text with "inf" that the parser then rejects: an accepted file
// must write back to one that reads.
TEST(ParserRegressionTest, DISABLED_CrazyswarmCsvHugeCoefficientsRoundTrip) {
  const std::string text("duration,x^0,x^1,x^2,x^^2,yaw^3,yaw^4,yaw^5,yaw^6,yaw^7\n1,01e308,0,0,0,0,0,0,0,0,0,0,0,0,0,1,0,0,0,.5,0,0,0,0,0,0,0,0,0,0,0,0,0,1,0,0,0,0,0,0,0,0,0,0*,0,0,0\n", 157);
  const trajectory::PiecewisePolynomial t = io::ParseCrazyswarmCsv(text, "huge.csv");
  EXPECT_NO_THROW((void)io::ParseCrazyswarmCsv(io::FormatCrazyswarmCsv(t), "roundtrip.csv"));
}

// fuzz_regions_json: the same number overflow in a region set file escaped
// regions::RegionSetFromJson as nlohmann::json::out_of_range in the build the fuzzer ran on; the
// regions module now converts json::exception (3f538f0), so this one is live.
TEST(ParserRegressionTest, RegionsJsonNumberOverflowIsInvalidArgument) {
  // The input libFuzzer wrote (a mutated two-box file with 1e3080 in a row of A).
  const std::string text(
      "{\"format\": \"cwaypointy-regions\", \"version\": 1, \"min_overlap_depth\": 1e-4,\n"
      " \"regions\": [\n"
      "  {\"A\": [[1,0,0],[-1,0,0],[0,1,0],[0,-1,0],[0,0,1],[0,0,-1]], \"b\": [0.6,0,1,0,1,0],\n"
      "   \"ellipsoid\": {\"C\": [[0.25,0,0],[0,0.25,0],[0,0,0.25]], \"d\": [5.3,0.2,0.5]}, \"seed\": [0.3,0.5,0.5], \"seed_kin!\": \"start\"},\n"
      "  {\"A\": [[140,0],[-1,0,0],[1e3080,1,0],[0,-1,0],[0,0.1],[0,0,-1]], \"b\": [1,-0.4,1,0,1,0],\n"
      "  id\": {\"C\": [Z0.25,0,0],[0,0.25,0],[0,0,0.25]], \"d\": [a.7,0.5,0.5]}, \"seed\": [0.7,0.5,0.5], \"seed_kind\": \"auto\"}],\n"
      " \"overlaps\": [{\"a\": 0,: [[1,0,0],[-1,0, [0.5,0.5,9.5], \"depth\": 0.1e308",
      574);
  EXPECT_THROW((void)regions::RegionSetFromJson(text, "overflow.json"), std::invalid_argument);
}

}  // namespace
}  // namespace clutterfly::verification
