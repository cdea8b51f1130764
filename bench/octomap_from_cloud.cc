// Writes an OctoMap .bt from a point cloud, for the map benchmarks (bench/results/maps.md):
// every voxel of the cloud (point_cloud.h's grid, aligned like OctoMap's keys) is one occupied
// observation, every other voxel of the cloud's block one free observation, except the voxels
// inside the --unknown boxes, which stay unobserved (unknown in the map).
//
//   octomap_from_cloud IN.pcd OUT.bt RES [XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX ...]

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <octomap/OcTree.h>

#include "clutterfly/environment/occupancy.h"
#include "clutterfly/environment/point_cloud.h"

namespace env = clutterfly::environment;

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s IN.pcd OUT.bt RES [XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX ...]\n", argv[0]);
    return 2;
  }
  try {
    const double res = std::stod(argv[3]);
    std::vector<Eigen::AlignedBox3d> unknown;
    for (int a = 4; a < argc; ++a) {
      std::string text = argv[a];
      for (char& c : text) c = c == ',' ? ' ' : c;
      std::istringstream in(text);
      Eigen::Vector3d lo, hi;
      if (!(in >> lo.x() >> lo.y() >> lo.z() >> hi.x() >> hi.y() >> hi.z())) {
        std::fprintf(stderr, "octomap_from_cloud: bad box '%s'\n", argv[a]);
        return 2;
      }
      unknown.emplace_back(lo, hi);
    }
    const env::OccupancyGrid grid = env::VoxelizePoints(argv[1], env::ReadPcdPoints(argv[1]), res);
    octomap::OcTree tree(res);
    const Eigen::Vector3i key0 =
        (grid.origin / res).array().round().cast<int>().matrix() + Eigen::Vector3i::Constant(32768);
    long occupied = 0;
    long free = 0;
    for (int k = 0; k < grid.size.z(); ++k) {
      for (int j = 0; j < grid.size.y(); ++j) {
        for (int i = 0; i < grid.size.x(); ++i) {
          const bool occ = grid.At(i, j, k) == env::Cell::kOccupied;
          if (!occ) {
            const Eigen::Vector3d c = grid.origin + res * (Eigen::Vector3d(i, j, k).array() + 0.5).matrix();
            bool hidden = false;
            for (const Eigen::AlignedBox3d& b : unknown) hidden = hidden || b.contains(c);
            if (hidden) continue;
          }
          const octomap::OcTreeKey key(static_cast<octomap::key_type>(key0.x() + i),
                                       static_cast<octomap::key_type>(key0.y() + j),
                                       static_cast<octomap::key_type>(key0.z() + k));
          tree.updateNode(key, occ);
          (occ ? occupied : free) += 1;
        }
      }
    }
    if (!tree.writeBinary(argv[2])) {
      std::fprintf(stderr, "octomap_from_cloud: cannot write %s\n", argv[2]);
      return 1;
    }
    std::printf("%s: %ld occupied, %ld free voxels of %g m, %zu tree nodes\n", argv[2], occupied,
                free, res, tree.size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "octomap_from_cloud: %s\n", e.what());
    return 2;
  }
  return 0;
}
