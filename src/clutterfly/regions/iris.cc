#include "clutterfly/regions/iris.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "clutterfly/geometry/closest_point.h"
#include "clutterfly/geometry/lp.h"
#include "clutterfly/geometry/vpolytope.h"

namespace clutterfly::regions {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Points within this distance (metres) of an obstacle's face planes count as inside it.
constexpr double kInsideTolerance = 1e-12;
// Redundant-face tolerance (metres): a face that bounds the set by less than this is dropped.
constexpr double kRedundancyTolerance = 1e-9;
// Box culling of the obstacle queue costs six 3-variable LPs; it pays only when many obstacles
// wait (popping one that a sphere test sets aside costs a few nanoseconds per plane). It runs
// when at least kCullMinQueue obstacles wait, after kFirstCull planes and then each time the
// number of planes has doubled.
constexpr size_t kCullMinQueue = 256;
constexpr size_t kFirstCull = 8;

std::string Vec(const Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "(%.9g, %.9g, %.9g)", v.x(), v.y(), v.z());
  return buf;
}

void ValidateOptions(const IrisOptions& o) {
  if (!(o.relative_volume_tolerance >= 0.0) || !std::isfinite(o.relative_volume_tolerance)) {
    throw std::invalid_argument(
        "InflateRegion: option relative_volume_tolerance = " +
        std::to_string(o.relative_volume_tolerance) + ", expected a finite value >= 0");
  }
  if (o.max_iterations <= 0) {
    throw std::invalid_argument("InflateRegion: option max_iterations = " +
                                std::to_string(o.max_iterations) + ", expected >= 1");
  }
  if (!(o.initial_radius > 0.0) || !std::isfinite(o.initial_radius)) {
    throw std::invalid_argument("InflateRegion: option initial_radius = " +
                                std::to_string(o.initial_radius) +
                                ", expected a finite value > 0 (metres)");
  }
}

void CheckInputs(const ObstacleSet& obstacles, const Eigen::AlignedBox3d& bounds,
                 const Vector3d& seed) {
  if (!bounds.min().allFinite() || !bounds.max().allFinite() ||
      !(bounds.min().array() < bounds.max().array()).all()) {
    throw std::invalid_argument("InflateRegion: world bounds " + Vec(bounds.min()) + " - " +
                                Vec(bounds.max()) +
                                " are not a finite box of positive size");
  }
  if (!seed.allFinite()) {
    throw std::invalid_argument("InflateRegion: seed " + Vec(seed) + " is not finite");
  }
  if (!bounds.contains(seed)) {
    throw std::invalid_argument("InflateRegion: seed " + Vec(seed) +
                                " lies outside the world bounds " + Vec(bounds.min()) + " - " +
                                Vec(bounds.max()));
  }
  const int inside = obstacles.ObstacleContaining(seed);
  if (inside >= 0) {
    throw std::invalid_argument("InflateRegion: seed " + Vec(seed) +
                                " lies inside inflated obstacle '" + obstacles.name(inside) +
                                "'; expected a point of free space");
  }
}

struct Plane {
  Vector3d a;  // unit outward normal
  double b;
};

// min over the columns v of V of a.v (no temporary: this runs for every plane and obstacle).
double MinDot(const Vector3d& a, const Eigen::Ref<const Eigen::Matrix3Xd>& V) {
  double best = kInf;
  for (Eigen::Index k = 0; k < V.cols(); ++k) {
    best = std::min(best, a(0) * V(0, k) + a(1) * V(1, k) + a(2) * V(2, k));
  }
  return best;
}

// The obstacles whose bounding box meets the bounds, with their centres and radii packed for the
// vectorized lower bounds.
struct Relevant {
  std::vector<int> index;
  Eigen::Matrix3Xd centers;
  Eigen::ArrayXd radii;
  Eigen::Matrix3Xd box_min, box_max;  // bounding boxes, in the same order (sequential culls)
};

Relevant RelevantObstacles(const ObstacleSet& obstacles, const Eigen::AlignedBox3d& bounds) {
  Relevant r;
  r.index.reserve(obstacles.size());
  for (int j = 0; j < obstacles.size(); ++j) {
    if (obstacles.box(j).intersects(bounds)) r.index.push_back(j);
  }
  const int n = static_cast<int>(r.index.size());
  r.centers.resize(3, n);
  r.radii.resize(n);
  r.box_min.resize(3, n);
  r.box_max.resize(3, n);
  for (int k = 0; k < n; ++k) {
    r.centers.col(k) = obstacles.center(r.index[k]);
    r.radii(k) = obstacles.radius(r.index[k]);
    r.box_min.col(k) = obstacles.box(r.index[k]).min();
    r.box_max.col(k) = obstacles.box(r.index[k]).max();
  }
  return r;
}

// Work arrays of the hyperplane step, sized once per InflateRegion() call.
struct Scratch {
  struct Entry {
    double key;
    int k;       // index into Relevant::index
    bool exact;  // key is the exact normalized distance (else a lower bound)
  };
  std::vector<Entry> queue;  // a binary heap
  std::vector<int> checked;  // planes already tested against obstacle k
  std::vector<char> done;    // obstacle k generated a plane or was set aside
  std::vector<char> exact;   // distance[k] holds obstacle k's exact distance
  std::vector<double> order; // scratch for selecting the nearest lower bounds
  std::vector<Vector3d> closest;
  std::vector<double> distance;
  Eigen::Matrix3Xd transformed;  // obstacle centres in the normalized frame
  Eigen::Matrix3Xd vertices;     // one obstacle's vertices in the normalized frame
  Eigen::ArrayXd lower;
};

// Min-heap order on the key; ties broken by index so the order is a pure function of input.
bool Later(const Scratch::Entry& x, const Scratch::Entry& y) {
  return x.key > y.key || (x.key == y.key && x.k > y.k);
}

// About this many obstacles (the smallest lower bounds) enter the heap at first; the rest wait
// in the reserve until the heap's nearest key passes their smallest lower bound, or a box cull
// thins them out.
constexpr size_t kHeapStart = 64;

// Bounding box of {x : a_p.x <= b_p} intersected with the bounds (six LPs).
bool PlanesBox(const std::vector<Plane>& planes, const Eigen::AlignedBox3d& bounds,
               Eigen::AlignedBox3d* box) {
  const int m = static_cast<int>(planes.size());
  Eigen::MatrixXd A(m + 6, 3);
  Eigen::VectorXd b(m + 6);
  for (int p = 0; p < m; ++p) {
    A.row(p) = planes[p].a.transpose();
    b(p) = planes[p].b;
  }
  for (int k = 0; k < 3; ++k) {
    A.row(m + 2 * k) = Eigen::RowVector3d::Unit(k);
    b(m + 2 * k) = bounds.max()(k);
    A.row(m + 2 * k + 1) = -Eigen::RowVector3d::Unit(k);
    b(m + 2 * k + 1) = -bounds.min()(k);
  }
  for (int k = 0; k < 3; ++k) {
    for (int s = 0; s < 2; ++s) {
      const Vector3d c = (s == 0 ? 1.0 : -1.0) * Vector3d::Unit(k);
      const geometry::LpResult r = geometry::SolveSmallLp(c, A, b);
      if (r.status != geometry::LpStatus::kOptimal) return false;
      // Pad by more than the LP tolerance so the box surely holds the set.
      const double pad = 1e-8;
      if (s == 0) box->min()(k) = r.x(k) - pad;
      else box->max()(k) = r.x(k) + pad;
    }
  }
  return true;
}

// One hyperplane step around the ellipsoid {C u + d} (see InflateRegion()).
std::vector<Plane> SeparatingPlanes(const ObstacleSet& obstacles, const Relevant& relevant,
                                    const Eigen::AlignedBox3d& bounds, const Matrix3d& C,
                                    const Vector3d& d, Scratch* s, IrisStatistics* stats) {
  const Eigen::LLT<Matrix3d> llt(C);
  Matrix3d L = llt.solve(Matrix3d::Identity());
  L = 0.5 * (L + L.transpose()).eval();
  Eigen::SelfAdjointEigenSolver<Matrix3d> eig;
  eig.computeDirect(C, Eigen::EigenvaluesOnly);
  const double norm_L = 1.0 / eig.eigenvalues()(0);  // ||C^-1||_2

  // Lower bounds on the normalized distances: |C^-1 (c - d)| - |C^-1| r for the bounding sphere.
  const int n = static_cast<int>(relevant.index.size());
  s->transformed.noalias() = L * (relevant.centers.colwise() - d);
  s->lower = (s->transformed.colwise().norm().transpose().array() - norm_L * relevant.radii)
                 .max(0.0);
  s->checked.assign(n, 0);
  s->done.assign(n, 0);
  s->exact.assign(n, 0);
  s->closest.resize(n);
  s->distance.resize(n);
  s->queue.clear();
  // The reserve is implicit: every obstacle not done with lower(k) >= reserve_min that is not in
  // the heap yet. Selecting the threshold costs one nth_element over the lower bounds.
  double reserve_min = kInf;
  bool have_reserve = false;
  if (static_cast<size_t>(n) > kHeapStart) {
    s->order.assign(s->lower.data(), s->lower.data() + n);
    std::nth_element(s->order.begin(), s->order.begin() + kHeapStart, s->order.end());
    reserve_min = s->order[kHeapStart];
    for (int k = 0; k < n; ++k) {
      if (s->lower(k) < reserve_min) s->queue.push_back({s->lower(k), k, false});
    }
    have_reserve = true;
  } else {
    for (int k = 0; k < n; ++k) s->queue.push_back({s->lower(k), k, false});
  }
  std::make_heap(s->queue.begin(), s->queue.end(), Later);
  int remaining = n;  // obstacles not done

  std::vector<Plane> planes;
  size_t next_cull = kFirstCull;
  // True if obstacle k lies entirely beyond one of the planes it was not yet tested against.
  auto excluded = [&](int k) {
    const int j = relevant.index[k];
    const Vector3d& c = obstacles.center(j);
    const double r = obstacles.radius(j);
    for (size_t p = s->checked[k]; p < planes.size(); ++p) {
      const double ac = planes[p].a.dot(c);
      if (ac - r >= planes[p].b) return true;  // the bounding sphere is beyond
      if (ac + r < planes[p].b) continue;      // the whole sphere is on the near side
      if (MinDot(planes[p].a, obstacles.vertices(j)) >= planes[p].b) return true;
    }
    s->checked[k] = static_cast<int>(planes.size());
    return false;
  };
  // Box cull of the heap and the reserve when many obstacles remain (valid whenever planes
  // exist: the final region lies in the box of the planes found so far), in one sequential pass
  // over the obstacles; the heap is rebuilt from every obstacle not done, the reserve included.
  auto cull_and_merge = [&] {
    Eigen::AlignedBox3d box = bounds;
    const bool have_box = !planes.empty() && static_cast<size_t>(remaining) >= kCullMinQueue &&
                          PlanesBox(planes, bounds, &box);
    s->queue.clear();
    for (int k = 0; k < n; ++k) {
      if (s->done[k]) continue;
      if (have_box && ((relevant.box_min.col(k).array() > box.max().array()).any() ||
                       (relevant.box_max.col(k).array() < box.min().array()).any())) {
        s->done[k] = 1;
        --remaining;
        ++stats->box_culled;
        continue;
      }
      s->queue.push_back({s->exact[k] ? s->distance[k] : s->lower(k), k, s->exact[k] != 0});
    }
    have_reserve = false;
    reserve_min = kInf;
    std::make_heap(s->queue.begin(), s->queue.end(), Later);
  };

  for (;;) {
    if (s->queue.empty() || (have_reserve && s->queue.front().key > reserve_min)) {
      if (!have_reserve) break;
      cull_and_merge();
      continue;
    }
    std::pop_heap(s->queue.begin(), s->queue.end(), Later);
    const Scratch::Entry e = s->queue.back();
    s->queue.pop_back();
    const int k = e.k;
    if (s->done[k]) continue;
    if (excluded(k)) {
      s->done[k] = 1;
      --remaining;
      continue;
    }
    const int j = relevant.index[k];
    if (!e.exact) {
      // Exact closest point of the hull to the centre in the normalized frame.
      const auto V = obstacles.vertices(j);
      Eigen::Matrix3Xd& Vt = s->vertices;
      Vt.resize(3, V.cols());
      Eigen::Index best = 0;
      double best_norm = kInf;
      for (Eigen::Index c = 0; c < V.cols(); ++c) {
        Vt.col(c).noalias() = L * (V.col(c) - d);
        const double n2 = Vt.col(c).squaredNorm();
        if (n2 < best_norm) {
          best_norm = n2;
          best = c;
        }
      }
      const Vector3d v = Vt.col(best);
      ++stats->closest_points;
      // The nearest vertex is the nearest point iff the hull lies beyond its supporting plane.
      if (MinDot(v, Vt) >= best_norm) {
        ++stats->vertex_shortcuts;
        s->closest[k] = v;
        s->distance[k] = v.norm();
      } else {
        const geometry::MinimumNormPointResult mn = geometry::MinimumNormPoint(Vt);
        s->closest[k] = mn.point;
        s->distance[k] = mn.distance;
      }
      if (!(s->distance[k] > 0.0)) {
        throw std::invalid_argument("InflateRegion: the ellipsoid centre " + Vec(d) +
                                    " touches inflated obstacle '" + obstacles.name(j) + "'");
      }
      s->exact[k] = 1;
      s->queue.push_back({s->distance[k], k, true});
      std::push_heap(s->queue.begin(), s->queue.end(), Later);
      continue;
    }
    // The nearest remaining obstacle: the plane tangent to the scaled ellipsoid at its closest
    // point, n.x~ <= |x~*| in the normalized frame, has the world normal C^-1 n.
    Plane plane;
    plane.a = (L * (s->closest[k] / s->distance[k])).normalized();
    // Offset at the obstacle's exact support value: every vertex satisfies a.v >= b as
    // computed, so the obstacle is excluded without relying on the closest point's round-off.
    plane.b = MinDot(plane.a, obstacles.vertices(j));
    planes.push_back(plane);
    s->done[k] = 1;
    --remaining;
    ++stats->planes;

    if (planes.size() >= next_cull && static_cast<size_t>(remaining) >= kCullMinQueue) {
      next_cull = 2 * planes.size();
      cull_and_merge();
    }
  }
  return planes;
}

// {x : A x <= b}: the six bounds faces, then the planes.
void Assemble(const Eigen::AlignedBox3d& bounds, const std::vector<Plane>& planes,
              Eigen::MatrixX3d* A, Eigen::VectorXd* b) {
  const int m = 6 + static_cast<int>(planes.size());
  A->resize(m, 3);
  b->resize(m);
  A->topRows(6) << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  (*b).head(6) << bounds.max().x(), -bounds.min().x(), bounds.max().y(), -bounds.min().y(),
      bounds.max().z(), -bounds.min().z();
  for (size_t p = 0; p < planes.size(); ++p) {
    A->row(6 + p) = planes[p].a.transpose();
    (*b)(6 + p) = planes[p].b;
  }
}

// Removes redundant faces of {A x <= b}, which contains the ellipsoid {C u + d}. Face i is
// certainly needed if its point nearest d in the ellipsoid's metric, x_i = d + C C a_i (b_i -
// a_i.d) / |C a_i|^2 (on face i), satisfies every other kept face strictly: the set would grow
// past face i without it. Otherwise one LP decides: max a_i.x over the other kept faces.
geometry::HPolytope ReduceFaces(const Eigen::MatrixX3d& A, const Eigen::VectorXd& b,
                                const Matrix3d& C, const Vector3d& d) {
  const int m = static_cast<int>(b.size());
  std::vector<char> keep(m, 1);
  for (int i = 0; i < m; ++i) {
    const Vector3d a = A.row(i).transpose();
    const Vector3d Ca = C * a;
    const Vector3d x = d + C * Ca * ((b(i) - a.dot(d)) / Ca.squaredNorm());
    bool certified = true;
    for (int j = 0; j < m && certified; ++j) {
      if (j != i && keep[j] && A.row(j).dot(x) > b(j) - kRedundancyTolerance) certified = false;
    }
    if (certified) continue;
    Eigen::MatrixXd As(m - 1, 3);
    Eigen::VectorXd bs(m - 1);
    int rows = 0;
    for (int j = 0; j < m; ++j) {
      if (j == i || !keep[j]) continue;
      As.row(rows) = A.row(j);
      bs(rows++) = b(j);
    }
    const geometry::LpResult r =
        geometry::SolveSmallLp(-a, As.topRows(rows), bs.head(rows));
    if (r.status == geometry::LpStatus::kOptimal && -r.objective <= b(i) + kRedundancyTolerance) {
      keep[i] = 0;
    }
  }
  int kept = 0;
  for (int i = 0; i < m; ++i) kept += keep[i];
  Eigen::MatrixX3d Ak(kept, 3);
  Eigen::VectorXd bk(kept);
  for (int i = 0, r = 0; i < m; ++i) {
    if (!keep[i]) continue;
    Ak.row(r) = A.row(i);
    bk(r++) = b(i);
  }
  return geometry::HPolytope(std::move(Ak), std::move(bk));
}

}  // namespace

const char* ToString(IrisStatus status) {
  switch (status) {
    case IrisStatus::kConverged:
      return "converged";
    case IrisStatus::kIterationLimit:
      return "iteration limit";
    case IrisStatus::kSeedConstraint:
      return "seed constraint";
    case IrisStatus::kEllipsoidFailure:
      return "ellipsoid failure";
  }
  return "unknown";
}

ObstacleSet::ObstacleSet(const std::vector<environment::Obstacle>& obstacles) {
  int total = 0;
  for (const auto& o : obstacles) total += o.hull.num_vertices();
  vertices_.resize(3, total);
  names_.reserve(obstacles.size());
  boxes_.reserve(obstacles.size());
  centers_.reserve(obstacles.size());
  radii_.reserve(obstacles.size());
  halfspaces_.reserve(obstacles.size());
  offsets_.reserve(obstacles.size() + 1);
  for (const auto& o : obstacles) {
    const Eigen::Matrix3Xd& V = o.hull.vertices();
    if (V.cols() == 0 || !V.allFinite()) {
      throw std::invalid_argument("ObstacleSet: obstacle '" + o.name +
                                  "' has no vertices or a vertex that is not finite");
    }
    const int start = offsets_.back();
    vertices_.middleCols(start, V.cols()) = V;
    offsets_.push_back(start + static_cast<int>(V.cols()));
    names_.push_back(o.name);
    const Eigen::AlignedBox3d box(V.rowwise().minCoeff(), V.rowwise().maxCoeff());
    boxes_.push_back(box);
    centers_.push_back(box.center());
    radii_.push_back((V.colwise() - box.center()).colwise().norm().maxCoeff());
    halfspaces_.push_back(o.halfspaces.num_faces() > 0 ? o.halfspaces : o.hull.ToHPolytope());
  }
}

int ObstacleSet::ObstacleContaining(const Eigen::Vector3d& x) const {
  const Vector3d pad = Vector3d::Constant(kInsideTolerance + 1e-12 * x.cwiseAbs().maxCoeff());
  for (int i = 0; i < size(); ++i) {
    if (!Eigen::AlignedBox3d(boxes_[i].min() - pad, boxes_[i].max() + pad).contains(x)) continue;
    if (halfspaces_[i].MaxViolation(x) <= kInsideTolerance) return i;
  }
  return -1;
}

IrisResult InflateRegion(const ObstacleSet& obstacles, const Eigen::AlignedBox3d& bounds,
                         const Vector3d& seed, const IrisOptions& options) {
  ValidateOptions(options);
  CheckInputs(obstacles, bounds, seed);
  IrisResult result;
  const Relevant relevant = RelevantObstacles(obstacles, bounds);
  result.statistics.relevant_obstacles = static_cast<int>(relevant.index.size());
  Scratch scratch;

  Matrix3d C = options.initial_radius * Matrix3d::Identity();
  Vector3d d = seed;
  double previous_volume = 4.0 / 3.0 * std::numbers::pi * std::pow(options.initial_radius, 3);
  Eigen::MatrixX3d A, A_kept;
  Eigen::VectorXd b, b_kept;
  bool have_region = false;
  result.status = IrisStatus::kIterationLimit;
  for (int iteration = 1; iteration <= options.max_iterations; ++iteration) {
    const std::vector<Plane> planes =
        SeparatingPlanes(obstacles, relevant, bounds, C, d, &scratch, &result.statistics);
    Assemble(bounds, planes, &A, &b);
    if (options.require_seed_inside && have_region &&
        ((A * seed - b).array() > 0.0).any()) {
      result.status = IrisStatus::kSeedConstraint;
      break;
    }
    const MvieResult ellipse = SolveMvie(A, b, C, d, options.mvie);
    result.statistics.mvie_iterations += ellipse.iterations;
    if (ellipse.status == MvieStatus::kEmpty || ellipse.status == MvieStatus::kUnbounded) {
      if (!have_region) {
        throw std::logic_error("InflateRegion: the ellipsoid step found the first region around " +
                               Vec(seed) + " " + ToString(ellipse.status) +
                               " (broken invariant: it holds a ball around the seed)");
      }
      result.status = IrisStatus::kEllipsoidFailure;
      break;
    }
    A_kept = A;
    b_kept = b;
    C = ellipse.C;
    d = ellipse.d;
    have_region = true;
    result.iterations = iteration;
    result.volumes.push_back(ellipse.volume);
    if (iteration > 1 &&
        ellipse.volume - previous_volume <= options.relative_volume_tolerance * previous_volume) {
      result.status = IrisStatus::kConverged;
      break;
    }
    previous_volume = ellipse.volume;
  }
  result.polytope = options.reduce_faces ? ReduceFaces(A_kept, b_kept, C, d)
                                         : geometry::HPolytope(A_kept, b_kept);
  result.ellipsoid = geometry::Ellipsoid(C, d);
  return result;
}

IrisResult InflateRegion(const std::vector<environment::Obstacle>& obstacles,
                         const Eigen::AlignedBox3d& bounds, const Vector3d& seed,
                         const IrisOptions& options) {
  return InflateRegion(ObstacleSet(obstacles), bounds, seed, options);
}

geometry::HPolytope SinglePassRegion(const std::vector<environment::Obstacle>& obstacles,
                                     const Eigen::AlignedBox3d& bounds, const Vector3d& seed,
                                     double initial_radius) {
  IrisOptions options;
  options.initial_radius = initial_radius;
  ValidateOptions(options);
  const ObstacleSet set(obstacles);
  CheckInputs(set, bounds, seed);
  const Relevant relevant = RelevantObstacles(set, bounds);
  Scratch scratch;
  IrisStatistics stats;
  const std::vector<Plane> planes =
      SeparatingPlanes(set, relevant, bounds, initial_radius * Matrix3d::Identity(), seed,
                       &scratch, &stats);
  Eigen::MatrixX3d A;
  Eigen::VectorXd b;
  Assemble(bounds, planes, &A, &b);
  // Any interior point and metric serve the redundancy test's first check: the seed ball.
  return ReduceFaces(A, b, initial_radius * Matrix3d::Identity(), seed);
}

}  // namespace clutterfly::regions
