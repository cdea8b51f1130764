// The mesh plugin (libclutterfly_assimp.so, mesh_plugin.h): assimp reads the file, the scene graph
// is walked into triangles. Opened by mesh_obstacles.cc on the first mesh file; the only code
// that links assimp.

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <string>
#include <system_error>
#include <vector>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Core>

#include "clutterfly/environment/mesh_plugin.h"

namespace clutterfly::environment::internal {
namespace {

constexpr unsigned kImportFlags = aiProcess_JoinIdenticalVertices | aiProcess_ValidateDataStructure;

/** The double nearest the shortest decimal that reads back as `f`: assimp stores coordinates as
floats, and a text file's "1.3" comes back as 1.3, not 1.29999995. */
double Widen(float f) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), f);
  if (result.ec != std::errc()) return static_cast<double>(f);
  *result.ptr = '\0';
  return std::strtod(buffer, nullptr);
}

Eigen::Matrix4d Widen(const aiMatrix4x4& m) {
  Eigen::Matrix4d out;
  for (unsigned r = 0; r < 4; ++r) {
    for (unsigned c = 0; c < 4; ++c) out(r, c) = Widen(m[r][c]);
  }
  return out;
}

// Returns false when the walk stopped (out->failure set).
bool Collect(const aiScene* scene, const aiNode* node, const Eigen::Matrix4d& parent,
             MeshImport* out, int depth) {
  if (depth > 256) return true;  // a cycle or a pathological file: assimp validates, this bounds it
  const Eigen::Matrix4d transform = parent * Widen(node->mTransformation);
  for (unsigned m = 0; m < node->mNumMeshes; ++m) {
    if (node->mMeshes[m] >= scene->mNumMeshes) continue;
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[m]];
    const std::string node_name = node->mName.C_Str();
    out->names.push_back(node_name.empty() || node_name == "RootNode" ? mesh->mName.C_Str()
                                                                      : node_name);
    const int name = static_cast<int>(out->names.size()) - 1;
    // Polygons are fanned from their first corner here rather than by aiProcess_Triangulate
    // (whose ai_assert aborts on some malformed PLY files, found by fuzz_mesh). A fan keeps the
    // polygon's edges and its winding number; points and lines are skipped.
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices < 3 || face.mIndices == nullptr) continue;
      std::vector<Eigen::Vector3d> corners;
      bool valid = true;
      for (unsigned k = 0; k < face.mNumIndices && valid; ++k) {
        if (face.mIndices[k] >= mesh->mNumVertices) {
          valid = false;
          break;
        }
        const aiVector3D& v = mesh->mVertices[face.mIndices[k]];
        if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
          out->failure = "mesh '" + out->names.back() + "' vertex " +
                         std::to_string(face.mIndices[k]) + " is not finite (" +
                         std::to_string(v.x) + ", " + std::to_string(v.y) + ", " +
                         std::to_string(v.z) + "); expected finite coordinates";
          return false;
        }
        corners.push_back(transform.block<3, 3>(0, 0) *
                              Eigen::Vector3d(Widen(v.x), Widen(v.y), Widen(v.z)) +
                          transform.block<3, 1>(0, 3));
      }
      if (!valid) continue;
      for (std::size_t k = 1; k + 1 < corners.size(); ++k) {
        MeshImportTriangle t;
        t.name = name;
        for (int j = 0; j < 3; ++j) {
          const Eigen::Vector3d& c = j == 0 ? corners[0] : corners[k + static_cast<std::size_t>(j) - 1];
          t.p[static_cast<std::size_t>(j)] = {c.x(), c.y(), c.z()};
        }
        out->triangles.push_back(t);
      }
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) {
    if (!Collect(scene, node->mChildren[c], transform, out, depth + 1)) return false;
  }
  return true;
}

}  // namespace
}  // namespace clutterfly::environment::internal

extern "C" __attribute__((visibility("default"))) long clutterfly_assimp_abi() {
  return clutterfly::environment::internal::MeshPluginAbiStamp();
}

extern "C" __attribute__((visibility("default"))) void clutterfly_assimp_import(
    const clutterfly::environment::internal::MeshImportRequest& request,
    clutterfly::environment::internal::MeshImport* result) {
  using namespace clutterfly::environment::internal;
  Assimp::Importer importer;
  const aiScene* scene =
      request.data == nullptr
          ? importer.ReadFile(request.path, kImportFlags)
          : importer.ReadFileFromMemory(request.data, request.size, kImportFlags, request.extension.c_str());
  if (scene == nullptr) {
    result->importer_error = importer.GetErrorString();
    return;
  }
  result->ok = true;
  if (scene->mMetaData != nullptr) {
    aiString value;
    if (scene->mMetaData->Get("SourceAsset_Format", value)) result->format = value.C_Str();
  }
  if (scene->mRootNode != nullptr) {
    if (!Collect(scene, scene->mRootNode, Eigen::Matrix4d::Identity(), result, 0)) return;
  }
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) result->faces += scene->mMeshes[m]->mNumFaces;
}
