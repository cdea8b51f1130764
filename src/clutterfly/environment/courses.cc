// Built-in courses, file-type dispatch and mission defaults.

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "clutterfly/environment/builtin_courses.h"
#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mesh_obstacles.h"
#include "clutterfly/environment/mission.h"
#include "clutterfly/environment/octomap_map.h"
#include "clutterfly/environment/point_cloud.h"

namespace clutterfly::environment {
namespace {

int DifficultyRank(const std::string& name) {
  static const char* const kOrder[] = {"forest", "walls", "poles11", "strings"};
  for (int i = 0; i < 4; ++i) {
    if (name == kOrder[i]) return i;
  }
  return 4;
}

std::string CourseNames() {
  std::string names;
  for (const CourseInfo& c : ListCourses()) names += (names.empty() ? "" : ", ") + c.name;
  return names;
}

}  // namespace

void FillMissionDefaults(Environment* env, bool has_bounds, bool has_start, bool has_goal,
                         bool has_radius) {
  if (!has_radius) env->vehicle_radius = kDefaultVehicleRadius;
  if (!has_bounds) {
    if (env->obstacles.empty()) {
      env->bounds = Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
    } else {
      Eigen::AlignedBox3d box;
      for (const Obstacle& o : env->obstacles) box.extend(o.hull.BoundingBox());
      env->bounds = Eigen::AlignedBox3d(box.min().array() - kDefaultBoundsMargin,
                                        box.max().array() + kDefaultBoundsMargin);
    }
  }
  const Eigen::Vector3d centre = env->bounds.center();
  if (!has_start) {
    env->start = Eigen::Vector3d(env->bounds.min().x() + 0.5 * kDefaultBoundsMargin, centre.y(),
                                 centre.z());
  }
  if (!has_goal) {
    env->goal = Eigen::Vector3d(env->bounds.max().x() - 0.5 * kDefaultBoundsMargin, centre.y(),
                                centre.z());
  }
}

std::vector<CourseInfo> ListCourses() {
  std::vector<CourseInfo> courses;
  for (const internal::BuiltinCourse& c : internal::BuiltinCourses()) {
    CourseInfo info{c.name, ""};
    try {
      const YAML::Node root = YAML::Load(c.yaml);
      if (root["description"]) info.description = root["description"].Scalar();
    } catch (const YAML::Exception&) {
      info.description = "";
    }
    courses.push_back(std::move(info));
  }
  std::sort(courses.begin(), courses.end(), [](const CourseInfo& a, const CourseInfo& b) {
    const int ra = DifficultyRank(a.name);
    const int rb = DifficultyRank(b.name);
    return ra != rb ? ra < rb : a.name < b.name;
  });
  return courses;
}

const std::string& BuiltinCourseYaml(const std::string& name) {
  for (const internal::BuiltinCourse& c : internal::BuiltinCourses()) {
    if (c.name == name) return c.yaml;
  }
  throw std::invalid_argument("unknown course '" + name + "'; expected one of " + CourseNames());
}

Environment LoadEnvironment(const std::string& course_name_or_path, const LoadOptions& options) {
  for (const internal::BuiltinCourse& c : internal::BuiltinCourses()) {
    if (c.name == course_name_or_path) return ParseYamlEnvironment(c.yaml, c.name, ".", options);
  }
  std::string extension = std::filesystem::path(course_name_or_path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (extension == ".yaml" || extension == ".yml") {
    return LoadYamlEnvironment(course_name_or_path, options);
  }
  if (extension == ".urdf") return LoadUrdfEnvironment(course_name_or_path, options);
  // SDFormat worlds and models (sdf_loader.cc).
  if (extension == ".sdf" || extension == ".world") {
    return LoadSdfEnvironment(course_name_or_path, options);
  }
  // Point clouds and occupancy maps (point_cloud.h, octomap_map.h). A .ply with faces is a mesh.
  if (extension == ".pcd" || (extension == ".ply" && IsPlyPointCloud(course_name_or_path))) {
    return LoadPointCloudEnvironment(course_name_or_path, options);
  }
  if (extension == ".bt" || extension == ".ot") {
    return LoadOctoMapEnvironment(course_name_or_path, options);
  }
  // Mesh files (mesh_obstacles.h): the whole file is the environment.
  if (IsMeshExtension(extension)) return LoadMeshEnvironment(course_name_or_path, options);
  throw std::invalid_argument("'" + course_name_or_path + "' is neither a built-in course (" +
                              CourseNames() +
                              ") nor a .yaml, .yml, .urdf, .sdf or .world file, a point cloud or "
                              "occupancy map (.pcd, .ply without faces, .bt, .ot) nor a mesh (.obj, "
                              ".dae, .ply, .gltf, .glb, .stl, .3mf, .off, .fbx)");
}

Environment LoadValidEnvironment(const std::string& course_name_or_path,
                                 const EnvironmentOverrides& overrides,
                                 const LoadOptions& options) {
  Environment env = LoadEnvironment(course_name_or_path, options);
  ApplyOverrides(overrides, &env);
  ValidateEnvironment(env);
  return env;
}

}  // namespace clutterfly::environment
