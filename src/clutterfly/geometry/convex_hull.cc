#include "clutterfly/geometry/convex_hull.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace clutterfly::geometry {
namespace {

// qhull writes diagnostics to the FILE* it is given; ours all go to one sink that is never read.
FILE* NullSink() {
  static FILE* const sink = [] {
    FILE* f = std::fopen("/dev/null", "w");
    if (f == nullptr) f = std::tmpfile();
    return f;
  }();
  return sink;
}

// Owns one qhull run and frees it whatever happens.
class QhullRun {
 public:
  QhullRun() : qh_(std::make_unique<qhT>()) { qh_zero(qh_.get(), NullSink()); }
  ~QhullRun() {
    qh_freeqhull(qh_.get(), !qh_ALL);
    int curlong = 0;
    int totlong = 0;
    qh_memfreeshort(qh_.get(), &curlong, &totlong);
  }
  QhullRun(const QhullRun&) = delete;
  QhullRun& operator=(const QhullRun&) = delete;
  qhT* get() { return qh_.get(); }

 private:
  std::unique_ptr<qhT> qh_;
};

// Orders a facet's vertices counter-clockwise about its outward normal and returns its area.
double OrderFacet(const Eigen::Ref<const Eigen::Matrix3Xd>& points, HullFacet* facet) {
  const Eigen::Vector3d& n = facet->normal;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int id : facet->vertices) centre += points.col(id);
  centre /= static_cast<double>(facet->vertices.size());
  const Eigen::Vector3d u = n.unitOrthogonal();
  const Eigen::Vector3d v = n.cross(u);
  std::vector<std::pair<double, int>> by_angle;
  by_angle.reserve(facet->vertices.size());
  for (int id : facet->vertices) {
    const Eigen::Vector3d r = points.col(id) - centre;
    by_angle.emplace_back(std::atan2(r.dot(v), r.dot(u)), id);
  }
  std::sort(by_angle.begin(), by_angle.end());
  for (std::size_t i = 0; i < by_angle.size(); ++i) facet->vertices[i] = by_angle[i].second;
  double area = 0.0;
  const Eigen::Vector3d p0 = points.col(facet->vertices[0]);
  for (std::size_t i = 1; i + 1 < facet->vertices.size(); ++i) {
    area += 0.5 * (points.col(facet->vertices[i]) - p0)
                      .cross(points.col(facet->vertices[i + 1]) - p0)
                      .dot(n);
  }
  return area;
}

}  // namespace

int AffineDimension(const Eigen::Ref<const Eigen::Matrix3Xd>& points, double relative_tolerance) {
  const Eigen::Index n = points.cols();
  if (n == 0) return -1;
  const Eigen::Vector3d lo = points.rowwise().minCoeff();
  const Eigen::Vector3d hi = points.rowwise().maxCoeff();
  const double diameter = (hi - lo).norm();
  const double tol = relative_tolerance * diameter;
  if (!(diameter > 0.0)) return 0;
  // Greedy simplex: the two extreme points along the widest axis, then the point farthest from
  // their line, then the point farthest from that plane.
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  Eigen::Index i0 = 0;
  Eigen::Index i1 = 0;
  points.row(axis).minCoeff(&i0);
  points.row(axis).maxCoeff(&i1);
  const Eigen::Vector3d p0 = points.col(i0);
  const Eigen::Vector3d e1 = (points.col(i1) - p0).normalized();
  double best = -1.0;
  Eigen::Index i2 = 0;
  for (Eigen::Index j = 0; j < n; ++j) {
    const Eigen::Vector3d r = points.col(j) - p0;
    const double d = (r - r.dot(e1) * e1).norm();
    if (d > best) {
      best = d;
      i2 = j;
    }
  }
  if (best <= tol) return 1;
  const Eigen::Vector3d normal = e1.cross(points.col(i2) - p0).normalized();
  best = -1.0;
  for (Eigen::Index j = 0; j < n; ++j) {
    best = std::max(best, std::abs((points.col(j) - p0).dot(normal)));
  }
  return best <= tol ? 2 : 3;
}

namespace {

// One qhull run on `points` (checked as ComputeConvexHull() documents): the facet planes, and with
// `with_vertices` the hull's vertex ids and each facet's (unordered) vertex ids.
void RunQhull(const Eigen::Ref<const Eigen::Matrix3Xd>& points, bool with_vertices,
              std::vector<int>* vertices, std::vector<HullFacet>* facets) {
  if (!points.allFinite()) {
    throw std::invalid_argument("convex hull: point coordinates must be finite");
  }
  const int dimension = AffineDimension(points);
  if (dimension < 3) {
    throw std::invalid_argument(
        "degenerate hull: the points span only " + std::to_string(std::max(dimension, 0)) +
        " dimensions (" + std::to_string(points.cols()) +
        " points); expected at least 4 points not all in one plane");
  }
  const Eigen::Index n = points.cols();
  // qhull takes a mutable, contiguous x y z array.
  std::vector<coordT> coords(static_cast<std::size_t>(3 * n));
  for (Eigen::Index j = 0; j < n; ++j) {
    for (int k = 0; k < 3; ++k) coords[static_cast<std::size_t>(3 * j + k)] = points(k, j);
  }
  QhullRun run;
  qhT* qh = run.get();
  char command[] = "qhull Pp";
  const int code = qh_new_qhull(qh, 3, static_cast<int>(n), coords.data(), False, command,
                                NullSink(), NullSink());
  if (code != 0) {
    throw std::invalid_argument("qhull failed: error code " + std::to_string(code) + " on " +
                                std::to_string(n) +
                                " points (nearly degenerate input?); expected a solid hull");
  }
  facetT* facet = nullptr;
  vertexT* vertex = nullptr;
  vertexT** vertexp = nullptr;
  if (with_vertices) {
    vertices->reserve(static_cast<std::size_t>(qh->num_vertices));
    FORALLvertices { vertices->push_back(qh_pointid(qh, vertex->point)); }
    std::sort(vertices->begin(), vertices->end());
  }
  facets->reserve(static_cast<std::size_t>(qh->num_facets));
  FORALLfacets {
    HullFacet f;
    f.normal = Eigen::Vector3d(facet->normal[0], facet->normal[1], facet->normal[2]);
    const double norm = f.normal.norm();
    f.normal /= norm;
    f.offset = -facet->offset / norm;
    if (with_vertices) {
      FOREACHvertex_(facet->vertices) { f.vertices.push_back(qh_pointid(qh, vertex->point)); }
    }
    facets->push_back(std::move(f));
  }
}

}  // namespace

ConvexHullResult ComputeConvexHull(const Eigen::Ref<const Eigen::Matrix3Xd>& points) {
  ConvexHullResult result;
  RunQhull(points, true, &result.vertices, &result.facets);
  // Volume by cones from an interior point (the vertex centroid) over the facets.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int id : result.vertices) centre += points.col(id);
  centre /= static_cast<double>(result.vertices.size());
  for (HullFacet& f : result.facets) {
    const double area = OrderFacet(points, &f);
    result.area += area;
    result.volume += area * (f.offset - f.normal.dot(centre)) / 3.0;
  }
  return result;
}

ConvexHullResult ComputeHullVerticesAndPlanes(const Eigen::Ref<const Eigen::Matrix3Xd>& points) {
  ConvexHullResult result;
  std::vector<HullFacet> facets;
  RunQhull(points, true, &result.vertices, &facets);
  for (HullFacet& f : facets) f.vertices.clear();
  result.facets = std::move(facets);
  return result;
}

std::vector<HullFacet> ComputeHullPlanes(const Eigen::Ref<const Eigen::Matrix3Xd>& points) {
  std::vector<HullFacet> facets;
  RunQhull(points, false, nullptr, &facets);
  return facets;
}

}  // namespace clutterfly::geometry
