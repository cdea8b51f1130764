#pragma once
/** @file
Seeded random obstacle fields of any size, for scaling benchmarks: forests of vertical poles and
fields of thin strings at random orientations. The same options (seed included) always give the
same field on the same standard library (std::mt19937 with uniform distributions).

The fields are not guaranteed passable: a dense field may block every route. Start and goal lie
outside the obstacle region, `approach_length` / 2 before and after it along x, so they always
have that much clearance. */

#include <cstdint>

#include <Eigen/Geometry>

#include "clutterfly/environment/environment.h"
#include "clutterfly/environment/primitives.h"

namespace clutterfly::environment {

/** Options for GenerateRandomForest(). */
struct RandomForestOptions {
  /** Number of poles (>= 0). */
  int num_poles{100};
  /** Box the obstacles fill (metres); poles span its full height. */
  Eigen::AlignedBox3d region{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1)};
  /** Pole radii are uniform in [min_radius, max_radius] (metres, 0 < min <= max). */
  double min_radius{0.01};
  double max_radius{0.03};
  /** Vehicle radius written into the environment (metres, > 0). */
  double vehicle_radius{0.06};
  /** Length (metres, > 0) added to the region on the -x and +x sides to form the bounds. */
  double approach_length{0.3};
  /** Prism sides per pole (>= 3). */
  int sides{kDefaultCylinderSides};
  std::uint32_t seed{0};
};

/** Poles with axis-parallel (vertical) axes at uniformly random (x, y) in the region, named
"pole_<i>". @throws std::invalid_argument naming the option if an option is out of range. */
[[nodiscard]] Environment GenerateRandomForest(const RandomForestOptions& options);

/** Options for GenerateRandomStringField(). */
struct RandomStringFieldOptions {
  /** Number of strings (>= 0). */
  int num_strings{100};
  Eigen::AlignedBox3d region{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1)};
  /** String radii, metres (2 to 3 mm thick by default). */
  double min_radius{0.001};
  double max_radius{0.0015};
  double vehicle_radius{0.06};
  double approach_length{0.3};
  int sides{kDefaultCylinderSides};
  std::uint32_t seed{0};
};

/** Strings through a uniformly random point of the region along a uniformly random direction,
clipped to the region (so each spans it wall to wall), named "string_<i>".
@throws std::invalid_argument naming the option if an option is out of range. */
[[nodiscard]] Environment GenerateRandomStringField(const RandomStringFieldOptions& options);

}  // namespace clutterfly::environment
