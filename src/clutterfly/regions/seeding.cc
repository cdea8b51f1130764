#include "clutterfly/regions/seeding.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>

namespace clutterfly::regions {
namespace {

using Eigen::Vector3d;

// Grows one region per seed on up to `threads` workers; results in seed order.
std::vector<Region> GrowAll(const std::vector<environment::Obstacle>& obstacles,
                            const Eigen::AlignedBox3d& bounds, const std::vector<Seed>& seeds,
                            const IrisOptions& iris, int threads) {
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

bool Overlaps(const Region& x, const Region& y, double depth) {
  return x.polytope.Intersection(y.polytope).ChebyshevBall().radius > depth;
}

// Union-find over region indices.
int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

std::vector<Seed> SeedsOf(const environment::Environment& environment) {
  std::vector<Seed> seeds{{environment.start, "start"}, {environment.goal, "goal"}};
  for (const auto& w : environment.waypoints) seeds.push_back({w, "waypoint"});
  for (const auto& s : environment.seeds) seeds.push_back({s, "user"});
  return seeds;
}

RegionSet SegmentFreeSpace(const std::vector<environment::Obstacle>& obstacles,
                           const Eigen::AlignedBox3d& bounds, const std::vector<Seed>& seeds,
                           const SegmentationOptions& options) {
  if (!(options.coverage_target > 0.0 && options.coverage_target <= 1.0)) {
    throw std::invalid_argument("SegmentFreeSpace: coverage_target must be in (0, 1], got " +
                                std::to_string(options.coverage_target));
  }
  if (options.max_regions < static_cast<int>(seeds.size()) || options.max_regions < 1) {
    throw std::invalid_argument("SegmentFreeSpace: max_regions (" +
                                std::to_string(options.max_regions) +
                                ") must be at least 1 and at least the number of explicit seeds (" +
                                std::to_string(seeds.size()) + ")");
  }
  if (options.seeds_per_round < 1 || options.samples < 1 || options.num_threads < 0) {
    throw std::invalid_argument(
        "SegmentFreeSpace: seeds_per_round and samples must be positive and num_threads >= 0");
  }
  for (const Seed& s : seeds) {
    if (!s.point.allFinite() || !bounds.contains(s.point)) {
      throw std::invalid_argument("SegmentFreeSpace: " + s.kind +
                                  " seed is outside the world bounds or not finite");
    }
    for (const auto& o : obstacles) {
      if (o.halfspaces.num_faces() > 0 && o.halfspaces.MaxViolation(s.point) <= 1e-12) {
        throw std::invalid_argument("SegmentFreeSpace: " + s.kind +
                                    " seed lies inside inflated obstacle '" + o.name + "'");
      }
    }
  }
  const int threads = options.num_threads > 0
                          ? options.num_threads
                          : std::max(1u, std::thread::hardware_concurrency());

  // Seeded free samples with a lower bound on their distance to the nearest obstacle.
  std::mt19937 rng(options.random_seed);
  std::uniform_real_distribution<double> ux(bounds.min().x(), bounds.max().x());
  std::uniform_real_distribution<double> uy(bounds.min().y(), bounds.max().y());
  std::uniform_real_distribution<double> uz(bounds.min().z(), bounds.max().z());
  std::vector<Vector3d> free;
  std::vector<double> obstacle_clearance;
  free.reserve(options.samples);
  for (int i = 0; i < options.samples; ++i) {
    const Vector3d p(ux(rng), uy(rng), uz(rng));
    double clearance = std::numeric_limits<double>::infinity();
    for (const auto& o : obstacles) {
      if (o.halfspaces.num_faces() == 0) continue;
      clearance = std::min(clearance, o.halfspaces.MaxViolation(p));
      if (clearance <= 0.0) break;
    }
    if (clearance > 0.0) {
      free.push_back(p);
      obstacle_clearance.push_back(clearance);
    }
  }
  const int num_free = static_cast<int>(free.size());

  std::vector<Region> regions;
  std::vector<int> parent;
  std::vector<char> covered(num_free, 0);
  int num_covered = 0;
  auto add_regions = [&](std::vector<Region> grown) {
    for (Region& r : grown) {
      const int id = static_cast<int>(regions.size());
      parent.push_back(id);
      for (int k = 0; k < id; ++k) {
        if (Find(parent, k) != Find(parent, id) &&
            Overlaps(regions[k], r, options.min_overlap_depth)) {
          parent[Find(parent, k)] = Find(parent, id);
        }
      }
      for (int s = 0; s < num_free; ++s) {
        if (!covered[s] && r.polytope.Contains(free[s])) {
          covered[s] = 1;
          ++num_covered;
        }
      }
      regions.push_back(std::move(r));
    }
  };
  auto connected = [&] {
    for (size_t i = 1; i < seeds.size(); ++i) {
      if (Find(parent, static_cast<int>(i)) != Find(parent, 0)) return false;
    }
    return true;
  };
  auto report = [&] {
    if (options.progress) {
      options.progress(SegmentationProgress{
          static_cast<int>(regions.size()),
          num_free > 0 ? static_cast<double>(num_covered) / num_free : 1.0, connected()});
    }
  };

  add_regions(GrowAll(obstacles, bounds, seeds, options.iris, threads));
  report();

  while (static_cast<int>(regions.size()) < options.max_regions) {
    const double coverage = num_free > 0 ? static_cast<double>(num_covered) / num_free : 1.0;
    if (coverage >= options.coverage_target && connected()) break;
    // Score every uncovered free sample by its distance (lower bound) to obstacles and regions.
    std::vector<double> score(num_free, -1.0);
    for (int s = 0; s < num_free; ++s) {
      if (covered[s]) continue;
      double v = obstacle_clearance[s];
      for (const Region& r : regions) v = std::min(v, r.polytope.MaxViolation(free[s]));
      score[s] = v;
    }
    const int want = std::min(options.seeds_per_round,
                              options.max_regions - static_cast<int>(regions.size()));
    std::vector<Seed> batch;
    for (int k = 0; k < want; ++k) {
      int best = -1;
      double best_value = 0.0;
      for (int s = 0; s < num_free; ++s) {
        if (score[s] <= 0.0) continue;
        double v = score[s];
        for (const Seed& chosen : batch) v = std::min(v, (free[s] - chosen.point).norm());
        if (v > best_value) {
          best = s;
          best_value = v;
        }
      }
      if (best < 0) break;
      batch.push_back(Seed{free[best], "auto"});
      score[best] = -1.0;
    }
    if (batch.empty()) break;
    add_regions(GrowAll(obstacles, bounds, batch, options.iris, threads));
    report();
  }
  return RegionSet(std::move(regions), options.min_overlap_depth);
}

}  // namespace clutterfly::regions
