#include "clutterfly/environment/primitives.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "clutterfly/environment/text.h"
#include "clutterfly/geometry/convex_hull.h"

namespace clutterfly::environment {
namespace {

void CheckFinite(const std::string& name, const char* what, const Eigen::Vector3d& v) {
  if (!v.allFinite()) {
    throw std::invalid_argument("obstacle '" + name + "': " + what + " is " + FormatVector(v) +
                                "; expected finite numbers");
  }
}

void CheckPositive(const std::string& name, const char* what, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument("obstacle '" + name + "': " + what + " is " +
                                FormatNumber(value) + "; expected a finite number > 0");
  }
}

// Unit vertices of the once-subdivided icosahedron (42 points).
std::vector<Eigen::Vector3d> GeodesicVertices() {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {
      {-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
      {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (Eigen::Vector3d& p : v) p.normalize();
  const int faces[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                            {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                            {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                            {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  std::map<std::pair<int, int>, int> midpoint;
  for (const auto& f : faces) {
    for (int e = 0; e < 3; ++e) {
      const int a = std::min(f[e], f[(e + 1) % 3]);
      const int b = std::max(f[e], f[(e + 1) % 3]);
      if (midpoint.emplace(std::make_pair(a, b), static_cast<int>(v.size())).second) {
        v.push_back((v[a] + v[b]).normalized());
      }
    }
  }
  return v;
}

/** The obstacle MakeObstacle() builds from the eight corners of an axis-aligned box (corner i at
lo or hi in x, y, z by bits 0, 1, 2 of i), without running qhull: every corner is extreme, so the
hull's vertices are the corners in order, and qhull (libqhull_r 2020.2, option Pp) lists the six
facets as -z, -y, +x, -x, +y, +z with unit normals whose zero entries carry the signs below; the
offsets are the box's planes (MakeObstacle writes a zero offset as +0). The test
`MakeBoxAxisAlignedMatchesQhull` compares this with MakeObstacle() bit for bit on random boxes.
nullopt (so the caller runs qhull) for a box too thin for its coordinates (an edge below 1e-9 of
the largest coordinate) or one whose corners are not in that form. */
std::optional<Obstacle> AxisAlignedBoxObstacle(const std::string& name,
                                               const Eigen::Matrix3Xd& corners) {
  const Eigen::Vector3d lo = corners.col(0);
  const Eigen::Vector3d hi = corners.col(7);
  for (int i = 0; i < 8; ++i) {
    for (int k = 0; k < 3; ++k) {
      if (corners(k, i) != (((i >> k) & 1) ? hi[k] : lo[k])) return std::nullopt;
    }
  }
  const double scale = std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
  if (!((hi - lo).minCoeff() > 1e-9 * scale)) return std::nullopt;
  if (geometry::AffineDimension(corners) != 3) return std::nullopt;
  const double z = 0.0;
  Eigen::MatrixX3d A(6, 3);
  A << -z, -z, -1.0,  //
      z, -1.0, z,     //
      1.0, -z, -z,    //
      -1.0, -z, -z,   //
      z, 1.0, -z,     //
      -z, -z, 1.0;
  Eigen::VectorXd b(6);
  b << -lo.z() + 0.0, -lo.y() + 0.0, hi.x() + 0.0, -lo.x() + 0.0, hi.y() + 0.0, hi.z() + 0.0;
  Obstacle obstacle;
  obstacle.hull = geometry::VPolytope(corners);
  obstacle.halfspaces = geometry::HPolytope(std::move(A), std::move(b));
  obstacle.name = name;
  return obstacle;
}

}  // namespace

Eigen::Matrix3d RotationFromRpy(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Obstacle MakeBox(std::string name, const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                 const Eigen::Vector3d& rpy) {
  CheckFinite(name, "box center", center);
  CheckFinite(name, "box size", size);
  CheckFinite(name, "box rpy", rpy);
  for (int k = 0; k < 3; ++k) CheckPositive(name, "box size entry", size[k]);
  const Eigen::Matrix3d R = RotationFromRpy(rpy);
  Eigen::Matrix3Xd corners(3, 8);
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d local(i & 1 ? 0.5 : -0.5, i & 2 ? 0.5 : -0.5, i & 4 ? 0.5 : -0.5);
    corners.col(i) = center + R * local.cwiseProduct(size);
  }
  if (rpy.x() == 0.0 && rpy.y() == 0.0 && rpy.z() == 0.0) {
    if (std::optional<Obstacle> box = AxisAlignedBoxObstacle(name, corners)) return *std::move(box);
  }
  return MakeObstacle(std::move(name), corners);
}

Obstacle MakeCylinder(std::string name, const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                      double radius, int sides) {
  CheckFinite(name, "cylinder 'from'", from);
  CheckFinite(name, "cylinder 'to'", to);
  CheckPositive(name, "cylinder radius", radius);
  if (sides < 3) {
    throw std::invalid_argument("obstacle '" + name + "': cylinder sides is " +
                                std::to_string(sides) + "; expected at least 3");
  }
  const Eigen::Vector3d axis = to - from;
  if (axis.norm() < 1e-9) {
    throw std::invalid_argument("obstacle '" + name + "': cylinder end points coincide (" +
                                FormatVector(from) + "); expected a positive length");
  }
  const Eigen::Vector3d w = axis.normalized();
  // Reference for the angular phase: world x, or world y for axes within 26 degrees of x.
  const Eigen::Vector3d e =
      std::abs(w.x()) <= 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d u = (e - e.dot(w) * w).normalized();
  const Eigen::Vector3d v = w.cross(u);
  const double circumradius = radius / std::cos(std::numbers::pi / sides);
  Eigen::Matrix3Xd points(3, 2 * sides);
  for (int k = 0; k < sides; ++k) {
    const double angle = std::numbers::pi * (2.0 * k + 1.0) / sides;
    const Eigen::Vector3d offset = circumradius * (std::cos(angle) * u + std::sin(angle) * v);
    points.col(k) = from + offset;
    points.col(sides + k) = to + offset;
  }
  return MakeObstacle(std::move(name), points);
}

Obstacle MakeSphere(std::string name, const Eigen::Vector3d& center, double radius) {
  CheckFinite(name, "sphere center", center);
  CheckPositive(name, "sphere radius", radius);
  static const std::vector<Eigen::Vector3d> unit = GeodesicVertices();
  // The facets of the hull of unit-sphere points are at distance < 1: scale them out until the
  // nearest facet plane is at distance 1 (computed once for the unit polyhedron).
  static const double scale = [] {
    Eigen::Matrix3Xd p(3, static_cast<Eigen::Index>(unit.size()));
    for (std::size_t i = 0; i < unit.size(); ++i) p.col(static_cast<Eigen::Index>(i)) = unit[i];
    return 1.0 / MakeObstacle("unit sphere", p).halfspaces.b().minCoeff();
  }();
  Eigen::Matrix3Xd points(3, static_cast<Eigen::Index>(unit.size()));
  for (std::size_t i = 0; i < unit.size(); ++i) {
    points.col(static_cast<Eigen::Index>(i)) = center + (radius * scale) * unit[i];
  }
  return MakeObstacle(std::move(name), points);
}

Eigen::Matrix3Xd ReadStlVertices(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(path + ": cannot open STL file");
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<Eigen::Vector3d> vertices;
  // Binary STL: 80-byte header, uint32 count, 50 bytes per triangle. ASCII files start with
  // "solid" but so do some binary ones, so the size decides.
  bool binary = false;
  std::uint32_t count = 0;
  if (data.size() >= 84) {
    std::memcpy(&count, data.data() + 80, 4);
    binary = data.size() == 84 + 50ull * count;
  }
  const bool ascii_header =
      data.compare(0, 5, "solid") == 0 && data.find('\0') == std::string::npos;
  if (binary) {
    for (std::uint32_t t = 0; t < count; ++t) {
      const char* tri = data.data() + 84 + 50ull * t;
      for (int corner = 0; corner < 3; ++corner) {
        float xyz[3];
        std::memcpy(xyz, tri + 12 + 12 * corner, 12);
        vertices.emplace_back(xyz[0], xyz[1], xyz[2]);
      }
    }
  } else if (ascii_header) {
    std::istringstream text(data);
    std::string token;
    int line = 1;
    std::size_t pos = 0;
    while (text >> token) {
      if (token == "vertex") {
        double x = 0, y = 0, z = 0;
        if (!(text >> x >> y >> z)) {
          // Count lines up to the failure for the message.
          pos = static_cast<std::size_t>(std::max<std::streamoff>(text.tellg(), 0));
          line = 1 + static_cast<int>(std::count(data.begin(),
                                                 data.begin() + static_cast<std::ptrdiff_t>(
                                                                    std::min(pos, data.size())),
                                                 '\n'));
          throw std::invalid_argument(path + ": ASCII STL near line " + std::to_string(line) +
                                      ": 'vertex' must be followed by three numbers");
        }
        vertices.emplace_back(x, y, z);
      }
    }
    if (vertices.size() % 3 != 0) {
      throw std::invalid_argument(path + ": ASCII STL has " + std::to_string(vertices.size()) +
                                  " vertices; expected a multiple of 3 (truncated file?)");
    }
  } else if (data.size() >= 84) {
    throw std::invalid_argument(path + ": binary STL declares " + std::to_string(count) +
                                " triangles (" + std::to_string(84 + 50ull * count) +
                                " bytes) but the file has " + std::to_string(data.size()) +
                                " bytes (truncated file?)");
  } else {
    throw std::invalid_argument(path + ": not an STL file (" + std::to_string(data.size()) +
                                " bytes, no 'solid' header)");
  }
  if (vertices.empty()) throw std::invalid_argument(path + ": STL file has no triangle");
  Eigen::Matrix3Xd points(3, static_cast<Eigen::Index>(vertices.size()));
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    points.col(static_cast<Eigen::Index>(i)) = vertices[i];
  }
  if (!points.allFinite()) throw std::invalid_argument(path + ": STL file has non-finite vertices");
  return points;
}

Obstacle MakeMesh(std::string name, const std::string& path, const Eigen::Vector3d& scale,
                  const Eigen::Vector3d& position, const Eigen::Vector3d& rpy) {
  CheckFinite(name, "mesh scale", scale);
  CheckFinite(name, "mesh position", position);
  CheckFinite(name, "mesh rpy", rpy);
  for (int k = 0; k < 3; ++k) CheckPositive(name, "mesh scale entry", scale[k]);
  Eigen::Matrix3Xd points;
  try {
    points = ReadStlVertices(path);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("obstacle '" + name + "': " + e.what());
  }
  const Eigen::Matrix3d R = RotationFromRpy(rpy);
  for (Eigen::Index j = 0; j < points.cols(); ++j) {
    points.col(j) = R * points.col(j).cwiseProduct(scale) + position;
  }
  try {
    return MakeObstacle(name, points);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(e.what()) + " (mesh " + path + ")");
  }
}

}  // namespace clutterfly::environment
