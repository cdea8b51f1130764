#include "clutterfly/regions/seeding.h"

#include "clutterfly/regions/free_space_grid.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <numeric>
#include <optional>
#include <queue>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

namespace clutterfly::regions {
namespace {

using Eigen::Vector3d;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Roadmap: each free sample links to at most this many nearest samples, within a radius of
// kRoadmapRadiusFactor mean sample spacings.
constexpr int kRoadmapNeighbors = 10;
constexpr double kRoadmapRadiusFactor = 2.0;
// A roadmap query gives up after checking this many edges.
constexpr int kMaxEdgeChecks = 200000;
// Roadmap edge cost: length x (1 + kClearanceWeight max(0, 1 - c / (kClearanceReference r))),
// c the smaller obstacle clearance (lower bound) of its two samples, r the roadmap radius. The
// path keeps away from obstacles where that costs little, so the seeds along it grow wide
// regions instead of slivers against an obstacle or in a gap too narrow for two regions to
// overlap in. The cost is at least the length, so the straight-line A* heuristic stays exact.
constexpr double kClearanceWeight = 2.0;
constexpr double kClearanceReference = 0.5;
// Where a step of the route walk joins two components and its end point was tried already (its
// region did not reach back), the next seed is the first untried point of the step at these
// fractions of it: halving down to an eighth of a step.
constexpr std::array<double, 7> kBridgeFractions{0.5, 0.75, 0.25, 0.875, 0.625, 0.375, 0.125};
// The local grid of the route connection (coarse to fine) reaches at least this far (metres)
// beyond the box of the two route points.
constexpr double kLocalGridMargin = 1.0;

std::string Vec(const Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "(%.9g, %.9g, %.9g)", v.x(), v.y(), v.z());
  return buf;
}

void ValidateOptions(const SegmentationOptions& o, size_t num_seeds) {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("SegmentFreeSpace: option " + what);
  };
  if (!(o.coverage_target > 0.0 && o.coverage_target <= 1.0)) {
    fail("coverage_target = " + std::to_string(o.coverage_target) + ", expected (0, 1]");
  }
  if (o.max_regions < 1 || o.max_regions < static_cast<int>(num_seeds)) {
    fail("max_regions = " + std::to_string(o.max_regions) +
         ", expected >= 1 and >= the number of explicit seeds (" + std::to_string(num_seeds) +
         ")");
  }
  if (o.seeds_per_round < 1) {
    fail("seeds_per_round = " + std::to_string(o.seeds_per_round) + ", expected >= 1");
  }
  if (o.num_threads < 0) {
    fail("num_threads = " + std::to_string(o.num_threads) + ", expected >= 0");
  }
  if (o.samples < 1) fail("samples = " + std::to_string(o.samples) + ", expected >= 1");
  if (!(o.min_overlap_depth >= 0.0) || !std::isfinite(o.min_overlap_depth)) {
    fail("min_overlap_depth = " + std::to_string(o.min_overlap_depth) +
         ", expected a finite value >= 0 (metres)");
  }
  if (o.max_repair_regions < 0) {
    fail("max_repair_regions = " + std::to_string(o.max_repair_regions) + ", expected >= 0");
  }
  if (o.max_route_regions < 0) {
    fail("max_route_regions = " + std::to_string(o.max_route_regions) + ", expected >= 0");
  }
  if (o.grid_cells < 8) {
    fail("grid_cells = " + std::to_string(o.grid_cells) + ", expected >= 8");
  }
}

// Grows one region per seed on up to `threads` workers; results in seed order. The first error
// (by seed index) is rethrown, so errors do not depend on the thread count either.
std::vector<Region> GrowAll(const ObstacleSet& obstacles, const Eigen::AlignedBox3d& bounds,
                            const std::vector<Seed>& seeds, const IrisOptions& iris,
                            int threads) {
  std::vector<Region> out(seeds.size());
  std::vector<std::exception_ptr> errors(seeds.size());
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i = next++; i < seeds.size(); i = next++) {
      try {
        IrisResult r = InflateRegion(obstacles, bounds, seeds[i].point, iris);
        out[i] = Region{std::move(r.polytope), r.ellipsoid, seeds[i].point, seeds[i].kind};
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  const int n = std::max(1, std::min<int>(threads, static_cast<int>(seeds.size())));
  std::vector<std::thread> pool;
  for (int t = 1; t < n; ++t) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  for (auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return out;
}

// True if the segment [p, q] meets the closed polytope {A x <= b} (Cyrus-Beck clipping).
bool SegmentMeets(const geometry::HPolytope& h, const Vector3d& p, const Vector3d& q) {
  double t0 = 0.0, t1 = 1.0;
  const Vector3d dir = q - p;
  for (int i = 0; i < h.num_faces(); ++i) {
    const double num = h.b()(i) - h.A().row(i).dot(p);
    const double den = h.A().row(i).dot(dir);
    if (den == 0.0) {
      if (num < 0.0) return false;
      continue;
    }
    const double t = num / den;
    if (den > 0.0) {
      t1 = std::min(t1, t);
    } else {
      t0 = std::max(t0, t);
    }
    if (t0 > t1) return false;
  }
  return true;
}

// The state of the segmentation: regions, their boxes, the overlap graph (union-find), and the
// Monte-Carlo samples with what covers them.
class Segmenter {
 public:
  Segmenter(const ObstacleSet& obstacles, const Eigen::AlignedBox3d& bounds,
            const SegmentationOptions& options)
      : obstacles_(obstacles), bounds_(bounds), options_(options) {
    threads_ = options.num_threads > 0 ? options.num_threads
                                       : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    DrawSamples();
  }

  /** Regions held, less those superseded by a later region that contains them. */
  int size() const { return held() - num_superseded_; }
  int held() const { return static_cast<int>(regions_.size()); }
  double coverage() const {
    return samples_.empty() ? 1.0 : static_cast<double>(num_covered_) / samples_.size();
  }
  int free_samples() const { return static_cast<int>(samples_.size()); }

  std::vector<Region> Grow(const std::vector<Seed>& seeds) const {
    return GrowAll(obstacles_, bounds_, seeds, options_.iris, threads_);
  }

  /** Adds the grown regions. With `drop_contained` (every stage after the explicit seeds), a
  region that lies inside one already held (to 1 um) is left out, and a held region past the
  first `protect` that lies inside the new one is superseded (left out of the result; the graph
  keeps its links, which the container has too): seeds of one batch are chosen before any of
  them is grown, so two can grow the same region (the forest course, 2.5-D, grew three pairs of
  equal prisms from seeds stacked in z). */
  enum class Stage { kExplicit, kRepair, kHeuristic };
  void Add(std::vector<Region> grown, Stage stage, int protect) {
    const bool drop_contained = stage != Stage::kExplicit;
    for (Region& r : grown) {
      if (drop_contained && ContainedInHeld(r.polytope)) {
        ++num_dropped_;
        continue;
      }
      if (drop_contained) SupersedeInside(r.polytope, protect);
      const int id = held();
      parent_.push_back(id);
      boxes_.push_back(r.polytope.BoundingBox());
      for (int k = 0; k < id; ++k) {
        if (Find(k) == Find(id) || !boxes_[k].intersects(boxes_[id])) continue;
        if (regions_[k].polytope.Intersection(r.polytope).ChebyshevBall().radius >
            options_.min_overlap_depth) {
          parent_[Find(k)] = Find(id);
        }
      }
      // Coverage and each uncovered sample's region clearance (the least largest face
      // violation over the regions): the faces are scanned until the running maximum reaches
      // the sample's clearance so far (> 0 while uncovered; the minimum is then unchanged and
      // the sample stays uncovered), each violation computed as HPolytope::MaxViolation does,
      // without its temporary vector: the same values as the full scan.
      const Eigen::MatrixX3d& A = r.polytope.A();
      const Eigen::VectorXd& b = r.polytope.b();
      for (size_t s = 0; s < samples_.size(); ++s) {
        if (covered_[s]) continue;
        const Vector3d& x = samples_[s];
        const double limit = region_clearance_[s];
        double v = -kInf;
        for (Eigen::Index l = 0; l < A.rows() && v < limit; ++l) {
          v = std::max(v, A(l, 0) * x(0) + A(l, 1) * x(1) + A(l, 2) * x(2) - b(l));
        }
        if (v <= 0.0) {
          covered_[s] = 1;
          ++num_covered_;
        }
        region_clearance_[s] = std::min(region_clearance_[s], v);
      }
      regions_.push_back(std::move(r));
      superseded_.push_back(0);
      stage_.push_back(stage);
    }
  }

  /** Whether p lies inside a held region up to kContainmentTolerance (every vertex of p within
  the region's faces). */
  bool ContainedInHeld(const geometry::HPolytope& p) const {
    const Eigen::AlignedBox3d box = p.BoundingBox();
    std::optional<Eigen::Matrix3Xd> vertices;
    for (int k = 0; k < held(); ++k) {
      if (superseded_[k] || !BoxWithin(box, boxes_[k])) continue;
      if (!vertices) vertices = VerticesOf(p);
      if (vertices->cols() == 0) return false;  // degenerate: keep it, the overlap test decides
      if (AllInside(*vertices, regions_[k].polytope)) return true;
    }
    return false;
  }

  /** Marks the held regions k >= protect that lie inside p superseded. */
  void SupersedeInside(const geometry::HPolytope& p, int protect) {
    const Eigen::AlignedBox3d box = p.BoundingBox();
    for (int k = protect; k < held(); ++k) {
      if (superseded_[k] || !BoxWithin(boxes_[k], box)) continue;
      const Eigen::Matrix3Xd vertices = VerticesOf(regions_[k].polytope);
      if (vertices.cols() > 0 && AllInside(vertices, p)) {
        superseded_[k] = 1;
        ++num_superseded_;
      }
    }
  }

  /** inner lies within outer, up to kContainmentTolerance. */
  static bool BoxWithin(const Eigen::AlignedBox3d& inner, const Eigen::AlignedBox3d& outer) {
    return (outer.min().array() <= inner.min().array() + kContainmentTolerance).all() &&
           (outer.max().array() >= inner.max().array() - kContainmentTolerance).all();
  }

  /** The vertices of p (qhull); none if p is degenerate. */
  static Eigen::Matrix3Xd VerticesOf(const geometry::HPolytope& p) {
    try {
      return p.ToVPolytope().vertices();
    } catch (const std::exception&) {
      return Eigen::Matrix3Xd(3, 0);
    }
  }

  /** Every vertex lies within the faces of outer, up to kContainmentTolerance. */
  static bool AllInside(const Eigen::Matrix3Xd& vertices, const geometry::HPolytope& outer) {
    for (Eigen::Index v = 0; v < vertices.cols(); ++v) {
      if (outer.MaxViolation(vertices.col(v)) > kContainmentTolerance) return false;
    }
    return true;
  }

  int Find(int i) {
    while (parent_[i] != i) i = parent_[i] = parent_[parent_[i]];
    return i;
  }

  // Up to `count` heuristic seeds (the coverage stages).
  std::vector<Seed> HeuristicSeeds(int count) const {
    std::vector<Seed> batch;
    std::vector<double> radius;
    std::vector<char> taken(samples_.size(), 0);
    for (int k = 0; k < count; ++k) {
      int best = -1;
      double best_value = 0.0;
      for (size_t s = 0; s < samples_.size(); ++s) {
        if (covered_[s] || taken[s]) continue;
        double v = std::min(obstacle_clearance_[s], region_clearance_[s]);
        for (size_t c = 0; c < batch.size() && v > best_value; ++c) {
          v = std::min(v, (samples_[s] - batch[c].point).norm() - radius[c]);
        }
        if (v > best_value) {
          best = static_cast<int>(s);
          best_value = v;
        }
      }
      if (best < 0) break;
      taken[best] = 1;
      batch.push_back(Seed{samples_[best], "auto"});
      radius.push_back(std::min(obstacle_clearance_[best], region_clearance_[best]));
    }
    return batch;
  }

  // Roots of the components whose regions contain x with the given margin (metres), ascending.
  std::vector<int> ComponentsHolding(const Vector3d& x, double margin) {
    std::vector<int> out;
    for (int k = 0; k < held(); ++k) {
      if (regions_[k].polytope.MaxViolation(x) <= -margin) out.push_back(Find(k));
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

  // A free path from p to q over the roadmap of free samples, as a polyline from p to q; empty
  // if none is found. A* whose edges are checked against the obstacles only when the search
  // would use them (when their far node is popped), so few of the roadmap's edges are checked.
  std::vector<Vector3d> FreePath(const Vector3d& p, const Vector3d& q) {
    BuildRoadmap();
    const int n = static_cast<int>(samples_.size());
    const int src = n, dst = n + 1;
    auto position = [&](int v) -> const Vector3d& {
      return v == src ? p : v == dst ? q : samples_[v];
    };
    if (SegmentFree(p, q)) return {p, q};
    // The end points link to their nearest samples within the roadmap radius.
    auto nearest = [&](const Vector3d& x) {
      std::vector<std::pair<double, int>> c;
      for (int v = 0; v < n; ++v) {
        const double dist = (samples_[v] - x).norm();
        if (dist <= radius_) c.push_back({dist, v});
      }
      const size_t keep = std::min<size_t>(c.size(), 2 * kRoadmapNeighbors);
      std::partial_sort(c.begin(), c.begin() + keep, c.end());
      std::vector<int> out;
      for (size_t i = 0; i < keep; ++i) out.push_back(c[i].second);
      return out;
    };
    const std::vector<int> near_p = nearest(p);
    std::vector<char> links_goal(n, 0);
    for (int v : nearest(q)) links_goal[v] = 1;

    struct Item {
      double f, g;
      int node, parent;
      bool operator>(const Item& o) const {
        return f > o.f || (f == o.f && node > o.node);
      }
    };
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
    std::vector<double> best(n + 2, kInf);
    std::vector<int> from(n + 2, -1);
    std::vector<char> closed(n + 2, 0);
    best[src] = 0;
    closed[src] = 1;
    // Edge cost: length, more near obstacles (kClearanceWeight); the end points count as clear
    // (they hold explicit seeds' regions).
    const double c_ref = kClearanceReference * radius_;
    auto clearance = [&](int v) { return v < n ? obstacle_clearance_[v] : kInf; };
    auto relax = [&](int u, double gu, int v) {
      const double c = std::min(clearance(u), clearance(v));
      const double penalty = 1.0 + kClearanceWeight * std::max(0.0, 1.0 - c / c_ref);
      const double g = gu + (position(u) - position(v)).norm() * penalty;
      if (closed[v] || g >= best[v]) return;
      best[v] = g;
      open.push({g + (position(v) - q).norm(), g, v, u});
    };
    for (int v : near_p) relax(src, 0.0, v);
    int checks = 0;
    while (!open.empty() && checks < kMaxEdgeChecks) {
      const Item it = open.top();
      open.pop();
      if (closed[it.node]) continue;
      ++checks;
      if (!SegmentFree(position(it.parent), position(it.node))) continue;
      closed[it.node] = 1;
      from[it.node] = it.parent;
      if (it.node == dst) break;
      for (int v : adjacency_[it.node]) relax(it.node, it.g, v);
      if (links_goal[it.node]) relax(it.node, it.g, dst);
    }
    if (!closed[dst]) {
      // The roadmap's samples missed a passage, or there is none (then proven at once, without
      // a search of every reachable cell): search the grid of surely-free cells.
      if (Grid().ProvablyDisconnected(p, q)) return {};
      const auto segment_free = [&](const Vector3d& a, const Vector3d& b) { return SegmentFree(a, b); };
      std::vector<Vector3d> path = Grid().Path(p, q, segment_free);
      if (!path.empty()) return path;
      // Coarse to fine: where the cells over the whole bounds are too coarse for a passage (a
      // big map), the same number of cells over the box of p and q grown by a quarter of their
      // distance (at least kLocalGridMargin) and clipped to the bounds. Any path it finds is free
      // (surely-free cells); only the whole-bounds grid proves disconnection.
      const double margin = std::max(kLocalGridMargin, 0.25 * (p - q).norm());
      const Eigen::AlignedBox3d local =
          Eigen::AlignedBox3d(p.cwiseMin(q) - Vector3d::Constant(margin),
                              p.cwiseMax(q) + Vector3d::Constant(margin))
              .intersection(bounds_);
      if (local.volume() > 0.5 * bounds_.volume()) return {};
      return FreeSpaceGrid(obstacles_, local, options_.grid_cells).Path(p, q, segment_free);
    }
    std::vector<Vector3d> out;
    for (int v = dst; v != -1; v = from[v]) out.push_back(position(v));
    std::reverse(out.begin(), out.end());
    return out;
  }

  /** The voxel grids of the free space (free_space_grid.h), built when first needed. */
  const FreeSpaceGrid& Grid() {
    if (!grid_) grid_.emplace(obstacles_, bounds_, options_.grid_cells);
    return *grid_;
  }

  double roadmap_radius() {
    BuildRoadmap();
    return radius_;
  }

  /** Grown regions left out: inside a held one, or superseded by a later one. */
  int left_out() const { return num_dropped_ + num_superseded_; }

  /** Regions kept from a stage. */
  int Kept(Stage stage) const {
    int n = 0;
    for (int k = 0; k < held(); ++k) n += !superseded_[k] && stage_[k] == stage;
    return n;
  }

  RegionSet TakeRegionSet() {
    std::vector<Region> kept;
    for (int k = 0; k < held(); ++k) {
      if (!superseded_[k]) kept.push_back(std::move(regions_[k]));
    }
    return RegionSet(std::move(kept), options_.min_overlap_depth);
  }

 private:
  void DrawSamples() {
    std::mt19937 rng(options_.random_seed);
    std::uniform_real_distribution<double> ux(bounds_.min().x(), bounds_.max().x());
    std::uniform_real_distribution<double> uy(bounds_.min().y(), bounds_.max().y());
    std::uniform_real_distribution<double> uz(bounds_.min().z(), bounds_.max().z());
    samples_.reserve(options_.samples);
    for (int i = 0; i < options_.samples; ++i) {
      const Vector3d p(ux(rng), uy(rng), uz(rng));
      // A lower bound on the distance to the nearest obstacle: for each obstacle the larger of
      // its largest face violation and the distance to its bounding sphere (through the tree).
      const double clearance = obstacles_.ClearanceBound(p);
      if (clearance > 0.0) {
        samples_.push_back(p);
        obstacle_clearance_.push_back(clearance);
      }
    }
    covered_.assign(samples_.size(), 0);
    region_clearance_.assign(samples_.size(), kInf);
  }

  bool SegmentFree(const Vector3d& p, const Vector3d& q) const {
    // The obstacles whose boxes meet the segment's box (through the tree), clipped exactly.
    const Eigen::AlignedBox3d box(p.cwiseMin(q), p.cwiseMax(q));
    bool free = true;
    obstacles_.tree().ForEachIntersecting(box, [&](int j) {
      free = free && !SegmentMeets(obstacles_.halfspaces(j), p, q);
    });
    return free;
  }

  // k-nearest-neighbour graph of the samples within radius_ (a uniform grid of cells radius_).
  void BuildRoadmap() {
    if (roadmap_built_) return;
    roadmap_built_ = true;
    const int n = static_cast<int>(samples_.size());
    const double volume = bounds_.volume() * n / std::max(1, options_.samples);
    radius_ = kRoadmapRadiusFactor * std::cbrt(volume / std::max(1, n));
    adjacency_.assign(n, {});
    if (n == 0) return;
    int cells[3];
    for (int k = 0; k < 3; ++k) {
      cells[k] = std::max(1, static_cast<int>(std::ceil(bounds_.sizes()(k) / radius_)));
    }
    auto cell_of = [&](const Vector3d& x) {
      std::array<int, 3> c;
      for (int k = 0; k < 3; ++k) {
        c[k] = std::clamp(static_cast<int>(std::floor((x(k) - bounds_.min()(k)) / radius_)), 0,
                          cells[k] - 1);
      }
      return c;
    };
    auto index = [&](const std::array<int, 3>& c) {
      return (static_cast<size_t>(c[2]) * cells[1] + c[1]) * cells[0] + c[0];
    };
    std::vector<std::vector<int>> grid(static_cast<size_t>(cells[0]) * cells[1] * cells[2]);
    for (int v = 0; v < n; ++v) grid[index(cell_of(samples_[v]))].push_back(v);
    for (int v = 0; v < n; ++v) {
      const std::array<int, 3> c = cell_of(samples_[v]);
      std::vector<std::pair<double, int>> near;
      for (int dz = -1; dz <= 1; ++dz) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const std::array<int, 3> k{c[0] + dx, c[1] + dy, c[2] + dz};
            bool outside = false;
            for (int a = 0; a < 3; ++a) outside = outside || k[a] < 0 || k[a] >= cells[a];
            if (outside) continue;
            for (int u : grid[index(k)]) {
              if (u == v) continue;
              const double dist = (samples_[u] - samples_[v]).norm();
              if (dist <= radius_) near.push_back({dist, u});
            }
          }
        }
      }
      const size_t keep = std::min<size_t>(near.size(), kRoadmapNeighbors);
      std::partial_sort(near.begin(), near.begin() + keep, near.end());
      for (size_t i = 0; i < keep; ++i) {
        adjacency_[v].push_back(near[i].second);
        adjacency_[near[i].second].push_back(v);
      }
    }
    for (auto& list : adjacency_) {
      std::sort(list.begin(), list.end());
      list.erase(std::unique(list.begin(), list.end()), list.end());
    }
  }

  const ObstacleSet& obstacles_;
  const Eigen::AlignedBox3d bounds_;
  const SegmentationOptions& options_;
  int threads_{1};
  std::vector<Region> regions_;
  std::vector<char> superseded_;
  std::vector<Stage> stage_;
  std::optional<FreeSpaceGrid> grid_;
  int num_superseded_{0};
  int num_dropped_{0};
  static constexpr double kContainmentTolerance = 1e-6;  // metres
  std::vector<Eigen::AlignedBox3d> boxes_;
  std::vector<int> parent_;
  std::vector<Vector3d> samples_;
  std::vector<double> obstacle_clearance_;
  std::vector<double> region_clearance_;
  std::vector<char> covered_;
  int num_covered_{0};
  bool roadmap_built_{false};
  double radius_{0.0};
  std::vector<std::vector<int>> adjacency_;
};

}  // namespace

const char* ToString(SegmentationStage stage) {
  switch (stage) {
    case SegmentationStage::kExplicitSeeds:
      return "explicit seeds";
    case SegmentationStage::kConnectingRoute:
      return "connecting route";
    case SegmentationStage::kCoverage:
      return "coverage";
    case SegmentationStage::kDone:
      return "done";
  }
  return "unknown";
}

std::vector<Seed> SeedsOf(const environment::Environment& environment) {
  std::vector<Seed> seeds{{environment.start, "start"}, {environment.goal, "goal"}};
  for (const auto& w : environment.waypoints) seeds.push_back({w, "waypoint"});
  for (const auto& s : environment.seeds) seeds.push_back({s, "user"});
  return seeds;
}

SegmentationResult SegmentFreeSpaceWithReport(const std::vector<environment::Obstacle>& obstacles,
                                              const Eigen::AlignedBox3d& bounds,
                                              const std::vector<Seed>& seeds,
                                              const SegmentationOptions& options) {
  ValidateOptions(options, seeds.size());
  return SegmentFreeSpaceWithReport(ObstacleSet(obstacles), bounds, seeds, options);
}

SegmentationResult SegmentFreeSpaceWithReport(const ObstacleSet& set,
                                              const Eigen::AlignedBox3d& bounds,
                                              const std::vector<Seed>& seeds,
                                              const SegmentationOptions& options) {
  ValidateOptions(options, seeds.size());
  if (!bounds.min().allFinite() || !bounds.max().allFinite() ||
      !(bounds.min().array() < bounds.max().array()).all()) {
    throw std::invalid_argument("SegmentFreeSpace: world bounds " + Vec(bounds.min()) + " - " +
                                Vec(bounds.max()) + " are not a finite box of positive size");
  }
  for (size_t i = 0; i < seeds.size(); ++i) {
    const Seed& s = seeds[i];
    const std::string what = "SegmentFreeSpace: " + s.kind + " seed " + std::to_string(i) +
                             " at " + Vec(s.point);
    if (!s.point.allFinite()) throw std::invalid_argument(what + " is not finite");
    if (!bounds.contains(s.point)) {
      throw std::invalid_argument(what + " lies outside the world bounds " + Vec(bounds.min()) +
                                  " - " + Vec(bounds.max()));
    }
    const int inside = set.ObstacleContaining(s.point);
    if (inside >= 0) {
      throw std::invalid_argument(what + " lies inside inflated obstacle '" + set.name(inside) +
                                  "'");
    }
  }

  Segmenter seg(set, bounds, options);
  SegmentationResult result;
  result.free_samples = seg.free_samples();

  // The route: first start, the waypoints in order, first goal (as region indices).
  std::vector<int> route;
  {
    int start = -1, goal = -1;
    std::vector<int> waypoints;
    for (size_t i = 0; i < seeds.size(); ++i) {
      if (seeds[i].kind == "start" && start < 0) start = static_cast<int>(i);
      if (seeds[i].kind == "goal" && goal < 0) goal = static_cast<int>(i);
      if (seeds[i].kind == "waypoint") waypoints.push_back(static_cast<int>(i));
    }
    if (start >= 0) route.push_back(start);
    route.insert(route.end(), waypoints.begin(), waypoints.end());
    if (goal >= 0) route.push_back(goal);
  }
  auto connected = [&] {
    for (size_t k = 0; k + 1 < route.size(); ++k) {
      if (seg.Find(route[k]) != seg.Find(route[k + 1])) return false;
    }
    return true;
  };
  auto report = [&](SegmentationStage stage) {
    if (options.progress) {
      options.progress(
          SegmentationProgress{seg.size(), seg.coverage(), connected(), stage, options.max_regions});
    }
  };

  // Stage 1: explicit seeds.
  seg.Add(seg.Grow(seeds), Segmenter::Stage::kExplicit, 0);
  result.explicit_regions = seg.size();
  report(SegmentationStage::kExplicitSeeds);

  // Coverage rounds up to `cap` regions (until the target is met or no candidate is left).
  auto coverage_rounds = [&](int cap) {
    while (seg.size() < cap && seg.coverage() < options.coverage_target) {
      const std::vector<Seed> batch =
          seg.HeuristicSeeds(std::min(options.seeds_per_round, cap - seg.size()));
      if (batch.empty()) return;
      const int before = seg.size();
      seg.Add(seg.Grow(batch), Segmenter::Stage::kHeuristic, result.explicit_regions);
      if (seg.size() <= before) return;  // no progress (not seen)
      report(SegmentationStage::kCoverage);
    }
  };

  // The heuristic's regions are large and often connect the route by themselves, so coverage
  // runs first, keeping room for the route connection.
  const int reserve = options.connect_route && !connected()
                          ? std::min(options.max_repair_regions, options.max_regions - seg.size())
                          : 0;
  coverage_rounds(options.max_regions - reserve);

  // Route connection: consecutive route points along free paths (one path per pair, computed
  // when first needed: it depends on the obstacles only).
  if (options.connect_route) {
    std::vector<std::vector<Vector3d>> paths(route.size());
    std::vector<char> have_path(route.size(), 0);
    std::vector<Vector3d> tried;
    const double margin = 2.0 * options.min_overlap_depth;
    int repair_seeds = 0;  // the budget counts seeds grown, kept or not
    // Past the budgets only along a known free path, up to max_route_regions in all.
    auto any_path = [&] {
      for (size_t k = 0; k < paths.size(); ++k) {
        if (have_path[k] && !paths[k].empty()) return true;
      }
      return false;
    };
    auto room = [&] {
      if (seg.size() < options.max_regions && repair_seeds < options.max_repair_regions) {
        return std::min({options.seeds_per_round, options.max_regions - seg.size(),
                         options.max_repair_regions - repair_seeds});
      }
      if (any_path() && seg.size() < options.max_route_regions) {
        return std::min(options.seeds_per_round, options.max_route_regions - seg.size());
      }
      return 0;
    };
    while (!connected() && room() > 0) {
      const int want = room();
      std::vector<Seed> batch;
      // Adds x to the batch unless it was tried before, is in the batch or lies in an obstacle.
      auto propose = [&](const Vector3d& x) {
        for (const Vector3d& t : tried) {
          if ((t - x).norm() <= 1e-9) return false;
        }
        for (const Seed& b : batch) {
          if ((b.point - x).norm() <= 1e-9) return false;
        }
        if (set.ObstacleContaining(x) >= 0) return false;
        batch.push_back(Seed{x, "auto"});
        return true;
      };
      for (size_t k = 0; k + 1 < route.size() && static_cast<int>(batch.size()) < want; ++k) {
        if (seg.Find(route[k]) == seg.Find(route[k + 1])) continue;
        const Vector3d p = seeds[route[k]].point, q = seeds[route[k + 1]].point;
        if (!have_path[k]) {
          paths[k] = seg.FreePath(p, q);
          have_path[k] = 1;
        }
        const std::vector<Vector3d>& path = paths[k];
        if (path.empty()) continue;
        // Walk the path in steps of a quarter roadmap radius. A point is covered by the
        // components of the regions that hold it with margin 2 min_overlap_depth (two regions
        // holding the same point so overlap deeply enough to be neighbours). Seeds: the first
        // untried point of every uncovered stretch, and for every step between points covered
        // by no common component its end point or, once that was tried (its region did not
        // reach back across the step), the first untried of kBridgeFractions along the step.
        // A tried point never blocks its stretch or step: a seed whose region misses its own
        // point by the margin (seeds close to an obstacle) or does not reach back used to end
        // the stage with most of its budget left.
        const double step = 0.25 * seg.roadmap_radius();
        std::vector<int> previous{seg.Find(route[k])};
        Vector3d previous_point = p;
        bool pending = false;
        for (size_t i = 0; i + 1 < path.size() && static_cast<int>(batch.size()) < want; ++i) {
          const double length = (path[i + 1] - path[i]).norm();
          const int n = std::max(1, static_cast<int>(std::ceil(length / step)));
          for (int t = 1; t <= n && static_cast<int>(batch.size()) < want; ++t) {
            const Vector3d x = path[i] + (path[i + 1] - path[i]) * (static_cast<double>(t) / n);
            std::vector<int> here = seg.ComponentsHolding(x, margin);
            if (i + 2 == path.size() && t == n) here.push_back(seg.Find(route[k + 1]));
            bool shared = false;
            for (int c : here) {
              shared = shared || std::find(previous.begin(), previous.end(), c) != previous.end();
            }
            if (here.empty()) {
              if (!previous.empty() || pending) pending = !propose(x);
            } else if (!shared && !previous.empty()) {
              bool ok = propose(x);
              for (size_t c = 0; c < kBridgeFractions.size() && !ok; ++c) {
                ok = propose(previous_point + (x - previous_point) * kBridgeFractions[c]);
              }
              pending = false;
            } else {
              pending = false;
            }
            previous = std::move(here);
            previous_point = x;
          }
        }
      }
      if (batch.empty()) break;
      for (const Seed& b : batch) tried.push_back(b.point);
      seg.Add(seg.Grow(batch), Segmenter::Stage::kRepair, result.explicit_regions);
      repair_seeds += static_cast<int>(batch.size());
      report(SegmentationStage::kConnectingRoute);
    }
  }

  // Coverage again with the rest of the budget.
  coverage_rounds(options.max_regions);

  result.coverage = seg.coverage();
  result.route_connected = connected();
  if (!result.route_connected) {
    // Is the route's break real? Proven where the grid's possibly-free cells do not join the
    // two points: no regions could connect them.
    for (size_t k = 0; k + 1 < route.size(); ++k) {
      if (seg.Find(route[k]) == seg.Find(route[k + 1])) continue;
      if (seg.Grid().ProvablyDisconnected(seeds[route[k]].point, seeds[route[k + 1]].point)) {
        result.route_proven_disconnected = true;
        result.disconnected_leg = static_cast<int>(k);
        break;
      }
    }
  }
  report(SegmentationStage::kDone);
  result.repair_regions = seg.Kept(Segmenter::Stage::kRepair);
  result.heuristic_regions = seg.Kept(Segmenter::Stage::kHeuristic);
  result.contained_regions = seg.left_out();
  result.regions = seg.TakeRegionSet();
  return result;
}

RegionSet SegmentFreeSpace(const std::vector<environment::Obstacle>& obstacles,
                           const Eigen::AlignedBox3d& bounds, const std::vector<Seed>& seeds,
                           const SegmentationOptions& options) {
  return SegmentFreeSpaceWithReport(obstacles, bounds, seeds, options).regions;
}

SegmentationResult SegmentFreeSpaceWithReport(const environment::Environment& environment,
                                              const SegmentationOptions& options) {
  return SegmentFreeSpaceWithReport(
      environment::InflateObstacles(environment.obstacles, environment.vehicle_radius),
      environment.bounds, SeedsOf(environment), options);
}

}  // namespace clutterfly::regions
