#include "clutterfly/geometry/convex_decomposition.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Dense>

#include "clutterfly/geometry/convex_hull.h"

namespace clutterfly::geometry {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Polygon {
  std::vector<Eigen::Vector3d> points;
  /** Outward unit normal (zero if unknown). */
  Eigen::Vector3d normal{Eigen::Vector3d::Zero()};
};

/** {x : normal.x <= offset}. */
struct HalfSpace {
  Eigen::Vector3d normal;
  double offset;
};

struct Part {
  std::vector<Polygon> polygons;
  std::vector<HalfSpace> cell;
  /** The cell's vertices strictly inside the solid. */
  std::vector<Eigen::Vector3d> cell_points;
};

/** Splits `polygon` by the plane n.x = d: the parts with n.x <= d and n.x >= d. A polygon in the
plane goes to the side opposite its outward normal (where the solid is), or to both if it has
none. */
void Clip(const Polygon& polygon, const Eigen::Vector3d& n, double d, double eps,
          std::vector<Polygon>* below, std::vector<Polygon>* above) {
  const std::size_t m = polygon.points.size();
  std::vector<double> dist(m);
  bool any_below = false;
  bool any_above = false;
  for (std::size_t i = 0; i < m; ++i) {
    dist[i] = n.dot(polygon.points[i]) - d;
    if (std::abs(dist[i]) <= eps) dist[i] = 0.0;
    any_below = any_below || dist[i] < 0.0;
    any_above = any_above || dist[i] > 0.0;
  }
  if (!any_below && !any_above) {
    const double facing = polygon.normal.dot(n);
    if (facing >= 0.0) below->push_back(polygon);
    if (facing <= 0.0) above->push_back(polygon);
    return;
  }
  if (!any_above) {
    below->push_back(polygon);
    return;
  }
  if (!any_below) {
    above->push_back(polygon);
    return;
  }
  Polygon lo{{}, polygon.normal};
  Polygon hi{{}, polygon.normal};
  for (std::size_t i = 0; i < m; ++i) {
    const std::size_t j = (i + 1) % m;
    const Eigen::Vector3d& a = polygon.points[i];
    if (dist[i] <= 0.0) lo.points.push_back(a);
    if (dist[i] >= 0.0) hi.points.push_back(a);
    if ((dist[i] < 0.0 && dist[j] > 0.0) || (dist[i] > 0.0 && dist[j] < 0.0)) {
      const double t = dist[i] / (dist[i] - dist[j]);
      const Eigen::Vector3d p = a + t * (polygon.points[j] - a);
      lo.points.push_back(p);
      hi.points.push_back(p);
    }
  }
  below->push_back(std::move(lo));
  above->push_back(std::move(hi));
}

double PolygonArea(const Polygon& p) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = 1; i + 1 < p.points.size(); ++i) {
    sum += (p.points[i] - p.points[0]).cross(p.points[i + 1] - p.points[0]);
  }
  return 0.5 * sum.norm();
}

Eigen::Matrix3Xd ToMatrix(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(points.size()));
  for (std::size_t i = 0; i < points.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = points[i];
  return m;
}

std::vector<Eigen::Vector3d> PolygonPoints(const std::vector<Polygon>& polygons) {
  std::vector<Eigen::Vector3d> points;
  for (const Polygon& p : polygons) points.insert(points.end(), p.points.begin(), p.points.end());
  return points;
}

/** Volume of the hull of the points, or a negative number if they are degenerate. */
double HullVolume(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 4) return -1.0;
  try {
    return ComputeConvexHull(ToMatrix(points)).volume;
  } catch (const std::invalid_argument&) {
    return -1.0;
  }
}

/** A bounding-volume hierarchy over a mesh's triangles: distance queries with pruning and
inside tests by ray parity (the concavity estimate's inner loops). */
class MeshIndex {
 public:
  explicit MeshIndex(const TriangleMesh& mesh) : mesh_(mesh) {
    const std::size_t n = mesh.triangles.size();
    order_.resize(n);
    std::iota(order_.begin(), order_.end(), 0);
    centroids_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3i& t = mesh.triangles[i];
      centroids_[i] = (mesh.vertices.col(t[0]) + mesh.vertices.col(t[1]) + mesh.vertices.col(t[2])) / 3.0;
    }
    nodes_.reserve(2 * n + 1);
    Build(0, n);
  }

  /** Distance from x to the surface. */
  double Distance(const Eigen::Vector3d& x) const {
    double best = std::numeric_limits<double>::infinity();
    Nearest(0, x, &best);
    return std::sqrt(best);
  }

  /** Inside by the parity of the crossings of a ray in a fixed generic direction. */
  bool Inside(const Eigen::Vector3d& x) const {
    const Eigen::Vector3d dir = Eigen::Vector3d(0.5773502691896258, 0.5773509, 0.5773496).normalized();
    int crossings = 0;
    Crossings(0, x, dir, &crossings);
    return crossings % 2 == 1;
  }

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    std::size_t begin;
    std::size_t end;
    int left{-1};
    int right{-1};
  };

  int Build(std::size_t begin, std::size_t end) {
    const int id = static_cast<int>(nodes_.size());
    nodes_.push_back({Eigen::AlignedBox3d(), begin, end});
    Eigen::AlignedBox3d box;
    Eigen::AlignedBox3d cbox;
    for (std::size_t i = begin; i < end; ++i) {
      const Eigen::Vector3i& t = mesh_.triangles[order_[i]];
      for (int k = 0; k < 3; ++k) box.extend(mesh_.vertices.col(t[k]));
      cbox.extend(centroids_[order_[i]]);
    }
    nodes_[static_cast<std::size_t>(id)].box = box;
    if (end - begin <= 4) return id;
    int axis = 0;
    cbox.diagonal().maxCoeff(&axis);
    const std::size_t mid = (begin + end) / 2;
    std::nth_element(order_.begin() + static_cast<std::ptrdiff_t>(begin),
                     order_.begin() + static_cast<std::ptrdiff_t>(mid),
                     order_.begin() + static_cast<std::ptrdiff_t>(end),
                     [&](int a, int b) { return centroids_[a][axis] < centroids_[b][axis]; });
    const int left = Build(begin, mid);
    const int right = Build(mid, end);
    nodes_[static_cast<std::size_t>(id)].left = left;
    nodes_[static_cast<std::size_t>(id)].right = right;
    return id;
  }

  void Nearest(int id, const Eigen::Vector3d& x, double* best) const {
    const Node& node = nodes_[static_cast<std::size_t>(id)];
    if (node.box.squaredExteriorDistance(x) >= *best) return;
    if (node.left < 0) {
      for (std::size_t i = node.begin; i < node.end; ++i) {
        const Eigen::Vector3i& t = mesh_.triangles[order_[i]];
        const Eigen::Vector3d q = ClosestPointOnTriangle(
            mesh_.vertices.col(t[0]), mesh_.vertices.col(t[1]), mesh_.vertices.col(t[2]), x);
        *best = std::min(*best, (q - x).squaredNorm());
      }
      return;
    }
    const Node& l = nodes_[static_cast<std::size_t>(node.left)];
    const Node& r = nodes_[static_cast<std::size_t>(node.right)];
    if (l.box.squaredExteriorDistance(x) <= r.box.squaredExteriorDistance(x)) {
      Nearest(node.left, x, best);
      Nearest(node.right, x, best);
    } else {
      Nearest(node.right, x, best);
      Nearest(node.left, x, best);
    }
  }

  static bool RayHitsBox(const Eigen::AlignedBox3d& box, const Eigen::Vector3d& o,
                         const Eigen::Vector3d& d) {
    double t0 = 0.0;
    double t1 = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      const double inv = 1.0 / d[a];
      double ta = (box.min()[a] - o[a]) * inv;
      double tb = (box.max()[a] - o[a]) * inv;
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      if (t0 > t1) return false;
    }
    return true;
  }

  void Crossings(int id, const Eigen::Vector3d& o, const Eigen::Vector3d& d, int* count) const {
    const Node& node = nodes_[static_cast<std::size_t>(id)];
    if (!RayHitsBox(node.box, o, d)) return;
    if (node.left < 0) {
      for (std::size_t i = node.begin; i < node.end; ++i) {
        const Eigen::Vector3i& t = mesh_.triangles[order_[i]];
        const Eigen::Vector3d a = mesh_.vertices.col(t[0]);
        const Eigen::Vector3d e1 = mesh_.vertices.col(t[1]) - a;
        const Eigen::Vector3d e2 = mesh_.vertices.col(t[2]) - a;
        const Eigen::Vector3d p = d.cross(e2);
        const double det = e1.dot(p);
        if (std::abs(det) < 1e-300) continue;
        const Eigen::Vector3d sv = o - a;
        const double u = sv.dot(p) / det;
        if (u < 0.0 || u > 1.0) continue;
        const Eigen::Vector3d q = sv.cross(e1);
        const double v = d.dot(q) / det;
        if (v < 0.0 || u + v > 1.0) continue;
        if (e2.dot(q) / det > 0.0) ++*count;
      }
      return;
    }
    Crossings(node.left, o, d, count);
    Crossings(node.right, o, d, count);
  }

  const TriangleMesh& mesh_;
  std::vector<int> order_;
  std::vector<Eigen::Vector3d> centroids_;
  std::vector<Node> nodes_;
};

class Decomposer {
 public:
  Decomposer(const TriangleMesh& mesh, const ConvexDecompositionOptions& options)
      : mesh_(mesh), index_(mesh), options_(options) {
    const Eigen::AlignedBox3d box = Box(mesh.vertices);
    scale_ = std::max(box.diagonal().norm(), 1e-300);
    eps_ = 1e-10 * scale_;
    orientation_ = SignedVolume(mesh) >= 0.0 ? 1.0 : -1.0;
  }

  ConvexDecomposition Run() {
    Part root;
    for (const Eigen::Vector3i& t : mesh_.triangles) {
      Polygon p;
      for (int k = 0; k < 3; ++k) p.points.push_back(mesh_.vertices.col(t[k]));
      const Eigen::Vector3d n = (p.points[1] - p.points[0]).cross(p.points[2] - p.points[0]);
      if (n.norm() > 0.0) p.normal = orientation_ * n.normalized();
      root.polygons.push_back(std::move(p));
    }
    std::vector<std::pair<double, Part>> open;  // (hull volume, part)
    open.emplace_back(HullVolume(PolygonPoints(root.polygons)), std::move(root));
    ConvexDecomposition result;
    while (!open.empty()) {
      const auto largest = std::max_element(
          open.begin(), open.end(),
          [](const auto& a, const auto& b) { return a.first < b.first; });
      Part part = std::move(largest->second);
      open.erase(largest);
      const std::vector<Eigen::Vector3d> points = PiecePoints(part);
      const Eigen::AlignedBox3d box = Box(ToMatrix(points));
      const bool at_cap =
          static_cast<int>(result.pieces.size() + open.size()) + 1 >= options_.max_pieces;
      double excess = 0.0;
      bool split = false;
      if (box.diagonal().norm() > options_.tolerance) {
        ++result.parts_evaluated;
        excess = Excess(points, at_cap);
        if (excess > options_.tolerance && !at_cap) {
          Part below;
          Part above;
          if (Split(part, &below, &above)) {
            const double vb = HullVolume(PiecePoints(below));
            const double va = HullVolume(PiecePoints(above));
            open.emplace_back(vb, std::move(below));
            open.emplace_back(va, std::move(above));
            split = true;
          }
        }
      }
      if (split) continue;
      if (excess > options_.tolerance) result.capped = true;
      result.max_excess = std::max(result.max_excess, excess);
      const ConvexHullResult hull = ComputeConvexHull(ToMatrix(points));
      Eigen::Matrix3Xd piece(3, static_cast<Eigen::Index>(hull.vertices.size()));
      for (std::size_t i = 0; i < hull.vertices.size(); ++i) {
        piece.col(static_cast<Eigen::Index>(i)) = points[static_cast<std::size_t>(hull.vertices[i])];
      }
      result.pieces.push_back(std::move(piece));
    }
    return result;
  }

 private:
  static Eigen::AlignedBox3d Box(const Eigen::Matrix3Xd& points) {
    Eigen::AlignedBox3d box;
    for (Eigen::Index j = 0; j < points.cols(); ++j) box.extend(points.col(j));
    return box;
  }

  bool Inside(const Eigen::Vector3d& x) const { return index_.Inside(x); }

  /** The polygons' points and the cell's vertices inside the solid. */
  static std::vector<Eigen::Vector3d> PiecePoints(const Part& part) {
    std::vector<Eigen::Vector3d> points = PolygonPoints(part.polygons);
    points.insert(points.end(), part.cell_points.begin(), part.cell_points.end());
    return points;
  }

  /** The cell points of the child of `parent` on the side h of a new cut: the parent's that
  satisfy h, and the vertices where h meets two of the parent's planes, if they satisfy every
  cut and lie strictly inside the solid (one on the surface lies on the part's clipped polygons
  where the part's solid reaches it, and on a neighbour's otherwise). */
  std::vector<Eigen::Vector3d> ChildCellPoints(const Part& parent, const HalfSpace& h) const {
    std::vector<Eigen::Vector3d> points;
    for (const Eigen::Vector3d& v : parent.cell_points) {
      if (h.normal.dot(v) <= h.offset + 1e3 * eps_) points.push_back(v);
    }
    const std::size_t n = parent.cell.size();
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        Eigen::Matrix3d a;
        a.row(0) = h.normal.transpose();
        a.row(1) = parent.cell[i].normal.transpose();
        a.row(2) = parent.cell[j].normal.transpose();
        if (std::abs(a.determinant()) < 1e-9) continue;
        const Eigen::Vector3d v = a.partialPivLu().solve(
            Eigen::Vector3d(h.offset, parent.cell[i].offset, parent.cell[j].offset));
        bool in_cell = v.allFinite();
        for (const HalfSpace& c : parent.cell) {
          in_cell = in_cell && c.normal.dot(v) <= c.offset + 1e3 * eps_;
        }
        if (in_cell && index_.Distance(v) > 1e3 * eps_ &&
            std::abs(WindingNumber(mesh_, v)) > 0.5) {
          points.push_back(v);
        }
      }
    }
    return points;
  }

  /** Largest sampled distance from the hull of `points` to the solid; stops early once it
  exceeds the tolerance (unless `full`, when the exact estimate is reported). */
  double Excess(const std::vector<Eigen::Vector3d>& points, bool full) const {
    const Eigen::Matrix3Xd m = ToMatrix(points);
    ConvexHullResult hull;
    try {
      hull = ComputeConvexHull(m);
    } catch (const std::invalid_argument&) {
      return 0.0;
    }
    const Eigen::AlignedBox3d box = Box(m);
    const double box_volume = std::max(box.volume(), 1e-300);
    const double s = std::max(0.5 * options_.tolerance,
                              std::cbrt(box_volume / static_cast<double>(options_.max_samples)));
    double worst = 0.0;
    // A point within max(worst, tolerance) of the surface cannot raise the estimate above the
    // tolerance, inside or not: only farther points need the winding number.
    auto visit = [&](const Eigen::Vector3d& x) {
      const double d = index_.Distance(x);
      if (d <= std::max(worst, options_.tolerance) || Inside(x)) return false;
      worst = d;
      return !full && worst > options_.tolerance;
    };
    // Facet samples: about max_samples in all, at least the lattice spacing apart.
    double area = 0.0;
    for (const HullFacet& f : hull.facets) {
      for (std::size_t i = 1; i + 1 < f.vertices.size(); ++i) {
        area += 0.5 * (m.col(f.vertices[i]) - m.col(f.vertices[0]))
                          .cross(m.col(f.vertices[i + 1]) - m.col(f.vertices[0]))
                          .norm();
      }
    }
    const double sf =
        std::max(s, std::sqrt(2.0 * area / static_cast<double>(options_.max_samples)));
    for (const HullFacet& f : hull.facets) {
      const Eigen::Vector3d p0 = m.col(f.vertices[0]);
      for (std::size_t i = 1; i + 1 < f.vertices.size(); ++i) {
        const Eigen::Vector3d p1 = m.col(f.vertices[i]);
        const Eigen::Vector3d p2 = m.col(f.vertices[i + 1]);
        const double edge = std::max({(p1 - p0).norm(), (p2 - p0).norm(), (p2 - p1).norm()});
        const int k = std::clamp(static_cast<int>(std::ceil(edge / sf)), 1, 64);
        for (int a = 0; a <= k; ++a) {
          for (int b = 0; a + b <= k; ++b) {
            const double u = static_cast<double>(a) / k;
            const double v = static_cast<double>(b) / k;
            if (visit(p0 + u * (p1 - p0) + v * (p2 - p0))) return worst;
          }
        }
      }
    }
    const Eigen::Vector3d lo = box.min();
    // A thin part's volume says little about its lattice: coarsen until it has at most
    // 8 max_samples points (bounded: each step multiplies the spacing by 1.25).
    double spacing = s;
    Eigen::Array3d cells = ((box.max() - lo) / spacing).array().ceil().max(1.0);
    for (int step = 0; step < 200 && cells.prod() > 8.0 * options_.max_samples; ++step) {
      spacing *= 1.25;
      cells = ((box.max() - lo) / spacing).array().ceil().max(1.0);
    }
    const Eigen::Array3i count = cells.min(4096.0).cast<int>();
    for (int i = 0; i < count.x(); ++i) {
      for (int j = 0; j < count.y(); ++j) {
        for (int k = 0; k < count.z(); ++k) {
          const Eigen::Vector3d x = lo + spacing * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
          bool in_hull = true;
          for (const HullFacet& f : hull.facets) {
            if (f.normal.dot(x) > f.offset) {
              in_hull = false;
              break;
            }
          }
          if (in_hull && visit(x)) return worst;
        }
      }
    }
    return worst;
  }

  /** Directions of the candidate planes: the axes and up to three dominant face normals. */
  std::vector<Eigen::Vector3d> Directions(const Part& part) const {
    std::vector<Eigen::Vector3d> dirs = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                         Eigen::Vector3d::UnitZ()};
    const double cos_min = std::cos(10.0 * kPi / 180.0);
    std::vector<std::pair<double, Eigen::Vector3d>> clusters;
    for (const Polygon& p : part.polygons) {
      if (p.normal.isZero()) continue;
      bool near_axis = false;
      for (int a = 0; a < 3; ++a) near_axis = near_axis || std::abs(p.normal[a]) > cos_min;
      if (near_axis) continue;
      const double area = PolygonArea(p);
      bool merged = false;
      for (auto& c : clusters) {
        if (std::abs(c.second.dot(p.normal)) > cos_min) {
          c.first += area;
          merged = true;
          break;
        }
      }
      if (!merged) clusters.emplace_back(area, p.normal);
    }
    std::stable_sort(clusters.begin(), clusters.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    for (std::size_t i = 0; i < clusters.size() && i < 3; ++i) dirs.push_back(clusters[i].second);
    return dirs;
  }

  bool Split(const Part& part, Part* below_out, Part* above_out) const {
    const std::vector<Eigen::Vector3d> points = PolygonPoints(part.polygons);
    const double parent = std::max(HullVolume(PiecePoints(part)), 0.0);
    struct Candidate {
      Eigen::Vector3d n;
      double d;
      double volume;
      double area;
      double imbalance;
    };
    std::vector<Candidate> candidates;
    for (const Eigen::Vector3d& n : Directions(part)) {
      std::vector<double> proj;
      proj.reserve(points.size());
      for (const Eigen::Vector3d& p : points) proj.push_back(n.dot(p));
      std::sort(proj.begin(), proj.end());
      const double lo = proj.front();
      const double hi = proj.back();
      const double margin = 1e-6 * scale_ + 1e-3 * (hi - lo);
      std::vector<double> unique;
      for (double v : proj) {
        if (v <= lo + margin || v >= hi - margin) continue;
        if (unique.empty() || v - unique.back() > margin) unique.push_back(v);
      }
      std::vector<double> positions;
      const std::size_t keep = 16;
      if (unique.size() <= keep) {
        positions = unique;
      } else {
        for (std::size_t i = 0; i < keep; ++i) {
          positions.push_back(unique[(i * (unique.size() - 1)) / (keep - 1)]);
        }
      }
      if (hi - lo > 2.0 * margin) positions.push_back(0.5 * (lo + hi));
      for (double d : positions) {
        std::vector<Polygon> below;
        std::vector<Polygon> above;
        double area = 0.0;
        for (const Polygon& p : part.polygons) {
          Clip(p, n, d, eps_, &below, &above);
          bool in_plane = true;
          for (const Eigen::Vector3d& q : p.points) {
            in_plane = in_plane && std::abs(n.dot(q) - d) <= eps_;
          }
          if (in_plane) area += PolygonArea(p);
        }
        if (below.empty() || above.empty()) continue;
        std::vector<Eigen::Vector3d> pb = PolygonPoints(below);
        std::vector<Eigen::Vector3d> pa = PolygonPoints(above);
        const std::vector<Eigen::Vector3d> cb = ChildCellPoints(part, {n, d});
        const std::vector<Eigen::Vector3d> ca = ChildCellPoints(part, {-n, -d});
        pb.insert(pb.end(), cb.begin(), cb.end());
        pa.insert(pa.end(), ca.begin(), ca.end());
        const double vb = HullVolume(pb);
        const double va = HullVolume(pa);
        if (vb < 0.0 || va < 0.0) continue;
        candidates.push_back({n, d, vb + va, area, std::abs(vb - va)});
      }
    }
    if (candidates.empty()) return false;
    double best = candidates.front().volume;
    for (const Candidate& c : candidates) best = std::min(best, c.volume);
    const Candidate* chosen = nullptr;
    for (const Candidate& c : candidates) {
      if (c.volume > best + 0.01 * parent) continue;
      if (chosen == nullptr || c.area > chosen->area * (1.0 + 1e-9) + 1e-300 ||
          (c.area >= chosen->area * (1.0 - 1e-9) && c.imbalance < chosen->imbalance)) {
        chosen = &c;
      }
    }
    below_out->cell_points = ChildCellPoints(part, {chosen->n, chosen->d});
    above_out->cell_points = ChildCellPoints(part, {-chosen->n, -chosen->d});
    below_out->cell = part.cell;
    above_out->cell = part.cell;
    below_out->cell.push_back({chosen->n, chosen->d});
    above_out->cell.push_back({-chosen->n, -chosen->d});
    for (const Polygon& p : part.polygons) {
      Clip(p, chosen->n, chosen->d, eps_, &below_out->polygons, &above_out->polygons);
    }
    return true;
  }

  const TriangleMesh& mesh_;
  MeshIndex index_;
  ConvexDecompositionOptions options_;
  double scale_{1.0};
  double eps_{0.0};
  double orientation_{1.0};
};

}  // namespace

int CountOpenEdges(const TriangleMesh& mesh) {
  std::map<std::pair<int, int>, int> uses;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k];
      const int b = t[(k + 1) % 3];
      if (a == b) continue;
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  }
  int open = 0;
  for (const auto& [edge, count] : uses) open += count % 2;
  return open;
}

std::vector<TriangleMesh> ConnectedComponents(const TriangleMesh& mesh,
                                              std::vector<int>* first_triangle) {
  if (first_triangle != nullptr) first_triangle->clear();
  const int nv = static_cast<int>(mesh.vertices.cols());
  std::vector<int> parent(static_cast<std::size_t>(nv));
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int v) {
    while (parent[static_cast<std::size_t>(v)] != v) {
      parent[static_cast<std::size_t>(v)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(v)])];
      v = parent[static_cast<std::size_t>(v)];
    }
    return v;
  };
  std::vector<Eigen::Vector3i> kept;
  std::vector<int> kept_index;
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    kept.push_back(t);
    kept_index.push_back(static_cast<int>(i));
    for (int k = 1; k < 3; ++k) {
      const int a = find(t[0]);
      const int b = find(t[k]);
      if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    }
  }
  std::map<int, std::size_t> component_of_root;
  std::vector<TriangleMesh> components;
  std::vector<std::map<int, int>> remap;
  std::vector<std::vector<int>> order;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    const Eigen::Vector3i& t = kept[i];
    const int root = find(t[0]);
    auto [it, inserted] = component_of_root.emplace(root, components.size());
    if (inserted) {
      if (first_triangle != nullptr) first_triangle->push_back(kept_index[i]);
      components.emplace_back();
      remap.emplace_back();
      order.emplace_back();
    }
    const std::size_t c = it->second;
    Eigen::Vector3i u;
    for (int k = 0; k < 3; ++k) {
      auto [r, fresh] = remap[c].emplace(t[k], static_cast<int>(order[c].size()));
      if (fresh) order[c].push_back(t[k]);
      u[k] = r->second;
    }
    components[c].triangles.push_back(u);
  }
  for (std::size_t c = 0; c < components.size(); ++c) {
    components[c].vertices.resize(3, static_cast<Eigen::Index>(order[c].size()));
    for (std::size_t i = 0; i < order[c].size(); ++i) {
      components[c].vertices.col(static_cast<Eigen::Index>(i)) = mesh.vertices.col(order[c][i]);
    }
  }
  return components;
}

std::vector<std::vector<int>> GroupIntoSolids(const std::vector<TriangleMesh>& components) {
  const std::size_t n = components.size();
  std::vector<Eigen::AlignedBox3d> boxes(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < components[i].vertices.cols(); ++j) {
      boxes[i].extend(components[i].vertices.col(j));
    }
  }
  // inside[i][j]: component i lies inside component j.
  std::vector<std::vector<bool>> inside(n, std::vector<bool>(n, false));
  std::vector<int> depth(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Index nv = components[i].vertices.cols();
    if (nv == 0) continue;
    for (std::size_t j = 0; j < n; ++j) {
      if (i == j || !boxes[j].contains(boxes[i])) continue;
      // Up to 16 vertices spread over the component vote; those on j's surface abstain.
      int in = 0;
      int out = 0;
      const Eigen::Index step = std::max<Eigen::Index>(1, nv / 16);
      for (Eigen::Index v = 0; v < nv; v += step) {
        const double w = std::abs(WindingNumber(components[j], components[i].vertices.col(v)));
        if (w > 0.5 + 1e-6) ++in;
        if (w < 0.5 - 1e-6) ++out;
      }
      if (in > out) {
        inside[i][j] = true;
        ++depth[i];
      }
    }
  }
  std::vector<std::vector<int>> solids;
  std::vector<int> solid_of(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    if (depth[i] % 2 != 0) continue;
    solid_of[i] = static_cast<int>(solids.size());
    solids.push_back({static_cast<int>(i)});
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (depth[i] % 2 == 0) continue;
    // The innermost container: the one of depth depth[i] - 1.
    for (std::size_t j = 0; j < n; ++j) {
      if (inside[i][j] && depth[j] == depth[i] - 1 && solid_of[j] >= 0) {
        solids[static_cast<std::size_t>(solid_of[j])].push_back(static_cast<int>(i));
        break;
      }
    }
  }
  return solids;
}

TriangleMesh MergeMeshes(const std::vector<const TriangleMesh*>& meshes) {
  TriangleMesh out;
  Eigen::Index total = 0;
  for (const TriangleMesh* m : meshes) total += m->vertices.cols();
  out.vertices.resize(3, total);
  Eigen::Index at = 0;
  for (const TriangleMesh* m : meshes) {
    out.vertices.middleCols(at, m->vertices.cols()) = m->vertices;
    for (const Eigen::Vector3i& t : m->triangles) {
      out.triangles.push_back(t + Eigen::Vector3i::Constant(static_cast<int>(at)));
    }
    at += m->vertices.cols();
  }
  return out;
}

double SignedVolume(const TriangleMesh& mesh) {
  double six_v = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    six_v += mesh.vertices.col(t[0]).dot(mesh.vertices.col(t[1]).cross(mesh.vertices.col(t[2])));
  }
  return six_v / 6.0;
}

double WindingNumber(const TriangleMesh& mesh, const Eigen::Vector3d& x) {
  double total = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices.col(t[0]) - x;
    const Eigen::Vector3d b = mesh.vertices.col(t[1]) - x;
    const Eigen::Vector3d c = mesh.vertices.col(t[2]) - x;
    const double la = a.norm();
    const double lb = b.norm();
    const double lc = c.norm();
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    total += 2.0 * std::atan2(num, den);
  }
  return total / (4.0 * kPi);
}

Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = b - a;
  const Eigen::Vector3d ac = c - a;
  const Eigen::Vector3d ap = p - a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

double DistanceToSurface(const TriangleMesh& mesh, const Eigen::Vector3d& x) {
  double best = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d q = ClosestPointOnTriangle(mesh.vertices.col(t[0]),
                                                     mesh.vertices.col(t[1]),
                                                     mesh.vertices.col(t[2]), x);
    best = std::min(best, (q - x).squaredNorm());
  }
  return std::sqrt(best);
}

ConvexDecomposition DecomposeConvex(const TriangleMesh& closed_mesh,
                                    const ConvexDecompositionOptions& options) {
  if (!(options.tolerance > 0.0) || !std::isfinite(options.tolerance)) {
    throw std::invalid_argument("convex decomposition: tolerance is " +
                                std::to_string(options.tolerance) + "; expected a number > 0");
  }
  if (options.max_pieces < 1 || options.max_samples < 64) {
    throw std::invalid_argument(
        "convex decomposition: max_pieces must be >= 1 and max_samples >= 64");
  }
  if (closed_mesh.triangles.empty()) {
    throw std::invalid_argument("convex decomposition: the mesh has no triangle");
  }
  if (!closed_mesh.vertices.allFinite()) {
    throw std::invalid_argument("convex decomposition: a vertex is not finite");
  }
  for (const Eigen::Vector3i& t : closed_mesh.triangles) {
    if ((t.array() < 0).any() || (t.array() >= closed_mesh.vertices.cols()).any()) {
      throw std::invalid_argument("convex decomposition: a triangle's vertex index is out of range");
    }
  }
  const int dim = AffineDimension(closed_mesh.vertices);
  if (dim < 3) {
    throw std::invalid_argument("degenerate: the mesh spans only " + std::to_string(dim) +
                                " dimensions; expected a solid");
  }
  return Decomposer(closed_mesh, options).Run();
}

}  // namespace clutterfly::geometry
