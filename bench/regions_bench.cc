// Free-space segmentation benchmarks (bench/results/regions.md has the figures):
//  (a) BM_Mvie*: the ellipsoid step alone, 8 to 1024 faces, cold (Chebyshev LP, analytic
//      centre, Dikin start) and warm (from a ball at an interior point, as IRIS starts);
//  (b) BM_InflateRegionCubes: one region against the obstacle count with iris-distro's
//      protocol (+test/test_timing.m): n cubes of side 1/sqrt(n), centres uniform in [0, 10]^3,
//      seed at the centre (5, 5, 5), 10 trials (scenes) per n, cycled through in the timed loop;
//  (c) BM_SegmentCourse: the complete segmentation of each built-in course (inflation included)
//      on 2 threads; BM_RegionVolume compares IRIS with one pass of tangent planes on the same
//      seeds.
// Every family has a "Smoke" variant on a tiny problem that ctest runs so it cannot rot.

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <benchmark/benchmark.h>

#include "clutterfly/environment/environment.h"
#include "clutterfly/environment/loaders.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/geometry/vpolytope.h"
#include "clutterfly/regions/free_space_grid.h"
#include "clutterfly/regions/iris.h"
#include "clutterfly/regions/mvie.h"
#include "clutterfly/regions/seeding.h"

namespace {

namespace env = clutterfly::environment;
namespace geo = clutterfly::geometry;
namespace reg = clutterfly::regions;
using Eigen::Vector3d;

// ---- (a) the ellipsoid step ----

struct Faces {
  Eigen::MatrixX3d A;
  Eigen::VectorXd b;
};

// m tangent planes of spheres of radius 1 to 1.5 in random directions (m >= 8; redrawn until
// bounded), 10 instances per size.
const std::vector<Faces>& Polytopes(int m) {
  static std::vector<std::pair<int, std::vector<Faces>>> cache;
  for (const auto& [size, list] : cache) {
    if (size == m) return list;
  }
  std::mt19937 rng(static_cast<unsigned>(m));
  std::normal_distribution<double> normal(0, 1);
  std::uniform_real_distribution<double> offset(1.0, 1.5);
  std::vector<Faces> list;
  while (list.size() < 10) {
    Faces f{Eigen::MatrixX3d(m, 3), Eigen::VectorXd(m)};
    for (int i = 0; i < m; ++i) {
      f.A.row(i) = Vector3d(normal(rng), normal(rng), normal(rng)).normalized().transpose();
      f.b(i) = offset(rng);
    }
    if (reg::SolveMvie(f.A, f.b).status == reg::MvieStatus::kOptimal) list.push_back(f);
  }
  cache.emplace_back(m, list);
  return cache.back().second;
}

void BM_MvieCold(benchmark::State& state) {
  const std::vector<Faces>& list = Polytopes(static_cast<int>(state.range(0)));
  size_t k = 0;
  double iterations = 0;
  for (auto _ : state) {
    const reg::MvieResult r = reg::SolveMvie(list[k].A, list[k].b);
    iterations += r.iterations;
    benchmark::DoNotOptimize(r.log_det);
    k = (k + 1) % list.size();
  }
  state.counters["faces"] = static_cast<double>(state.range(0));
  state.counters["ipm_iterations"] = iterations / state.iterations();
}
BENCHMARK(BM_MvieCold)->RangeMultiplier(2)->Range(8, 1024)->Unit(benchmark::kMicrosecond);

// Warm start from the ball of radius 0.1 at the origin (inside every instance), as IRIS starts
// its first ellipsoid step from the seed ball.
void BM_MvieWarm(benchmark::State& state) {
  const std::vector<Faces>& list = Polytopes(static_cast<int>(state.range(0)));
  size_t k = 0;
  double iterations = 0;
  const Eigen::Matrix3d C0 = 0.1 * Eigen::Matrix3d::Identity();
  for (auto _ : state) {
    const reg::MvieResult r = reg::SolveMvie(list[k].A, list[k].b, C0, Vector3d::Zero());
    iterations += r.iterations;
    benchmark::DoNotOptimize(r.log_det);
    k = (k + 1) % list.size();
  }
  state.counters["faces"] = static_cast<double>(state.range(0));
  state.counters["ipm_iterations"] = iterations / state.iterations();
}
BENCHMARK(BM_MvieWarm)->RangeMultiplier(2)->Range(8, 1024)->Unit(benchmark::kMicrosecond);

// The IRIS setting: 1e-6 relative-volume tolerance, warm start.
void BM_MvieWarmIrisTolerance(benchmark::State& state) {
  const std::vector<Faces>& list = Polytopes(static_cast<int>(state.range(0)));
  reg::MvieOptions options;
  options.tolerance = reg::IrisOptions{}.mvie.tolerance;
  size_t k = 0;
  const Eigen::Matrix3d C0 = 0.1 * Eigen::Matrix3d::Identity();
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        reg::SolveMvie(list[k].A, list[k].b, C0, Vector3d::Zero(), options).log_det);
    k = (k + 1) % list.size();
  }
  state.counters["faces"] = static_cast<double>(state.range(0));
}
BENCHMARK(BM_MvieWarmIrisTolerance)->Arg(32)->Unit(benchmark::kMicrosecond);

void BM_MvieCold_Smoke(benchmark::State& state) {
  const std::vector<Faces>& list = Polytopes(8);
  for (auto _ : state) benchmark::DoNotOptimize(reg::SolveMvie(list[0].A, list[0].b).log_det);
}
BENCHMARK(BM_MvieCold_Smoke);

// ---- (b) one region against the obstacle count (iris-distro's protocol) ----

env::Obstacle Cube(const std::string& name, const Vector3d& center, double side) {
  Eigen::Matrix3Xd V(3, 8);
  for (int k = 0; k < 8; ++k) {
    V.col(k) = center + 0.5 * side * Vector3d(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1);
  }
  env::Obstacle o;
  o.name = name;
  o.hull = geo::VPolytope(V);
  o.halfspaces = geo::HPolytope::FromBox(
      Eigen::AlignedBox3d(center - Vector3d::Constant(0.5 * side),
                          center + Vector3d::Constant(0.5 * side)));
  return o;
}

const Eigen::AlignedBox3d kCubeBounds(Vector3d::Zero(), Vector3d::Constant(10.0));
const Vector3d kCubeSeed(5, 5, 5);

// Trial `trial` of n cubes; a cube that would contain the seed is redrawn.
std::vector<env::Obstacle> CubeScene(int n, int trial) {
  std::mt19937 rng(1000003u * static_cast<unsigned>(n) + static_cast<unsigned>(trial));
  std::uniform_real_distribution<double> u(0.0, 10.0);
  const double side = 1.0 / std::sqrt(static_cast<double>(n));
  std::vector<env::Obstacle> out;
  out.reserve(n);
  while (static_cast<int>(out.size()) < n) {
    const Vector3d c(u(rng), u(rng), u(rng));
    if (((c - kCubeSeed).cwiseAbs().array() <= 0.5 * side + 1e-9).all()) continue;
    out.push_back(Cube("cube_" + std::to_string(out.size()), c, side));
  }
  return out;
}

const std::vector<reg::ObstacleSet>& CubeSets(int n) {
  static std::vector<std::pair<int, std::vector<reg::ObstacleSet>>> cache;
  for (const auto& [size, list] : cache) {
    if (size == n) return list;
  }
  std::vector<reg::ObstacleSet> list;
  for (int trial = 0; trial < 10; ++trial) list.emplace_back(CubeScene(n, trial));
  cache.emplace_back(n, std::move(list));
  return cache.back().second;
}

void BM_InflateRegionCubes(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<reg::ObstacleSet>& sets = CubeSets(n);
  size_t k = 0;
  double iterations = 0, planes = 0, faces = 0, mvie = 0, closest = 0, culled = 0;
  for (auto _ : state) {
    const reg::IrisResult r = reg::InflateRegion(sets[k], kCubeBounds, kCubeSeed);
    iterations += r.iterations;
    planes += r.statistics.planes;
    faces += r.polytope.num_faces();
    mvie += r.statistics.mvie_iterations;
    closest += r.statistics.closest_points;
    culled += r.statistics.box_culled;
    k = (k + 1) % sets.size();
  }
  const double runs = static_cast<double>(state.iterations());
  state.counters["obstacles"] = n;
  state.counters["iris_iterations"] = iterations / runs;
  state.counters["planes"] = planes / runs;
  state.counters["faces"] = faces / runs;
  state.counters["mvie_iterations"] = mvie / runs;
  state.counters["closest_points"] = closest / runs;
  state.counters["box_culled"] = culled / runs;
}
BENCHMARK(BM_InflateRegionCubes)
    ->RangeMultiplier(10)
    ->Range(10, 100000)
    ->Unit(benchmark::kMillisecond);

// The same, with the ObstacleSet preparation (copying vertices, spheres, boxes) inside the
// timed loop, as the std::vector<Obstacle> overload does it.
void BM_InflateRegionCubesWithSetup(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::vector<std::vector<env::Obstacle>> scenes;
  for (int trial = 0; trial < 10; ++trial) scenes.push_back(CubeScene(n, trial));
  size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(reg::InflateRegion(scenes[k], kCubeBounds, kCubeSeed).iterations);
    k = (k + 1) % scenes.size();
  }
  state.counters["obstacles"] = n;
}
BENCHMARK(BM_InflateRegionCubesWithSetup)
    ->RangeMultiplier(10)
    ->Range(100, 100000)
    ->Unit(benchmark::kMillisecond);

void BM_InflateRegionCubes_Smoke(benchmark::State& state) {
  const std::vector<reg::ObstacleSet>& sets = CubeSets(10);
  for (auto _ : state) {
    benchmark::DoNotOptimize(reg::InflateRegion(sets[0], kCubeBounds, kCubeSeed).iterations);
  }
}
BENCHMARK(BM_InflateRegionCubes_Smoke);

// ---- (c) complete segmentation of the courses ----

const char* const kCourses[] = {"forest", "walls", "poles11", "strings"};

const env::Environment& Course(int i) {
  static const std::vector<env::Environment> courses = [] {
    std::vector<env::Environment> out;
    for (const char* name : kCourses) out.push_back(env::LoadEnvironment(name));
    return out;
  }();
  return courses.at(i);
}

void BM_SegmentCourse(benchmark::State& state) {
  const env::Environment& course = Course(static_cast<int>(state.range(0)));
  reg::SegmentationOptions options;
  options.num_threads = static_cast<int>(state.range(1));
  reg::SegmentationResult r;
  for (auto _ : state) {
    r = reg::SegmentFreeSpaceWithReport(course, options);
    benchmark::DoNotOptimize(r.coverage);
  }
  state.SetLabel(course.name);
  state.counters["regions"] = r.regions.size();
  state.counters["repair"] = r.repair_regions;
  state.counters["coverage"] = r.coverage;
  state.counters["connected"] = r.route_connected ? 1 : 0;
  state.counters["overlaps"] = static_cast<double>(r.regions.overlaps().size());
}
BENCHMARK(BM_SegmentCourse)
    ->ArgsProduct({{0, 1, 2, 3}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_SegmentCourse_Smoke(benchmark::State& state) {
  reg::SegmentationOptions options;
  options.max_regions = 3;
  options.samples = 200;
  for (auto _ : state) {
    benchmark::DoNotOptimize(reg::SegmentFreeSpaceWithReport(Course(0), options).coverage);
  }
}
BENCHMARK(BM_SegmentCourse_Smoke)->Unit(benchmark::kMillisecond);

// Region volume on the seeds of the course's segmentation: IRIS against one pass of tangent
// planes around the seed (no ellipsoid iterations). Timed: both, for every seed.
void RegionVolume(benchmark::State& state, int course_index, int max_seeds) {
  const env::Environment& course = Course(course_index);
  const auto inflated = env::InflateObstacles(course.obstacles, course.vehicle_radius);
  const reg::RegionSet set = reg::SegmentFreeSpaceWithReport(course).regions;
  double iris_polytope = 0, iris_ellipsoid = 0, single_polytope = 0, single_ellipsoid = 0;
  const int n = std::min(set.size(), max_seeds);
  for (auto _ : state) {
    iris_polytope = iris_ellipsoid = single_polytope = single_ellipsoid = 0;
    for (int i = 0; i < n; ++i) {
      const Vector3d seed = set.region(i).seed;
      const reg::IrisResult iris = reg::InflateRegion(inflated, course.bounds, seed);
      reg::IrisOptions one;
      one.max_iterations = 1;
      const reg::IrisResult single = reg::InflateRegion(inflated, course.bounds, seed, one);
      iris_polytope += iris.polytope.Volume();
      iris_ellipsoid += iris.ellipsoid.Volume();
      single_polytope += single.polytope.Volume();
      single_ellipsoid += single.ellipsoid.Volume();
    }
  }
  state.SetLabel(course.name);
  state.counters["seeds"] = n;
  state.counters["iris_polytope_m3"] = iris_polytope;
  state.counters["single_polytope_m3"] = single_polytope;
  state.counters["polytope_ratio"] = iris_polytope / single_polytope;
  state.counters["iris_ellipsoid_m3"] = iris_ellipsoid;
  state.counters["single_ellipsoid_m3"] = single_ellipsoid;
  state.counters["ellipsoid_ratio"] = iris_ellipsoid / single_ellipsoid;
}

void BM_RegionVolume(benchmark::State& state) {
  RegionVolume(state, static_cast<int>(state.range(0)), 1000);
}
BENCHMARK(BM_RegionVolume)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

void BM_RegionVolume_Smoke(benchmark::State& state) { RegionVolume(state, 0, 1); }
BENCHMARK(BM_RegionVolume_Smoke)->Unit(benchmark::kMillisecond);

// ---- (d) big maps: one region against the map size at a fixed density, tree against scan ----

// n cubes of side 0.3 m, centres uniform in a cube of n m^3 (one obstacle per cubic metre
// whatever n: 21.5 m on a side at 10^4, 100 m at 10^6), already inflated; a cube holding the
// centre is redrawn. Built straight into an ObstacleSet (exact half-spaces, no hulls).
const reg::ObstacleSet& FieldSet(int n) {
  static std::vector<std::pair<int, std::unique_ptr<reg::ObstacleSet>>> cache;
  for (const auto& [size, set] : cache) {
    if (size == n) return *set;
  }
  const double side = std::cbrt(static_cast<double>(n));
  const Vector3d middle = Vector3d::Constant(0.5 * side);
  std::mt19937 rng(77u + static_cast<unsigned>(n));
  std::uniform_real_distribution<double> u(0.0, side);
  std::vector<env::Obstacle> cubes;
  cubes.reserve(n);
  while (static_cast<int>(cubes.size()) < n) {
    const Vector3d c(u(rng), u(rng), u(rng));
    if (((c - middle).cwiseAbs().array() <= 0.15 + 1e-9).all()) continue;
    cubes.push_back(Cube("c" + std::to_string(cubes.size()), c, 0.3));
  }
  cache.emplace_back(n, std::make_unique<reg::ObstacleSet>(cubes));
  return *cache.back().second;
}

// Seeds: the centre and 9 free points within 2 m of it (same for both traversals).
std::vector<Vector3d> FieldSeeds(const reg::ObstacleSet& set, int n) {
  const double side = std::cbrt(static_cast<double>(n));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::vector<Vector3d> seeds{Vector3d::Constant(0.5 * side)};
  while (seeds.size() < 10) {
    const Vector3d p = Vector3d::Constant(0.5 * side) + Vector3d(u(rng), u(rng), u(rng));
    if (set.ClearanceBound(p) > 0.05) seeds.push_back(p);
  }
  return seeds;
}

// Args: obstacles, tree (1) or linear scan (0).
void BM_RegionBigField(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const reg::ObstacleSet& set = FieldSet(n);
  const double side = std::cbrt(static_cast<double>(n));
  const Eigen::AlignedBox3d bounds(Vector3d::Zero(), Vector3d::Constant(side));
  const std::vector<Vector3d> seeds = FieldSeeds(set, n);
  reg::IrisOptions options;
  options.spatial_index = state.range(1) != 0;
  size_t k = 0;
  double bounded = 0, nodes = 0, planes = 0, faces = 0;
  for (auto _ : state) {
    const reg::IrisResult r = reg::InflateRegion(set, bounds, seeds[k], options);
    bounded += static_cast<double>(r.statistics.obstacles_bounded);
    nodes += static_cast<double>(r.statistics.nodes_visited);
    planes += r.statistics.planes;
    faces += r.polytope.num_faces();
    k = (k + 1) % seeds.size();
  }
  const double runs = static_cast<double>(state.iterations());
  state.SetLabel(options.spatial_index ? "tree" : "linear scan");
  state.counters["obstacles"] = n;
  state.counters["bounded"] = bounded / runs;
  state.counters["nodes"] = nodes / runs;
  state.counters["planes"] = planes / runs;
  state.counters["faces"] = faces / runs;
}
BENCHMARK(BM_RegionBigField)
    ->ArgsProduct({{10000, 100000, 1000000}, {0, 1}})
    ->Unit(benchmark::kMillisecond);

// Building the ObstacleSet (vertices, spheres, boxes, half-spaces, the tree) from obstacles.
void BM_ObstacleSetBuild(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::mt19937 rng(3);
  const double side = std::cbrt(static_cast<double>(n));
  std::uniform_real_distribution<double> u(0.0, side);
  std::vector<env::Obstacle> cubes;
  for (int i = 0; i < n; ++i) cubes.push_back(Cube("c", Vector3d(u(rng), u(rng), u(rng)), 0.3));
  for (auto _ : state) benchmark::DoNotOptimize(reg::ObstacleSet(cubes).size());
  state.counters["obstacles"] = n;
}
BENCHMARK(BM_ObstacleSetBuild)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond);

// ---- (e) segmentation against the obstacles near the route ----

// A route 20 m long along x at (y, z) = (0, 1.5) through a corridor box [0, 20] x [-2, 2] x
// [0, 3] holding `near` cubes of side 0.15 m (uniform), and `total - near` cubes of the same size
// outside it, at one per 0.5 m^3, in a slab around the corridor 3 m high (the far part of the
// map). Bounds: the corridor grown by 1 m (the segmentation sees the route's neighbourhood and a
// band of the far obstacles); the ObstacleSet holds them all.
struct RouteScene {
  std::vector<env::Obstacle> obstacles;
  std::unique_ptr<reg::ObstacleSet> set;
  Eigen::AlignedBox3d bounds;
  std::vector<reg::Seed> seeds;
};

const RouteScene& RouteField(int near, int total) {
  static std::vector<std::pair<std::pair<int, int>, std::unique_ptr<RouteScene>>> cache;
  for (const auto& [key, scene] : cache) {
    if (key == std::make_pair(near, total)) return *scene;
  }
  auto scene = std::make_unique<RouteScene>();
  const Eigen::AlignedBox3d corridor(Vector3d(0, -2, 0), Vector3d(20, 2, 3));
  std::mt19937 rng(11u + static_cast<unsigned>(near) * 7919u + static_cast<unsigned>(total));
  std::uniform_real_distribution<double> cx(0, 20), cy(-2, 2), cz(0, 3);
  const Vector3d start(0.5, 0, 1.5), goal(19.5, 0, 1.5);
  auto clear_of_ends = [&](const Vector3d& c) {
    return (c - start).norm() > 0.5 && (c - goal).norm() > 0.5;
  };
  while (static_cast<int>(scene->obstacles.size()) < near) {
    const Vector3d c(cx(rng), cy(rng), cz(rng));
    if (clear_of_ends(c)) scene->obstacles.push_back(Cube("n", c, 0.15));
  }
  // The far ones: a square slab around the corridor with room for them at 0.5 m^3 each.
  const int far = total - near;
  const double area = 0.5 * far / 3.0 + corridor.sizes().head<2>().prod();
  const double half = 0.5 * std::sqrt(area);
  std::uniform_real_distribution<double> fx(10 - half, 10 + half), fy(-half, half);
  const Eigen::AlignedBox3d grown(corridor.min() - Vector3d(0.2, 0.2, 0), corridor.max() + Vector3d(0.2, 0.2, 0));
  while (static_cast<int>(scene->obstacles.size()) < total) {
    const Vector3d c(fx(rng), fy(rng), cz(rng));
    if (!grown.contains(c)) scene->obstacles.push_back(Cube("f", c, 0.15));
  }
  scene->bounds = Eigen::AlignedBox3d(corridor.min() - Vector3d(1, 1, 0), corridor.max() + Vector3d(1, 1, 0));
  scene->seeds = {{start, "start"}, {goal, "goal"}};
  scene->set = std::make_unique<reg::ObstacleSet>(scene->obstacles);
  cache.emplace_back(std::make_pair(near, total), std::move(scene));
  return *cache.back().second;
}

// Args: near, total, tree (1) or linear scan (0) in IRIS. One thread; the ObstacleSet (and its
// tree) is prepared once outside the timed loop (BM_ObstacleSetBuild times that).
void BM_SegmentNearRoute(benchmark::State& state) {
  const RouteScene& scene =
      RouteField(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  reg::SegmentationOptions options;
  options.num_threads = 1;
  options.iris.spatial_index = state.range(2) != 0;
  reg::SegmentationResult r;
  for (auto _ : state) {
    r = reg::SegmentFreeSpaceWithReport(*scene.set, scene.bounds, scene.seeds, options);
    benchmark::DoNotOptimize(r.coverage);
  }
  state.SetLabel(options.iris.spatial_index ? "tree" : "linear scan");
  state.counters["near"] = static_cast<double>(state.range(0));
  state.counters["total"] = static_cast<double>(state.range(1));
  state.counters["regions"] = r.regions.size();
  state.counters["connected"] = r.route_connected ? 1 : 0;
}
BENCHMARK(BM_SegmentNearRoute)
    ->ArgsProduct({{250, 500, 1000, 2000}, {100000}, {1}})
    ->ArgsProduct({{500}, {10000, 100000, 1000000}, {1}})
    ->Args({500, 100000, 0})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

void BM_SegmentNearRoute_Smoke(benchmark::State& state) {
  const RouteScene& scene = RouteField(20, 200);
  reg::SegmentationOptions options;
  options.num_threads = 1;
  options.max_regions = 4;
  options.samples = 200;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        reg::SegmentFreeSpaceWithReport(scene.obstacles, scene.bounds, scene.seeds, options).coverage);
  }
}
BENCHMARK(BM_SegmentNearRoute_Smoke)->Unit(benchmark::kMillisecond);

// ---- (f) a building floor from scripts/regression/building_yaml.py (file named by the environment
// variable CLUTTERFLY_BUILDING; skipped without it) ----

struct Building {
  std::unique_ptr<env::Environment> environment;
  std::unique_ptr<reg::ObstacleSet> set;
  double load_s{0}, inflate_s{0}, set_s{0};
};

// The building named by CLUTTERFLY_BUILDING, loaded, inflated (radius + the CLI's 1 cm tracking
// margin) and prepared once, each step timed; null without the variable.
const Building* LoadBuilding() {
  static Building b;
  const char* path = std::getenv("CLUTTERFLY_BUILDING");
  if (path == nullptr) return nullptr;
  if (!b.environment) {
    using Clock = std::chrono::steady_clock;
    auto seconds = [](Clock::time_point t0) {
      return std::chrono::duration<double>(Clock::now() - t0).count();
    };
    auto t0 = Clock::now();
    b.environment = std::make_unique<env::Environment>(env::LoadEnvironment(path));
    b.load_s = seconds(t0);
    t0 = Clock::now();
    const auto inflated =
        env::InflateObstacles(b.environment->obstacles, b.environment->vehicle_radius + 0.01);
    b.inflate_s = seconds(t0);
    t0 = Clock::now();
    b.set = std::make_unique<reg::ObstacleSet>(inflated);
    b.set_s = seconds(t0);
  }
  return &b;
}

// Args: tree (1) or linear scan (0). The load, the inflation and the ObstacleSet are timed once,
// outside the loop, and reported as counters (seconds, wall clock).
void BM_SegmentBuilding(benchmark::State& state) {
  const Building* b = LoadBuilding();
  if (b == nullptr) {
    state.SkipWithError("set CLUTTERFLY_BUILDING to a file written by scripts/regression/building_yaml.py");
    for (auto _ : state) {
    }
    return;
  }
  const env::Environment* building = b->environment.get();
  const reg::ObstacleSet* set = b->set.get();
  const double load_s = b->load_s, inflate_s = b->inflate_s, set_s = b->set_s;
  reg::SegmentationOptions options;
  options.num_threads = 1;
  options.iris.spatial_index = state.range(0) != 0;
  reg::SegmentationResult r;
  for (auto _ : state) {
    r = reg::SegmentFreeSpaceWithReport(*set, building->bounds, reg::SeedsOf(*building), options);
    benchmark::DoNotOptimize(r.coverage);
  }
  state.SetLabel(options.iris.spatial_index ? "tree" : "linear scan");
  state.counters["obstacles"] = set->size();
  state.counters["regions"] = r.regions.size();
  state.counters["repair"] = r.repair_regions;
  state.counters["connected"] = r.route_connected ? 1 : 0;
  state.counters["load_s"] = load_s;
  state.counters["inflate_s"] = inflate_s;
  state.counters["set_s"] = set_s;
}
BENCHMARK(BM_SegmentBuilding)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->Iterations(1);

// The route-connection grid over the whole building (grid_cells = 10^6, the default): building
// it (cell classification through the tree, components, clearance) and an A* path from start
// to goal, whose segments are then checked against every obstacle.
void BM_GridBuilding(benchmark::State& state) {
  const Building* b = LoadBuilding();
  if (b == nullptr) {
    state.SkipWithError("set CLUTTERFLY_BUILDING to a file written by scripts/regression/building_yaml.py");
    for (auto _ : state) {
    }
    return;
  }
  const env::Environment& e = *b->environment;
  std::vector<Vector3d> path;
  double cell = 0;
  for (auto _ : state) {
    const reg::FreeSpaceGrid grid(*b->set, e.bounds, 1000000);
    cell = grid.cell_size().maxCoeff();
    path = grid.Path(e.start, e.goal, [&](const Vector3d& p, const Vector3d& q) {
      // Cyrus-Beck clipping against the obstacles whose boxes meet the segment's box.
      bool free = true;
      b->set->tree().ForEachIntersecting(Eigen::AlignedBox3d(p.cwiseMin(q), p.cwiseMax(q)), [&](int j) {
        const geo::HPolytope& h = b->set->halfspaces(j);
        double t0 = 0, t1 = 1;
        for (int f = 0; f < h.num_faces() && t0 <= t1; ++f) {
          const double num = h.b()(f) - h.A().row(f).dot(p), den = h.A().row(f).dot(q - p);
          if (den == 0) {
            if (num < 0) t0 = 2;
          } else if (den > 0) {
            t1 = std::min(t1, num / den);
          } else {
            t0 = std::max(t0, num / den);
          }
        }
        free = free && t0 > t1;
      });
      return free;
    });
    benchmark::DoNotOptimize(path.size());
  }
  // Points along the path (21 per segment) inside an obstacle: must be 0.
  int hits = 0;
  for (size_t i = 0; i + 1 < path.size(); ++i) {
    for (int t = 0; t <= 20; ++t) {
      const Vector3d x = path[i] + (path[i + 1] - path[i]) * (t / 20.0);
      hits += b->set->ObstacleContaining(x) >= 0;
    }
  }
  double length = 0;
  for (size_t i = 0; i + 1 < path.size(); ++i) length += (path[i + 1] - path[i]).norm();
  state.counters["cell_m"] = cell;
  state.counters["path_m"] = length;
  state.counters["points_in_obstacles"] = hits;
}
BENCHMARK(BM_GridBuilding)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
