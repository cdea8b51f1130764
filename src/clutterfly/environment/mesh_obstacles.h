#pragma once
/** @file
Obstacles from a mesh file: the one entry point every loader (YAML `mesh`, URDF and SDF mesh
geometry, a mesh file given as the environment) reads meshes through. */

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/environment/environment.h"
#include "clutterfly/environment/load_options.h"

namespace clutterfly::environment {

/** Convex obstacles whose union covers the mesh in the file at `path`, each vertex p of the file
mapped to pose * (scale .* (s p)), where s converts the file's unit to metres (options.mesh_scale
for formats without a unit). Named `name` when there is one piece, `name_<k>` (k from 0)
otherwise.
@throws std::invalid_argument naming `name` and the file if it cannot be read or has no solid
geometry, or a scale entry is not > 0. */
[[nodiscard]] std::vector<Obstacle> LoadMeshObstacles(const std::string& name,
                                                      const std::string& path,
                                                      const Eigen::Isometry3d& pose,
                                                      const Eigen::Vector3d& scale,
                                                      const LoadOptions& options);

}  // namespace clutterfly::environment
