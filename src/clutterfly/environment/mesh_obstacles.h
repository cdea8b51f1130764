#pragma once
/** @file
Obstacles from a mesh file: the one entry point every loader (YAML `mesh`, URDF and SDF mesh
geometry, a mesh file given as the environment) reads meshes through.

Files are read with assimp (OBJ, COLLADA .dae, PLY with faces, glTF .gltf/.glb, STL, 3MF and the
other formats assimp knows), the scene graph's node transforms applied. Units: COLLADA's
<unit meter=...> and glTF's metres are honoured (assimp 5.2 applies COLLADA's unit itself); 3MF
files are read in their `unit` attribute (millimetres by default, as the 3MF specification
says); every other format carries no unit and is scaled by LoadOptions::mesh_scale. Up axis:
clutterfly's world is z up. COLLADA's <up_axis> is honoured (assimp turns every COLLADA file y
up; it is then turned z up), glTF is y up by its specification and is turned z up (a glTF point
(x, y, z) is (x, -z, y) here); OBJ, STL, PLY and 3MF are read as they are, z up (the ROS and
Gazebo convention for mesh resources).

Each mesh of the file is welded (vertices closer than 1e-9 of the mesh's size are one) and split
into connected components; every component must be a closed surface (else an error naming the
file and the number of open edges); each becomes the convex pieces of
geometry::DecomposeConvex() at LoadOptions::decomposition_tolerance, which cover it. */

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/environment/environment.h"
#include "clutterfly/environment/load_options.h"
#include "clutterfly/geometry/convex_decomposition.h"

namespace clutterfly::environment {

/** The triangles of a file, welded into one mesh (metres, z up, node transforms applied), and
for each triangle the name of the node or mesh it came from. */
struct MeshFile {
  geometry::TriangleMesh mesh;
  /** Names of the file's meshes (node name, else mesh name; may be empty). */
  std::vector<std::string> names;
  /** For each triangle, its index into `names`. */
  std::vector<int> triangle_name;
};

/** Largest coordinate (metres, after units and --mesh-scale) a mesh vertex may have: beyond
any map (UTM northings are below 1e7 m). Vertices near 1e22 m (found by fuzz_mesh) broke the
inflation and region growth (internal errors). */
inline constexpr double kMaxMeshCoordinate = 1e7;

/** The triangles of a file (see the file comment for units and axes). Points and lines are
skipped; triangles whose corners weld together are dropped.
@throws std::invalid_argument "PATH: problem" if the file is missing, assimp cannot read it, it
has no triangle (a PLY without faces: "has no faces; point clouds: see --voxel"), a vertex is
not finite or beyond kMaxMeshCoordinate in some axis. */
[[nodiscard]] MeshFile ReadMeshFile(const std::string& path, double mesh_scale);

/** As ReadMeshFile() on the bytes of a file whose extension is `extension` (e.g. "obj");
`source_name` names it in messages. Formats that refer to other files (OBJ's .mtl, glTF's .bin)
read only what is in the bytes. */
[[nodiscard]] MeshFile ReadMeshBuffer(const std::uint8_t* data, std::size_t size,
                                      const std::string& extension,
                                      const std::string& source_name, double mesh_scale);

/** Statistics of MeshToObstacles(). */
struct MeshDecompositionStats {
  int components{0};
  int pieces{0};
  /** Largest concavity estimate of a piece (metres). */
  double max_excess{0.0};
  /** Components whose piece cap stopped the splitting before the tolerance was met. */
  int capped_components{0};
};

/** Convex obstacles covering `mesh` (already in world coordinates): its connected components,
each decomposed at options.decomposition_tolerance. Named `name` when there is one piece,
`name_<k>` (k from 0) otherwise. `source_name` (the file) names the mesh in messages.
@throws std::invalid_argument "SOURCE: mesh 'NAME' is not closed: N open edges ..." or as
DecomposeConvex(). */
[[nodiscard]] std::vector<Obstacle> MeshToObstacles(const std::string& name,
                                                    const geometry::TriangleMesh& mesh,
                                                    const std::string& source_name,
                                                    const LoadOptions& options,
                                                    MeshDecompositionStats* stats = nullptr);

/** Convex obstacles whose union covers the mesh in the file at `path`, each vertex p of the file
mapped to pose * (scale .* (s p)), where s converts the file's unit to metres (options.mesh_scale
for formats without a unit). Named `name` when there is one piece, `name_<k>` (k from 0)
otherwise.
@throws std::invalid_argument naming `name` and the file if it cannot be read or has no solid
geometry, is not closed, or a scale entry is not > 0. */
[[nodiscard]] std::vector<Obstacle> LoadMeshObstacles(const std::string& name,
                                                      const std::string& path,
                                                      const Eigen::Isometry3d& pose,
                                                      const Eigen::Vector3d& scale,
                                                      const LoadOptions& options);

/** True for the extensions (lower case, with the dot) read as a mesh environment: .obj .dae .ply
.gltf .glb .stl .3mf .off .fbx. */
[[nodiscard]] bool IsMeshExtension(const std::string& extension);

/** A mesh file as the whole environment: every mesh of the file becomes its pieces, named after
the mesh (`<mesh>_<k>`; `mesh<i>` for unnamed meshes); mission defaults as FillMissionDefaults()
(bounds around the pieces). `name` is the path. Validates and records `options`.
@throws std::invalid_argument as ReadMeshFile() and MeshToObstacles(). */
[[nodiscard]] Environment LoadMeshEnvironment(const std::string& path,
                                              const LoadOptions& options = {});

}  // namespace clutterfly::environment
