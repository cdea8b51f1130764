// The YAML environment format (docs/environment_format.md).

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_set>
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

  /** Which mission keys the document gave (FillMissionDefaults() fills the others). */
  struct Given {
    bool radius = false, bounds = false, start = false, goal = false;
  };

  /** Every key of the document but the obstacles. */
  Environment ParseHeader(const YAML::Node& root, Given* given) const {
    if (!root.IsMap()) Fail(root.Mark(), "document", "expected a map of environment keys, got " + Kind(root));
    CheckKeys(root, "document", {"description", "vehicle_radius", "bounds", "start", "goal",
                                 "waypoints", "seeds", "obstacles"});
    Environment env;
    env.name = source_;
    if (root["description"]) (void)String(root["description"], "description");
    given->radius = static_cast<bool>(root["vehicle_radius"]);
    if (given->radius) env.vehicle_radius = Positive(root["vehicle_radius"], "vehicle_radius");
    given->bounds = static_cast<bool>(root["bounds"]);
    if (given->bounds) env.bounds = Bounds(root["bounds"], "bounds");
    given->start = static_cast<bool>(root["start"]);
    if (given->start) env.start = Vector(root["start"], "start");
    given->goal = static_cast<bool>(root["goal"]);
    if (given->goal) env.goal = Vector(root["goal"], "goal");
    if (root["waypoints"]) env.waypoints = VectorList(root["waypoints"], "waypoints");
    if (root["seeds"]) env.seeds = VectorList(root["seeds"], "seeds");
    return env;
  }

  std::optional<Environment> ParsePlainOnly(const std::string& text) const { return ParsePlain(text); }

  Environment Parse(const std::string& text) const {
    if (std::optional<Environment> env = ParsePlain(text)) return *std::move(env);
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      Fail(e.mark, "YAML syntax", e.msg);
    }
    Given given;
    Environment env = ParseHeader(root, &given);
    const bool has_radius = given.radius;
    const bool has_bounds = given.bounds;
    const bool has_start = given.start;
    const bool has_goal = given.goal;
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
  // --- The plain reader -------------------------------------------------------------------
  // yaml-cpp reads about 1.3 MB/s (its scanner alone 1 MB/s): 12 s of the building floor's
  // 15 MB of voxel boxes. The obstacles of the files this project and occupancy tools write are
  // one flow map a line ("  - {name: v0, type: box, center: [x, y, z], size: [x, y, z]}"). Such a
  // document is read here: the obstacles block is cut out line by line, the rest (the mission
  // keys) goes to yaml-cpp, each box line is tokenized here and every other obstacle line goes
  // to yaml-cpp on its own. Whatever this reader does not recognize, or any problem at all
  // (a bad value, a duplicate name, a syntax error), returns nullopt, and the whole text is read
  // again by yaml-cpp, so accepted files give the same environment and refused ones the same
  // message with its line and column.

  /** A flow value of one obstacle line: a plain scalar, or a flow list of values. */
  struct PlainValue {
    std::string_view scalar;
    std::vector<PlainValue> list;
    bool is_list = false;
  };

  static bool PlainChar(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-' ||
           c == '+' || c == '/';
  }

  static void SkipSpaces(std::string_view t, std::size_t* at) {
    while (*at < t.size() && t[*at] == ' ') ++*at;
  }

  /** A plain scalar of PlainChar()s, or a flow list, nested at most `depth` deep. */
  static bool ReadPlainValue(std::string_view t, std::size_t* at, int depth, PlainValue* out) {
    if (*at < t.size() && t[*at] == '[') {
      if (depth == 0) return false;
      out->is_list = true;
      ++*at;
      SkipSpaces(t, at);
      if (*at < t.size() && t[*at] == ']') return false;  // an empty list: leave it to yaml-cpp
      while (true) {
        PlainValue item;
        if (!ReadPlainValue(t, at, depth - 1, &item)) return false;
        out->list.push_back(std::move(item));
        SkipSpaces(t, at);
        if (*at >= t.size()) return false;
        if (t[*at] == ']') {
          ++*at;
          return true;
        }
        if (t[*at] != ',') return false;
        ++*at;
        SkipSpaces(t, at);
      }
    }
    const std::size_t start = *at;
    while (*at < t.size() && PlainChar(t[*at])) ++*at;
    if (*at == start) return false;
    out->scalar = t.substr(start, *at - start);
    // The forms yaml-cpp reads as null, and a lone '-', are yaml-cpp's.
    return out->scalar != "null" && out->scalar != "Null" && out->scalar != "NULL" &&
           out->scalar != "-";
  }

  /** "{key: value, ...}" with plain keys, each once; false if the line is anything else. */
  static bool ReadPlainMap(std::string_view t,
                           std::vector<std::pair<std::string_view, PlainValue>>* entries) {
    std::size_t at = 0;
    if (t.empty() || t[0] != '{') return false;
    ++at;
    SkipSpaces(t, &at);
    while (true) {
      const std::size_t key_start = at;
      while (at < t.size() && (std::isalnum(static_cast<unsigned char>(t[at])) || t[at] == '_')) ++at;
      if (at == key_start || at + 1 >= t.size() || t[at] != ':' || t[at + 1] != ' ') return false;
      const std::string_view key = t.substr(key_start, at - key_start);
      for (const auto& e : *entries) {
        if (e.first == key) return false;
      }
      at += 2;
      SkipSpaces(t, &at);
      PlainValue value;
      if (!ReadPlainValue(t, &at, 2, &value)) return false;
      entries->emplace_back(key, std::move(value));
      SkipSpaces(t, &at);
      if (at >= t.size()) return false;
      if (t[at] == '}') return at + 1 == t.size();
      if (t[at] != ',') return false;
      ++at;
      SkipSpaces(t, &at);
    }
  }

  /** A decimal number as yaml-cpp's as<double>() reads it (both round correctly), or nullopt
  for any other form (yaml-cpp decides those). */
  static std::optional<double> PlainNumber(const PlainValue& v) {
    if (v.is_list) return std::nullopt;
    const std::string_view s = v.scalar;
    std::size_t i = s.size() > 0 && s[0] == '-' ? 1 : 0;
    const std::size_t digits = i;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
    if (i == digits) return std::nullopt;
    if (i < s.size() && s[i] == '.') {
      const std::size_t fraction = ++i;
      while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
      if (i == fraction) return std::nullopt;
    }
    if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
      ++i;
      if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
      const std::size_t exponent = i;
      while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
      if (i == exponent) return std::nullopt;
    }
    if (i != s.size()) return std::nullopt;
    double value = 0.0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
    if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(value)) return std::nullopt;
    // Subnormals: leave the stream's range handling to yaml-cpp.
    if (value != 0.0 && std::abs(value) < 1e-300) return std::nullopt;
    return value;
  }

  static std::optional<Eigen::Vector3d> PlainVector(const PlainValue& v) {
    if (!v.is_list || v.list.size() != 3) return std::nullopt;
    Eigen::Vector3d out;
    for (int k = 0; k < 3; ++k) {
      const std::optional<double> x = PlainNumber(v.list[static_cast<std::size_t>(k)]);
      if (!x) return std::nullopt;
      out[k] = *x;
    }
    return out;
  }

  /** The box of a plain box line, as ParseObstacle() makes it; nullopt for anything else,
  including every value ParseObstacle() would refuse. */
  static std::optional<Obstacle> PlainBox(
      const std::vector<std::pair<std::string_view, PlainValue>>& entries) {
    const PlainValue* name = nullptr;
    const PlainValue* type = nullptr;
    const PlainValue* center = nullptr;
    const PlainValue* size = nullptr;
    const PlainValue* rpy = nullptr;
    for (const auto& [key, value] : entries) {
      if (key == "name") name = &value;
      else if (key == "type") type = &value;
      else if (key == "center") center = &value;
      else if (key == "size") size = &value;
      else if (key == "rpy") rpy = &value;
      else return std::nullopt;
    }
    if (name == nullptr || type == nullptr || center == nullptr || size == nullptr) return std::nullopt;
    if (name->is_list || type->is_list || type->scalar != "box") return std::nullopt;
    const std::optional<Eigen::Vector3d> c = PlainVector(*center);
    const std::optional<Eigen::Vector3d> s = PlainVector(*size);
    if (!c || !s || !(s->array() > 0.0).all()) return std::nullopt;
    Eigen::Vector3d angles = Eigen::Vector3d::Zero();
    if (rpy != nullptr) {
      const std::optional<Eigen::Vector3d> r = PlainVector(*rpy);
      if (!r) return std::nullopt;
      angles = *r;
    }
    return MakeBox(std::string(name->scalar), *c, *s, angles);
  }

  /** A line without the trailing spaces. */
  static std::string_view TrimEnd(std::string_view line) {
    while (!line.empty() && line.back() == ' ') line.remove_suffix(1);
    return line;
  }

  std::optional<Environment> ParsePlain(const std::string& text) const {
    try {
      return ParsePlainOrThrow(text);
    } catch (const std::exception&) {
      return std::nullopt;
    }
  }

  std::optional<Environment> ParsePlainOrThrow(const std::string& text) const {
    const std::string_view all(text);
    // Characters that change how YAML reads lines (tabs, carriage returns, block scalars,
    // anchors, aliases, tags, directives) send the whole text to yaml-cpp; quotes only where a
    // quoted scalar could span lines (below).
    if (all.find_first_of("\t\r|>&*!%@`?") != std::string_view::npos) return std::nullopt;
    std::string header;
    std::vector<std::string_view> items;
    bool seen_obstacles = false;
    bool in_block = false;
    std::size_t indent = std::string_view::npos;
    std::size_t at = 0;
    while (at < all.size()) {
      const std::size_t end = std::min(all.find('\n', at), all.size());
      const std::string_view line = TrimEnd(all.substr(at, end - at));
      at = end + 1;
      const std::size_t first = line.find_first_not_of(' ');
      if (in_block) {
        if (first == std::string_view::npos || line[first] == '#') continue;
        if (line.substr(first, 2) == "- ") {
          if (indent == std::string_view::npos) indent = first;
          if (first != indent) return std::nullopt;
          std::string_view item = line.substr(first + 2);
          item.remove_prefix(std::min(item.find_first_not_of(' '), item.size()));
          items.push_back(item);
          continue;
        }
        if (first != 0) return std::nullopt;
        in_block = false;
      }
      if (line == "obstacles:") {
        if (seen_obstacles) return std::nullopt;
        seen_obstacles = in_block = true;
        continue;
      }
      // Mission lines: a key at column 0, its nested lines, comments. Documents markers, lines
      // that start with the obstacles key in another form and brackets spanning lines are
      // yaml-cpp's.
      if (line.rfind("---", 0) == 0 || line.rfind("...", 0) == 0 || line.rfind("obstacles", 0) == 0 ||
          (first == 0 && line[0] == '-')) {
        return std::nullopt;
      }
      int depth = 0;
      for (char c : line) {
        if (c == '#') break;
        depth += (c == '[' || c == '{') ? 1 : (c == ']' || c == '}') ? -1 : 0;
      }
      if (depth != 0) return std::nullopt;
      // A quoted scalar (a quoted description) must close on its line: every quote character
      // opens one, a double-quoted one may not hold escapes, a single-quoted one ends at a
      // quote not doubled.
      char open = 0;
      const bool comment = first != std::string_view::npos && line[first] == '#';
      for (std::size_t k = 0; k < line.size() && !comment; ++k) {
        const char c = line[k];
        if (open == 0) {
          if (c == '"' || c == '\'') open = c;
        } else if (open == '"') {
          if (c == '\\') return std::nullopt;
          if (c == '"') open = 0;
        } else if (c == '\'') {
          if (k + 1 < line.size() && line[k + 1] == '\'') {
            ++k;
          } else {
            open = 0;
          }
        }
      }
      if (open != 0) return std::nullopt;
      header.append(line);
      header.push_back('\n');
    }
    if (!seen_obstacles || items.empty()) return std::nullopt;
    header += "obstacles: []\n";
    const YAML::Node root = YAML::Load(header);
    Given given;
    Environment env = ParseHeader(root, &given);
    env.obstacles.reserve(items.size());
    std::unordered_set<std::string> names;
    names.reserve(items.size());
    std::vector<std::pair<std::string_view, PlainValue>> entries;
    for (std::size_t i = 0; i < items.size(); ++i) {
      entries.clear();
      if (!ReadPlainMap(items[i], &entries)) return std::nullopt;
      std::optional<Obstacle> box = PlainBox(entries);
      std::vector<Obstacle> parsed;
      if (box) {
        parsed.push_back(*std::move(box));
      } else {
        parsed = ParseObstacle(YAML::Load(std::string(items[i])), i);
      }
      for (Obstacle& o : parsed) {
        if (!names.insert(o.name).second) return std::nullopt;
        env.obstacles.push_back(std::move(o));
      }
    }
    FillMissionDefaults(&env, given.bounds, given.start, given.goal, given.radius);
    return env;
  }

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

std::optional<Environment> ParsePlainYamlEnvironment(const std::string& text,
                                                     const std::string& source_name,
                                                     const std::string& base_directory,
                                                     const LoadOptions& options) {
  ValidateLoadOptions(options);
  std::optional<Environment> env =
      YamlReader(source_name, base_directory, options).ParsePlainOnly(text);
  if (env) env->load_options = options;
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
