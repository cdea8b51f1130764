#include "clutterfly/regions/region_set_io.h"

#include "clutterfly/environment/text.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "clutterfly/regions/seeding.h"

namespace clutterfly::regions {
namespace {

using nlohmann::json;

// Ellipsoids and seeds may lie outside their polytope by this much (metres): round-off of
// the decimal text and of the solver's strict-feasibility margin.
constexpr double kContainmentTolerance = 1e-7;

std::string Describe(const json& j) {
  std::string text = j.dump();
  if (text.size() > 40) {
    text.resize(37);
    text.append("...");
  }
  return std::string(j.type_name()) + " " + text;
}

[[noreturn]] void Fail(const std::string& source, const std::string& field,
                       const std::string& expected, const std::string& got) {
  throw std::invalid_argument(source + ": " + field + ": expected " + expected + ", got " + got);
}

// Checks that j is an object with the required keys and no others (optional keys allowed).
void CheckKeys(const json& j, const std::string& source, const std::string& field,
               const std::set<std::string>& required, const std::set<std::string>& optional) {
  if (!j.is_object()) Fail(source, field, "an object", Describe(j));
  for (const std::string& key : required) {
    if (!j.contains(key)) {
      Fail(source, (field.empty() ? "" : field + ".") + key, "a value", "nothing (missing)");
    }
  }
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!required.count(it.key()) && !optional.count(it.key())) {
      Fail(source, (field.empty() ? "" : field + ".") + it.key(), "no such field",
           "an unknown field");
    }
  }
}

double Number(const json& j, const std::string& source, const std::string& field) {
  if (!j.is_number()) Fail(source, field, "a number", Describe(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) Fail(source, field, "a finite number", Describe(j));
  return v;
}

Eigen::Vector3d Vector(const json& j, const std::string& source, const std::string& field) {
  if (!j.is_array() || j.size() != 3) Fail(source, field, "an array of 3 numbers", Describe(j));
  return {Number(j[0], source, field + "[0]"), Number(j[1], source, field + "[1]"),
          Number(j[2], source, field + "[2]")};
}

std::string ErrnoText() { return std::strerror(errno); }

// JSON text of a double: the shortest decimal that reads back to the same value (nlohmann's
// formatting); -0 is written as 0.
std::string Num(double v) { return json(v + 0.0).dump(); }

std::string Vec3(const Eigen::Vector3d& v) {
  std::string out = "[";
  out.append(Num(v.x())).append(", ").append(Num(v.y())).append(", ").append(Num(v.z()));
  out.push_back(']');
  return out;
}

}  // namespace

// Written by hand rather than by json::dump() so that every vector sits on one line (one face
// per line) while the numbers keep nlohmann's exact round-trip formatting.
std::string RegionSetToJson(const RegionSet& set) {
  std::string out;
  out += "{\n  \"format\": " + json(kRegionSetFormat).dump() + ",\n";
  out += "  \"version\": " + std::to_string(kRegionSetVersion) + ",\n";
  out += "  \"min_overlap_depth\": " + Num(set.min_overlap_depth()) + ",\n";
  out += "  \"regions\": [";
  for (int r = 0; r < set.size(); ++r) {
    const Region& region = set.region(r);
    out += r == 0 ? "\n" : ",\n";
    out += "    {\n";
    out += "      \"seed\": " + Vec3(region.seed) + ",\n";
    out += "      \"seed_kind\": " + json(region.seed_kind).dump() + ",\n";
    out += "      \"A\": [";
    for (int i = 0; i < region.polytope.num_faces(); ++i) {
      out += (i == 0 ? "\n        " : ",\n        ") +
             Vec3(region.polytope.A().row(i).transpose());
    }
    out += "\n      ],\n      \"b\": [";
    for (int i = 0; i < region.polytope.num_faces(); ++i) {
      out += (i == 0 ? "" : ", ") + Num(region.polytope.b()(i));
    }
    out += "],\n      \"ellipsoid\": {\n        \"C\": [";
    for (int i = 0; i < 3; ++i) {
      out += (i == 0 ? "" : ", ") + Vec3(region.ellipsoid.C().row(i).transpose());
    }
    out += "],\n        \"d\": " + Vec3(region.ellipsoid.d()) + "\n      }\n    }";
  }
  out += set.size() > 0 ? "\n  ],\n" : "],\n";
  out += "  \"overlaps\": [";
  for (size_t k = 0; k < set.overlaps().size(); ++k) {
    const RegionOverlap& o = set.overlaps()[k];
    out += k == 0 ? "\n" : ",\n";
    out += "    {\"a\": " + std::to_string(o.a) + ", \"b\": " + std::to_string(o.b) +
           ", \"point\": " + Vec3(o.point) + ", \"depth\": " + Num(o.depth) + "}";
  }
  out += set.overlaps().empty() ? "]\n}\n" : "\n  ]\n}\n";
  return out;
}

void SaveRegionSet(const std::string& path, const RegionSet& set) {
  const std::string text = RegionSetToJson(set);
  const std::filesystem::path target(path);
  const std::filesystem::path folder =
      target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  std::string leaf = ".";
  leaf.append(target.filename().string());
  leaf.append(".tmp.XXXXXX");
  const std::string name = (folder / leaf).string();
  std::vector<char> buffer(name.begin(), name.end());
  buffer.push_back('\0');
  const int fd = mkstemp(buffer.data());
  if (fd < 0) {
    throw std::runtime_error("SaveRegionSet: " + path + ": cannot create a temporary file in '" +
                             folder.string() + "': " + ErrnoText());
  }
  const std::string temp(buffer.data());
  auto fail = [&](const std::string& what) {
    const std::string reason = ErrnoText();
    ::close(fd);
    ::unlink(temp.c_str());
    throw std::runtime_error("SaveRegionSet: " + path + ": " + what + ": " + reason);
  };
  size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("write failed");
    }
    written += static_cast<size_t>(n);
  }
  if (::fchmod(fd, 0644) != 0) fail("cannot set permissions");
  if (::fsync(fd) != 0) fail("cannot flush to disk");
  if (::close(fd) != 0) {
    const std::string reason = ErrnoText();
    ::unlink(temp.c_str());
    throw std::runtime_error("SaveRegionSet: " + path + ": close failed: " + reason);
  }
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    const std::string reason = ErrnoText();
    ::unlink(temp.c_str());
    throw std::runtime_error("SaveRegionSet: " + path + ": cannot rename the temporary file: " +
                             reason);
  }
}

RegionSet RegionSetFromJson(const std::string& text, const std::string& source) {
  // Before parsing: messages quote values with json::dump(), which recurses as deep as the
  // nesting (a million brackets overflowed the stack).
  environment::CheckJsonNesting(text, source);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw std::invalid_argument(source + ": malformed JSON at byte " + std::to_string(e.byte) +
                                ": " + e.what());
  } catch (const json::exception& e) {  // e.g. a number too large for a double
    throw std::invalid_argument(source + ": malformed JSON: " + e.what());
  }
  CheckKeys(j, source, "(top level)", {"format", "version", "regions"},
            {"min_overlap_depth", "overlaps"});
  const json& format = j["format"];
  if (!format.is_string() || format.get<std::string>() != kRegionSetFormat) {
    Fail(source, "format", std::string("\"") + kRegionSetFormat + "\"", Describe(format));
  }
  const json& version = j["version"];
  if (!version.is_number_integer() || version.get<long long>() != kRegionSetVersion) {
    Fail(source, "version", std::to_string(kRegionSetVersion), Describe(version));
  }
  double depth = SegmentationOptions{}.min_overlap_depth;
  if (j.contains("min_overlap_depth")) {
    depth = Number(j["min_overlap_depth"], source, "min_overlap_depth");
    if (depth < 0) Fail(source, "min_overlap_depth", "a number >= 0", Describe(j["min_overlap_depth"]));
  }
  if (j.contains("overlaps")) {
    const json& o = j["overlaps"];
    if (!o.is_array()) Fail(source, "overlaps", "an array", Describe(o));
    for (size_t i = 0; i < o.size(); ++i) {
      if (!o[i].is_object()) {
        Fail(source, "overlaps[" + std::to_string(i) + "]", "an object", Describe(o[i]));
      }
    }
  }
  const json& list = j["regions"];
  if (!list.is_array()) Fail(source, "regions", "an array", Describe(list));
  static const std::set<std::string> kinds = {"start", "goal", "waypoint", "user", "auto"};
  std::vector<Region> regions;
  regions.reserve(list.size());
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = "regions[" + std::to_string(i) + "]";
    const json& r = list[i];
    CheckKeys(r, source, p, {"A", "b", "ellipsoid", "seed"}, {"seed_kind"});
    const json& A = r["A"];
    const json& b = r["b"];
    if (!A.is_array() || A.empty()) Fail(source, p + ".A", "a non-empty array of rows", Describe(A));
    if (!b.is_array()) Fail(source, p + ".b", "an array of numbers", Describe(b));
    if (A.size() != b.size()) {
      Fail(source, p + ".b", std::to_string(A.size()) + " entries (one per row of A)",
           std::to_string(b.size()));
    }
    Eigen::MatrixX3d Am(A.size(), 3);
    Eigen::VectorXd bm(b.size());
    for (size_t k = 0; k < A.size(); ++k) {
      const std::string row = p + ".A[" + std::to_string(k) + "]";
      Am.row(k) = Vector(A[k], source, row).transpose();
      if (Am.row(k).norm() < 1e-12) Fail(source, row, "a nonzero normal", Describe(A[k]));
      bm[k] = Number(b[k], source, p + ".b[" + std::to_string(k) + "]");
    }
    const json& e = r["ellipsoid"];
    CheckKeys(e, source, p + ".ellipsoid", {"C", "d"}, {});
    const json& C = e["C"];
    if (!C.is_array() || C.size() != 3) {
      Fail(source, p + ".ellipsoid.C", "a 3 x 3 array (3 rows of 3 numbers)", Describe(C));
    }
    Eigen::Matrix3d Cm;
    for (int k = 0; k < 3; ++k) {
      Cm.row(k) = Vector(C[k], source, p + ".ellipsoid.C[" + std::to_string(k) + "]").transpose();
    }
    const Eigen::Vector3d d = Vector(e["d"], source, p + ".ellipsoid.d");
    Region region;
    region.polytope = geometry::HPolytope(Am, bm);
    // RegionSet needs every region's bounding box (HPolytope throws std::logic_error for an
    // empty or unbounded one, found by fuzz_regions_json): reject them here, by name.
    if (region.polytope.IsEmpty()) {
      Fail(source, p + ".A", "faces that enclose a non-empty region", "an empty polytope");
    }
    if (!region.polytope.IsBounded()) {
      Fail(source, p + ".A", "faces that enclose a bounded region", "an unbounded polytope");
    }
    try {
      region.ellipsoid = geometry::Ellipsoid(Cm, d);
    } catch (const std::invalid_argument& err) {
      Fail(source, p + ".ellipsoid.C", "a symmetric positive definite matrix", err.what());
    }
    if (!region.ellipsoid.IsInside(region.polytope, kContainmentTolerance)) {
      Fail(source, p + ".ellipsoid", "an ellipsoid inside the region's polytope",
           "one that leaves it");
    }
    region.seed = Vector(r["seed"], source, p + ".seed");
    if (!region.polytope.Contains(region.seed, kContainmentTolerance)) {
      Fail(source, p + ".seed", "a point inside the region's polytope", "one outside it");
    }
    if (r.contains("seed_kind")) {
      const json& kind = r["seed_kind"];
      if (!kind.is_string() || !kinds.count(kind.get<std::string>())) {
        Fail(source, p + ".seed_kind", "one of \"start\", \"goal\", \"waypoint\", \"user\", \"auto\"",
             Describe(kind));
      }
      region.seed_kind = kind.get<std::string>();
    }
    regions.push_back(std::move(region));
  }
  return RegionSet(std::move(regions), depth);
}

RegionSet LoadRegionSet(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f || std::filesystem::is_directory(path)) {
    throw std::invalid_argument(path + ": cannot open the regions file (" +
                                (std::filesystem::exists(path) ? std::string("not a readable file")
                                                               : std::string("no such file")) +
                                ")");
  }
  std::stringstream ss;
  ss << f.rdbuf();
  return RegionSetFromJson(ss.str(), path);
}

}  // namespace clutterfly::regions
