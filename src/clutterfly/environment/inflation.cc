#include "clutterfly/environment/inflation.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <exception>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include "clutterfly/environment/axis_aligned_box.h"
#include "clutterfly/environment/text.h"

namespace clutterfly::environment {
namespace {

using Eigen::Vector3d;

constexpr int kMaxCutDepth = 20;
constexpr double kPi = 3.14159265358979323846;

void CheckRadius(double radius) {
  if (!(radius >= 0.0) || !std::isfinite(radius)) {
    throw std::invalid_argument("InflateObstacles: radius is " + FormatNumber(radius) +
                                "; expected a finite value >= 0");
  }
}

double Angle(const Vector3d& a, const Vector3d& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

Vector3d Midpoint(const Vector3d& a, const Vector3d& b) { return (a + b).normalized(); }

// Farthest point of the spherical triangle (a, b, c) from its nearest corner, bounded as the
// header says: the circumradius when the circumcentre lies in the triangle, else half the
// longest side (a degenerate triangle has no circumcentre inside).
double CoveringRadius(const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  const double half_side = 0.5 * std::max({Angle(a, b), Angle(b, c), Angle(c, a)});
  Vector3d n = (b - a).cross(c - a);
  const double norm = n.norm();
  if (!(norm > 1e-14)) return half_side;
  n /= norm;
  if (n.dot(a + b + c) < 0.0) n = -n;
  // Orient the corners counter-clockwise seen from outside, then test the three sides.
  Vector3d p = a, q = b, s = c;
  if (p.cross(q).dot(s) < 0.0) std::swap(q, s);
  const bool inside = n.dot(p.cross(q)) >= 0.0 && n.dot(q.cross(s)) >= 0.0 && n.dot(s.cross(p)) >= 0.0;
  if (!inside) return half_side;
  return std::max(half_side, Angle(n, a));
}

// Appends to `out` the directions needed so every point of the triangle is within max_angle of
// a corner or an added direction (the corners are already in D).
void CoverTriangle(const Vector3d& a, const Vector3d& b, const Vector3d& c, double max_angle,
                   int depth, std::vector<Vector3d>* out) {
  if (depth >= kMaxCutDepth || CoveringRadius(a, b, c) <= max_angle) return;
  const double ab = Angle(a, b);
  const double bc = Angle(b, c);
  const double ca = Angle(c, a);
  if (ab >= bc && ab >= ca) {
    const Vector3d m = Midpoint(a, b);
    out->push_back(m);
    CoverTriangle(a, m, c, max_angle, depth + 1, out);
    CoverTriangle(m, b, c, max_angle, depth + 1, out);
  } else if (bc >= ca) {
    const Vector3d m = Midpoint(b, c);
    out->push_back(m);
    CoverTriangle(a, b, m, max_angle, depth + 1, out);
    CoverTriangle(a, m, c, max_angle, depth + 1, out);
  } else {
    const Vector3d m = Midpoint(c, a);
    out->push_back(m);
    CoverTriangle(a, b, m, max_angle, depth + 1, out);
    CoverTriangle(m, b, c, max_angle, depth + 1, out);
  }
}

// The interior samples of the arc from a to b, in order from a: midpoints, recursively, until
// each piece is at most 2 max_angle long.
void CutArc(const Vector3d& a, const Vector3d& b, double max_angle, int depth,
            std::vector<Vector3d>* out) {
  if (depth >= kMaxCutDepth || Angle(a, b) <= 2.0 * max_angle) return;
  const Vector3d m = Midpoint(a, b);
  CutArc(a, m, max_angle, depth + 1, out);
  out->push_back(m);
  CutArc(m, b, max_angle, depth + 1, out);
}

}  // namespace

const char* ToString(InflationMethod method) {
  switch (method) {
    case InflationMethod::kBevel: return "bevel";
    case InflationMethod::kFaces: return "faces";
  }
  return "bevel";
}

InflationMethod ParseInflationMethod(const std::string& name) {
  if (name == "bevel") return InflationMethod::kBevel;
  if (name == "faces") return InflationMethod::kFaces;
  throw std::invalid_argument("inflation '" + name + "' is not a method; expected 'bevel' or 'faces'");
}

void ValidateInflationOptions(const InflationOptions& options) {
  if (!(options.tolerance >= kMinInflationTolerance && options.tolerance <= kMaxInflationTolerance)) {
    throw std::invalid_argument("inflation tolerance is " + FormatNumber(options.tolerance) +
                                "; expected a fraction of the radius in [" +
                                FormatNumber(kMinInflationTolerance) + ", " +
                                FormatNumber(kMaxInflationTolerance) + "]");
  }
  if (options.num_threads < 0) {
    throw std::invalid_argument("inflation num_threads is " + std::to_string(options.num_threads) +
                                "; expected >= 0 (0: all cores)");
  }
}

double InflationFactor(const InflationOptions& options) {
  return options.method == InflationMethod::kBevel ? 1.0 + options.tolerance
                                                   : std::numeric_limits<double>::infinity();
}

std::vector<Vector3d> BevelDirections(const Obstacle& obstacle, double max_angle) {
  if (!(max_angle > 0.0 && max_angle < 0.5 * kPi)) {
    throw std::invalid_argument("BevelDirections: max_angle is " + FormatNumber(max_angle) +
                                "; expected an angle in (0, pi/2) radians");
  }
  const Eigen::MatrixX3d& A = obstacle.halfspaces.A();
  const Eigen::VectorXd& b = obstacle.halfspaces.b();
  const Eigen::Matrix3Xd& V = obstacle.hull.vertices();
  const int m = static_cast<int>(A.rows());
  std::vector<Vector3d> directions;
  directions.reserve(static_cast<std::size_t>(4 * m));
  for (int i = 0; i < m; ++i) directions.push_back(A.row(i).transpose());
  if (V.cols() == 0 || m == 0) return directions;
  const double scale = 1.0 + V.cwiseAbs().maxCoeff();
  const double on_face = 1e-9 * scale;
  std::map<std::pair<int, int>, std::vector<Vector3d>> edges;  // (i < j): samples from a_i to a_j
  for (Eigen::Index k = 0; k < V.cols(); ++k) {
    const Vector3d v = V.col(k);
    std::vector<int> faces;
    for (int i = 0; i < m; ++i) {
      if (std::abs(A.row(i).dot(v) - b[i]) <= on_face) faces.push_back(i);
    }
    if (faces.size() < 3) continue;  // round-off: leave this vertex to the face planes
    Vector3d c = Vector3d::Zero();
    for (int i : faces) c += A.row(i).transpose();
    if (!(c.norm() > 1e-12)) continue;
    c.normalize();
    // Facet normals in order around c.
    const Vector3d e1 = c.unitOrthogonal();
    const Vector3d e2 = c.cross(e1);
    std::vector<std::pair<double, int>> order;
    for (int i : faces) {
      const Vector3d a = A.row(i).transpose();
      order.emplace_back(std::atan2(a.dot(e2), a.dot(e1)), i);
    }
    std::sort(order.begin(), order.end());
    // The boundary polygon: each facet normal followed by the samples of the edge to the next.
    std::vector<Vector3d> polygon;
    for (std::size_t s = 0; s < order.size(); ++s) {
      const int i = order[s].second;
      const int j = order[(s + 1) % order.size()].second;
      polygon.push_back(A.row(i).transpose());
      const std::pair<int, int> key(std::min(i, j), std::max(i, j));
      auto it = edges.find(key);
      if (it == edges.end()) {
        std::vector<Vector3d> samples;
        CutArc(A.row(key.first).transpose(), A.row(key.second).transpose(), max_angle, 0, &samples);
        it = edges.emplace(key, std::move(samples)).first;
        directions.insert(directions.end(), it->second.begin(), it->second.end());
      }
      if (i == key.first) {
        polygon.insert(polygon.end(), it->second.begin(), it->second.end());
      } else {
        polygon.insert(polygon.end(), it->second.rbegin(), it->second.rend());
      }
    }
    // A fan from the polygon's first corner may cover it already (a narrow cone): then no
    // interior direction is needed. Otherwise fan from c and cut what is still too wide.
    bool covered = polygon.size() >= 3;
    for (std::size_t s = 1; covered && s + 1 < polygon.size(); ++s) {
      covered = CoveringRadius(polygon[0], polygon[s], polygon[s + 1]) <= max_angle;
    }
    if (covered) continue;
    std::vector<Vector3d> interior;
    interior.push_back(c);
    for (std::size_t s = 0; s < polygon.size(); ++s) {
      CoverTriangle(c, polygon[s], polygon[(s + 1) % polygon.size()], max_angle, 0, &interior);
    }
    directions.insert(directions.end(), interior.begin(), interior.end());
  }
  // Distinct directions, the face normals first (they are distinct already).
  std::vector<Vector3d> distinct;
  distinct.reserve(directions.size());
  for (const Vector3d& d : directions) {
    bool seen = false;
    for (const Vector3d& e : distinct) {
      if ((d - e).squaredNorm() < 1e-24) {
        seen = true;
        break;
      }
    }
    if (!seen) distinct.push_back(d);
  }
  return distinct;
}

namespace {


/** What the bevel construction computed before its plane reduction: every plane (the directions
D with their offsets, in order) and the indices of those kept. */
struct BevelPlanes {
  geometry::HPolytope all;
  std::vector<Eigen::Index> kept;
};

/** The general construction of InflateObstacle() (no shortcut); with `planes` (bevel only), also
what BevelPlanes holds (left empty for faces or an obstacle without vertices). */
Obstacle InflateGeneral(const Obstacle& obstacle, double radius, const InflationOptions& options,
                        BevelPlanes* planes = nullptr);

/** The bevel inflation of the box [-h, h]^3, for the inflation of every axis-aligned box with the
same radius and options: the directions of a box do not depend on its size (its dihedral angles
are all 90 degrees), and every vertex of the inflated box [c - s, c + s] is c + sigma.(s + q)
for a vertex sigma.(h + q) of the template (sigma the signs, q >= 0 componentwise): near each
corner the inflated box is that corner plus the same polytope. `usable` is false if a template
vertex lies on a coordinate plane of a corner (|v_i| = h), where that map would be ambiguous;
then boxes take the general construction. Checked against it on random boxes (tests). */
struct BoxTemplate {
  double h{1.0};
  Obstacle inflated;
  bool usable{false};
};

BoxTemplate MakeBoxTemplate(double radius, const InflationOptions& options) {
  BoxTemplate t;
  t.h = std::max(1.0, 10.0 * radius);
  Eigen::Matrix3Xd corners(3, 8);
  for (int k = 0; k < 8; ++k) {
    corners.col(k) = t.h * Vector3d((k & 1) ? 1 : -1, (k & 2) ? 1 : -1, (k & 4) ? 1 : -1);
  }
  t.inflated = InflateGeneral(MakeObstacle("box template", corners), radius, options);
  const Eigen::Matrix3Xd& V = t.inflated.hull.vertices();
  t.usable = (V.cwiseAbs().array() > t.h * (1.0 + 1e-9)).all();
  return t;
}

/** The inflation of the axis-aligned box [lo, hi] through `t` (t.usable): the template's planes
with this box's support function, its vertices moved corner by corner. */
Obstacle InflateBoxFromTemplate(const BoxTemplate& t, const std::string& name, const Vector3d& lo,
                                const Vector3d& hi, double radius) {
  const Vector3d c = 0.5 * (lo + hi), s = 0.5 * (hi - lo);
  const geometry::HPolytope& T = t.inflated.halfspaces;
  Eigen::MatrixX3d A = T.A();
  Eigen::VectorXd b(T.num_faces());
  for (int k = 0; k < T.num_faces(); ++k) {
    const Vector3d d = A.row(k).transpose();
    // h_B(d) = d.c + sum |d_i| s_i, the support function of the box; r |d| as in the general
    // construction.
    b[k] = d.dot(c) + d.cwiseAbs().dot(s) + radius * std::max(1.0, d.norm());
  }
  const Eigen::Matrix3Xd& TV = t.inflated.hull.vertices();
  Eigen::Matrix3Xd V(3, TV.cols());
  for (Eigen::Index j = 0; j < TV.cols(); ++j) {
    for (int i = 0; i < 3; ++i) {
      const double v = TV(i, j);
      V(i, j) = c[i] + std::copysign(s[i] + (std::abs(v) - t.h), v);
    }
  }
  Obstacle inflated;
  inflated.name = name;
  inflated.halfspaces = geometry::HPolytope(std::move(A), std::move(b));
  inflated.hull = geometry::VPolytope(std::move(V));
  return inflated;
}

/** Face shifting of the axis-aligned box [lo, hi] (AxisAlignedBoxOf() of `obstacle`): the box
[lo - r, hi + r], its planes in the obstacle's face order. */
Obstacle InflateBoxByFaces(const Obstacle& obstacle, const Vector3d& lo, const Vector3d& hi,
                           double radius) {
  Eigen::Matrix3Xd V(3, 8);
  for (int k = 0; k < 8; ++k) {
    for (int i = 0; i < 3; ++i) V(i, k) = (k >> i) & 1 ? hi[i] + radius : lo[i] - radius;
  }
  Obstacle inflated;
  inflated.name = obstacle.name;
  // The obstacle's faces in its order (callers match them one to one), as exact axis planes
  // at the grown box's offsets.
  const geometry::HPolytope& H = obstacle.halfspaces;
  Eigen::MatrixX3d A = Eigen::MatrixX3d::Zero(6, 3);
  Eigen::VectorXd b(6);
  for (int k = 0; k < 6; ++k) {
    int axis = 0;
    for (int i = 1; i < 3; ++i) {
      if (std::abs(H.A()(k, i)) > std::abs(H.A()(k, axis))) axis = i;
    }
    const bool upper = H.A()(k, axis) > 0;
    A(k, axis) = upper ? 1.0 : -1.0;
    b[k] = (upper ? hi[axis] : -lo[axis]) + radius;
  }
  inflated.halfspaces = geometry::HPolytope(std::move(A), std::move(b));
  inflated.hull = geometry::VPolytope(std::move(V));
  return inflated;
}

}  // namespace

Obstacle InflateObstacle(const Obstacle& obstacle, double radius, const InflationOptions& options) {
  CheckRadius(radius);
  ValidateInflationOptions(options);
  if (radius == 0.0) return obstacle;
  if (options.method == InflationMethod::kFaces) {
    if (const auto box = AxisAlignedBoxOf(obstacle)) {
      return InflateBoxByFaces(obstacle, box->min(), box->max(), radius);
    }
  }
  return InflateGeneral(obstacle, radius, options);
}

namespace {

Obstacle InflateGeneral(const Obstacle& obstacle, double radius, const InflationOptions& options,
                        BevelPlanes* planes) {
  Obstacle inflated;
  inflated.name = obstacle.name;
  if (options.method == InflationMethod::kFaces || obstacle.hull.num_vertices() == 0) {
    inflated.halfspaces = obstacle.halfspaces.Inflated(radius);
    inflated.hull = inflated.halfspaces.ToVPolytope();
    return inflated;
  }
  const double max_angle = std::acos(1.0 / (1.0 + options.tolerance));
  const std::vector<Vector3d> D = BevelDirections(obstacle, max_angle);
  const Eigen::Matrix3Xd& V = obstacle.hull.vertices();
  const int m = obstacle.halfspaces.num_faces();
  const auto n = static_cast<Eigen::Index>(D.size());
  Eigen::MatrixX3d A(n, 3);
  Eigen::VectorXd b(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Vector3d& d = D[static_cast<std::size_t>(k)];
    A.row(k) = d.transpose();
    // Face planes keep the face offsets (so bevel lies inside faces); the others the support
    // function. r |d| covers a direction a rounding off unit length.
    b[k] = k < m ? obstacle.halfspaces.b()[k] + radius
                 : (V.transpose() * d).maxCoeff() + radius * std::max(1.0, d.norm());
  }
  const geometry::HPolytope all(std::move(A), std::move(b));
  geometry::VPolytope vertices = all.ToVPolytope();
  // Drop the planes that hold fewer than three vertices (redundant; dropping only enlarges).
  const Eigen::Matrix3Xd& Q = vertices.vertices();
  const double on_face = 1e-9 * (1.0 + Q.cwiseAbs().maxCoeff());
  std::vector<Eigen::Index> keep;
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::VectorXd slack = (all.A().row(k) * Q).transpose().array() - all.b()[k];
    if ((slack.array().abs() <= on_face).count() >= 3) keep.push_back(k);
  }
  Eigen::MatrixX3d Ak(static_cast<Eigen::Index>(keep.size()), 3);
  Eigen::VectorXd bk(static_cast<Eigen::Index>(keep.size()));
  for (std::size_t k = 0; k < keep.size(); ++k) {
    Ak.row(static_cast<Eigen::Index>(k)) = all.A().row(keep[k]);
    bk[static_cast<Eigen::Index>(k)] = all.b()[keep[k]];
  }
  inflated.halfspaces = geometry::HPolytope(std::move(Ak), std::move(bk));
  inflated.hull = std::move(vertices);
  if (planes != nullptr) {
    planes->all = all;
    planes->kept = std::move(keep);
  }
  return inflated;
}

/** The obstacles of InflateObstacles() that share their face normals (a forest's vertical
poles, which differ in position, radius and height only) take the combinatorics of their
inflation from the first of them. P0 is that first one, D its bevel directions (they depend on
the normals and on which faces meet at each vertex, both checked to be P0's) and Q0 its inflation
by the general construction, qhull's dual hull of the planes d.x <= h_P0(d) + r |d|. For an
obstacle P, the same planes with P's support function bound Q; each vertex w of Q0, with its set
I(w) of planes through it (to 1e-9 of the scale), gives the point w_P where three independent
planes of I(w) meet with P's offsets. If every w_P lies on the rest of I(w) and strictly (by more
than 1e-9) inside every other plane of D, the w_P are exactly Q's vertices and Q has Q0's
faces: each w_P is a vertex of Q (on independent tight planes, feasible) with the same tight
planes, so its edges run along the same lines; along each, the segment to the neighbour w'_P
(the vertex of Q0's edge, through the same two planes) is feasible and on a one-dimensional face:
an edge of Q. So the w_P are closed under Q's edges, and Q's edge graph is connected: there is no
other vertex. The planes kept are Q0's (a plane holds the same vertices). Found without a hull
computation; the same polytope as the general construction of P (its directions are P0's to
round-off), and checked against it in tests. */
struct NormalTemplate {
  Obstacle source;                        // P0
  Obstacle inflated;                      // Q0
  BevelPlanes planes;                     // D with P0's offsets, and those kept
  std::vector<std::vector<int>> faces;    // per vertex of P0: the faces through it, ascending
  std::vector<std::array<Eigen::Index, 3>> corner;  // per vertex of Q0: three independent planes through it
  std::vector<Eigen::Matrix3d> inverse;   // per vertex of Q0: the inverse of their normals
  std::vector<std::vector<Eigen::Index>> others;  // per vertex of Q0: the other planes through it
  bool usable{false};
};

/** The faces of `o` through each of its vertices (within 1e-9 of the scale, as BevelDirections()
finds them), ascending; `remap` maps o's face indices to the template's (identity if empty). */
std::vector<std::vector<int>> FacesThroughVertices(const Obstacle& o, const std::vector<int>& remap) {
  const Eigen::MatrixX3d& A = o.halfspaces.A();
  const Eigen::VectorXd& b = o.halfspaces.b();
  const Eigen::Matrix3Xd& V = o.hull.vertices();
  const double on_face = 1e-9 * (1.0 + V.cwiseAbs().maxCoeff());
  std::vector<std::vector<int>> out(static_cast<std::size_t>(V.cols()));
  for (Eigen::Index k = 0; k < V.cols(); ++k) {
    for (Eigen::Index i = 0; i < A.rows(); ++i) {
      if (std::abs(A.row(i).dot(V.col(k)) - b[i]) <= on_face) {
        out[static_cast<std::size_t>(k)].push_back(remap.empty() ? static_cast<int>(i) : remap[i]);
      }
    }
    std::sort(out[static_cast<std::size_t>(k)].begin(), out[static_cast<std::size_t>(k)].end());
  }
  return out;
}

/** The template of P0 = source, with its inflation and planes (see NormalTemplate); usable only
if every vertex of Q0 has three independent planes through it and lies strictly inside the others. */
NormalTemplate MakeNormalTemplate(const Obstacle& source, Obstacle inflated, BevelPlanes planes) {
  NormalTemplate t;
  t.source = source;
  t.inflated = std::move(inflated);
  t.planes = std::move(planes);
  const Eigen::MatrixX3d& A = t.planes.all.A();
  const Eigen::VectorXd& b = t.planes.all.b();
  const Eigen::Matrix3Xd& W = t.inflated.hull.vertices();
  if (W.cols() == 0 || A.rows() == 0) return t;
  // The tolerance scales with the obstacle's size, not with its distance from the origin: far
  // away, round-off exceeds it and the check fails (the general construction then), rather than
  // accept a combinatorial difference at that scale.
  const Vector3d centre = 0.5 * (W.rowwise().minCoeff() + W.rowwise().maxCoeff());
  const double on_face = 1e-9 * (1.0 + (W.colwise() - centre).cwiseAbs().maxCoeff());
  t.faces = FacesThroughVertices(source, {});
  for (Eigen::Index j = 0; j < W.cols(); ++j) {
    std::vector<Eigen::Index> through;
    for (Eigen::Index k = 0; k < A.rows(); ++k) {
      const double slack = A.row(k).dot(W.col(j)) - b[k];
      if (slack > on_face) return t;  // round-off in the hull: leave it to the general construction
      if (slack >= -on_face) through.push_back(k);
    }
    // Three independent planes: the first triple (in plane order) whose unit normals have a
    // determinant of at least 1e-3.
    std::array<Eigen::Index, 3> c{-1, -1, -1};
    Eigen::Matrix3d N;
    for (std::size_t p = 0; p < through.size() && c[2] < 0; ++p) {
      for (std::size_t q = p + 1; q < through.size() && c[2] < 0; ++q) {
        for (std::size_t u = q + 1; u < through.size() && c[2] < 0; ++u) {
          N.row(0) = A.row(through[p]);
          N.row(1) = A.row(through[q]);
          N.row(2) = A.row(through[u]);
          if (std::abs(N.determinant()) >= 1e-3) c = {through[p], through[q], through[u]};
        }
      }
    }
    if (c[2] < 0) return t;
    std::vector<Eigen::Index> rest;
    for (const Eigen::Index k : through) {
      if (k != c[0] && k != c[1] && k != c[2]) rest.push_back(k);
    }
    t.corner.push_back(c);
    t.inverse.push_back(N.inverse());
    t.others.push_back(std::move(rest));
  }
  t.usable = true;
  return t;
}

/** The inflation of `obstacle` through `t` (usable), or nothing when the check of NormalTemplate
fails or the obstacle's faces are not P0's (normals, and faces through corresponding vertices). */
std::optional<Obstacle> InflateFromNormalTemplate(const NormalTemplate& t, const Obstacle& obstacle,
                                                  double radius) {
  const Eigen::MatrixX3d& A0 = t.source.halfspaces.A();
  const Eigen::MatrixX3d& A = obstacle.halfspaces.A();
  const Eigen::Matrix3Xd& V = obstacle.hull.vertices();
  if (A.rows() != A0.rows() || V.cols() != t.source.hull.vertices().cols()) return std::nullopt;
  // The template's face for each of the obstacle's faces (normals within 1e-9, one to one).
  std::vector<int> remap(static_cast<std::size_t>(A.rows()), -1);
  std::vector<char> taken(static_cast<std::size_t>(A0.rows()), 0);
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    for (Eigen::Index j = 0; j < A0.rows(); ++j) {
      if (!taken[static_cast<std::size_t>(j)] && (A.row(i) - A0.row(j)).cwiseAbs().maxCoeff() <= 1e-9) {
        remap[static_cast<std::size_t>(i)] = static_cast<int>(j);
        taken[static_cast<std::size_t>(j)] = 1;
        break;
      }
    }
    if (remap[static_cast<std::size_t>(i)] < 0) return std::nullopt;
  }
  // The same faces through the vertices (as sets of vertices' face sets): the same directions D.
  std::vector<std::vector<int>> faces = FacesThroughVertices(obstacle, remap);
  std::vector<std::vector<int>> faces0 = t.faces;
  std::sort(faces.begin(), faces.end());
  std::sort(faces0.begin(), faces0.end());
  if (faces != faces0) return std::nullopt;
  // Every plane with the obstacle's support function, as the general construction computes it.
  const Eigen::MatrixX3d& D = t.planes.all.A();
  const Eigen::Index n = D.rows();
  Eigen::VectorXd b(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Vector3d d = D.row(k).transpose();
    b[k] = (V.transpose() * d).maxCoeff() + radius * std::max(1.0, d.norm());
  }
  // The vertices and the check in coordinates about the obstacle's box centre (the tolerance
  // scales with its size, as in MakeNormalTemplate()).
  const Vector3d centre = 0.5 * (V.rowwise().minCoeff() + V.rowwise().maxCoeff());
  const Eigen::VectorXd local = b - D * centre;
  const Eigen::Index vertices = static_cast<Eigen::Index>(t.corner.size());
  Eigen::Matrix3Xd W(3, vertices);
  for (Eigen::Index j = 0; j < vertices; ++j) {
    const std::array<Eigen::Index, 3>& c = t.corner[static_cast<std::size_t>(j)];
    W.col(j) = t.inverse[static_cast<std::size_t>(j)] * Vector3d(local[c[0]], local[c[1]], local[c[2]]);
  }
  const double on_face = 1e-9 * (1.0 + W.cwiseAbs().maxCoeff());
  const Eigen::MatrixXd slack = (D * W).colwise() - local;  // n x vertices
  std::vector<char> tight(static_cast<std::size_t>(n));
  for (Eigen::Index j = 0; j < vertices; ++j) {
    std::fill(tight.begin(), tight.end(), 0);
    const std::array<Eigen::Index, 3>& c = t.corner[static_cast<std::size_t>(j)];
    for (const Eigen::Index k : c) tight[static_cast<std::size_t>(k)] = 1;
    for (const Eigen::Index k : t.others[static_cast<std::size_t>(j)]) {
      if (std::abs(slack(k, j)) > on_face) return std::nullopt;
      tight[static_cast<std::size_t>(k)] = 1;
    }
    for (Eigen::Index k = 0; k < n; ++k) {
      if (!tight[static_cast<std::size_t>(k)] && slack(k, j) >= -on_face) return std::nullopt;
    }
  }
  const std::vector<Eigen::Index>& kept = t.planes.kept;
  Eigen::MatrixX3d Ak(static_cast<Eigen::Index>(kept.size()), 3);
  Eigen::VectorXd bk(static_cast<Eigen::Index>(kept.size()));
  for (std::size_t k = 0; k < kept.size(); ++k) {
    Ak.row(static_cast<Eigen::Index>(k)) = D.row(kept[k]);
    bk[static_cast<Eigen::Index>(k)] = b[kept[k]];
  }
  Obstacle inflated;
  inflated.name = obstacle.name;
  inflated.halfspaces = geometry::HPolytope(std::move(Ak), std::move(bk));
  inflated.hull = geometry::VPolytope(W.colwise() + centre);
  return inflated;
}

/** The obstacle's face normals rounded to 1e-9 and sorted: obstacles with equal keys may share
a NormalTemplate (InflateFromNormalTemplate() checks the normals again). */
std::vector<std::array<long long, 3>> NormalKey(const Obstacle& o) {
  const Eigen::MatrixX3d& A = o.halfspaces.A();
  std::vector<std::array<long long, 3>> key(static_cast<std::size_t>(A.rows()));
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    for (int c = 0; c < 3; ++c) key[static_cast<std::size_t>(i)][c] = std::llround(A(i, c) * 1e9);
  }
  std::sort(key.begin(), key.end());
  return key;
}

/** Runs work(k) for k in [0, count) on up to `num_threads` workers (0: all cores), at least
kMinPerThread items per worker. */
template <typename Work>
void OnWorkers(std::size_t count, int num_threads, std::size_t min_per_thread, const Work& work) {
  std::atomic<std::size_t> next{0};
  auto loop = [&] {
    for (std::size_t k = next++; k < count; k = next++) work(k);
  };
  int threads = num_threads > 0 ? num_threads
                                : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  threads = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(threads), count / min_per_thread));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(loop);
  loop();
  for (std::thread& t : pool) t.join();
}

}  // namespace

std::vector<Obstacle> InflateObstacles(const std::vector<Obstacle>& obstacles, double radius,
                                       const InflationOptions& options) {
  CheckRadius(radius);
  ValidateInflationOptions(options);
  std::vector<Obstacle> inflated(obstacles.size());
  // Axis-aligned boxes (occupancy maps give 10^5 and more) share one template per call: O(1)
  // each instead of a hull computation.
  std::optional<BoxTemplate> box_template;
  std::vector<std::size_t> general;  // the obstacles that take a hull computation each
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const Obstacle& obstacle = obstacles[i];
    if (radius > 0.0 && options.method == InflationMethod::kBevel) {
      if (const auto box = AxisAlignedBoxOf(obstacle)) {
        if (!box_template) box_template = MakeBoxTemplate(radius, options);
        if (box_template->usable) {
          inflated[i] = InflateBoxFromTemplate(*box_template, obstacle.name, box->min(),
                                               box->max(), radius);
          continue;
        }
      }
    }
    general.push_back(i);
  }
  // Obstacles with the same face normals (bevel): the first of each class takes the general
  // construction and serves as the others' template (NormalTemplate); the rest, and every
  // obstacle of a class of one, take the general construction too.
  std::vector<std::size_t> leaders;  // general construction, on the workers
  std::vector<std::size_t> members;  // from their class's template
  std::vector<std::size_t> leader_of(obstacles.size(), 0);
  if (radius > 0.0 && options.method == InflationMethod::kBevel) {
    std::map<std::vector<std::array<long long, 3>>, std::vector<std::size_t>> classes;
    for (const std::size_t i : general) {
      if (obstacles[i].hull.num_vertices() == 0 || obstacles[i].halfspaces.num_faces() == 0) {
        leaders.push_back(i);
        continue;
      }
      classes[NormalKey(obstacles[i])].push_back(i);
    }
    for (const auto& [key, indices] : classes) {
      leaders.push_back(indices.front());
      for (std::size_t k = 1; k < indices.size(); ++k) {
        members.push_back(indices[k]);
        leader_of[indices[k]] = indices.front();
      }
    }
    std::sort(leaders.begin(), leaders.end());
    std::sort(members.begin(), members.end());
  } else {
    leaders = general;
  }
  // Each obstacle independently on the workers, stored at its index; the error of the lowest
  // index is rethrown, as a serial loop would throw it.
  std::vector<std::exception_ptr> errors(obstacles.size());
  std::vector<char> leads(obstacles.size(), 0);  // a leader of a class of two or more
  for (const std::size_t i : members) leads[leader_of[i]] = 1;
  std::map<std::size_t, BevelPlanes> leader_planes;  // filled before the workers start
  for (const std::size_t i : members) leader_planes[leader_of[i]];
  constexpr std::size_t kMinPerThread = 8;  // a hull takes 0.05 to 0.5 ms, a thread's start ~0.05
  OnWorkers(leaders.size(), options.num_threads, kMinPerThread, [&](std::size_t k) {
    const std::size_t i = leaders[k];
    try {
      // (radius > 0 and bevel here, as for InflateObstacle()'s general construction.)
      inflated[i] = leads[i] ? InflateGeneral(obstacles[i], radius, options, &leader_planes.at(i))
                             : InflateObstacle(obstacles[i], radius, options);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  });
  if (!members.empty()) {
    std::map<std::size_t, NormalTemplate> templates;  // by leader
    for (auto& [l, planes] : leader_planes) {
      templates.emplace(l, errors[l] ? NormalTemplate{}
                                     : MakeNormalTemplate(obstacles[l], inflated[l], std::move(planes)));
    }
    // The templates' checks first (a few us each); what they refuse then takes the general
    // construction, as many hulls per worker as the leaders.
    constexpr std::size_t kMinMembersPerThread = 64;
    std::vector<char> refused(members.size(), 0);
    OnWorkers(members.size(), options.num_threads, kMinMembersPerThread, [&](std::size_t k) {
      const std::size_t i = members[k];
      try {
        const NormalTemplate& t = templates.at(leader_of[i]);
        std::optional<Obstacle> fast;
        if (t.usable) fast = InflateFromNormalTemplate(t, obstacles[i], radius);
        if (fast) {
          inflated[i] = *std::move(fast);
        } else {
          refused[k] = 1;
        }
      } catch (...) {
        errors[i] = std::current_exception();
      }
    });
    std::vector<std::size_t> rest;
    for (std::size_t k = 0; k < members.size(); ++k) {
      if (refused[k]) rest.push_back(members[k]);
    }
    OnWorkers(rest.size(), options.num_threads, kMinPerThread, [&](std::size_t k) {
      try {
        inflated[rest[k]] = InflateObstacle(obstacles[rest[k]], radius, options);
      } catch (...) {
        errors[rest[k]] = std::current_exception();
      }
    });
  }
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return inflated;
}

std::vector<Obstacle> InflateObstacles(const std::vector<Obstacle>& obstacles, double radius) {
  return InflateObstacles(obstacles, radius, InflationOptions{});
}

}  // namespace clutterfly::environment
