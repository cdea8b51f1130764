#pragma once
/** @file
Triangle meshes of convex polytopes, for drawing. */

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace clutterfly::report {

/** A closed triangle mesh: `vertices` (metres, one per column) and triangles as index triples,
counter-clockwise seen from outside (outward normals). */
struct TriangleMesh {
  Eigen::Matrix3Xd vertices;
  std::vector<Eigen::Vector3i> triangles;
};

/** The boundary of the convex polytope whose extreme points are `vertices` and whose faces are
{x : A.row(i) x = b(i)} (rows of A unit outward normals, as HPolytope keeps them): for each face,
the vertices within `tolerance` metres of its plane, ordered around the face and fanned into
triangles. Faces with fewer than three such vertices are skipped.
@throws std::invalid_argument if A and b sizes disagree or there are fewer than 4 vertices. */
TriangleMesh MeshFromPolytope(const Eigen::Matrix3Xd& vertices, const Eigen::MatrixX3d& A,
                              const Eigen::VectorXd& b, double tolerance = 1e-7);

}  // namespace clutterfly::report
