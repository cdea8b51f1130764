// SDFormat input: libsdformat (in the plugin libclutterfly_sdformat.so, opened on the first
// SDFormat load: sdf_plugin.h says why) reads the document and poses every collision of every
// model in the world frame; this file checks what it read and builds the obstacles.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <tinyxml.h>

#include <Eigen/Geometry>

#include "clutterfly/environment/console_capture.h"
#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mesh_obstacles.h"
#include "clutterfly/environment/plugin_loader.h"
#include "clutterfly/environment/primitives.h"
#include "clutterfly/environment/resource_paths.h"
#include "clutterfly/environment/sdf_plugin.h"
#include "clutterfly/environment/text.h"

namespace clutterfly::environment {
namespace {

namespace fs = std::filesystem;

// The plugin's entry point, opened on the first SDFormat load and kept (plugin_loader.h).
internal::SdfPluginReadFunction SdfPlugin(const std::string& source) {
  static const internal::PluginEntry plugin =
      internal::OpenPlugin(internal::kSdfPluginFile, internal::kSdfPluginAbiSymbol,
                           internal::SdfPluginAbiStamp(), internal::kSdfPluginReadSymbol,
                           "SDFormat files");
  if (plugin.entry == nullptr) throw std::invalid_argument(source + ": " + plugin.error);
  return reinterpret_cast<internal::SdfPluginReadFunction>(plugin.entry);
}

Eigen::Vector3d ToEigen(const std::array<double, 3>& v) { return {v[0], v[1], v[2]}; }

// libsdformat's file name for what was parsed from a string.
bool IsDataString(const std::string& path) {
  return path.empty() || path == "data-string" || path == "<data-string>";
}

// A plane geometry, kept until the other obstacles' bounds are known.
struct PendingPlane {
  std::string name;
  Eigen::Vector3d point;
  Eigen::Vector3d normal;
};

class SdfReader {
 public:
  SdfReader(std::string source, std::string base, LoadOptions options)
      : source_(std::move(source)), base_(std::move(base)), options_(std::move(options)) {}

  Environment Parse(const std::string* text) {
    CheckXml(text);
    const internal::SdfPluginReadFunction read = SdfPlugin(source_);
    internal::SdfRequest request;
    request.source = source_;
    request.text = text;
    request.model_paths = options_.package_paths;
    request.find = [this](const std::string& uri) { return Find(uri); };
    internal::SdfDocument document;
    {
      // libsdformat tries urdfdom on what may be URDF, which prints through console_bridge.
      const std::lock_guard<std::mutex> console_lock(internal::ConsoleBridgeMutex());
      const internal::ConsoleCapture capture;
      read(request, &document);
    }
    if (document.exception) {
      throw std::invalid_argument(source_ + ": libsdformat: " + *document.exception);
    }
    if (!document.errors.empty()) ThrowErrors(document.errors);

    Environment env;
    env.name = source_;
    for (const internal::SdfCollision& collision : document.collisions) {
      const std::string element = "collision '" + collision.name + "'";
      if (!collision.has_geometry) Fail(element, "no geometry");
      Eigen::Isometry3d T;
      T.matrix() = Eigen::Map<const Eigen::Matrix4d>(collision.world_from_collision.data());
      for (Obstacle& o : MakeGeometry(collision.name, element, T, collision)) {
        env.obstacles.push_back(std::move(o));
      }
    }
    if (document.failure) Fail(document.failure->first, document.failure->second);

    FillMissionDefaults(&env, false, false, false, false);
    if (!planes_.empty()) AddPlanes(&env);
    return env;
  }

 private:
  // Malformed XML with its line and column (libsdformat only says it cannot read the file).
  void CheckXml(const std::string* text) const {
    TiXmlDocument xml;
    if (text != nullptr) {
      xml.Parse(text->c_str());
    } else {
      xml.LoadFile(source_.c_str());
    }
    if (xml.Error()) {
      // TinyXML gives row 0 for what it found missing at the end of the file.
      const std::string where = xml.ErrorRow() > 0 ? ":" + std::to_string(xml.ErrorRow()) + ":" +
                                                         std::to_string(xml.ErrorCol())
                                                   : std::string(" (at the end)");
      throw std::invalid_argument(source_ + where + ": malformed XML: " + xml.ErrorDesc());
    }
  }

  [[noreturn]] void Fail(const std::string& element, const std::string& message) const {
    throw std::invalid_argument(source_ + ": " + element + ": " + message);
  }

  // libsdformat's find-file callback (include URIs it did not find itself). A failure is kept:
  // libsdformat only reports "unable to find", the resolver's message says where it looked.
  std::string Find(const std::string& uri) {
    try {
      const std::string path = ResolveResourceUri(uri, base_, options_, "<include>");
      std::error_code error;
      const fs::path absolute = fs::absolute(path, error);
      return error ? path : absolute.string();
    } catch (const std::invalid_argument& e) {
      if (find_error_.empty()) find_error_ = e.what();
      return "";
    }
  }

  [[noreturn]] void ThrowErrors(const std::vector<internal::SdfError>& errors) const {
    // libsdformat reports a bad element and then each element around it ("Error reading
    // element <box>", "<geometry>", ...): the first error is the one that says what is wrong.
    std::string message;
    for (const internal::SdfError& e : errors) {
      if (!message.empty()) break;
      std::string where = e.file_path ? *e.file_path : source_;
      if (IsDataString(where)) where = source_;
      if (e.line) where += ":" + std::to_string(*e.line);
      std::string text = e.message;
      for (char& c : text) {
        if (c == '\n' || c == '\r') c = ' ';
      }
      message += (message.empty() ? "" : "; ") + where + ": " + text;
    }
    if (!find_error_.empty()) {
      // The first error is the one that names the include; the resolver says why.
      message += "; " + find_error_;
    }
    if (message.rfind(source_, 0) != 0) message = source_ + ": " + message;
    throw std::invalid_argument(message);
  }

  std::vector<Obstacle> MakeGeometry(const std::string& name, const std::string& element,
                                     const Eigen::Isometry3d& T, const internal::SdfCollision& geometry) {
    auto positive = [&](double value, const char* what) {
      if (!std::isfinite(value) || !(value > 0.0)) {
        Fail(element, std::string(what) + " is " + FormatNumber(value) + "; expected > 0 (metres)");
      }
    };
    try {
      switch (geometry.kind) {
        case internal::SdfGeometryKind::kBox: {
          const Eigen::Vector3d size = ToEigen(geometry.vector);
          if (!size.allFinite() || !(size.array() > 0.0).all()) {
            Fail(element, "box size is " + FormatVector(size) + "; expected sizes > 0 (metres)");
          }
          Eigen::Matrix3Xd corners(3, 8);
          for (int c = 0; c < 8; ++c) {
            const Eigen::Vector3d local(c & 1 ? 0.5 : -0.5, c & 2 ? 0.5 : -0.5, c & 4 ? 0.5 : -0.5);
            corners.col(c) = T * local.cwiseProduct(size);
          }
          return {MakeObstacle(name, corners)};
        }
        case internal::SdfGeometryKind::kCylinder: {
          positive(geometry.radius, "cylinder radius");
          positive(geometry.length, "cylinder length");
          return {MakeCylinder(name, T * Eigen::Vector3d(0, 0, -0.5 * geometry.length),
                               T * Eigen::Vector3d(0, 0, 0.5 * geometry.length), geometry.radius)};
        }
        case internal::SdfGeometryKind::kSphere: {
          positive(geometry.radius, "sphere radius");
          return {MakeSphere(name, T.translation(), geometry.radius)};
        }
        case internal::SdfGeometryKind::kCapsule: {
          // The hull of the two end balls' containing polyhedra contains the hull of the two
          // balls, which is the capsule.
          positive(geometry.radius, "capsule radius");
          const double length = geometry.length;
          if (!std::isfinite(length) || length < 0.0) {
            Fail(element, "capsule length is " + FormatNumber(length) + "; expected >= 0 (metres)");
          }
          const Eigen::Matrix3Xd ball = MakeSphere(name, Eigen::Vector3d::Zero(), geometry.radius).hull.vertices();
          Eigen::Matrix3Xd points(3, 2 * ball.cols());
          for (Eigen::Index k = 0; k < ball.cols(); ++k) {
            points.col(k) = T * (ball.col(k) + Eigen::Vector3d(0, 0, 0.5 * length));
            points.col(ball.cols() + k) = T * (ball.col(k) - Eigen::Vector3d(0, 0, 0.5 * length));
          }
          return {MakeObstacle(name, points)};
        }
        case internal::SdfGeometryKind::kEllipsoid: {
          // The unit ball's containing polyhedron, stretched by the radii, contains the
          // ellipsoid (a linear map keeps containment).
          const Eigen::Vector3d radii = ToEigen(geometry.vector);
          if (!radii.allFinite() || !(radii.array() > 0.0).all()) {
            Fail(element, "ellipsoid radii are " + FormatVector(radii) + "; expected > 0 (metres)");
          }
          const Eigen::Matrix3Xd ball = MakeSphere(name, Eigen::Vector3d::Zero(), 1.0).hull.vertices();
          Eigen::Matrix3Xd points(3, ball.cols());
          for (Eigen::Index k = 0; k < ball.cols(); ++k) points.col(k) = T * ball.col(k).cwiseProduct(radii);
          return {MakeObstacle(name, points)};
        }
        case internal::SdfGeometryKind::kMesh: {
          if (!geometry.mesh_submesh.empty() && geometry.mesh_center_submesh) {
            Fail(element, "mesh '" + geometry.mesh_uri + "' submesh '" + geometry.mesh_submesh +
                              "' with <center>true</center>: not supported; expected the whole "
                              "mesh or a submesh that is not re-centred");
          }
          const Eigen::Vector3d scale = ToEigen(geometry.vector);
          if (!scale.allFinite() || !(scale.array() > 0.0).all()) {
            Fail(element, "mesh scale is " + FormatVector(scale) + "; expected entries > 0");
          }
          // A relative URI is relative to the SDFormat file that holds the mesh (an included
          // model's model.sdf), which libsdformat records.
          std::string base = base_;
          if (!IsDataString(geometry.mesh_file_path)) {
            base = fs::path(geometry.mesh_file_path).parent_path().string();
            if (base.empty()) base = ".";
          }
          const std::string path =
              ResolveResourceUri(geometry.mesh_uri, base, options_, source_ + ": " + element + " mesh");
          // A submesh without re-centring lies inside the whole mesh: the whole mesh covers it.
          return LoadMeshObstacles(name, path, T, scale, options_);
        }
        case internal::SdfGeometryKind::kPlane: {
          const Eigen::Vector3d normal = ToEigen(geometry.vector);
          if (!normal.allFinite() || normal.norm() < 1e-9) {
            Fail(element, "plane normal is " + FormatVector(normal) + "; expected a non-zero vector");
          }
          planes_.push_back({name, T.translation(), (T.linear() * normal).normalized()});
          return {};
        }
        case internal::SdfGeometryKind::kHeightmap:
          Fail(element, "heightmap geometry is not supported; expected box, cylinder, sphere, "
                        "capsule, ellipsoid, mesh or plane (export the terrain as a mesh)");
        case internal::SdfGeometryKind::kEmpty:
          Fail(element, "empty geometry; expected box, cylinder, sphere, capsule, ellipsoid, mesh "
                        "or plane");
        case internal::SdfGeometryKind::kUnknown:
          break;
      }
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      if (what.rfind(source_, 0) == 0) throw;
      const std::string prefix = "obstacle '" + name + "': ";
      Fail(element, what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what);
    }
    Fail(element, "unknown geometry type; expected box, cylinder, sphere, capsule, ellipsoid, "
                  "mesh or plane");
  }

  // Planes: the bounds reach each plane (its point nearest the bounds' centre, plus the margin);
  // each plane becomes a box under it covering those bounds and kPlaneSlabMargin more.
  void AddPlanes(Environment* env) {
    Eigen::AlignedBox3d bounds = env->bounds;
    for (const PendingPlane& p : planes_) {
      const Eigen::Vector3d c = env->bounds.center();
      const Eigen::Vector3d nearest = c - p.normal.dot(c - p.point) * p.normal;
      if (!bounds.contains(nearest)) {
        bounds.extend(Eigen::AlignedBox3d(nearest.array() - kDefaultBoundsMargin,
                                          nearest.array() + kDefaultBoundsMargin));
      }
    }
    env->bounds = bounds;
    const double half = 0.5 * bounds.diagonal().norm() + kPlaneSlabMargin;
    for (const PendingPlane& p : planes_) {
      const Eigen::Vector3d c = bounds.center();
      const Eigen::Vector3d centre = c - p.normal.dot(c - p.point) * p.normal;
      // An orthonormal frame with z along the normal.
      const Eigen::Vector3d helper =
          std::abs(p.normal.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
      const Eigen::Vector3d u = p.normal.cross(helper).normalized();
      const Eigen::Vector3d v = p.normal.cross(u);
      Eigen::Matrix3Xd corners(3, 8);
      for (int k = 0; k < 8; ++k) {
        corners.col(k) = centre + (k & 1 ? half : -half) * u + (k & 2 ? half : -half) * v -
                         (k & 4 ? kPlaneSlabThickness : 0.0) * p.normal;
      }
      env->obstacles.push_back(MakeObstacle(p.name, corners));
    }
    FillMissionDefaults(env, true, false, false, false);
  }

  std::string source_;
  std::string base_;
  LoadOptions options_;
  std::string find_error_;
  std::vector<PendingPlane> planes_;
};

}  // namespace

Environment ParseSdfEnvironment(const std::string& text, const std::string& source_name,
                                const std::string& base_directory, const LoadOptions& options) {
  ValidateLoadOptions(options);
  Environment env = SdfReader(source_name, base_directory, options).Parse(&text);
  env.load_options = options;
  return env;
}

Environment LoadSdfEnvironment(const std::string& path, const LoadOptions& options) {
  ValidateLoadOptions(options);
  {
    std::ifstream in(path);
    if (!in) throw std::invalid_argument(path + ": cannot open file");
  }
  const fs::path parent = fs::path(path).parent_path();
  Environment env =
      SdfReader(path, parent.empty() ? "." : parent.string(), options).Parse(nullptr);
  env.load_options = options;
  return env;
}

}  // namespace clutterfly::environment
