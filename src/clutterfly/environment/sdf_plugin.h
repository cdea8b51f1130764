#pragma once
/** @file
Internal to the SDFormat loader: the interface between sdf_loader.cc (in the environment
library) and the plugin that holds libsdformat (sdf_plugin.cc, built as the loadable module
libclutterfly_sdformat.so).

Why a plugin: libsdformat 12 and ignition-math 6 run static initializers that compile std::regex
patterns when they are loaded (measured in bench/results/startup.md). Linked into the
environment library they ran in every process that links it (every `clutterfly`
command, `import clutterfly`, every test) although only .sdf/.world files need them. The
environment library now opens the plugin with dlopen() on the first SDFormat load and keeps it
for the life of the process; nothing else links libsdformat.

The plugin only runs libsdformat: it reads the document (expanding <include>s through the
host's resolver, resolving every pose through libsdformat's pose graph) into an SdfDocument of
plain values; the host checks those values and builds the obstacles (primitives, meshes,
planes), exactly as when libsdformat was linked in. Both sides are built from this header by
the same build, so C++ types cross the boundary; SdfPluginAbiStamp() is compared before the
first call so that a plugin built from other sources is refused by name. */

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace clutterfly::environment::internal {

/** Bumped whenever SdfRequest, SdfDocument or the entry points change. */
inline constexpr int kSdfPluginAbi = 1;

/** The plugin's file name (CMake's MODULE library name for target clutterfly_sdformat). */
inline constexpr const char* kSdfPluginFile = "libclutterfly_sdformat.so";

/** What the host asks: a file (`text` null) or text (`source` names it). */
struct SdfRequest {
  std::string source;
  const std::string* text = nullptr;
  /** --package-path folders, searched first for model:// (libsdformat's URI map). */
  std::vector<std::string> model_paths;
  /** libsdformat's find-file callback: the path of an <include> URI, or "" if none. */
  std::function<std::string(const std::string&)> find;
};

/** One libsdformat error, as libsdformat gives it. */
struct SdfError {
  std::optional<std::string> file_path;
  std::optional<int> line;
  std::string message;
};

enum class SdfGeometryKind : std::uint8_t {
  kBox, kCylinder, kSphere, kCapsule, kEllipsoid, kMesh, kPlane, kHeightmap, kEmpty, kUnknown
};

/** One <collision>, in the world frame, with its geometry's fields (those of its kind set). */
struct SdfCollision {
  /** "MODEL::...::LINK::COLLISION". */
  std::string name;
  /** The collision frame in the world: a 4x4 homogeneous matrix, column-major (Eigen's
  Isometry3d::matrix().data()), composed in the plugin as the linked loader composed it. */
  std::array<double, 16> world_from_collision{};
  bool has_geometry = false;
  SdfGeometryKind kind = SdfGeometryKind::kEmpty;
  /** Box size; ellipsoid radii; plane normal; mesh scale. */
  std::array<double, 3> vector{};
  /** Cylinder, sphere, capsule radius. */
  double radius = 0.0;
  /** Cylinder and capsule length. */
  double length = 0.0;
  /** Mesh: its <uri>, <submesh> name and <center>, and the SDFormat file that holds it. */
  std::string mesh_uri;
  std::string mesh_submesh;
  bool mesh_center_submesh = false;
  std::string mesh_file_path;
};

/** What libsdformat read. The host builds the collisions in order, then reports `failure`. */
struct SdfDocument {
  /** libsdformat's errors from parsing; when not empty nothing else is set. */
  std::vector<SdfError> errors;
  /** A libsdformat exception's text (sdf::Exception, not a std::exception). */
  std::optional<std::string> exception;
  std::vector<SdfCollision> collisions;
  /** The traversal stopped here, after `collisions`: element and message (a pose that does not
  resolve, no world and no model, more than 10^6 models). */
  std::optional<std::pair<std::string, std::string>> failure;
};

/** kSdfPluginAbi with the sizes of the types that cross the boundary, as each side compiled them. */
constexpr long SdfPluginAbiStamp() {
  return kSdfPluginAbi * 1000000L + static_cast<long>(sizeof(SdfRequest) + 7 * sizeof(SdfError) +
                                                      31 * sizeof(SdfCollision) + 127 * sizeof(SdfDocument));
}

/** The plugin's entry points (extern "C" names, looked up with dlsym). */
using SdfPluginAbiFunction = long (*)();
using SdfPluginReadFunction = void (*)(const SdfRequest& request, SdfDocument* document);
inline constexpr const char* kSdfPluginAbiSymbol = "clutterfly_sdformat_abi";
inline constexpr const char* kSdfPluginReadSymbol = "clutterfly_sdformat_read";

}  // namespace clutterfly::environment::internal
