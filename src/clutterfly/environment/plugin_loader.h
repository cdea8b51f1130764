#pragma once
/** @file
Internal to the environment loaders: opening a loader plugin (a loadable module that holds a
heavy third-party library, see sdf_plugin.h and mesh_plugin.h) on its first use.

The plugin is opened with dlopen() by its file name, so the dynamic loader finds it through the
calling program's RUNPATH (the build tree's lib/, or <prefix>/<libdir> and $ORIGIN for installed
programs; see the environment module's CMakeLists.txt), LD_LIBRARY_PATH and the system's library
folders. It is never closed (the libraries keep process-wide state). Before its entry point is
used, its ABI function must return the stamp this build computed from the same header. */

#include <string>

namespace clutterfly::environment::internal {

/** An opened plugin's entry point, or why there is none. */
struct PluginEntry {
  void* entry = nullptr;
  /** When `entry` is null: what is missing and why, naming the plugin file. */
  std::string error;
};

/** Opens `file`, checks that `abi_symbol` (a `long ()`) returns `stamp` and looks up
`entry_symbol`. `what` says what the plugin reads ("SDFormat files"), for the message. Call once
per plugin and keep the result (a function-local static). */
[[nodiscard]] PluginEntry OpenPlugin(const char* file, const char* abi_symbol, long stamp,
                                     const char* entry_symbol, const std::string& what);

}  // namespace clutterfly::environment::internal
