#pragma once
/** @file
Recognizing the obstacles that are axis-aligned boxes (occupancy maps give 10^5 and more of
them), for the shortcuts that treat them as boxes: their inflation without a hull computation
(inflation.cc) and their instanced drawing in the report. */

#include <optional>

#include <Eigen/Geometry>

#include "clutterfly/environment/environment.h"

namespace clutterfly::environment {

/** The box of `obstacle` if it is an axis-aligned box: eight vertices and six faces whose unit
normals are +-e_x, +-e_y, +-e_z to 1e-12, one for each; nullopt otherwise. The box returned
contains the obstacle (its faces' offsets widened to the hull's extremes). */
[[nodiscard]] std::optional<Eigen::AlignedBox3d> AxisAlignedBoxOf(const Obstacle& obstacle);

}  // namespace clutterfly::environment
