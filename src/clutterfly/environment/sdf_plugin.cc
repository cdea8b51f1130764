// The SDFormat plugin (libclutterfly_sdformat.so, sdf_plugin.h): libsdformat reads the document,
// every collision of every model is posed in the world frame and handed back as plain values.
// Loaded by sdf_loader.cc with dlopen() on the first SDFormat load; the only code that links
// libsdformat.

#include <cstdint>
#include <mutex>
#include <string>

#include <sdf/sdf.hh>

#include <Eigen/Geometry>

#include "clutterfly/environment/sdf_plugin.h"

namespace clutterfly::environment::internal {
namespace {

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

std::array<double, 3> ToArray(const ignition::math::Vector3d& v) { return {v.X(), v.Y(), v.Z()}; }

// Stops the traversal: the host reports it after building what came before.
struct Stop {};

class Traversal {
 public:
  explicit Traversal(SdfDocument* document) : document_(document) {}

  void Read(const sdf::Root& root) {
    try {
      if (root.WorldCount() > 0) {
        const sdf::World* world = root.WorldByIndex(0);
        for (uint64_t i = 0; i < world->ModelCount(); ++i) {
          const sdf::Model* model = world->ModelByIndex(i);
          ignition::math::Pose3d pose;
          CheckResolve(model->SemanticPose().Resolve(pose, "world"), "model '" + model->Name() + "'");
          ReadModel(*model, ToIsometry(pose), model->Name());
        }
      } else if (root.Model() != nullptr) {
        const sdf::Model* model = root.Model();
        ReadModel(*model, ToIsometry(model->RawPose()), model->Name());
      } else {
        Fail("document", "no <world> and no <model>; expected an SDFormat world or model");
      }
    } catch (const Stop&) {
    }
  }

 private:
  void Fail(const std::string& element, const std::string& message) {
    document_->failure.emplace(element, message);
    throw Stop{};
  }

  void CheckResolve(const sdf::Errors& errors, const std::string& element) {
    if (errors.empty()) return;
    std::string text;
    for (const sdf::Error& e : errors) text += (text.empty() ? "" : "; ") + e.Message();
    Fail(element, "cannot resolve its pose: " + text);
  }

  // `T_world_model`: the model frame in the world. Links and nested models are resolved in the
  // model's own scope ("__model__"), then composed.
  void ReadModel(const sdf::Model& model, const Eigen::Isometry3d& T_world_model,
                 const std::string& scoped) {
    if (++models_read_ > 1000000) Fail("model '" + scoped + "'", "more than 10^6 models");
    for (uint64_t i = 0; i < model.LinkCount(); ++i) {
      const sdf::Link* link = model.LinkByIndex(i);
      for (uint64_t j = 0; j < link->CollisionCount(); ++j) {
        const sdf::Collision* collision = link->CollisionByIndex(j);
        const std::string name = scoped + "::" + link->Name() + "::" + collision->Name();
        ignition::math::Pose3d pose;
        CheckResolve(collision->SemanticPose().Resolve(pose, "__model__"), "collision '" + name + "'");
        SdfCollision out;
        out.name = name;
        const Eigen::Isometry3d T = T_world_model * ToIsometry(pose);
        const Eigen::Matrix4d& M = T.matrix();
        for (int k = 0; k < 16; ++k) out.world_from_collision[k] = M.data()[k];
        if (const sdf::Geometry* geometry = collision->Geom()) {
          out.has_geometry = true;
          ReadGeometry(*geometry, &out);
        }
        document_->collisions.push_back(std::move(out));
      }
    }
    for (uint64_t i = 0; i < model.ModelCount(); ++i) {
      const sdf::Model* nested = model.ModelByIndex(i);
      const std::string nested_name = scoped + "::" + nested->Name();
      ignition::math::Pose3d pose;
      CheckResolve(nested->SemanticPose().Resolve(pose, "__model__"), "model '" + nested_name + "'");
      ReadModel(*nested, T_world_model * ToIsometry(pose), nested_name);
    }
  }

  static void ReadGeometry(const sdf::Geometry& geometry, SdfCollision* out) {
    switch (geometry.Type()) {
      case sdf::GeometryType::BOX:
        out->kind = SdfGeometryKind::kBox;
        out->vector = ToArray(geometry.BoxShape()->Size());
        return;
      case sdf::GeometryType::CYLINDER:
        out->kind = SdfGeometryKind::kCylinder;
        out->radius = geometry.CylinderShape()->Radius();
        out->length = geometry.CylinderShape()->Length();
        return;
      case sdf::GeometryType::SPHERE:
        out->kind = SdfGeometryKind::kSphere;
        out->radius = geometry.SphereShape()->Radius();
        return;
      case sdf::GeometryType::CAPSULE:
        out->kind = SdfGeometryKind::kCapsule;
        out->radius = geometry.CapsuleShape()->Radius();
        out->length = geometry.CapsuleShape()->Length();
        return;
      case sdf::GeometryType::ELLIPSOID:
        out->kind = SdfGeometryKind::kEllipsoid;
        out->vector = ToArray(geometry.EllipsoidShape()->Radii());
        return;
      case sdf::GeometryType::MESH: {
        const sdf::Mesh& mesh = *geometry.MeshShape();
        out->kind = SdfGeometryKind::kMesh;
        out->vector = ToArray(mesh.Scale());
        out->mesh_uri = mesh.Uri();
        out->mesh_submesh = mesh.Submesh();
        out->mesh_center_submesh = mesh.CenterSubmesh();
        out->mesh_file_path = mesh.FilePath();
        return;
      }
      case sdf::GeometryType::PLANE:
        out->kind = SdfGeometryKind::kPlane;
        out->vector = ToArray(geometry.PlaneShape()->Normal());
        return;
      case sdf::GeometryType::HEIGHTMAP:
        out->kind = SdfGeometryKind::kHeightmap;
        return;
      case sdf::GeometryType::EMPTY:
        out->kind = SdfGeometryKind::kEmpty;
        return;
      default:
        out->kind = SdfGeometryKind::kUnknown;
        return;
    }
  }

  SdfDocument* document_;
  int models_read_{0};
};

}  // namespace
}  // namespace clutterfly::environment::internal

extern "C" __attribute__((visibility("default"))) long clutterfly_sdformat_abi() {
  return clutterfly::environment::internal::SdfPluginAbiStamp();
}

extern "C" __attribute__((visibility("default"))) void clutterfly_sdformat_read(
    const clutterfly::environment::internal::SdfRequest& request,
    clutterfly::environment::internal::SdfDocument* document) {
  using namespace clutterfly::environment::internal;
  sdf::Root root;
  sdf::Errors errors;
  {
    const std::lock_guard<std::mutex> lock(SdfMutex());
    sdf::Console::Instance()->SetQuiet(true);
    sdf::ParserConfig config;
    config.SetWarningsPolicy(sdf::EnforcementPolicy::LOG);
    // --package-path folders first for model:// (libsdformat searches its URI map before
    // SDF_PATH); everything else, package:// included, through the callback.
    for (const std::string& folder : request.model_paths) config.AddURIPath("model://", folder);
    config.SetFindCallback(request.find);
    try {
      errors = request.text != nullptr ? root.LoadSdfString(*request.text, config)
                                       : root.Load(request.source, config);
    } catch (const sdf::Exception& e) {
      // libsdformat's own exceptions (not std::exception) for what its asserts reject.
      document->exception = e.GetErrorStr();
      return;
    }
  }
  if (!errors.empty()) {
    for (const sdf::Error& e : errors) {
      SdfError out;
      out.file_path = e.FilePath();
      if (e.LineNumber()) out.line = static_cast<int>(*e.LineNumber());
      out.message = e.Message();
      document->errors.push_back(std::move(out));
    }
    return;
  }
  Traversal(document).Read(root);
}
