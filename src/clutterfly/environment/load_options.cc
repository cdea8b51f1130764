#include "clutterfly/environment/load_options.h"

#include <cmath>
#include <stdexcept>

#include <sstream>

namespace clutterfly::environment {

const char* ToString(UnknownSpace unknown) {
  return unknown == UnknownSpace::kFree ? "free" : "occupied";
}

UnknownSpace ParseUnknownSpace(const std::string& text, const std::string& what) {
  if (text == "occupied") return UnknownSpace::kOccupied;
  if (text == "free") return UnknownSpace::kFree;
  throw std::invalid_argument(what + ": '" + text + "', expected 'occupied' or 'free'");
}

bool IsDefault(const LoadOptions& options) {
  const LoadOptions d;
  return options.package_paths.empty() && options.mesh_scale == d.mesh_scale &&
         options.decomposition_tolerance == d.decomposition_tolerance &&
         options.voxel_size == d.voxel_size && options.unknown == d.unknown;
}

void ValidateLoadOptions(const LoadOptions& options) {
  auto positive = [](double value, const char* field, const char* unit) {
    if (!std::isfinite(value) || value <= 0.0) {
      std::ostringstream message;
      message << "load options: " << field << ": " << value << unit
              << "; expected a positive finite number";
      throw std::invalid_argument(message.str());
    }
  };
  positive(options.mesh_scale, "mesh_scale", "");
  positive(options.decomposition_tolerance, "decomposition_tolerance", " m");
  positive(options.voxel_size, "voxel_size", " m");
  for (const std::string& p : options.package_paths) {
    if (p.empty()) throw std::invalid_argument("load options: package_paths: an empty folder name");
  }
}

}  // namespace clutterfly::environment
