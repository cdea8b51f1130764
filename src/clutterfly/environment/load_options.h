#pragma once
/** @file
How environment files are read beyond what they say themselves: where `package://` and
`model://` URIs are looked up, the scale of mesh files without units, the tolerance of the convex
decomposition of non-convex meshes, and how point clouds and occupancy maps become obstacles.
The command line sets these with --package-path, --mesh-scale, --decomposition-tolerance,
--voxel and --unknown (docs/cli.md); a plan records them so that `simulate` and `report` read the
same obstacles again. */

#include <string>
#include <vector>

namespace clutterfly::environment {

/** What an occupancy map's unknown (never observed) space counts as. */
enum class UnknownSpace {
  /** Unknown space is an obstacle (the safe default: a plan only crosses observed free space). */
  kOccupied,
  /** Unknown space is free (for maps known to be complete). */
  kFree,
};

/** "occupied" or "free". */
const char* ToString(UnknownSpace unknown);

/** Parses "occupied" or "free".
@throws std::invalid_argument naming `what` (e.g. "--unknown") and the accepted values. */
UnknownSpace ParseUnknownSpace(const std::string& text, const std::string& what);

/** Options of the loaders (LoadEnvironment()). The defaults read every file as it says. */
struct LoadOptions {
  /** Folders searched, in order, for the package of a `package://NAME/...` URI (NAME/ below
  one of them, or the folder itself when its name is NAME) and for the model of a
  `model://NAME/...` URI; after them come ROS_PACKAGE_PATH, then GAZEBO_MODEL_PATH and SDF_PATH
  (colon-separated). */
  std::vector<std::string> package_paths;
  /** Factor (> 0) applied to the coordinates of mesh files whose format carries no unit (OBJ,
  PLY, STL, OFF); formats with units (COLLADA's <unit>, glTF's metres, 3MF's unit) are converted to metres
  and not scaled again. A mesh's own scale in URDF/SDF/YAML multiplies it. */
  double mesh_scale{1.0};
  /** Largest distance (metres, > 0) by which the convex pieces of a non-convex mesh may reach
  beyond the mesh's surface (the pieces always cover the mesh). */
  double decomposition_tolerance{0.02};
  /** Edge (metres, > 0) of the voxels a point cloud is binned into before its occupied voxels
  are merged into boxes. */
  double voxel_size{0.1};
  /** What the unknown space of an occupancy map counts as. */
  UnknownSpace unknown{UnknownSpace::kOccupied};
};

/** True if every member is the default. */
bool IsDefault(const LoadOptions& options);

/** Checks the values (finite and positive sizes).
@throws std::invalid_argument "load options: FIELD: what was found; what was expected". */
void ValidateLoadOptions(const LoadOptions& options);

}  // namespace clutterfly::environment
