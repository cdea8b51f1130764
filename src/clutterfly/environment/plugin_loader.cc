#include "clutterfly/environment/plugin_loader.h"

#include <dlfcn.h>

namespace clutterfly::environment::internal {

PluginEntry OpenPlugin(const char* file, const char* abi_symbol, long stamp,
                       const char* entry_symbol, const std::string& what) {
  PluginEntry p;
  const std::string by = what + " are read by the plugin " + file + " (built and installed with clutterfly)";
  dlerror();
  void* handle = dlopen(file, RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* error = dlerror();
    p.error = by + ", which could not be loaded: " + (error ? error : "unknown error") +
              "; expected it in the program's RUNPATH, LD_LIBRARY_PATH or the system's library folders";
    return p;
  }
  const auto abi = reinterpret_cast<long (*)()>(dlsym(handle, abi_symbol));
  void* entry = dlsym(handle, entry_symbol);
  if (abi == nullptr || entry == nullptr) {
    p.error = by + ", but the library loaded has no " + abi_symbol + " or " + entry_symbol +
              "; expected clutterfly's plugin";
  } else if (const long found = abi(); found != stamp) {
    p.error = by + ", but the library loaded was built from other clutterfly sources (ABI " +
              std::to_string(found) + ", expected " + std::to_string(stamp) +
              "); expected the plugin of this build";
  } else {
    p.entry = entry;
  }
  return p;
}

}  // namespace clutterfly::environment::internal
