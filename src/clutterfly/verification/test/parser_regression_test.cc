// Regression tests for the crashes the fuzzers found (docs/fuzzing.md). Each input is the one
// libFuzzer wrote (or a minimal form of it), inline. They test the parsers' documented
// contract: bad input is rejected with std::invalid_argument only, and an accepted file writes
// back to one that reads again.
//
// The parsers belong to other modules (io, model, regions). io and model fixed theirs: io turns
// nlohmann's out_of_range and lcm-gen's length_error into std::invalid_argument, checks LCM
// length fields before lcm-gen sizes anything and bounds JSON nesting; Crazyswarm CSV rows that
// could not write back are rejected (naming the line and field); model::VehicleToYaml escapes the
// name. Their own tests (src/clutterfly/io/test, src/clutterfly/model/test) cover the same fixes
// in more detail. A test stays DISABLED_ while its parser's owner has not fixed the bug (reported
// to the lead with the input); run those with
//   verification_parser_regression_test --gtest_also_run_disabled_tests
#include <stdexcept>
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
TEST(ParserRegressionTest, TrajectoryJsonNumberOverflowIsInvalidArgument) {
  const std::string text = R"({"trajectory": {"pieces": [{"duration_s": 1e3080}]}})";
  try {
    (void)io::ParseTrajectoryJson(text, "overflow.json");
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("overflow.json: not valid JSON: number out of range"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("1e3080"));
  }
}

// fuzz_lcm_trajectory: 23 bytes whose string length field is huge: lcm-gen's decode calls
// std::string::assign with it and std::length_error escapes DecodeLcm.
TEST(ParserRegressionTest, LcmTrajectoryHugeStringLengthIsInvalidArgument) {
  const std::string bytes("};\xaa""\x1e""\x0b""\xbe""AG\xff""%\x00""\x00""C\x00""\x00""\x00""\x00""\x00""\x00""\x00""\x00""\xec""]", 23);
  EXPECT_THROW((void)io::DecodeLcm<clutterfly_lcm::trajectory_t>(bytes, "fuzz.lcm"),
               std::invalid_argument);
}

// fuzz_vehicle_yaml: a plain scalar name with a backslash ("cr\zyflie") is accepted, but
// VehicleToYaml writes it in double quotes without escaping, which does not parse back.
TEST(ParserRegressionTest, VehicleYamlNameWithBackslashRoundTrips) {
  std::string text = model::VehicleToYaml(model::ParseVehicle(
      model::VehicleToYaml(model::VehicleParameters{}), "default.yaml"));
  const std::string key = "name: ";
  const size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  const size_t end = text.find('\n', at);
  text.replace(at, end - at, "name: cr\\zyflie");
  const model::VehicleParameters params = model::ParseVehicle(text, "backslash.yaml");
  ASSERT_EQ(params.name, "cr\\zyflie");
  model::VehicleParameters back;
  ASSERT_NO_THROW(back = model::ParseVehicle(model::VehicleToYaml(params), "roundtrip.yaml"));
  EXPECT_EQ(back.name, params.name);
  EXPECT_EQ(model::VehicleToYaml(back), model::VehicleToYaml(params));
}

// fuzz_crazyswarm_csv: coefficients near the double range (x^0 = 1e308) were accepted, but the
// trajectory formatted back to text with "inf" that the parser then rejected. An accepted file
// must write back to one that reads, so the parser now rejects such a row, naming the line and
// the field.
TEST(ParserRegressionTest, CrazyswarmCsvHugeCoefficientsAreRejected) {
  const std::string text("duration,x^0,x^1,x^2,x^^2,yaw^3,yaw^4,yaw^5,yaw^6,yaw^7\n1,01e308,0,0,0,0,0,0,0,0,0,0,0,0,0,1,0,0,0,.5,0,0,0,0,0,0,0,0,0,0,0,0,0,1,0,0,0,0,0,0,0,0,0,0*,0,0,0\n", 157);
  try {
    (void)io::ParseCrazyswarmCsv(text, "huge.csv");
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("huge.csv line 2, field 2 (x^0)"));
  }
}

// Found by hand while preparing the fuzz runs: arrays nested 30 000 deep (a 60 KB input, within
// the fuzzers' 64 KiB) overflowed the stack under AddressSanitizer, and 1 000 000 deep (2 MB)
// does so in any build. nlohmann::json parses them without recursion but copies and writes them
// recursively: ParseTrajectoryJson copied the planner statistics and quoted values in messages.
TEST(ParserRegressionTest, TrajectoryJsonDeepNestingIsInvalidArgument) {
  const std::string deep = std::string(1000000, '[') + std::string(1000000, ']');
  const std::string text =
      R"({"trajectory": {"pieces": [{"duration_s": 1, "control_points": [[0]]}]}, "planner": )"
      R"({"a": )" + deep + "}}";
  EXPECT_THROW((void)io::ParseTrajectoryJson(text, "deep.json"), std::invalid_argument);
  EXPECT_THROW((void)io::ParseTrajectoryJson(R"({"trajectory": )" + deep + "}", "deep.json"),
               std::invalid_argument);
}

// The same input for a region set file: RegionSetFromJson quoted the offending value in its
// message with json::dump(), which recursed as deep as the nesting and overflowed the stack (the
// test binary crashed, from 30 000 levels under AddressSanitizer). Fixed: the nesting is checked
// before parsing (environment::CheckJsonNesting, shared with io's trajectory reader).
TEST(ParserRegressionTest, RegionsJsonDeepNestingIsInvalidArgument) {
  const std::string deep = std::string(1000000, '[') + std::string(1000000, ']');
  const std::string text =
      R"({"format": "clutterfly-regions", "version": 1, "regions": )" + deep + "}";
  EXPECT_THROW((void)regions::RegionSetFromJson(text, "deep.json"), std::invalid_argument);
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

// fuzz_regions_json, on the rerun after the fixes above (within a minute): the second box's
// +y face turned into a second -y face, so the region is unbounded. The file is accepted up to
// regions::RegionSet's constructor, whose HPolytope::BoundingBox() throws std::logic_error ("the
// polytope is unbounded"), which escaped RegionSetFromJson. Fixed: the reader rejects empty and
// unbounded regions with std::invalid_argument naming the region.
TEST(ParserRegressionTest, RegionsJsonUnboundedRegionIsInvalidArgument) {
  // The input libFuzzer wrote.
  const std::string text(
      "{\"format\": \"clutterfly-regions\", \"version\": 1, \"min_overlap_depth\": 1e-4,\n"
      " \"regions\": [\n"
      "  {\"A\": [[1,0,0],[-1,0,0],[0,1,0],[0,-1,0],[0,0,1],[0,0,-1]], \"b\": [0.6,0,1,0,1,0],\n"
      "   \"ellipsoid\": {\"C\": [[0.25,0,0],[0,0.25,0],[0,0,0.25]], \"d\": [0.3,0.5,0.5]}, \"seed\": [0.3,0.5,0.5], \"seed_kind\": \"start\"},\n"
      "  {\"A\": [[1,0,0],[-1,0,0],[0,-1,0],[0,-1,0],[0,0,1],[0,0,-1]], \"b\": [1,-0.4,1,0,1,0],\n"
      "   \"ellipsoid\": {\"C\": [[0.25,0,0],[0,0.25,0],[0,0,0.25]], \"d\": [0.7,0.5,0.5]}, \"seed\": [0.7,0.5,0.5], \"seed_kind\": \"auto\"}],\n"
      " \"overlaps\": [{\"a\": 0, \"b\": 1, \"point\": [0.5,0.5,0.5], \"depth\": 0.1}]}\n");
  EXPECT_THROW((void)regions::RegionSetFromJson(text, "unbounded.json"), std::invalid_argument);
}

}  // namespace
}  // namespace clutterfly::verification
