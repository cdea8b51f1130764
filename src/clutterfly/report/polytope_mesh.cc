#include "clutterfly/report/polytope_mesh.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace clutterfly::report {

TriangleMesh MeshFromPolytope(const Eigen::Matrix3Xd& vertices, const Eigen::MatrixX3d& A,
                              const Eigen::VectorXd& b, double tolerance) {
  if (A.rows() != b.size()) {
    throw std::invalid_argument("MeshFromPolytope: A has " + std::to_string(A.rows()) +
                                " rows but b has " + std::to_string(b.size()) + " entries");
  }
  if (vertices.cols() < 4) {
    throw std::invalid_argument("MeshFromPolytope: " + std::to_string(vertices.cols()) +
                                " vertices, expected at least 4");
  }
  TriangleMesh mesh;
  mesh.vertices = vertices;
  for (int f = 0; f < A.rows(); ++f) {
    const Eigen::Vector3d n = A.row(f).transpose();
    std::vector<int> on_face;
    for (int v = 0; v < vertices.cols(); ++v) {
      if (std::abs(n.dot(vertices.col(v)) - b(f)) <= tolerance) on_face.push_back(v);
    }
    if (on_face.size() < 3) continue;
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    for (int v : on_face) center += vertices.col(v);
    center /= static_cast<double>(on_face.size());
    // An orthonormal frame (u, w) of the face plane with u x w = n, so increasing angle runs
    // counter-clockwise seen from outside.
    const Eigen::Vector3d helper =
        std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    const Eigen::Vector3d u = n.cross(helper).normalized();
    const Eigen::Vector3d w = n.cross(u);
    std::vector<std::pair<double, int>> around;
    for (int v : on_face) {
      const Eigen::Vector3d r = vertices.col(v) - center;
      around.emplace_back(std::atan2(r.dot(w), r.dot(u)), v);
    }
    std::sort(around.begin(), around.end());
    for (size_t k = 1; k + 1 < around.size(); ++k) {
      mesh.triangles.emplace_back(around[0].second, around[k].second, around[k + 1].second);
    }
  }
  return mesh;
}

}  // namespace clutterfly::report
