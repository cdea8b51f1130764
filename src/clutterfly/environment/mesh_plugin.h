#pragma once
/** @file
Internal to the mesh loader: the interface between mesh_obstacles.cc (in the environment
library) and the plugin that holds assimp (mesh_plugin.cc, built as the loadable module
libclutterfly_assimp.so), opened on the first mesh file read (plugin_loader.h).

Why a plugin: assimp, with draco and minizip that it links, is mapped and relocated by every
process that links it (its cost: bench/results/startup.md), and only mesh files need it.

The plugin runs assimp's importer and walks the scene graph: every face of every mesh of every
node, placed by the node transforms, fanned into triangles, coordinates widened to the double
nearest their shortest decimal. The host checks and welds them as when assimp was linked in. */

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace clutterfly::environment::internal {

/** Bumped whenever MeshImportRequest, MeshImport or the entry points change. */
inline constexpr int kMeshPluginAbi = 1;

/** The plugin's file name (CMake's MODULE library name for target clutterfly_assimp). */
inline constexpr const char* kMeshPluginFile = "libclutterfly_assimp.so";

/** A file (`data` null: `path`) or a buffer (`data`, `size`, `extension` as assimp's hint). */
struct MeshImportRequest {
  std::string path;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  std::string extension;
};

/** One triangle in the file's frame (before units and the up axis), and its mesh name's index. */
struct MeshImportTriangle {
  std::array<std::array<double, 3>, 3> p{};
  int name = 0;
};

struct MeshImport {
  /** The importer returned a scene; else `importer_error` is assimp's message. */
  bool ok = false;
  std::string importer_error;
  /** The scene's SourceAsset_Format metadata ("" if none). */
  std::string format;
  /** Per mesh instance: the node's name, or the mesh's when the node has none. */
  std::vector<std::string> names;
  std::vector<MeshImportTriangle> triangles;
  /** Faces of all the scene's meshes (points and lines included). */
  long long faces = 0;
  /** The walk stopped: a problem with the file (a vertex that is not finite). */
  std::optional<std::string> failure;
};

/** kMeshPluginAbi with the sizes of the types that cross the boundary, as each side compiled them. */
constexpr long MeshPluginAbiStamp() {
  return kMeshPluginAbi * 1000000L + static_cast<long>(sizeof(MeshImportRequest) +
                                                       7 * sizeof(MeshImportTriangle) +
                                                       31 * sizeof(MeshImport));
}

/** The plugin's entry points (extern "C" names, looked up with dlsym). */
using MeshPluginImportFunction = void (*)(const MeshImportRequest& request, MeshImport* result);
inline constexpr const char* kMeshPluginAbiSymbol = "clutterfly_assimp_abi";
inline constexpr const char* kMeshPluginImportSymbol = "clutterfly_assimp_import";

}  // namespace clutterfly::environment::internal
