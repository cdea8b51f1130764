// libFuzzer target: mesh files through assimp and the convex decomposition
// (environment/mesh_obstacles.h). The first byte picks the format (the extension assimp is told),
// the rest is the file. Every accepted mesh must give pieces that cover its vertices.
#include <array>

#include "clutterfly/environment/mesh_obstacles.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace clutterfly;
  static const std::array<const char*, 8> kExtensions = {"obj", "stl", "ply", "dae",
                                                         "glb", "gltf", "off", "3mf"};
  if (size < 1) return 0;
  const std::string extension = kExtensions[data[0] % kExtensions.size()];
  environment::MeshFile file;
  if (!fuzz::ParsesOrRejects([&] {
        file = environment::ReadMeshBuffer(data + 1, size - 1, extension, "fuzz." + extension, 1.0);
      })) {
    return 0;
  }
  // Bounded work: the decomposition of what a few kilobytes describe.
  if (file.mesh.triangles.size() > 2000) return 0;
  environment::LoadOptions options;
  options.decomposition_tolerance = 0.05;
  std::vector<environment::Obstacle> pieces;
  if (!fuzz::ParsesOrRejects([&] {
        pieces = environment::MeshToObstacles("m", file.mesh, "fuzz." + extension, options);
      })) {
    return 0;
  }
  // Every vertex of the mesh lies in some piece (relative to the mesh's size).
  const Eigen::Matrix3Xd& v = file.mesh.vertices;
  double size_m = 0.0;
  for (Eigen::Index j = 0; j < v.cols(); ++j) size_m = std::max(size_m, v.col(j).cwiseAbs().maxCoeff());
  for (Eigen::Index j = 0; j < v.cols(); ++j) {
    bool covered = false;
    for (const environment::Obstacle& o : pieces) {
      const Eigen::VectorXd slack = o.halfspaces.A() * v.col(j) - o.halfspaces.b();
      covered = covered || slack.maxCoeff() <= 1e-6 * std::max(1.0, size_m);
    }
    fuzz::Require(covered, "a mesh vertex lies outside every convex piece");
  }
  return 0;
}
