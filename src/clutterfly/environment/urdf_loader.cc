// URDF input through urdfdom: every link's collision geometry (its visual geometry when it has
// no collision element) placed by the joint chain at the zero configuration.

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>

#include "clutterfly/environment/console_capture.h"
#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mesh_obstacles.h"
#include "clutterfly/environment/primitives.h"
#include "clutterfly/environment/resource_paths.h"
#include "clutterfly/environment/text.h"

namespace clutterfly::environment {
namespace {

Eigen::Isometry3d ToIsometry(const urdf::Pose& pose) {
  double x = 0, y = 0, z = 0, w = 1;
  pose.rotation.getQuaternion(x, y, z, w);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return T;
}

class UrdfReader {
 public:
  UrdfReader(std::string source, std::string base, LoadOptions options)
      : source_(std::move(source)), base_(std::move(base)), options_(std::move(options)) {}

  [[noreturn]] void Fail(int line, const std::string& element, const std::string& message) const {
    std::string where = source_;
    if (line > 0) where += ":" + std::to_string(line);
    throw std::invalid_argument(where + ": " + element + ": " + message);
  }

  Environment Parse(const std::string& text) {
    TiXmlDocument xml;
    xml.Parse(text.c_str());
    if (xml.Error()) {
      throw std::invalid_argument(source_ + ":" + std::to_string(xml.ErrorRow()) + ":" +
                                  std::to_string(xml.ErrorCol()) + ": malformed XML: " +
                                  xml.ErrorDesc());
    }
    const TiXmlElement* robot = xml.FirstChildElement("robot");
    if (robot == nullptr) Fail(1, "document", "no <robot> element; expected a URDF robot");
    std::vector<std::string> link_order;
    for (const TiXmlElement* e = robot->FirstChildElement(); e != nullptr; e = e->NextSiblingElement()) {
      const char* name = e->Attribute("name");
      if (name == nullptr) continue;
      if (e->ValueStr() == "link") {
        link_lines_[name] = e->Row();
        link_order.emplace_back(name);
      }
    }

    urdf::ModelInterfaceSharedPtr model;
    std::string messages;
    {
      // urdfdom prints through console_bridge: collect its messages for the exception instead.
      const std::lock_guard<std::mutex> lock(internal::ConsoleBridgeMutex());
      const internal::ConsoleCapture capture;
      model = urdf::parseURDF(text);
      messages = capture.errors();
    }
    // urdfdom drops some bad elements (an unknown geometry, an unreadable number) with an
    // error message but still returns a model: any error rejects the file.
    if (!model || !messages.empty()) {
      // Point at the link urdfdom names ("... for Link [NAME]"), if any.
      int line = robot->Row();
      std::string element = "robot";
      const std::size_t at = messages.find("Link [");
      if (at != std::string::npos) {
        const std::size_t close = messages.find(']', at);
        const std::string link = messages.substr(at + 6, close == std::string::npos ? 0 : close - at - 6);
        if (link_lines_.count(link) != 0) {
          line = link_lines_.at(link);
          element = "link '" + link + "'";
        }
      }
      Fail(line, element, "invalid URDF: " + (messages.empty() ? "urdfdom rejected it" : messages));
    }

    Environment env;
    env.name = source_;
    for (const std::string& link_name : link_order) {
      const urdf::LinkConstSharedPtr link = model->getLink(link_name);
      if (!link) continue;
      // Collision geometry is what the robot's owner says is solid; a link without any (many
      // descriptions ship only visuals, crazyflie_description among them) falls back to its
      // visual geometry, so that nothing drawn is left out of the obstacles.
      std::vector<std::pair<urdf::Pose, urdf::GeometrySharedPtr>> shapes;
      const char* kind = "collision";
      for (const urdf::CollisionSharedPtr& c : link->collision_array) {
        if (c) shapes.emplace_back(c->origin, c->geometry);
      }
      if (shapes.empty() && link->collision) {
        shapes.emplace_back(link->collision->origin, link->collision->geometry);
      }
      if (shapes.empty()) {
        kind = "visual";
        for (const urdf::VisualSharedPtr& v : link->visual_array) {
          if (v) shapes.emplace_back(v->origin, v->geometry);
        }
        if (shapes.empty() && link->visual) {
          shapes.emplace_back(link->visual->origin, link->visual->geometry);
        }
      }
      if (shapes.empty()) continue;
      const Eigen::Isometry3d T_world_link = LinkPose(link);
      for (std::size_t i = 0; i < shapes.size(); ++i) {
        const std::string name =
            shapes.size() == 1 ? link_name : link_name + "_" + std::to_string(i);
        for (Obstacle& o : MakeShape(link_name, kind, i, name,
                                     T_world_link * ToIsometry(shapes[i].first), shapes[i].second)) {
          env.obstacles.push_back(std::move(o));
        }
      }
    }
    FillMissionDefaults(&env, false, false, false, false);
    return env;
  }

 private:
  int LinkLine(const std::string& name) const {
    const auto it = link_lines_.find(name);
    return it == link_lines_.end() ? 0 : it->second;
  }

  // The link's pose in the root link's frame with every joint at position 0 (the robot as drawn):
  // a revolute, continuous, prismatic, planar or floating joint at zero displacement is its
  // <origin>, as for a fixed joint (URDF's joint frame is the child link's frame at q = 0).
  Eigen::Isometry3d LinkPose(const urdf::LinkConstSharedPtr& link) const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    urdf::LinkConstSharedPtr current = link;
    int depth = 0;
    while (current && current->parent_joint) {
      const urdf::JointConstSharedPtr& joint = current->parent_joint;
      T = ToIsometry(joint->parent_to_joint_origin_transform) * T;
      current = current->getParent();
      if (++depth > 100000) Fail(LinkLine(link->name), "link '" + link->name + "'", "joint cycle");
    }
    return T;
  }

  std::vector<Obstacle> MakeShape(const std::string& link_name, const char* kind,
                                  std::size_t index, const std::string& name,
                                  const Eigen::Isometry3d& T,
                                  const urdf::GeometrySharedPtr& geometry) const {
    std::string element = "link '";
    element.append(link_name).append("' ").append(kind).append(" ").append(std::to_string(index));
    const int line = LinkLine(link_name);
    if (!geometry) Fail(line, element, "no geometry; expected box, cylinder, sphere or mesh");
    try {
      switch (geometry->type) {
        case urdf::Geometry::BOX: {
          const auto& box = static_cast<const urdf::Box&>(*geometry);
          const Eigen::Vector3d size(box.dim.x, box.dim.y, box.dim.z);
          if (!size.allFinite() || !(size.array() > 0.0).all()) {
            Fail(line, element, "box size is " + FormatVector(size) + "; expected sizes > 0 (metres)");
          }
          Eigen::Matrix3Xd corners(3, 8);
          for (int c = 0; c < 8; ++c) {
            const Eigen::Vector3d local(c & 1 ? 0.5 : -0.5, c & 2 ? 0.5 : -0.5, c & 4 ? 0.5 : -0.5);
            corners.col(c) = T * local.cwiseProduct(size);
          }
          return {MakeObstacle(name, corners)};
        }
        case urdf::Geometry::CYLINDER: {
          const auto& cylinder = static_cast<const urdf::Cylinder&>(*geometry);
          if (!(cylinder.radius > 0.0) || !std::isfinite(cylinder.radius)) {
            Fail(line, element, "cylinder radius is " + FormatNumber(cylinder.radius) + "; expected > 0 (metres)");
          }
          if (!(cylinder.length > 0.0) || !std::isfinite(cylinder.length)) {
            Fail(line, element, "cylinder length is " + FormatNumber(cylinder.length) + "; expected > 0 (metres)");
          }
          const Eigen::Vector3d from = T * Eigen::Vector3d(0, 0, -0.5 * cylinder.length);
          const Eigen::Vector3d to = T * Eigen::Vector3d(0, 0, 0.5 * cylinder.length);
          return {MakeCylinder(name, from, to, cylinder.radius)};
        }
        case urdf::Geometry::SPHERE: {
          const auto& sphere = static_cast<const urdf::Sphere&>(*geometry);
          if (!(sphere.radius > 0.0) || !std::isfinite(sphere.radius)) {
            Fail(line, element, "sphere radius is " + FormatNumber(sphere.radius) + "; expected > 0 (metres)");
          }
          return {MakeSphere(name, T.translation(), sphere.radius)};
        }
        case urdf::Geometry::MESH: {
          const auto& mesh = static_cast<const urdf::Mesh&>(*geometry);
          std::string where = source_;
          if (line > 0) where.append(":").append(std::to_string(line));
          where.append(": ").append(element).append(" mesh");
          const std::string path = ResolveResourceUri(mesh.filename, base_, options_, where);
          const Eigen::Vector3d scale(mesh.scale.x, mesh.scale.y, mesh.scale.z);
          if (!scale.allFinite() || !(scale.array() > 0.0).all()) {
            Fail(line, element, "mesh scale is " + FormatVector(scale) + "; expected entries > 0");
          }
          return LoadMeshObstacles(name, path, T, scale, options_);
        }
      }
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      if (what.rfind(source_, 0) == 0) throw;
      const std::string prefix = "obstacle '" + name + "': ";
      Fail(line, element, what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what);
    }
    Fail(line, element, "unknown geometry; expected box, cylinder, sphere or mesh");
  }

  std::string source_;
  std::string base_;
  LoadOptions options_;
  std::map<std::string, int> link_lines_;
};

}  // namespace

Environment ParseUrdfEnvironment(const std::string& text, const std::string& source_name,
                                 const std::string& base_directory, const LoadOptions& options) {
  ValidateLoadOptions(options);
  Environment env = UrdfReader(source_name, base_directory, options).Parse(text);
  env.load_options = options;
  return env;
}

Environment LoadUrdfEnvironment(const std::string& path, const LoadOptions& options) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open file");
  std::stringstream text;
  text << in.rdbuf();
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  return ParseUrdfEnvironment(text.str(), path, parent.empty() ? "." : parent.string(), options);
}

}  // namespace clutterfly::environment
