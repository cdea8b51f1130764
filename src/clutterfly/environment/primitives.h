#pragma once
/** @file
Obstacle primitives, each turned into the convex hull of a finite point set that CONTAINS the true
shape (so planning around the hull is safe around the shape). Units are metres and radians. */

#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clutterfly/environment/environment.h"

namespace clutterfly::environment {

/** Default number of side faces of the prism that stands in for a cylinder. */
inline constexpr int kDefaultCylinderSides = 8;

/** Number of faces of the polyhedron that stands in for a sphere (a once-subdivided icosahedron:
80 triangles, 42 vertices). */
inline constexpr int kSphereFaces = 80;

/** Rotation from roll, pitch, yaw (radians): R = Rz(yaw) Ry(pitch) Rx(roll), the URDF
convention (fixed axes x, then y, then z). */
[[nodiscard]] Eigen::Matrix3d RotationFromRpy(const Eigen::Vector3d& rpy);

/** A box with centre `center`, edge lengths `size` (> 0) along its own axes, rotated by `rpy`.
The hull is exact (8 corners). With rpy exactly zero the obstacle is written directly (corners
and the six axis planes, in the order and with the bits MakeObstacle()'s qhull run gives them)
instead of running qhull, which dominates loading maps of 10^5 voxel boxes.
@throws std::invalid_argument naming `name` if a value is not finite or a size is not > 0. */
[[nodiscard]] Obstacle MakeBox(std::string name, const Eigen::Vector3d& center,
                               const Eigen::Vector3d& size,
                               const Eigen::Vector3d& rpy = Eigen::Vector3d::Zero());

/** The cylinder of `radius` around the segment from `from` to `to`, replaced by the prism with
`sides` side faces whose INSCRIBED circle has that radius (vertices at radius / cos(pi / sides)),
so the prism contains the cylinder; its end caps are the cylinder's. The prism's angular phase
depends only on the axis direction w: one face normal is the projection of world x onto the
plane normal to w (world y when |w.x| > 0.9), so a vertical pole has faces facing +-x and +-y,
and the same cylinder given in another form (YAML end points, URDF pose) gives the same prism.
@throws std::invalid_argument naming `name` if a value is not finite, radius <= 0, the end
points coincide (closer than 1e-9 m), or sides < 3. */
[[nodiscard]] Obstacle MakeCylinder(std::string name, const Eigen::Vector3d& from,
                                    const Eigen::Vector3d& to, double radius,
                                    int sides = kDefaultCylinderSides);

/** The ball of `radius` at `center`, replaced by a polyhedron with kSphereFaces faces, every face
plane at distance >= radius from the centre (so it contains the ball; its vertices are at most
1.1 radius away).
@throws std::invalid_argument naming `name` if a value is not finite or radius <= 0. */
[[nodiscard]] Obstacle MakeSphere(std::string name, const Eigen::Vector3d& center, double radius);

/** Triangle-mesh vertices from an STL file (binary or ASCII, detected from the content). Units
are those of the file (metres expected). Duplicated corners are kept (harmless for hulls).
@throws std::invalid_argument naming the file if it cannot be read, is truncated, or has no
triangle. */
[[nodiscard]] Eigen::Matrix3Xd ReadStlVertices(const std::string& path);

/** The convex hull of an STL file's vertices, each vertex p mapped to R (scale .* p) + position
with R = RotationFromRpy(rpy).
@throws std::invalid_argument naming `name` and the file as ReadStlVertices() and MakeObstacle(),
or if a scale entry is not > 0. */
[[nodiscard]] Obstacle MakeMesh(std::string name, const std::string& path,
                                const Eigen::Vector3d& scale = Eigen::Vector3d::Ones(),
                                const Eigen::Vector3d& position = Eigen::Vector3d::Zero(),
                                const Eigen::Vector3d& rpy = Eigen::Vector3d::Zero());

}  // namespace clutterfly::environment
