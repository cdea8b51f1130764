// libFuzzer target: OctoMap .bt and .ot trees (environment/octomap_map.h; the first byte picks
// the format), then the map's voxel grid when it is small.
#include <algorithm>

#include "clutterfly/environment/octomap_map.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace clutterfly;
  if (size == 0) return 0;
  const bool binary = (data[0] & 1) != 0;
  const std::string text = fuzz::AsText(data + 1, size - 1);
  environment::OctoMapTree tree;
  if (!fuzz::ParsesOrRejects([&] { tree = environment::ParseOctoMap(text, binary, "fuzz.bt"); })) {
    return 0;
  }
  fuzz::Require(tree.resolution > 0.0, "accepted resolution is positive");
  if (tree.leaves.empty()) return 0;
  Eigen::Vector3i lo = Eigen::Vector3i::Constant(1 << 16);
  Eigen::Vector3i hi = Eigen::Vector3i::Zero();
  for (const auto& leaf : tree.leaves) {
    fuzz::Require(leaf.depth >= 0 && leaf.depth <= 16, "leaf depth within the tree");
    lo = lo.cwiseMin(leaf.key);
    hi = hi.cwiseMax(leaf.key + Eigen::Vector3i::Constant(1 << (16 - leaf.depth)));
  }
  const Eigen::Vector3i extent = hi - lo;
  if (static_cast<double>(extent.x()) * extent.y() * extent.z() > 1 << 18) return 0;
  environment::OccupancyGrid grid;
  if (!fuzz::ParsesOrRejects([&] { grid = environment::OctoMapGrid("fuzz", tree); })) return 0;
  fuzz::Require(grid.size == extent, "the grid is the leaves' bounding box");
  return 0;
}
