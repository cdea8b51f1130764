#include "clutterfly/geometry/aabb_tree.h"

#include <random>
#include <stdexcept>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace clutterfly::geometry {
namespace {

using Eigen::AlignedBox3d;
using Eigen::Vector3d;

// n boxes of very different sizes (points, slabs, big boxes) in [0, 10]^3, some of them on a
// lattice so that faces touch exactly.
std::vector<AlignedBox3d> RandomBoxes(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 10.0), s(0.0, 1.0);
  std::vector<AlignedBox3d> boxes;
  for (int i = 0; i < n; ++i) {
    const Vector3d lo(u(rng), u(rng), u(rng));
    Vector3d size(s(rng), s(rng), s(rng));
    if (i % 7 == 0) size *= 4.0;
    if (i % 11 == 0) size.setZero();
    if (i % 5 == 0) {
      const Vector3d cell = (lo * 2.0).array().floor() / 2.0;
      boxes.emplace_back(cell, cell + Vector3d::Constant(0.5));
      continue;
    }
    boxes.emplace_back(lo, lo + size);
  }
  return boxes;
}

std::vector<int> BruteForce(const std::vector<AlignedBox3d>& boxes, const AlignedBox3d& q) {
  std::vector<int> out;
  for (int i = 0; i < static_cast<int>(boxes.size()); ++i) {
    bool meets = true;
    for (int a = 0; a < 3; ++a) {
      meets = meets && boxes[i].min()(a) <= q.max()(a) && q.min()(a) <= boxes[i].max()(a);
    }
    if (meets) out.push_back(i);
  }
  return out;
}

TEST(AabbTree, IntersectingEqualsBruteForce) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 11.0), s(0.0, 3.0);
  for (int n : {0, 1, 3, 4, 5, 17, 200, 3000}) {
    const std::vector<AlignedBox3d> boxes = RandomBoxes(n, rng);
    for (int leaf : {1, 4, 16}) {
      const AabbTree tree(boxes, leaf);
      ASSERT_EQ(tree.size(), n);
      for (int trial = 0; trial < 200; ++trial) {
        const Vector3d lo(u(rng), u(rng), u(rng));
        Vector3d size(s(rng), s(rng), s(rng));
        if (trial % 4 == 0) size.setZero();  // point queries
        AlignedBox3d q(lo, lo + size);
        if (trial % 9 == 0 && n > 0) q = boxes[trial % n];  // touching faces exactly
        const std::vector<int> expected = BruteForce(boxes, q);
        EXPECT_EQ(tree.Intersecting(q), expected) << "n " << n << " leaf " << leaf;
        EXPECT_EQ(tree.CountIntersecting(q), static_cast<int>(expected.size()));
      }
    }
  }
}

TEST(AabbTree, NodesHoldTheirItemsAndPartitionThem) {
  std::mt19937 rng(5);
  const std::vector<AlignedBox3d> boxes = RandomBoxes(1000, rng);
  const AabbTree tree(boxes, 4);
  std::vector<int> seen(boxes.size(), 0);
  for (int i = 0; i < tree.num_nodes(); ++i) {
    const AabbTree::Node& n = tree.node(i);
    ASSERT_GT(n.count(), 0);
    for (int k = n.begin; k < n.end; ++k) EXPECT_TRUE(n.box.contains(boxes[tree.items()[k]]));
    if (n.leaf()) {
      EXPECT_LE(n.count(), 4);
      for (int k = n.begin; k < n.end; ++k) ++seen[tree.items()[k]];
    } else {
      const AabbTree::Node& l = tree.node(n.left);
      const AabbTree::Node& r = tree.node(n.right);
      EXPECT_EQ(l.begin, n.begin);
      EXPECT_EQ(l.end, r.begin);
      EXPECT_EQ(r.end, n.end);
    }
  }
  for (int c : seen) EXPECT_EQ(c, 1);  // every item in exactly one leaf
}

TEST(AabbTree, Errors) {
  const std::vector<AlignedBox3d> bad{AlignedBox3d(Vector3d(1, 0, 0), Vector3d(0, 1, 1))};
  EXPECT_THAT([&] { AabbTree t(bad); }, ::testing::ThrowsMessage<std::invalid_argument>(
                                            ::testing::HasSubstr("box 0")));
  EXPECT_THROW(AabbTree({}, 0), std::invalid_argument);
}

}  // namespace
}  // namespace clutterfly::geometry
