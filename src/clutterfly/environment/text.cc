#include "clutterfly/environment/text.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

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

void CheckJsonNesting(std::string_view text, const std::string& source, int max_depth) {
  int depth = 0;
  bool in_string = false;
  std::size_t line = 1;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      line_start = i + 1;
    }
    if (in_string) {
      if (c == '\\') {
        ++i;  // an escape: the next character cannot end the string
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > max_depth) {
        throw std::invalid_argument(source + ": arrays and objects nested deeper than " +
                                    std::to_string(max_depth) + " levels at line " +
                                    std::to_string(line) + ", column " +
                                    std::to_string(i - line_start + 1));
      }
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

}  // namespace clutterfly::environment
