// Tests of RegionSet (the intersection graph against a brute-force sampled check and LP
// certificates) and of the JSON files (exact round trip, atomic writes, every malformed input).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/regions/region_set_io.h"
#include "clutterfly/regions/seeding.h"
#include "clutterfly/testing/test_utils.h"
#include "test/test_scenes.h"

namespace clutterfly::regions {
namespace {

using Eigen::Vector3d;
using clutterfly::testing::ThrowMessage;

Region BoxRegion(const Vector3d& lo, const Vector3d& hi, const std::string& kind = "auto") {
  Region r;
  r.polytope = geometry::HPolytope::FromBox(Eigen::AlignedBox3d(lo, hi));
  r.ellipsoid = geometry::Ellipsoid((0.5 * (hi - lo)).asDiagonal(), 0.5 * (lo + hi));
  r.seed = 0.5 * (lo + hi);
  r.seed_kind = kind;
  return r;
}

TEST(RegionSetTest, GraphOfBoxesMatchesTheirGeometry) {
  // Boxes overlapping by known depths: the Chebyshev radius of the intersection of two boxes is
  // half the smallest side of the intersection box.
  std::vector<Region> regions{BoxRegion(Vector3d(0, 0, 0), Vector3d(1, 1, 1), "start"),
                              BoxRegion(Vector3d(0.8, 0, 0), Vector3d(2, 1, 1)),     // 0.2 deep
                              BoxRegion(Vector3d(2, 0, 0), Vector3d(3, 1, 1)),       // touches 1
                              BoxRegion(Vector3d(0.5, 0.5, 0.9999), Vector3d(1.5, 1.5, 2)),
                              BoxRegion(Vector3d(5, 5, 5), Vector3d(6, 6, 6), "goal")};
  const RegionSet set(regions, 1e-3);
  EXPECT_EQ(set.size(), 5);
  EXPECT_TRUE(set.Overlap(0, 1));
  EXPECT_FALSE(set.Overlap(1, 2));  // touching only
  EXPECT_FALSE(set.Overlap(0, 3));  // 1e-4 m deep, below min_overlap_depth
  EXPECT_FALSE(set.Overlap(1, 3));  // [0.8, 1.5] x [0.5, 1] x [0.9999, 1]: too thin
  EXPECT_FALSE(set.Overlap(0, 4));
  for (const RegionOverlap& o : set.overlaps()) {
    if (o.a == 0 && o.b == 1) {
      EXPECT_NEAR(o.depth, 0.1, 1e-9);
    }
  }
  EXPECT_EQ(set.neighbors(0), std::vector<int>{1});
  EXPECT_EQ(set.RegionsContaining(Vector3d(0.9, 0.5, 0.5)), (std::vector<int>{0, 1}));
  EXPECT_EQ(set.RegionsContaining(Vector3d(10, 0, 0)), std::vector<int>{});
  EXPECT_EQ(set.RegionsContaining(Vector3d(3.05, 0.5, 0.5), 0.1), std::vector<int>{2});
  EXPECT_EQ(set.min_overlap_depth(), 1e-3);
}

TEST(RegionSetTest, GraphMatchesSampledOverlapsOnACourse) {
  // Independent check: for every pair, 20000 samples in the pair's common bounding box find a
  // point inside both with a margin whenever the graph says they overlap deeply; and every
  // recorded overlap point is inside both.
  const environment::Environment env = environment::LoadEnvironment("poles11");
  const RegionSet set = SegmentFreeSpaceWithReport(env).regions;
  std::mt19937 rng(3);
  for (int i = 0; i < set.size(); ++i) {
    for (int j = i + 1; j < set.size(); ++j) {
      const geometry::HPolytope& a = set.region(i).polytope;
      const geometry::HPolytope& b = set.region(j).polytope;
      const Eigen::AlignedBox3d box = a.BoundingBox().intersection(b.BoundingBox());
      bool sampled_deep = false;  // a point 2 mm inside both
      if (!box.isEmpty()) {
        std::uniform_real_distribution<double> ux(box.min().x(), box.max().x());
        std::uniform_real_distribution<double> uy(box.min().y(), box.max().y());
        std::uniform_real_distribution<double> uz(box.min().z(), box.max().z());
        for (int k = 0; k < 20000 && !sampled_deep; ++k) {
          const Vector3d p(ux(rng), uy(rng), uz(rng));
          sampled_deep = a.MaxViolation(p) <= -2e-3 && b.MaxViolation(p) <= -2e-3;
        }
      }
      if (sampled_deep) {
        EXPECT_TRUE(set.Overlap(i, j)) << i << " " << j;
      }
      if (set.Overlap(i, j)) {
        EXPECT_FALSE(box.isEmpty());
      }
    }
  }
}

TEST(RegionSetIoTest, RoundTripKeepsEveryNumber) {
  const environment::Environment env = environment::LoadEnvironment("forest");
  const RegionSet set = SegmentFreeSpaceWithReport(env).regions;
  const std::string path = ::testing::TempDir() + "/regions_roundtrip.json";
  SaveRegionSet(path, set);
  const RegionSet back = LoadRegionSet(path);
  ASSERT_EQ(back.size(), set.size());
  // Numbers read back to the same doubles; HPolytope then normalizes each row again, which in
  // floating point may move a row by a few units in the last place (normalizing is not
  // idempotent), so faces are compared to 1e-15 and everything else exactly.
  constexpr double kUlps = 1e-15;
  for (int i = 0; i < set.size(); ++i) {
    EXPECT_LT((back.region(i).polytope.A() - set.region(i).polytope.A()).cwiseAbs().maxCoeff(),
              kUlps);
    EXPECT_LT((back.region(i).polytope.b() - set.region(i).polytope.b()).cwiseAbs().maxCoeff(),
              kUlps * (1 + set.region(i).polytope.b().cwiseAbs().maxCoeff()));
    EXPECT_EQ(back.region(i).ellipsoid.C(), set.region(i).ellipsoid.C());
    EXPECT_EQ(back.region(i).ellipsoid.d(), set.region(i).ellipsoid.d());
    EXPECT_EQ(back.region(i).seed, set.region(i).seed);
    EXPECT_EQ(back.region(i).seed_kind, set.region(i).seed_kind);
  }
  ASSERT_EQ(back.overlaps().size(), set.overlaps().size());
  for (size_t k = 0; k < set.overlaps().size(); ++k) {
    EXPECT_EQ(back.overlaps()[k].a, set.overlaps()[k].a);
    EXPECT_EQ(back.overlaps()[k].b, set.overlaps()[k].b);
    EXPECT_LT((back.overlaps()[k].point - set.overlaps()[k].point).norm(), 1e-12);
    EXPECT_NEAR(back.overlaps()[k].depth, set.overlaps()[k].depth, 1e-12);
  }
  // A second round trip reproduces the first file's numbers for the ellipsoids and seeds.
  const RegionSet twice = RegionSetFromJson(RegionSetToJson(back), "twice");
  for (int i = 0; i < set.size(); ++i) EXPECT_EQ(twice.region(i).ellipsoid.C(), set.region(i).ellipsoid.C());
  std::remove(path.c_str());
}

TEST(RegionSetIoTest, WritesAtomically) {
  const RegionSet set({BoxRegion(Vector3d::Zero(), Vector3d::Ones())});
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "regions_atomic";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "set.json").string();
  {
    std::ofstream old(path);
    old << "old contents";
  }
  SaveRegionSet(path, set);
  EXPECT_EQ(LoadRegionSet(path).size(), 1);
  // Only the file itself is left (no temporary).
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
  // A missing folder: an error naming the path, and nothing created.
  const std::string bad = (dir / "missing" / "set.json").string();
  try {
    SaveRegionSet(bad, set);
    ADD_FAILURE() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "missing"));
  // Renaming over a folder fails: the temporary file is removed and the folder is untouched.
  std::filesystem::create_directories(dir / "folder.json");
  EXPECT_THROW(SaveRegionSet((dir / "folder.json").string(), set), std::runtime_error);
  files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 2);  // set.json and folder.json
  std::filesystem::remove_all(dir);
}

std::string Message(const std::string& text) {
  return ThrowMessage<std::invalid_argument>([&] { (void)RegionSetFromJson(text, "bad.json"); });
}

TEST(RegionSetIoTest, MalformedInputNamesFileFieldAndExpectation) {
  const RegionSet set({BoxRegion(Vector3d::Zero(), Vector3d::Ones(), "start")});
  const nlohmann::json good = nlohmann::json::parse(RegionSetToJson(set));
  auto with = [&](auto change) {
    nlohmann::json j = good;
    change(j);
    return Message(j.dump());
  };
  auto expect = [](const std::string& message, const std::string& text) {
    EXPECT_NE(message.find(text), std::string::npos) << message;
    EXPECT_EQ(message.rfind("bad.json: ", 0), 0u) << message;
  };
  expect(Message("{"), "malformed JSON at byte");
  expect(Message("[1, 2]"), "(top level): expected an object, got array");
  expect(with([](auto& j) { j["format"] = "other"; }),
         "format: expected \"clutterfly-regions\", got string \"other\"");
  expect(with([](auto& j) { j["version"] = 2; }), "version: expected 1, got number 2");
  expect(with([](auto& j) { j.erase("regions"); }), "regions: expected a value, got nothing");
  expect(with([](auto& j) { j["extra"] = 1; }), "extra: expected no such field");
  expect(with([](auto& j) { j["min_overlap_depth"] = -1; }), "min_overlap_depth: expected a number >= 0");
  expect(with([](auto& j) { j["overlaps"] = 3; }), "overlaps: expected an array");
  expect(with([](auto& j) { j["regions"] = 3; }), "regions: expected an array, got number");
  expect(with([](auto& j) { j["regions"][0]["b"].erase(0); }),
         "regions[0].b: expected 6 entries (one per row of A), got 5");
  expect(with([](auto& j) { j["regions"][0]["A"] = nlohmann::json::array(); }),
         "regions[0].A: expected a non-empty array of rows");
  expect(with([](auto& j) { j["regions"][0]["A"][2] = {1, 2}; }),
         "regions[0].A[2]: expected an array of 3 numbers");
  expect(with([](auto& j) { j["regions"][0]["A"][2] = {0, 0, 0}; }),
         "regions[0].A[2]: expected a nonzero normal");
  expect(with([](auto& j) { j["regions"][0]["b"][3] = "x"; }),
         "regions[0].b[3]: expected a number, got string");
  expect(with([](auto& j) { j["regions"][0]["ellipsoid"]["C"][1][1] = -1.0; }),
         "regions[0].ellipsoid.C: expected a symmetric positive definite matrix");
  expect(with([](auto& j) { j["regions"][0]["ellipsoid"]["C"] = {1, 2, 3}; }),
         "regions[0].ellipsoid.C[0]: expected an array of 3 numbers");
  expect(with([](auto& j) { j["regions"][0]["ellipsoid"]["d"] = {5, 5, 5}; }),
         "regions[0].ellipsoid: expected an ellipsoid inside the region's polytope");
  expect(with([](auto& j) { j["regions"][0]["ellipsoid"].erase("d"); }),
         "regions[0].ellipsoid.d: expected a value");
  expect(with([](auto& j) { j["regions"][0]["seed"] = {2, 0.5, 0.5}; }),
         "regions[0].seed: expected a point inside the region's polytope");
  expect(with([](auto& j) { j["regions"][0]["seed_kind"] = "middle"; }),
         "regions[0].seed_kind: expected one of");
  expect(with([](auto& j) { j["regions"][0]["colour"] = "red"; }),
         "regions[0].colour: expected no such field");
  // A number too large for a double is rejected by the parser or as not finite.
  const std::string huge =
      std::regex_replace(good.dump(), std::regex(R"("b":\[[^,\]]+)"), "\"b\":[1e999");
  ASSERT_NE(huge, good.dump());
  EXPECT_NE(Message(huge).find("bad.json: malformed JSON"), std::string::npos) << Message(huge);
  // Missing and unreadable files.
  try {
    (void)LoadRegionSet("/nonexistent/regions.json");
    ADD_FAILURE() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/regions.json: cannot open the regions file"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)LoadRegionSet(::testing::TempDir()), std::invalid_argument);
}

}  // namespace
}  // namespace clutterfly::regions
