#pragma once
/** @file
Obstacle inflation by the vehicle radius r: a polytope Q that contains the Minkowski sum
P + B_r of the obstacle P with the ball of radius r, so a vehicle sphere whose centre stays
outside Q cannot touch P. Two constructions:

**faces** (the paper's, Landry et al. Sec. III-A): every face plane moved outward by r,
Q = {x : A x <= b + r}. A box's corners grow to r sqrt(3) from the box, its edges to r sqrt(2).

**bevel** (the default): the face planes plus bevel planes at edges and vertices, as in the
"beveled" Minkowski sums of game physics, Q = {x : d.x <= h_P(d) + r for all d in D}, where
h_P(d) = max over the hull's vertices v of d.v is the support function and D a finite set of
unit directions that contains the face normals.

Conservative for ANY finite set of unit directions D: if |y - x| <= r with x in P, then
d.y = d.x + d.(y - x) <= h_P(d) + r. The offsets are computed from the support function (the
vertices), not from the combinatorics below, so a wrong edge or vertex adjacency (round-off)
can only cost tightness, never safety; dropping a plane (redundancy removal) only enlarges Q.
Since D contains the face normals with the face offsets b + r, bevel is a subset of faces.

Tight to a stated factor. Let alpha in (0, 90 deg) and require: for every face F of P (facet,
edge or vertex) and every unit u in the normal cone N(F) of P at F, some d in D lies in N(F)
with angle(d, u) <= alpha. Then every x in Q is within r sec(alpha) of P. Proof: let p be the
point of P nearest x, F the smallest face that contains p, u = (x - p) / |x - p|; u is in N(F).
Take d in D with d in N(F) and angle(d, u) <= alpha: h_P(d) = d.p (d is normal to P at p), so
|x - p| cos(alpha) <= |x - p| d.u = d.x - d.p <= r. Hence
  P + B_r  is inside  Q  is inside  P + B_(r sec alpha),
the Hausdorff distance from Q to the exact offset is at most r (sec(alpha) - 1), and the
tolerance eps of InflationOptions is that gap as a fraction of r: alpha = arccos(1 / (1 + eps)).

How D meets the requirement (N(F) of a facet is its normal; of an edge the great-circle arc
between its two facet normals; of a vertex the convex spherical polygon of its facet normals):
- facets: the normal itself (angle 0);
- edges: the arc cut at its midpoints, recursively, into 2^k equal pieces until each is at most
  2 alpha long (every point of the arc is then within alpha of a sample on it); the samples of an
  edge are computed once, from its facet of lower index, so both of its vertices share them;
- vertices: the polygon (facet normals and the samples of its edges, in order around the
  vertex) is kept as it is if the fan from its first corner has every triangle's covering
  radius at most alpha (a narrow cone); else it is fanned from c = the normalized sum of its
  facet normals (inside it, added to D), and each
  spherical triangle is accepted when its covering radius is at most alpha, else its longest
  side is cut at the midpoint and both halves are tried again (at most 20 cuts deep). The
  covering radius (farthest point of the triangle from its nearest corner) is bounded by the
  triangle's spherical circumradius rho when the circumcentre lies in the triangle, else by half
  its longest side: the nearest-corner distance has no local maximum inside a triangle except at
  a point equidistant from all three corners (moving away from a single nearest corner, or along
  the bisector of two, increases it), and on a side it is at most half that side.
Every sample is a midpoint of directions of N(F), so it lies in N(F) (a convex cone).

For a box and tolerances from 0.129 to 0.41 this gives the 26 directions of the face, edge and
corner normals (covering radius 27.57 deg, so within 1.128 r of the box where faces reach
1.732 r). The planes are then reduced: a plane that holds fewer than three of Q's vertices (qhull,
through geometry::HPolytope::ToVPolytope) is dropped. */

#include <string>
#include <vector>

#include "clutterfly/environment/environment.h"

namespace clutterfly::environment {

enum class InflationMethod {
  /** Face, edge and vertex planes: within radius * (1 + tolerance) of the exact offset. */
  kBevel,
  /** The paper's face shifting, {A x <= b + r}. */
  kFaces,
};

/** "bevel" or "faces". */
[[nodiscard]] const char* ToString(InflationMethod method);

/** The method named "bevel" or "faces". @throws std::invalid_argument naming the text and the
two names otherwise. */
[[nodiscard]] InflationMethod ParseInflationMethod(const std::string& name);

struct InflationOptions {
  InflationMethod method{InflationMethod::kBevel};
  /** Bevel: the largest gap to the exact offset P + B_r as a fraction eps of the radius (every
  point of the inflated polytope is within radius * (1 + eps) of the obstacle); in
  [kMinInflationTolerance, kMaxInflationTolerance]. Unused by faces. */
  double tolerance{0.15};
  /** Worker threads of InflateObstacles() (0: all cores; >= 0). The obstacles are inflated
  independently and stored by index, so the result does not depend on it. */
  int num_threads{0};
};

inline constexpr double kMinInflationTolerance = 0.01;
inline constexpr double kMaxInflationTolerance = 1.0;

/** @throws std::invalid_argument if options.tolerance is outside
[kMinInflationTolerance, kMaxInflationTolerance] or not finite (message names "tolerance"). */
void ValidateInflationOptions(const InflationOptions& options);

/** The bound the inflation guarantees: every point of the inflated polytope is within
radius * InflationFactor(options) of the obstacle: 1 + tolerance for bevel; for faces no bound
independent of the shape (a thin wedge grows without bound), so +infinity. */
[[nodiscard]] double InflationFactor(const InflationOptions& options);

/** The unit directions D of the bevel construction for `obstacle` with sampling angle
`max_angle` (radians, in (0, pi/2)): the face normals first (in the order of
obstacle.halfspaces), then the edge and vertex samples (distinct up to 1e-12).
@throws std::invalid_argument if max_angle is out of range. */
[[nodiscard]] std::vector<Eigen::Vector3d> BevelDirections(const Obstacle& obstacle, double max_angle);

/** One obstacle inflated by `radius` (metres) with `options` (see the file comment): halfspaces
hold the planes (unit normals), hull the vertices (qhull). radius 0 returns the obstacle.
@throws std::invalid_argument if radius is negative or not finite, or options are invalid. */
[[nodiscard]] Obstacle InflateObstacle(const Obstacle& obstacle, double radius,
                                       const InflationOptions& options = {});

/** Every obstacle inflated as InflateObstacle() does (the two-argument form in environment.h uses
the default options: bevel). Axis-aligned boxes (bevel) share one template. Obstacles whose face
normals agree to 1e-9 and whose vertices have the same faces through them (vertical poles of any
radius, height and place; copies of one shape) form a class: its first obstacle (lowest index)
takes the general construction, and each other one takes the same planes with its own support
function and the vertices where the same planes meet, when a check (inflation.cc,
NormalTemplate) proves those are all its inflation's vertices; otherwise the general
construction. Either way the same polytope to round-off, without a hull computation for the
class's others. The hull computations are spread over options.num_threads workers, one per 8 of
them at most, each result stored at its obstacle's index: the same output for any thread count
(a class's others depend on its first obstacle, which is the same whatever the threads).
@throws as InflateObstacle() (for several failing obstacles, the error of the lowest index), or
std::invalid_argument if options.num_threads is negative. */
[[nodiscard]] std::vector<Obstacle> InflateObstacles(const std::vector<Obstacle>& obstacles,
                                                     double radius, const InflationOptions& options);

}  // namespace clutterfly::environment
