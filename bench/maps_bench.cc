// Load times of point clouds and OctoMap maps, stage by stage (bench/results/maps.md):
// reading, voxels, merging into boxes, obstacles, and the inflation every plan starts with.
//
//   maps_bench FILE [VOXEL_M]     (a .pcd / face-less .ply, or a .bt / .ot)

#include <chrono>
#include <cstdio>
#include <string>

#include "clutterfly/environment/environment.h"
#include "clutterfly/environment/occupancy.h"
#include "clutterfly/environment/octomap_map.h"
#include "clutterfly/environment/point_cloud.h"

namespace env = clutterfly::environment;

namespace {
double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s FILE [VOXEL_M]\n", argv[0]);
    return 2;
  }
  try {
    const std::string path = argv[1];
    const double voxel = argc > 2 ? std::stod(argv[2]) : 0.1;
    const bool octomap = path.size() > 3 && (path.substr(path.size() - 3) == ".bt" ||
                                             path.substr(path.size() - 3) == ".ot");
    auto t0 = std::chrono::steady_clock::now();
    env::OccupancyGrid grid;
    double t_read = 0.0;
    double t_grid = 0.0;
    std::size_t points = 0;
    if (octomap) {
      std::FILE* f = std::fopen(path.c_str(), "rb");
      if (f == nullptr) throw std::invalid_argument(path + ": cannot open");
      std::string bytes;
      char buffer[1 << 16];
      std::size_t n;
      while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0) bytes.append(buffer, n);
      std::fclose(f);
      const env::OctoMapTree tree = env::ParseOctoMap(bytes, path.back() == 't' && path[path.size() - 2] == 'b', path);
      points = tree.leaves.size();
      t_read = Since(t0);
      t0 = std::chrono::steady_clock::now();
      grid = env::OctoMapGrid(path, tree);
      t_grid = Since(t0);
    } else {
      const Eigen::Matrix3Xd p = path.substr(path.size() - 4) == ".ply" ? env::ReadPlyPoints(path)
                                                                        : env::ReadPcdPoints(path);
      points = static_cast<std::size_t>(p.cols());
      t_read = Since(t0);
      t0 = std::chrono::steady_clock::now();
      grid = env::VoxelizePoints(path, p, voxel);
      t_grid = Since(t0);
    }
    const env::CellCounts counts = env::CountCells(grid);
    for (const bool with_unknown : {true, false}) {
      if (!with_unknown && counts.unknown == 0) continue;
      t0 = std::chrono::steady_clock::now();
      const auto boxes = env::MergeOccupiedCells(grid, with_unknown);
      const double t_merge = Since(t0);
      env::LoadOptions options;
      options.voxel_size = voxel;
      options.unknown = with_unknown ? env::UnknownSpace::kOccupied : env::UnknownSpace::kFree;
      t0 = std::chrono::steady_clock::now();
      const env::Environment e = env::OccupancyEnvironment(path, grid, options);
      const double t_env = Since(t0) - t_merge;  // OccupancyEnvironment merges again
      t0 = std::chrono::steady_clock::now();
      const auto inflated = env::InflateObstacles(e.obstacles, 0.06);
      const double t_inflate = Since(t0);
      const std::int64_t solid = counts.occupied + (with_unknown ? counts.unknown : 0);
      std::printf("%s unknown=%s: %zu %s, grid %d x %d x %d at %g m, %lld occupied + %lld unknown "
                  "cells, %zu boxes (%.1f solid cells per box); read %.3f s, grid %.3f s, merge "
                  "%.3f s, obstacles %.3f s, inflation by 0.06 m %.3f s\n",
                  path.c_str(), with_unknown ? "occupied" : "free", points,
                  octomap ? "leaves" : "points", grid.size.x(), grid.size.y(), grid.size.z(),
                  grid.voxel_size, static_cast<long long>(counts.occupied),
                  static_cast<long long>(counts.unknown), boxes.size(),
                  static_cast<double>(solid) / static_cast<double>(boxes.size()), t_read, t_grid,
                  t_merge, t_env, t_inflate);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "maps_bench: %s\n", e.what());
    return 2;
  }
  return 0;
}
