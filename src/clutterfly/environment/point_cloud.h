#pragma once
/** @file
Point clouds as environments: PCD (ASCII, binary and binary_compressed) and PLY point clouds
(ASCII, binary little and big endian; a PLY with a face element is a mesh, read by
LoadMeshObstacles()). Only the x, y, z fields are read (any numeric type); other fields are
skipped. The readers are written here rather than taken from PCL, which Debian ships with
thousands of dependent packages; binary_compressed PCD data is LZF (liblzf's format, the one PCL
writes), decompressed by a 40-line decoder below that checks every back reference.

Points become voxels of edge options.voxel_size on the grid of whole multiples of the voxel
(cell i on an axis is [i h, (i + 1) h)); a cell holding a point is occupied, every other cell is
free: a point cloud has no unknown space (options.unknown does not apply). The grid is the block
of cells from the lowest to the highest point, which is also the environment's default bounds;
the occupied cells are merged into boxes by OccupancyEnvironment().

Non-finite points: a PCD cloud that is organized (HEIGHT > 1) marks invalid pixels with x, y and
z all NaN, as PCL does; those points are skipped. Any other non-finite coordinate is an error
naming the file and the point's index. */

#include <string>

#include <Eigen/Core>

#include "clutterfly/environment/environment.h"
#include "clutterfly/environment/load_options.h"
#include "clutterfly/environment/occupancy.h"

namespace clutterfly::environment {

/** The points of a PCD file, one per column (invalid pixels of an organized cloud dropped).
@throws std::invalid_argument "FILE: ..." for a missing or malformed header, no x/y/z field,
truncated or corrupt data, a non-finite point ("point 17: x is nan"). */
[[nodiscard]] Eigen::Matrix3Xd ReadPcdPoints(const std::string& path);

/** As ReadPcdPoints() on the bytes of a file; `source_name` names it in messages. */
[[nodiscard]] Eigen::Matrix3Xd ParsePcdPoints(const std::string& bytes,
                                              const std::string& source_name);

/** The vertices of a PLY point cloud.
@throws std::invalid_argument "FILE: ..." as ReadPcdPoints(), and if the file has a face element
with at least one face ("has N faces: a mesh, not a point cloud"). */
[[nodiscard]] Eigen::Matrix3Xd ReadPlyPoints(const std::string& path);

/** As ReadPlyPoints() on bytes. */
[[nodiscard]] Eigen::Matrix3Xd ParsePlyPoints(const std::string& bytes,
                                              const std::string& source_name);

/** True if the file starts with a PLY header that declares no face (or zero faces): a point
cloud. False for a mesh and for anything that is not a readable PLY header (the mesh reader then
reports it). */
[[nodiscard]] bool IsPlyPointCloud(const std::string& path);

/** Bins points into occupied voxels of edge `voxel_size` (> 0) on the grid of whole multiples.
@throws std::invalid_argument naming `what` if there is no point or the block is too large
(MakeGrid()). */
[[nodiscard]] OccupancyGrid VoxelizePoints(const std::string& what, const Eigen::Matrix3Xd& points,
                                           double voxel_size);

/** A .pcd or .ply point cloud as an environment (VoxelizePoints() at options.voxel_size, then
OccupancyEnvironment()); the file's name decides the format.
@throws std::invalid_argument as the readers, or for another extension. */
[[nodiscard]] Environment LoadPointCloudEnvironment(const std::string& path,
                                                    const LoadOptions& options = {});

/** Decompresses LZF data (liblzf's format) into exactly `expected_size` bytes.
@throws std::invalid_argument if the data is corrupt (a reference before the start, a run past
the end) or decompresses to another size. */
[[nodiscard]] std::string LzfDecompress(const std::string& compressed, std::size_t expected_size);

}  // namespace clutterfly::environment
