#include "clutterfly/regions/region_set_io.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace clutterfly::regions {
namespace {

using nlohmann::json;

json Vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

[[noreturn]] void Fail(const std::string& source, const std::string& field,
                       const std::string& expected) {
  throw std::invalid_argument(source + ": field '" + field + "': expected " + expected);
}

const json& Field(const json& j, const char* key, const std::string& source,
                  const std::string& path) {
  if (!j.is_object() || !j.contains(key)) Fail(source, path + key, "a value (missing)");
  return j.at(key);
}

double Number(const json& j, const std::string& source, const std::string& field) {
  if (!j.is_number()) Fail(source, field, "a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) Fail(source, field, "a finite number");
  return v;
}

Eigen::Vector3d Vector(const json& j, const std::string& source, const std::string& field) {
  if (!j.is_array() || j.size() != 3) Fail(source, field, "an array of 3 numbers");
  return {Number(j[0], source, field + "[0]"), Number(j[1], source, field + "[1]"),
          Number(j[2], source, field + "[2]")};
}

}  // namespace

std::string RegionSetToJson(const RegionSet& set) {
  json regions = json::array();
  for (const Region& r : set.regions()) {
    json A = json::array();
    for (int i = 0; i < r.polytope.num_faces(); ++i) {
      A.push_back(Vec(r.polytope.A().row(i).transpose()));
    }
    json C = json::array();
    for (int i = 0; i < 3; ++i) C.push_back(Vec(r.ellipsoid.C().row(i).transpose()));
    regions.push_back({{"A", A},
                       {"b", std::vector<double>(r.polytope.b().data(),
                                                 r.polytope.b().data() + r.polytope.num_faces())},
                       {"ellipsoid", {{"C", C}, {"d", Vec(r.ellipsoid.d())}}},
                       {"seed", Vec(r.seed)},
                       {"seed_kind", r.seed_kind}});
  }
  json overlaps = json::array();
  for (const RegionOverlap& o : set.overlaps()) {
    overlaps.push_back({{"a", o.a}, {"b", o.b}, {"point", Vec(o.point)}, {"depth", o.depth}});
  }
  json out = {{"format", "clutterfly-regions"},
              {"version", 1},
              {"min_overlap_depth", set.min_overlap_depth()},
              {"regions", regions},
              {"overlaps", overlaps}};
  return out.dump(1);
}

void SaveRegionSet(const std::string& path, const RegionSet& set) {
  const std::string text = RegionSetToJson(set);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("SaveRegionSet: cannot write " + tmp);
    f << text << '\n';
    f.flush();
    if (!f) {
      std::remove(tmp.c_str());
      throw std::runtime_error("SaveRegionSet: write failed for " + tmp);
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("SaveRegionSet: cannot rename " + tmp + " to " + path);
  }
}

RegionSet RegionSetFromJson(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw std::invalid_argument(source + ": malformed JSON: " + e.what());
  }
  if (!j.is_object()) Fail(source, "(top level)", "an object");
  const json& format = Field(j, "format", source, "");
  if (!format.is_string() || format.get<std::string>() != "clutterfly-regions") {
    Fail(source, "format", "\"clutterfly-regions\"");
  }
  const json& version = Field(j, "version", source, "");
  if (!version.is_number_integer() || version.get<int>() != 1) Fail(source, "version", "1");
  double depth = 1e-4;
  if (j.contains("min_overlap_depth")) {
    depth = Number(j["min_overlap_depth"], source, "min_overlap_depth");
  }
  const json& list = Field(j, "regions", source, "");
  if (!list.is_array()) Fail(source, "regions", "an array");
  std::vector<Region> regions;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = "regions[" + std::to_string(i) + "].";
    const json& r = list[i];
    const json& A = Field(r, "A", source, p);
    const json& b = Field(r, "b", source, p);
    if (!A.is_array() || !b.is_array() || A.size() != b.size() || A.empty()) {
      Fail(source, p + "A", "a non-empty array of rows with one b entry per row");
    }
    Eigen::MatrixX3d Am(A.size(), 3);
    Eigen::VectorXd bm(b.size());
    for (size_t k = 0; k < A.size(); ++k) {
      Am.row(k) = Vector(A[k], source, p + "A[" + std::to_string(k) + "]").transpose();
      bm[k] = Number(b[k], source, p + "b[" + std::to_string(k) + "]");
    }
    const json& e = Field(r, "ellipsoid", source, p);
    const json& C = Field(e, "C", source, p + "ellipsoid.");
    if (!C.is_array() || C.size() != 3) Fail(source, p + "ellipsoid.C", "a 3x3 array");
    Eigen::Matrix3d Cm;
    for (int k = 0; k < 3; ++k) {
      Cm.row(k) = Vector(C[k], source, p + "ellipsoid.C[" + std::to_string(k) + "]").transpose();
    }
    const Eigen::Vector3d d = Vector(Field(e, "d", source, p + "ellipsoid."), source,
                                     p + "ellipsoid.d");
    Region region;
    try {
      region.polytope = geometry::HPolytope(Am, bm);
      region.ellipsoid = geometry::Ellipsoid(Cm, d);
    } catch (const std::invalid_argument& err) {
      throw std::invalid_argument(source + ": " + p.substr(0, p.size() - 1) + ": " + err.what());
    }
    region.seed = Vector(Field(r, "seed", source, p), source, p + "seed");
    if (r.contains("seed_kind")) {
      if (!r["seed_kind"].is_string()) Fail(source, p + "seed_kind", "a string");
      region.seed_kind = r["seed_kind"].get<std::string>();
    }
    regions.push_back(std::move(region));
  }
  return RegionSet(std::move(regions), depth);
}

RegionSet LoadRegionSet(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::invalid_argument(path + ": cannot open the regions file");
  std::stringstream ss;
  ss << f.rdbuf();
  return RegionSetFromJson(ss.str(), path);
}

}  // namespace clutterfly::regions
