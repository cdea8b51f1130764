#pragma once
/** @file
Number and vector formatting shared by the environment's messages and summaries. */

#include <string>

#include <Eigen/Core>

namespace clutterfly::environment {

/** Shortest round-trip decimal form of a number ("0.06", "nan", "-inf"). */
[[nodiscard]] std::string FormatNumber(double value);

/** "(x, y, z)" with FormatNumber() entries. */
[[nodiscard]] std::string FormatVector(const Eigen::Vector3d& v);

}  // namespace clutterfly::environment
