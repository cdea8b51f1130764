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

#include "clutterfly/geometry/aabb_tree.h"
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

// Bounding box of {x : a_p.x <= b_p} intersected with the bounds (six LPs); false if an LP
// fails (then *box is unchanged).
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
  Eigen::AlignedBox3d out;
  for (int k = 0; k < 3; ++k) {
    for (int s = 0; s < 2; ++s) {
      const Vector3d c = (s == 0 ? 1.0 : -1.0) * Vector3d::Unit(k);
      const geometry::LpResult r = geometry::SolveSmallLp(c, A, b);
      if (r.status != geometry::LpStatus::kOptimal) return false;
      // Pad by more than the LP tolerance so the box surely holds the set.
      const double pad = 1e-8;
      if (s == 0) out.min()(k) = r.x(k) - pad;
      else out.max()(k) = r.x(k) + pad;
    }
  }
  *box = out;
  return true;
}

// Lower bounds are scaled by this factor so that round-off in them (the eigen-decomposition of
// thin ellipsoids above all) can never put one above the exact distance it bounds: the order in
// which obstacles are used is then the exact one, whichever bounds a traversal uses.
constexpr double kBoundDeflation = 1.0 - 1e-6;

// Heap entry of the hyperplane step. Order: key, then lower bounds (and tree nodes) before
// exact distances, then id. So among obstacles at equal exact distance the lowest index is used
// first, whatever lower bounds led to it (a pure function of the obstacles, the same for the
// linear scan and the tree).
struct Entry {
  double key;
  int id;     // linear scan: index into Relevant::index; tree: node index or slot
  int kind;   // 0 tree node, 1 obstacle lower bound, 2 obstacle exact distance
  int tie;    // obstacle index (node index for nodes): breaks ties of the key
};
bool Later(const Entry& x, const Entry& y) {
  if (x.key != y.key) return x.key > y.key;
  const bool xe = x.kind == 2, ye = y.kind == 2;
  if (xe != ye) return xe;
  if (x.kind != y.kind) return x.kind > y.kind;
  return x.tie > y.tie;
}

// What both traversals share: the ellipsoid's frame, the planes, the cull box, the exact
// closest points. The semantics (docs/regions.md, "One region"): obstacles in exact nearest-first
// order (ties by index); each is set aside if ALL its vertices lie beyond one plane found so far,
// or if its bounding box misses the cull box; otherwise it gives a plane. The cull box is the
// bounds, and, when box culling is on (at least kCullMinQueue obstacles meet the bounds), the
// bounding box of the planes and the bounds recomputed when the number of planes reaches
// kFirstCull, 2 kFirstCull, 4 kFirstCull, ... (intersected with the previous one, so it only
// shrinks: an obstacle set aside early by an older box would be set aside at its turn too).
class PlaneStep {
 public:
  PlaneStep(const ObstacleSet& obstacles, const Eigen::AlignedBox3d& bounds, const Matrix3d& C,
            const Vector3d& d, bool box_culling, IrisStatistics* stats)
      : obstacles_(obstacles), bounds_(bounds), d_(d), box_culling_(box_culling), cull_(bounds),
        stats_(stats) {
    const Eigen::LLT<Matrix3d> llt(C);
    L_ = llt.solve(Matrix3d::Identity());
    L_ = 0.5 * (L_ + L_.transpose()).eval();
    Eigen::SelfAdjointEigenSolver<Matrix3d> eig;
    eig.computeDirect(C, Eigen::ComputeEigenvectors);
    norm_L_ = 1.0 / eig.eigenvalues()(0);  // ||C^-1||_2
    // Rows: the eigenvectors of C divided by their eigenvalues, so |L x|^2 = sum_i (U_i.x)^2.
    for (int i = 0; i < 3; ++i) {
      U_.row(i) = eig.eigenvectors().col(i).transpose() / eig.eigenvalues()(i);
    }
    absU_ = U_.cwiseAbs();
  }

  const Matrix3d& L() const { return L_; }
  double norm_L() const { return norm_L_; }
  const std::vector<Plane>& planes() const { return planes_; }
  std::vector<Plane> TakePlanes() { return std::move(planes_); }
  const Eigen::AlignedBox3d& cull_box() const { return cull_; }
  IrisStatistics* stats() { return stats_; }

  // Lower bound on the normalized distance of any point of `box` (sum over the ellipsoid's
  // axes of the squared distance of the box's projection), deflated.
  double BoxBound(const Eigen::AlignedBox3d& box) const {
    const Vector3d m = box.center() - d_;
    const Vector3d h = 0.5 * (box.max() - box.min());
    const Vector3d gap = ((U_ * m).cwiseAbs() - absU_ * h).cwiseMax(0.0);
    return kBoundDeflation * gap.norm();
  }
  // The bounding-sphere bound of the linear scan (as computed there), deflated.
  static double SphereBound(double transformed_norm, double norm_L, double radius) {
    return kBoundDeflation * std::max(0.0, transformed_norm - norm_L * radius);
  }

  bool Culled(const Eigen::AlignedBox3d& box) const {
    return !geometry::AabbTree::Meets(box, cull_);
  }

  // True if obstacle j lies entirely beyond one of the planes from *checked on; advances
  // *checked.
  bool Excluded(int j, int* checked) const {
    const Vector3d& c = obstacles_.center(j);
    const double r = obstacles_.radius(j);
    for (size_t p = *checked; p < planes_.size(); ++p) {
      const double ac = planes_[p].a.dot(c);
      if (ac - r >= planes_[p].b) return true;  // the bounding sphere is beyond
      if (ac + r < planes_[p].b) continue;      // the whole sphere is on the near side
      if (MinDot(planes_[p].a, obstacles_.vertices(j)) >= planes_[p].b) return true;
    }
    *checked = static_cast<int>(planes_.size());
    return false;
  }

  // True if every point of `box` lies beyond one plane with a margin far above the round-off
  // of Excluded()'s tests, so every obstacle inside would be excluded at its turn.
  bool BoxBeyondAPlane(const Eigen::AlignedBox3d& box) const {
    const Vector3d c = box.center();
    const Vector3d h = 0.5 * (box.max() - box.min());
    const double scale = c.cwiseAbs().sum() + h.sum();
    for (const Plane& p : planes_) {
      const double low = p.a.dot(c) - p.a.cwiseAbs().dot(h);
      if (low >= p.b + 1e-9 + 1e-12 * (scale + std::abs(p.b))) return true;
    }
    return false;
  }

  // Exact closest point of obstacle j's hull to the centre in the normalized frame.
  void Closest(int j, Vector3d* closest, double* distance) {
    const auto V = obstacles_.vertices(j);
    Vt_.resize(3, V.cols());
    Eigen::Index best = 0;
    double best_norm = kInf;
    for (Eigen::Index c = 0; c < V.cols(); ++c) {
      Vt_.col(c).noalias() = L_ * (V.col(c) - d_);
      const double n2 = Vt_.col(c).squaredNorm();
      if (n2 < best_norm) {
        best_norm = n2;
        best = c;
      }
    }
    const Vector3d v = Vt_.col(best);
    ++stats_->closest_points;
    // The nearest vertex is the nearest point iff the hull lies beyond its supporting plane.
    if (MinDot(v, Vt_) >= best_norm) {
      ++stats_->vertex_shortcuts;
      *closest = v;
      *distance = v.norm();
    } else {
      const geometry::MinimumNormPointResult mn = geometry::MinimumNormPoint(Vt_);
      *closest = mn.point;
      *distance = mn.distance;
    }
    if (!(*distance > 0.0)) {
      throw std::invalid_argument("InflateRegion: the ellipsoid centre " + Vec(d_) +
                                  " touches inflated obstacle '" + obstacles_.name(j) + "'");
    }
  }

  // The nearest remaining obstacle j: the plane tangent to the scaled ellipsoid at its closest
  // point, n.x~ <= |x~*| in the normalized frame, has the world normal C^-1 n. Returns true if
  // the cull box changed.
  bool AddPlane(int j, const Vector3d& closest, double distance) {
    Plane plane;
    plane.a = (L_ * (closest / distance)).normalized();
    // Offset at the obstacle's exact support value: every vertex satisfies a.v >= b as
    // computed, so the obstacle is excluded without relying on the closest point's round-off.
    plane.b = MinDot(plane.a, obstacles_.vertices(j));
    planes_.push_back(plane);
    ++stats_->planes;
    if (!box_culling_ || planes_.size() != next_box_) return false;
    next_box_ *= 2;
    Eigen::AlignedBox3d box;
    if (!PlanesBox(planes_, bounds_, &box)) return false;
    cull_ = cull_.intersection(box);
    return true;
  }

 private:
  const ObstacleSet& obstacles_;
  const Eigen::AlignedBox3d& bounds_;
  Vector3d d_;
  Matrix3d L_;
  double norm_L_{0.0};
  Eigen::Matrix3d U_, absU_;
  bool box_culling_;
  Eigen::AlignedBox3d cull_;
  size_t next_box_{kFirstCull};
  std::vector<Plane> planes_;
  Eigen::Matrix3Xd Vt_;
  IrisStatistics* stats_;
};

// Work arrays of the linear scan, sized once per InflateRegion() call.
struct Scratch {
  std::vector<Entry> queue;  // a binary heap
  std::vector<int> checked;  // planes already tested against obstacle k
  std::vector<char> done;    // obstacle k generated a plane or was set aside
  std::vector<char> exact;   // distance[k] holds obstacle k's exact distance
  std::vector<double> order; // scratch for selecting the nearest lower bounds
  std::vector<Vector3d> closest;
  std::vector<double> distance;
  Eigen::Matrix3Xd transformed;  // obstacle centres in the normalized frame
  Eigen::ArrayXd lower;
  // The tree traversal's per-obstacle state, one slot per obstacle reached this iteration.
  struct Slot {
    int obstacle;
    int checked;
    Vector3d closest;
    double distance;
  };
  std::vector<Slot> slots;
};

// About this many obstacles (the smallest lower bounds) enter the heap at first; the rest wait
// in the reserve until the heap's nearest key reaches their smallest lower bound, or a box cull
// thins them out.
constexpr size_t kHeapStart = 64;

// One hyperplane step around the ellipsoid {C u + d} by a linear scan: a lower bound for every
// obstacle that meets the bounds, then the heap (see PlaneStep for the semantics).
std::vector<Plane> LinearPlanes(const ObstacleSet& obstacles, const Relevant& relevant,
                                const Eigen::AlignedBox3d& bounds, const Matrix3d& C,
                                const Vector3d& d, Scratch* s, IrisStatistics* stats) {
  const int n = static_cast<int>(relevant.index.size());
  PlaneStep step(obstacles, bounds, C, d, static_cast<size_t>(n) >= kCullMinQueue, stats);
  const Matrix3d& L = step.L();
  // Lower bounds on the normalized distances: |C^-1 (c - d)| - |C^-1| r for the bounding sphere.
  s->transformed.noalias() = L * (relevant.centers.colwise() - d);
  s->lower = (s->transformed.colwise().norm().transpose().array() - step.norm_L() * relevant.radii)
                 .max(0.0) *
             kBoundDeflation;
  stats->obstacles_bounded += n;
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
      if (s->lower(k) < reserve_min) s->queue.push_back({s->lower(k), k, 1, relevant.index[k]});
    }
    have_reserve = true;
  } else {
    for (int k = 0; k < n; ++k) s->queue.push_back({s->lower(k), k, 1, relevant.index[k]});
  }
  std::make_heap(s->queue.begin(), s->queue.end(), Later);
  int remaining = n;  // obstacles not done

  auto culled = [&](int k) {
    return (relevant.box_min.col(k).array() > step.cull_box().max().array()).any() ||
           (relevant.box_max.col(k).array() < step.cull_box().min().array()).any();
  };
  // Box cull of the heap and the reserve when many obstacles remain, in one sequential pass
  // over the obstacles; the heap is rebuilt from every obstacle not done, the reserve included.
  auto cull_and_merge = [&] {
    s->queue.clear();
    for (int k = 0; k < n; ++k) {
      if (s->done[k]) continue;
      if (culled(k)) {
        s->done[k] = 1;
        --remaining;
        ++stats->box_culled;
        continue;
      }
      s->queue.push_back({s->exact[k] ? s->distance[k] : s->lower(k), k, s->exact[k] ? 2 : 1,
                          relevant.index[k]});
    }
    have_reserve = false;
    reserve_min = kInf;
    std::make_heap(s->queue.begin(), s->queue.end(), Later);
  };

  for (;;) {
    if (s->queue.empty() || (have_reserve && s->queue.front().key >= reserve_min)) {
      if (!have_reserve) break;
      cull_and_merge();
      continue;
    }
    std::pop_heap(s->queue.begin(), s->queue.end(), Later);
    const Entry e = s->queue.back();
    s->queue.pop_back();
    const int k = e.id;
    if (s->done[k]) continue;
    const int j = relevant.index[k];
    if (culled(k)) {
      s->done[k] = 1;
      --remaining;
      ++stats->box_culled;
      continue;
    }
    if (step.Excluded(j, &s->checked[k])) {
      s->done[k] = 1;
      --remaining;
      continue;
    }
    if (e.kind == 1) {
      step.Closest(j, &s->closest[k], &s->distance[k]);
      s->exact[k] = 1;
      s->queue.push_back({s->distance[k], k, 2, j});
      std::push_heap(s->queue.begin(), s->queue.end(), Later);
      continue;
    }
    const bool new_box = step.AddPlane(j, s->closest[k], s->distance[k]);
    s->done[k] = 1;
    --remaining;
    if (new_box && static_cast<size_t>(remaining) >= kCullMinQueue) cull_and_merge();
  }
  return step.TakePlanes();
}

// The same step by a best-first traversal of the obstacle tree: a node enters the heap with a
// lower bound on the normalized distance of its box, and is dropped when its box misses the cull
// box or lies beyond one plane; a leaf's obstacles enter with the larger of their sphere and box
// bounds. Only the nodes and obstacles near the region are reached.
std::vector<Plane> TreePlanes(const ObstacleSet& obstacles, const Eigen::AlignedBox3d& bounds,
                              bool box_culling, const Matrix3d& C, const Vector3d& d, Scratch* s,
                              IrisStatistics* stats) {
  const geometry::AabbTree& tree = obstacles.tree();
  PlaneStep step(obstacles, bounds, C, d, box_culling, stats);
  if (tree.empty()) return {};
  const Matrix3d& L = step.L();
  s->slots.clear();
  s->queue.clear();
  s->queue.push_back({step.BoxBound(tree.node(0).box), 0, 0, 0});
  while (!s->queue.empty()) {
    std::pop_heap(s->queue.begin(), s->queue.end(), Later);
    const Entry e = s->queue.back();
    s->queue.pop_back();
    if (e.kind == 0) {
      const geometry::AabbTree::Node& node = tree.node(e.id);
      ++stats->nodes_visited;
      if (step.Culled(node.box)) {
        stats->box_culled += node.count();
        continue;
      }
      if (step.BoxBeyondAPlane(node.box)) continue;
      if (!node.leaf()) {
        for (int child : {node.left, node.right}) {
          const Eigen::AlignedBox3d& cb = tree.node(child).box;
          if (step.Culled(cb)) {
            stats->box_culled += tree.node(child).count();
            continue;
          }
          s->queue.push_back({step.BoxBound(cb), child, 0, child});
          std::push_heap(s->queue.begin(), s->queue.end(), Later);
        }
        continue;
      }
      for (int i = node.begin; i < node.end; ++i) {
        const int j = tree.items()[i];
        if (step.Culled(obstacles.box(j))) {
          ++stats->box_culled;
          continue;
        }
        ++stats->obstacles_bounded;
        const double sphere =
            PlaneStep::SphereBound((L * (obstacles.center(j) - d)).norm(), step.norm_L(),
                                   obstacles.radius(j));
        const double key = std::max(sphere, step.BoxBound(obstacles.box(j)));
        s->slots.push_back({j, 0, Vector3d::Zero(), 0.0});
        s->queue.push_back({key, static_cast<int>(s->slots.size()) - 1, 1, j});
        std::push_heap(s->queue.begin(), s->queue.end(), Later);
      }
      continue;
    }
    Scratch::Slot& slot = s->slots[e.id];
    const int j = slot.obstacle;
    if (step.Culled(obstacles.box(j))) {
      ++stats->box_culled;
      continue;
    }
    if (step.Excluded(j, &slot.checked)) continue;
    if (e.kind == 1) {
      step.Closest(j, &slot.closest, &slot.distance);
      s->queue.push_back({slot.distance, e.id, 2, j});
      std::push_heap(s->queue.begin(), s->queue.end(), Later);
      continue;
    }
    step.AddPlane(j, slot.closest, slot.distance);
  }
  return step.TakePlanes();
}

// One hyperplane step around the ellipsoid {C u + d} (see InflateRegion()).
std::vector<Plane> SeparatingPlanes(const ObstacleSet& obstacles, const Relevant& relevant,
                                    const Eigen::AlignedBox3d& bounds, bool use_tree,
                                    const Matrix3d& C, const Vector3d& d, Scratch* s,
                                    IrisStatistics* stats) {
  if (use_tree) {
    return TreePlanes(obstacles, bounds,
                      static_cast<size_t>(stats->relevant_obstacles) >= kCullMinQueue, C, d, s,
                      stats);
  }
  return LinearPlanes(obstacles, relevant, bounds, C, d, s, stats);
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
  tree_ = geometry::AabbTree(boxes_);
  // Sphere radius of every node about its box centre holding the bounding spheres of its
  // obstacles, bottom up (children are built after their parent, so a reverse pass sees them
  // first).
  node_radii_.assign(tree_.num_nodes(), 0.0);
  for (int i = tree_.num_nodes() - 1; i >= 0; --i) {
    const geometry::AabbTree::Node& n = tree_.node(i);
    const Vector3d c = n.box.center();
    double r = 0.0;
    if (n.leaf()) {
      for (int k = n.begin; k < n.end; ++k) {
        const int j = tree_.items()[k];
        r = std::max(r, (centers_[j] - c).norm() + radii_[j]);
      }
    } else {
      for (int child : {n.left, n.right}) {
        r = std::max(r, (tree_.node(child).box.center() - c).norm() + node_radii_[child]);
      }
    }
    node_radii_[i] = r * (1.0 + 1e-12);
  }
}

int ObstacleSet::ObstacleContaining(const Eigen::Vector3d& x) const {
  const Vector3d pad = Vector3d::Constant(kInsideTolerance + 1e-12 * x.cwiseAbs().maxCoeff());
  int found = -1;
  tree_.ForEachIntersecting(Eigen::AlignedBox3d(x - pad, x + pad), [&](int i) {
    if ((found < 0 || i < found) && halfspaces_[i].MaxViolation(x) <= kInsideTolerance) found = i;
  });
  return found;
}

int ObstacleSet::CountMeeting(const Eigen::AlignedBox3d& bounds) const {
  {
    const std::lock_guard<std::mutex> lock(count_cache_->mutex);
    if (count_cache_->count >= 0 && count_cache_->bounds.min() == bounds.min() &&
        count_cache_->bounds.max() == bounds.max()) {
      return count_cache_->count;
    }
  }
  const int count = tree_.CountIntersecting(bounds);
  const std::lock_guard<std::mutex> lock(count_cache_->mutex);
  count_cache_->bounds = bounds;
  count_cache_->count = count;
  return count;
}

double ObstacleSet::ClearanceBound(const Eigen::Vector3d& p) const {
  double clearance = kInf;
  if (tree_.empty()) return clearance;
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0 && clearance > 0.0) {
    const int id = stack[--top];
    const geometry::AabbTree::Node& n = tree_.node(id);
    // Every obstacle's term is at least its sphere distance, which is at least the node's.
    if ((p - n.box.center()).norm() - node_radii_[id] >= clearance) continue;
    if (n.leaf()) {
      for (int k = n.begin; k < n.end && clearance > 0.0; ++k) {
        const int j = tree_.items()[k];
        const double sphere = (p - centers_[j]).norm() - radii_[j];
        if (sphere >= clearance) continue;
        // max(sphere, largest face violation), the faces scanned until the running maximum
        // reaches the clearance so far (then this term cannot lower it): the same minimum as
        // the full scan. Each violation is computed as HPolytope::MaxViolation does (a.p - b).
        const Eigen::MatrixX3d& A = halfspaces_[j].A();
        const Eigen::VectorXd& b = halfspaces_[j].b();
        double term = sphere;
        for (Eigen::Index l = 0; l < A.rows() && term < clearance; ++l) {
          term = std::max(term, A(l, 0) * p(0) + A(l, 1) * p(1) + A(l, 2) * p(2) - b(l));
        }
        clearance = std::min(clearance, term);
      }
      continue;
    }
    // Nearer child last, so it is searched first.
    const int a = n.left, b = n.right;
    const double da = (p - tree_.node(a).box.center()).norm() - node_radii_[a];
    const double db = (p - tree_.node(b).box.center()).norm() - node_radii_[b];
    stack[top++] = da <= db ? b : a;
    stack[top++] = da <= db ? a : b;
  }
  return clearance;
}

IrisResult InflateRegion(const ObstacleSet& obstacles, const Eigen::AlignedBox3d& bounds,
                         const Vector3d& seed, const IrisOptions& options) {
  ValidateOptions(options);
  CheckInputs(obstacles, bounds, seed);
  IrisResult result;
  const bool use_tree = options.spatial_index;
  const Relevant relevant = use_tree ? Relevant{} : RelevantObstacles(obstacles, bounds);
  result.statistics.relevant_obstacles =
      use_tree ? obstacles.CountMeeting(bounds) : static_cast<int>(relevant.index.size());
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
        SeparatingPlanes(obstacles, relevant, bounds, use_tree, C, d, &scratch,
                         &result.statistics);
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
  Scratch scratch;
  IrisStatistics stats;
  stats.relevant_obstacles = set.CountMeeting(bounds);
  const std::vector<Plane> planes =
      SeparatingPlanes(set, Relevant{}, bounds, /*use_tree=*/true,
                       initial_radius * Matrix3d::Identity(), seed, &scratch, &stats);
  Eigen::MatrixX3d A;
  Eigen::VectorXd b;
  Assemble(bounds, planes, &A, &b);
  // Any interior point and metric serve the redundancy test's first check: the seed ball.
  return ReduceFaces(A, b, initial_radius * Matrix3d::Identity(), seed);
}

}  // namespace clutterfly::regions
