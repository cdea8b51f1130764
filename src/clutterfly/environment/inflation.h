#pragma once
/** @file
Obstacle inflation by the vehicle radius, as the paper does it (Landry et al., Sec. III-A): every
face plane of an obstacle is moved outward along its unit normal by the radius r, giving
{x : A x <= b + r}.

Why this is safe: if y is within distance r of a point x of the obstacle, then for every unit
face normal a_i, a_i.y = a_i.x + a_i.(y - x) <= b_i + |y - x| <= b_i + r. So the inflated polytope
contains the Minkowski sum of the obstacle with the ball of radius r, and a vehicle sphere of
radius r whose centre stays outside the inflated polytope cannot touch the obstacle. The
inflated set is larger than the Minkowski sum near edges and corners (by up to r (sec(theta/2) -
1) at a dihedral angle theta); that is the price of keeping it a polytope with the same faces. */

#include "clutterfly/environment/environment.h"

namespace clutterfly::environment {

/** One obstacle inflated by `radius` (metres), as InflateObstacles() does for each.
@throws std::invalid_argument if radius is negative or not finite. */
[[nodiscard]] Obstacle InflateObstacle(const Obstacle& obstacle, double radius);

}  // namespace clutterfly::environment
