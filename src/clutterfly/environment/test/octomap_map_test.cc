// The OctoMap reader against liboctomap: trees written by liboctomap, compared cell by cell with
// liboctomap's own search() and isNodeOccupied().

#include "clutterfly/environment/octomap_map.h"

#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>
#include <octomap/OcTreeStamped.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/testing/test_utils.h"

namespace clutterfly::environment {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using testing::ThrowMessage;

// A random map: a solid block (so that pruning makes large leaves), random free and occupied
// voxels around it, and a region never observed.
template <typename Tree>
void FillRandom(Tree* tree, std::uint32_t seed) {
  std::mt19937 rng(seed);
  const double r = tree->getResolution();
  for (int i = 0; i < 8; ++i) {
    for (int j = 0; j < 8; ++j) {
      for (int k = 0; k < 8; ++k) {
        tree->updateNode(octomap::point3d(r * (i + 0.5), r * (j + 0.5), r * (k + 0.5)), true);
      }
    }
  }
  std::uniform_int_distribution<int> cell(-12, 11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int s = 0; s < 3000; ++s) {
    const octomap::point3d p(r * (cell(rng) + 0.5), r * (cell(rng) + 0.5), r * (cell(rng) / 2 + 0.5));
    if (p.x() > 0 && p.x() < r * 4 && p.y() < 0) continue;  // never observed
    tree->updateNode(p, u(rng) < 0.3);
  }
  tree->updateInnerOccupancy();
}

// Compares the grid with the tree cell by cell.
void ExpectSameCells(const OccupancyGrid& grid, const octomap::OcTree& tree) {
  double x0, y0, z0, x1, y1, z1;
  tree.getMetricMin(x0, y0, z0);
  tree.getMetricMax(x1, y1, z1);
  EXPECT_NEAR(grid.Box().min().x(), x0, 1e-9);
  EXPECT_NEAR(grid.Box().min().z(), z0, 1e-9);
  EXPECT_NEAR(grid.Box().max().y(), y1, 1e-9);
  EXPECT_NEAR(grid.Box().max().z(), z1, 1e-9);
  int counts[3] = {0, 0, 0};
  for (int k = 0; k < grid.size.z(); ++k) {
    for (int j = 0; j < grid.size.y(); ++j) {
      for (int i = 0; i < grid.size.x(); ++i) {
        const Eigen::Vector3d c =
            grid.origin + grid.voxel_size * (Eigen::Vector3d(i, j, k).array() + 0.5).matrix();
        const octomap::OcTreeNode* node = tree.search(c.x(), c.y(), c.z());
        const Cell expected = node == nullptr         ? Cell::kUnknown
                              : tree.isNodeOccupied(node) ? Cell::kOccupied
                                                          : Cell::kFree;
        ASSERT_EQ(grid.At(i, j, k), expected) << i << " " << j << " " << k;
        ++counts[static_cast<int>(expected)];
      }
    }
  }
  // The test map has all three kinds.
  EXPECT_GT(counts[0], 0);
  EXPECT_GT(counts[1], 0);
  EXPECT_GT(counts[2], 0);
}

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(OctoMap, BinaryTreeMatchesLiboctomapCellByCell) {
  const testing::TempDirectory dir;
  for (const double res : {0.1, 0.05}) {
    octomap::OcTree tree(res);
    FillRandom(&tree, 11);
    const std::string path = dir.File("map.bt");
    ASSERT_TRUE(tree.writeBinary(path));  // maximum likelihood, pruned
    octomap::OcTree reread(path);         // liboctomap's reading of the same file
    const OctoMapTree parsed = ParseOctoMap(Bytes(path), true, path);
    EXPECT_EQ(parsed.id, "OcTree");
    EXPECT_EQ(parsed.resolution, res);
    EXPECT_EQ(parsed.nodes, static_cast<std::int64_t>(reread.size()));
    bool pruned = false;
    for (const OctoMapLeaf& leaf : parsed.leaves) pruned = pruned || leaf.depth < 16;
    EXPECT_TRUE(pruned);
    ExpectSameCells(OctoMapGrid(path, parsed), reread);
  }
}

TEST(OctoMap, FullTreesMatchLiboctomapCellByCell) {
  const testing::TempDirectory dir;
  {
    octomap::OcTree tree(0.1);
    FillRandom(&tree, 12);
    tree.prune();
    const std::string path = dir.File("map.ot");
    ASSERT_TRUE(tree.write(path));
    ExpectSameCells(OctoMapGrid(path, ParseOctoMap(Bytes(path), false, path)), tree);
  }
  // The other node types carry extra bytes; their occupancy is the same as the plain tree's.
  octomap::ColorOcTree color(0.1);
  octomap::OcTreeStamped stamped(0.1);
  octomap::OcTree plain(0.1);
  FillRandom(&color, 13);
  FillRandom(&stamped, 13);
  FillRandom(&plain, 13);
  const std::string color_path = dir.File("color.ot");
  const std::string stamped_path = dir.File("stamped.ot");
  ASSERT_TRUE(color.write(color_path));
  ASSERT_TRUE(stamped.write(stamped_path));
  const OctoMapTree c = ParseOctoMap(Bytes(color_path), false, color_path);
  const OctoMapTree s = ParseOctoMap(Bytes(stamped_path), false, stamped_path);
  EXPECT_EQ(c.id, "ColorOcTree");
  EXPECT_EQ(s.id, "OcTreeStamped");
  ExpectSameCells(OctoMapGrid(color_path, c), plain);
  ExpectSameCells(OctoMapGrid(stamped_path, s), plain);
}

TEST(OctoMap, TruncatedAndCorruptFilesAreErrorsNamingTheFile) {
  const testing::TempDirectory dir;
  octomap::OcTree tree(0.1);
  FillRandom(&tree, 14);
  std::ostringstream bt;
  ASSERT_TRUE(tree.writeBinary(bt));
  std::ostringstream ot;
  ASSERT_TRUE(tree.write(ot));
  for (const bool binary : {true, false}) {
    const std::string bytes = binary ? bt.str() : ot.str();
    const std::size_t data = bytes.find("data\n") + 5;
    // Every cut inside the tree data is an error (a partial map would be a hole in the map).
    int errors = 0;
    int cuts = 0;
    for (std::size_t cut = data; cut + 1 < bytes.size(); cut += 1 + (bytes.size() - data) / 150) {
      ++cuts;
      const std::string message =
          ThrowMessage<std::invalid_argument>([&] { (void)ParseOctoMap(bytes.substr(0, cut), binary, "cut.bt"); });
      errors += message.find("cut.bt: ") == 0 ? 1 : 0;
    }
    EXPECT_EQ(errors, cuts) << (binary ? "bt" : "ot");
    // One flipped child-flag byte changes the node count or the layout: an error, never a crash.
    std::string flipped = bytes;
    flipped[data] = static_cast<char>(flipped[data] ^ 0x55);
    (void)ThrowMessage<std::invalid_argument>([&] { (void)ParseOctoMap(flipped, binary, "f"); });
  }
  EXPECT_THAT(ThrowMessage([&] { (void)ParseOctoMap("# Octomap OcTree binary file\nres -1\nsize 1\ndata\n", true, "r.bt"); }),
              AllOf(HasSubstr("r.bt"), HasSubstr("res is '-1'")));
  EXPECT_THAT(ThrowMessage([&] { (void)ParseOctoMap("hello\n", true, "h.bt"); }),
              AllOf(HasSubstr("h.bt"), HasSubstr("not an OctoMap .bt file")));
  EXPECT_THAT(ThrowMessage([&] { (void)ParseOctoMap("# Octomap OcTree file\nid CountingOcTree\nsize 1\nres 0.1\ndata\n", false, "c.ot"); }),
              AllOf(HasSubstr("c.ot"), HasSubstr("CountingOcTree")));
  const std::string bytes = bt.str();
  std::string extra = bytes + "xyz";
  EXPECT_THAT(ThrowMessage([&] { (void)ParseOctoMap(extra, true, "e.bt"); }),
              AllOf(HasSubstr("e.bt"), HasSubstr("after the tree")));
}

TEST(OctoMap, UnknownSpacePolicyAndDefaultBounds) {
  const testing::TempDirectory dir;
  octomap::OcTree tree(0.1);
  FillRandom(&tree, 15);
  const std::string path = dir.File("map.bt");
  ASSERT_TRUE(tree.writeBinary(path));
  octomap::OcTree reread(path);
  LoadOptions occupied;
  LoadOptions free;
  free.unknown = UnknownSpace::kFree;
  const Environment a = LoadEnvironment(path, occupied);
  const Environment b = LoadEnvironment(path, free);
  double x0, y0, z0, x1, y1, z1;
  reread.getMetricMin(x0, y0, z0);
  reread.getMetricMax(x1, y1, z1);
  EXPECT_TRUE(a.bounds.isApprox(Eigen::AlignedBox3d(Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1))));
  // Every cell centre: inside an obstacle iff occupied, or unknown under the occupied policy.
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> ux(x0, x1), uy(y0, y1), uz(z0, z1);
  int unknown_seen = 0;
  for (int s = 0; s < 3000; ++s) {
    const Eigen::Vector3d q(ux(rng), uy(rng), uz(rng));
    const octomap::OcTreeNode* node = reread.search(q.x(), q.y(), q.z());
    const bool occ = node != nullptr && reread.isNodeOccupied(node);
    unknown_seen += node == nullptr;
    auto inside = [&](const Environment& env) {
      for (const Obstacle& o : env.obstacles) {
        if (o.halfspaces.MaxViolation(q) < -1e-9) return true;
      }
      return false;
    };
    auto outside = [&](const Environment& env) {
      for (const Obstacle& o : env.obstacles) {
        if (o.halfspaces.MaxViolation(q) < 1e-9) return false;
      }
      return true;
    };
    // Points on a cell face are skipped (either answer is right there).
    if (occ || node == nullptr) {
      EXPECT_FALSE(outside(a)) << q.transpose();
    } else {
      EXPECT_FALSE(inside(a)) << q.transpose();
    }
    if (occ) EXPECT_FALSE(outside(b)) << q.transpose();
    else EXPECT_FALSE(inside(b)) << q.transpose();
  }
  EXPECT_GT(unknown_seen, 0);
  EXPECT_GT(a.obstacles.size(), 0u);
  EXPECT_THAT(ThrowMessage([&] { (void)LoadEnvironment(dir.File("none.bt")); }),
              AllOf(HasSubstr("none.bt"), HasSubstr("cannot open")));
}

}  // namespace
}  // namespace clutterfly::environment
