#pragma once
/** @file
Number and vector formatting shared by the environment's messages and summaries. */

#include <string>

#include <Eigen/Core>

namespace clutterfly::environment {

/** A number with 9 significant digits ("0.06", "1e-05", "nan", "-inf"). */
[[nodiscard]] std::string FormatNumber(double value);

/** "(x, y, z)" with FormatNumber() entries. */
[[nodiscard]] std::string FormatVector(const Eigen::Vector3d& v);

}  // namespace clutterfly::environment
