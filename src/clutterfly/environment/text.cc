#include "clutterfly/environment/text.h"

#include <cmath>
#include <cstdio>

namespace clutterfly::environment {

std::string FormatNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  // Nine significant digits: exact for what people type, free of round-off tails (0.01, not
  // 0.010000000000000009).
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.9g", value);
  return buffer;
}

std::string FormatVector(const Eigen::Vector3d& v) {
  // Appended piece by piece: "literal" + std::string trips GCC 12's -Wrestrict (PR 105329).
  std::string text = "(";
  text += FormatNumber(v.x());
  text += ", ";
  text += FormatNumber(v.y());
  text += ", ";
  text += FormatNumber(v.z());
  text += ")";
  return text;
}

}  // namespace clutterfly::environment
