#pragma once
/** @file
Number and vector formatting shared by the environment's messages and summaries, and the
nesting guard the JSON readers (io's trajectory files, regions' region sets) run first. */

#include <string>
#include <string_view>

#include <Eigen/Core>

namespace clutterfly::environment {

/** A number with 9 significant digits ("0.06", "1e-05", "nan", "-inf"). */
[[nodiscard]] std::string FormatNumber(double value);

/** "(x, y, z)" with FormatNumber() entries. */
[[nodiscard]] std::string FormatVector(const Eigen::Vector3d& v);

/** Throws std::invalid_argument naming `source` and the line and column of the bracket at which
`text` nests JSON arrays and objects deeper than `max_depth`. Brackets inside strings do not
count; every other error is left to the parser. nlohmann::json copies, writes and destroys
values recursively, so a file nested 30 000 levels deep would overflow the stack; the formats
read here need fewer than 10 levels. */
void CheckJsonNesting(std::string_view text, const std::string& source, int max_depth = 64);

}  // namespace clutterfly::environment
