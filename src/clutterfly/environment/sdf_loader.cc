// SDFormat input through libsdformat: every collision of every model in the world frame.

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

#include <sdf/sdf.hh>
#include <tinyxml.h>

#include <Eigen/Geometry>

#include "clutterfly/environment/console_capture.h"
#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mesh_obstacles.h"
#include "clutterfly/environment/primitives.h"
#include "clutterfly/environment/resource_paths.h"
#include "clutterfly/environment/text.h"

namespace clutterfly::environment {
namespace {

namespace fs = std::filesystem;

// libsdformat's console and parser configuration are process-wide: one parse at a time.
std::mutex& SdfMutex() {
  static std::mutex mutex;
  return mutex;
}

Eigen::Isometry3d ToIsometry(const ignition::math::Pose3d& pose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const ignition::math::Quaterniond& q = pose.Rot();
  T.linear() = Eigen::Quaterniond(q.W(), q.X(), q.Y(), q.Z()).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(pose.Pos().X(), pose.Pos().Y(), pose.Pos().Z());
  return T;
}

Eigen::Vector3d ToEigen(const ignition::math::Vector3d& v) { return {v.X(), v.Y(), v.Z()}; }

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
    sdf::Root root;
    sdf::Errors errors;
    {
      // libsdformat tries urdfdom on what may be URDF, which prints through console_bridge.
      const std::lock_guard<std::mutex> console_lock(internal::ConsoleBridgeMutex());
      const internal::ConsoleCapture capture;
      const std::lock_guard<std::mutex> lock(SdfMutex());
      sdf::Console::Instance()->SetQuiet(true);
      sdf::ParserConfig config;
      config.SetWarningsPolicy(sdf::EnforcementPolicy::LOG);
      // --package-path folders first for model:// (libsdformat searches its URI map before
      // SDF_PATH); everything else, package:// included, through the callback.
      for (const std::string& folder : options_.package_paths) {
        config.AddURIPath("model://", folder);
      }
      config.SetFindCallback([this](const std::string& uri) { return Find(uri); });
      try {
        errors = text != nullptr ? root.LoadSdfString(*text, config) : root.Load(source_, config);
      } catch (const sdf::Exception& e) {
        // libsdformat's own exceptions (not std::exception) for what its asserts reject.
        throw std::invalid_argument(source_ + ": libsdformat: " + e.GetErrorStr());
      }
    }
    if (!errors.empty()) ThrowErrors(errors);

    Environment env;
    env.name = source_;
    if (root.WorldCount() > 0) {
      const sdf::World* world = root.WorldByIndex(0);
      for (uint64_t i = 0; i < world->ModelCount(); ++i) {
        const sdf::Model* model = world->ModelByIndex(i);
        ignition::math::Pose3d pose;
        CheckResolve(model->SemanticPose().Resolve(pose, "world"), "model '" + model->Name() + "'");
        ReadModel(*model, ToIsometry(pose), model->Name(), &env);
      }
    } else if (root.Model() != nullptr) {
      const sdf::Model* model = root.Model();
      ReadModel(*model, ToIsometry(model->RawPose()), model->Name(), &env);
    } else {
      Fail("document", "no <world> and no <model>; expected an SDFormat world or model");
    }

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

  [[noreturn]] void ThrowErrors(const sdf::Errors& errors) const {
    // libsdformat reports a bad element and then each element around it ("Error reading
    // element <box>", "<geometry>", ...): the first error is the one that says what is wrong.
    std::string message;
    for (const sdf::Error& e : errors) {
      if (!message.empty()) break;
      std::string where = e.FilePath() ? *e.FilePath() : source_;
      if (IsDataString(where)) where = source_;
      if (e.LineNumber()) where += ":" + std::to_string(*e.LineNumber());
      std::string text = e.Message();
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

  void CheckResolve(const sdf::Errors& errors, const std::string& element) const {
    if (errors.empty()) return;
    std::string text;
    for (const sdf::Error& e : errors) text += (text.empty() ? "" : "; ") + e.Message();
    Fail(element, "cannot resolve its pose: " + text);
  }

  // `T_world_model`: the model frame in the world. Links and nested models are resolved in the
  // model's own scope ("__model__"), then composed.
  void ReadModel(const sdf::Model& model, const Eigen::Isometry3d& T_world_model,
                 const std::string& scoped, Environment* env) {
    if (++models_read_ > 1000000) Fail("model '" + scoped + "'", "more than 10^6 models");
    for (uint64_t i = 0; i < model.LinkCount(); ++i) {
      const sdf::Link* link = model.LinkByIndex(i);
      for (uint64_t j = 0; j < link->CollisionCount(); ++j) {
        const sdf::Collision* collision = link->CollisionByIndex(j);
        const std::string name = scoped + "::" + link->Name() + "::" + collision->Name();
        const std::string element = "collision '" + name + "'";
        ignition::math::Pose3d pose;
        CheckResolve(collision->SemanticPose().Resolve(pose, "__model__"), element);
        const sdf::Geometry* geometry = collision->Geom();
        if (geometry == nullptr) Fail(element, "no geometry");
        for (Obstacle& o : MakeGeometry(name, element, T_world_model * ToIsometry(pose), *geometry)) {
          env->obstacles.push_back(std::move(o));
        }
      }
    }
    for (uint64_t i = 0; i < model.ModelCount(); ++i) {
      const sdf::Model* nested = model.ModelByIndex(i);
      const std::string nested_name = scoped + "::" + nested->Name();
      ignition::math::Pose3d pose;
      CheckResolve(nested->SemanticPose().Resolve(pose, "__model__"), "model '" + nested_name + "'");
      ReadModel(*nested, T_world_model * ToIsometry(pose), nested_name, env);
    }
  }

  std::vector<Obstacle> MakeGeometry(const std::string& name, const std::string& element,
                                     const Eigen::Isometry3d& T, const sdf::Geometry& geometry) {
    auto positive = [&](double value, const char* what) {
      if (!std::isfinite(value) || !(value > 0.0)) {
        Fail(element, std::string(what) + " is " + FormatNumber(value) + "; expected > 0 (metres)");
      }
    };
    try {
      switch (geometry.Type()) {
        case sdf::GeometryType::BOX: {
          const Eigen::Vector3d size = ToEigen(geometry.BoxShape()->Size());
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
        case sdf::GeometryType::CYLINDER: {
          const sdf::Cylinder& c = *geometry.CylinderShape();
          positive(c.Radius(), "cylinder radius");
          positive(c.Length(), "cylinder length");
          return {MakeCylinder(name, T * Eigen::Vector3d(0, 0, -0.5 * c.Length()),
                               T * Eigen::Vector3d(0, 0, 0.5 * c.Length()), c.Radius())};
        }
        case sdf::GeometryType::SPHERE: {
          positive(geometry.SphereShape()->Radius(), "sphere radius");
          return {MakeSphere(name, T.translation(), geometry.SphereShape()->Radius())};
        }
        case sdf::GeometryType::CAPSULE: {
          // The hull of the two end balls' containing polyhedra contains the hull of the two
          // balls, which is the capsule.
          const sdf::Capsule& c = *geometry.CapsuleShape();
          positive(c.Radius(), "capsule radius");
          if (!std::isfinite(c.Length()) || c.Length() < 0.0) {
            Fail(element, "capsule length is " + FormatNumber(c.Length()) + "; expected >= 0 (metres)");
          }
          const Eigen::Matrix3Xd ball = MakeSphere(name, Eigen::Vector3d::Zero(), c.Radius()).hull.vertices();
          Eigen::Matrix3Xd points(3, 2 * ball.cols());
          for (Eigen::Index k = 0; k < ball.cols(); ++k) {
            points.col(k) = T * (ball.col(k) + Eigen::Vector3d(0, 0, 0.5 * c.Length()));
            points.col(ball.cols() + k) = T * (ball.col(k) - Eigen::Vector3d(0, 0, 0.5 * c.Length()));
          }
          return {MakeObstacle(name, points)};
        }
        case sdf::GeometryType::ELLIPSOID: {
          // The unit ball's containing polyhedron, stretched by the radii, contains the
          // ellipsoid (a linear map keeps containment).
          const Eigen::Vector3d radii = ToEigen(geometry.EllipsoidShape()->Radii());
          if (!radii.allFinite() || !(radii.array() > 0.0).all()) {
            Fail(element, "ellipsoid radii are " + FormatVector(radii) + "; expected > 0 (metres)");
          }
          const Eigen::Matrix3Xd ball = MakeSphere(name, Eigen::Vector3d::Zero(), 1.0).hull.vertices();
          Eigen::Matrix3Xd points(3, ball.cols());
          for (Eigen::Index k = 0; k < ball.cols(); ++k) points.col(k) = T * ball.col(k).cwiseProduct(radii);
          return {MakeObstacle(name, points)};
        }
        case sdf::GeometryType::MESH: {
          const sdf::Mesh& mesh = *geometry.MeshShape();
          if (!mesh.Submesh().empty() && mesh.CenterSubmesh()) {
            Fail(element, "mesh '" + mesh.Uri() + "' submesh '" + mesh.Submesh() +
                              "' with <center>true</center>: not supported; expected the whole "
                              "mesh or a submesh that is not re-centred");
          }
          const Eigen::Vector3d scale = ToEigen(mesh.Scale());
          if (!scale.allFinite() || !(scale.array() > 0.0).all()) {
            Fail(element, "mesh scale is " + FormatVector(scale) + "; expected entries > 0");
          }
          // A relative URI is relative to the SDFormat file that holds the mesh (an included
          // model's model.sdf), which libsdformat records.
          std::string base = base_;
          if (!IsDataString(mesh.FilePath())) {
            base = fs::path(mesh.FilePath()).parent_path().string();
            if (base.empty()) base = ".";
          }
          const std::string path =
              ResolveResourceUri(mesh.Uri(), base, options_, source_ + ": " + element + " mesh");
          // A submesh without re-centring lies inside the whole mesh: the whole mesh covers it.
          return LoadMeshObstacles(name, path, T, scale, options_);
        }
        case sdf::GeometryType::PLANE: {
          const Eigen::Vector3d normal = ToEigen(geometry.PlaneShape()->Normal());
          if (!normal.allFinite() || normal.norm() < 1e-9) {
            Fail(element, "plane normal is " + FormatVector(normal) + "; expected a non-zero vector");
          }
          planes_.push_back({name, T.translation(), (T.linear() * normal).normalized()});
          return {};
        }
        case sdf::GeometryType::HEIGHTMAP:
          Fail(element, "heightmap geometry is not supported; expected box, cylinder, sphere, "
                        "capsule, ellipsoid, mesh or plane (export the terrain as a mesh)");
        case sdf::GeometryType::EMPTY:
          Fail(element, "empty geometry; expected box, cylinder, sphere, capsule, ellipsoid, mesh "
                        "or plane");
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
  int models_read_{0};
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
