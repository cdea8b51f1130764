// The YAML environment format (docs/environment_format.md).

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mesh_obstacles.h"
#include "clutterfly/environment/primitives.h"
#include "clutterfly/environment/text.h"

namespace clutterfly::environment {
namespace {

// Reads one document, naming the source, element and line in every error.
class YamlReader {
 public:
  YamlReader(std::string source, std::string base_directory, LoadOptions options)
      : source_(std::move(source)), base_(std::move(base_directory)), options_(std::move(options)) {}

  [[noreturn]] void Fail(const YAML::Mark& mark, const std::string& element,
                         const std::string& message) const {
    std::string where = source_;
    if (mark.line >= 0) {
      where += ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
    }
    throw std::invalid_argument(where + ": " + element + ": " + message);
  }

  void CheckKeys(const YAML::Node& map, const std::string& element,
                 std::initializer_list<const char*> allowed) const {
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string key = it->first.Scalar();
      bool known = false;
      std::string list;
      for (const char* a : allowed) {
        known = known || key == a;
        list += std::string(list.empty() ? "" : ", ") + a;
      }
      if (!known) Fail(it->first.Mark(), element, "unknown key '" + key + "'; expected one of " + list);
    }
  }

  YAML::Node Require(const YAML::Node& map, const std::string& element, const char* key) const {
    const YAML::Node node = map[key];
    if (!node) Fail(map.Mark(), element, std::string("missing key '") + key + "'");
    return node;
  }

  double Number(const YAML::Node& node, const std::string& element) const {
    if (!node.IsScalar()) Fail(node.Mark(), element, "expected a number, got " + Kind(node));
    double value = 0.0;
    try {
      value = node.as<double>();
    } catch (const YAML::Exception&) {
      Fail(node.Mark(), element, "'" + node.Scalar() + "' is not a number; expected a number");
    }
    if (!std::isfinite(value)) {
      Fail(node.Mark(), element, "is " + FormatNumber(value) + "; expected a finite number");
    }
    return value;
  }

  double Positive(const YAML::Node& node, const std::string& element) const {
    const double value = Number(node, element);
    if (!(value > 0.0)) {
      Fail(node.Mark(), element, "is " + FormatNumber(value) + "; expected a number > 0");
    }
    return value;
  }

  int Integer(const YAML::Node& node, const std::string& element) const {
    if (!node.IsScalar()) Fail(node.Mark(), element, "expected an integer, got " + Kind(node));
    try {
      return node.as<int>();
    } catch (const YAML::Exception&) {
      Fail(node.Mark(), element, "'" + node.Scalar() + "' is not an integer; expected an integer");
    }
  }

  std::string String(const YAML::Node& node, const std::string& element) const {
    if (!node.IsScalar()) Fail(node.Mark(), element, "expected a string, got " + Kind(node));
    return node.Scalar();
  }

  Eigen::Vector3d Vector(const YAML::Node& node, const std::string& element) const {
    if (!node.IsSequence() || node.size() != 3) {
      Fail(node.Mark(), element, "expected [x, y, z] (three numbers), got " + Kind(node));
    }
    return {Number(node[0], element + "[0]"), Number(node[1], element + "[1]"),
            Number(node[2], element + "[2]")};
  }

  std::vector<Eigen::Vector3d> VectorList(const YAML::Node& node, const std::string& element) const {
    if (!node.IsSequence()) Fail(node.Mark(), element, "expected a list of [x, y, z], got " + Kind(node));
    std::vector<Eigen::Vector3d> list;
    for (std::size_t i = 0; i < node.size(); ++i) {
      list.push_back(Vector(node[i], element + "[" + std::to_string(i) + "]"));
    }
    return list;
  }

  Eigen::AlignedBox3d Bounds(const YAML::Node& node, const std::string& element) const {
    if (!node.IsMap()) Fail(node.Mark(), element, "expected {min: [x, y, z], max: [x, y, z]}, got " + Kind(node));
    CheckKeys(node, element, {"min", "max"});
    const Eigen::Vector3d lo = Vector(Require(node, element, "min"), element + ".min");
    const Eigen::Vector3d hi = Vector(Require(node, element, "max"), element + ".max");
    if (!(lo.array() < hi.array()).all()) {
      Fail(node.Mark(), element, "min " + FormatVector(lo) + " is not below max " +
                                     FormatVector(hi) + " in every axis; expected min < max");
    }
    return Eigen::AlignedBox3d(lo, hi);
  }

  std::vector<Obstacle> ParseObstacle(const YAML::Node& node, std::size_t index) const {
    std::string element = "obstacles[" + std::to_string(index) + "]";
    if (!node.IsMap()) Fail(node.Mark(), element, "expected a map with 'name' and 'type', got " + Kind(node));
    const std::string name = String(Require(node, element, "name"), element + ".name");
    element += " ('" + name + "')";
    const YAML::Node type_node = Require(node, element, "type");
    const std::string type = String(type_node, element + ".type");
    const YAML::Mark mark = node.Mark();
    try {
      if (type == "box") {
        CheckKeys(node, element, {"name", "type", "center", "size", "rpy"});
        const Eigen::Vector3d center = Vector(Require(node, element, "center"), element + ".center");
        const YAML::Node size_node = Require(node, element, "size");
        const Eigen::Vector3d size = Vector(size_node, element + ".size");
        for (int k = 0; k < 3; ++k) {
          if (!(size[k] > 0.0)) {
            Fail(size_node.Mark(), element + ".size", "entry " + std::to_string(k) + " is " +
                                                          FormatNumber(size[k]) +
                                                          "; expected sizes > 0 (metres)");
          }
        }
        const Eigen::Vector3d rpy =
            node["rpy"] ? Vector(node["rpy"], element + ".rpy") : Eigen::Vector3d::Zero();
        return {MakeBox(name, center, size, rpy)};
      }
      if (type == "cylinder") {
        CheckKeys(node, element, {"name", "type", "from", "to", "radius", "sides"});
        const Eigen::Vector3d from = Vector(Require(node, element, "from"), element + ".from");
        const Eigen::Vector3d to = Vector(Require(node, element, "to"), element + ".to");
        const double radius = Positive(Require(node, element, "radius"), element + ".radius");
        int sides = kDefaultCylinderSides;
        if (node["sides"]) {
          sides = Integer(node["sides"], element + ".sides");
          if (sides < 3) {
            Fail(node["sides"].Mark(), element + ".sides",
                 "is " + std::to_string(sides) + "; expected an integer >= 3");
          }
        }
        if ((to - from).norm() < 1e-9) {
          Fail(mark, element, "'from' and 'to' coincide; expected a positive length");
        }
        return {MakeCylinder(name, from, to, radius, sides)};
      }
      if (type == "sphere") {
        CheckKeys(node, element, {"name", "type", "center", "radius"});
        const Eigen::Vector3d center = Vector(Require(node, element, "center"), element + ".center");
        const double radius = Positive(Require(node, element, "radius"), element + ".radius");
        return {MakeSphere(name, center, radius)};
      }
      if (type == "hull") {
        CheckKeys(node, element, {"name", "type", "points"});
        const std::vector<Eigen::Vector3d> points =
            VectorList(Require(node, element, "points"), element + ".points");
        Eigen::Matrix3Xd P(3, static_cast<Eigen::Index>(points.size()));
        for (std::size_t i = 0; i < points.size(); ++i) P.col(static_cast<Eigen::Index>(i)) = points[i];
        return {MakeObstacle(name, P)};
      }
      if (type == "mesh") {
        CheckKeys(node, element, {"name", "type", "file", "scale", "position", "rpy"});
        std::filesystem::path file = String(Require(node, element, "file"), element + ".file");
        if (file.is_relative()) file = std::filesystem::path(base_) / file;
        Eigen::Vector3d scale = Eigen::Vector3d::Ones();
        if (const YAML::Node s = node["scale"]) {
          scale = s.IsScalar() ? Eigen::Vector3d::Constant(Positive(s, element + ".scale"))
                               : Vector(s, element + ".scale");
          for (int k = 0; k < 3; ++k) {
            if (!(scale[k] > 0.0)) Fail(s.Mark(), element + ".scale", "expected entries > 0");
          }
        }
        const Eigen::Vector3d position = node["position"]
                                             ? Vector(node["position"], element + ".position")
                                             : Eigen::Vector3d::Zero();
        const Eigen::Vector3d rpy =
            node["rpy"] ? Vector(node["rpy"], element + ".rpy") : Eigen::Vector3d::Zero();
        const Eigen::Isometry3d pose =
            Eigen::Translation3d(position) * Eigen::Isometry3d(RotationFromRpy(rpy));
        return LoadMeshObstacles(name, file.string(), pose, scale, options_);
      }
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      // Messages of our own Fail() already carry the location.
      if (what.rfind(source_, 0) == 0) throw;
      // Drop the "obstacle 'NAME': " prefix of the primitive's message: the element names it.
      const std::string prefix = "obstacle '" + name + "': ";
      Fail(mark, element, what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what);
    }
    Fail(type_node.Mark(), element + ".type",
         "unknown geometry type '" + type + "'; expected one of box, cylinder, sphere, hull, mesh");
  }

  Environment Parse(const std::string& text) const {
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      Fail(e.mark, "YAML syntax", e.msg);
    }
    if (!root.IsMap()) Fail(root.Mark(), "document", "expected a map of environment keys, got " + Kind(root));
    CheckKeys(root, "document", {"description", "vehicle_radius", "bounds", "start", "goal",
                                 "waypoints", "seeds", "obstacles"});
    Environment env;
    env.name = source_;
    if (root["description"]) (void)String(root["description"], "description");
    const bool has_radius = static_cast<bool>(root["vehicle_radius"]);
    if (has_radius) env.vehicle_radius = Positive(root["vehicle_radius"], "vehicle_radius");
    const bool has_bounds = static_cast<bool>(root["bounds"]);
    if (has_bounds) env.bounds = Bounds(root["bounds"], "bounds");
    const bool has_start = static_cast<bool>(root["start"]);
    if (has_start) env.start = Vector(root["start"], "start");
    const bool has_goal = static_cast<bool>(root["goal"]);
    if (has_goal) env.goal = Vector(root["goal"], "goal");
    if (root["waypoints"]) env.waypoints = VectorList(root["waypoints"], "waypoints");
    if (root["seeds"]) env.seeds = VectorList(root["seeds"], "seeds");
    const YAML::Node obstacles = Require(root, "document", "obstacles");
    if (!obstacles.IsSequence()) {
      Fail(obstacles.Mark(), "obstacles", "expected a list of obstacles, got " + Kind(obstacles));
    }
    std::set<std::string> names;
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      for (Obstacle& o : ParseObstacle(obstacles[i], i)) {
        if (!names.insert(o.name).second) {
          Fail(obstacles[i].Mark(), "obstacles[" + std::to_string(i) + "]",
               "name '" + o.name + "' is used twice; expected unique names");
        }
        env.obstacles.push_back(std::move(o));
      }
    }
    FillMissionDefaults(&env, has_bounds, has_start, has_goal, has_radius);
    return env;
  }

 private:
  static std::string Kind(const YAML::Node& node) {
    switch (node.Type()) {
      case YAML::NodeType::Null:
        return "nothing";
      case YAML::NodeType::Scalar:
        return "'" + node.Scalar() + "'";
      case YAML::NodeType::Sequence:
        return "a list of " + std::to_string(node.size());
      case YAML::NodeType::Map:
        return "a map";
      default:
        return "an undefined value";
    }
  }

  std::string source_;
  std::string base_;
  LoadOptions options_;
};

}  // namespace

Environment ParseYamlEnvironment(const std::string& text, const std::string& source_name,
                                 const std::string& base_directory, const LoadOptions& options) {
  ValidateLoadOptions(options);
  Environment env = YamlReader(source_name, base_directory, options).Parse(text);
  env.load_options = options;
  return env;
}

Environment LoadYamlEnvironment(const std::string& path, const LoadOptions& options) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open file");
  std::stringstream text;
  text << in.rdbuf();
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  return ParseYamlEnvironment(text.str(), path, parent.empty() ? "." : parent.string(), options);
}

}  // namespace clutterfly::environment
