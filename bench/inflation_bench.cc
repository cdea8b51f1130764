// Obstacle inflation: faces (the paper's) against bevel (environment/inflation.h) on the four
// courses, seeded random fields, and any YAML fields named in CLUTTERFLY_INFLATION_FIELDS
// (space separated; scripts/regression/make_fields.py writes some). Each benchmark times
// InflateObstacles() and reports, as counters:
//   planes, vertices  - summed over the inflated obstacles;
//   free              - fraction of the bounds' volume free (Monte Carlo, 100000 points, seed 1);
//   exact_free        - the same points judged by the exact offset (a point is blocked iff its
//                       exact distance to some obstacle, Wolfe's nearest point, is <= r);
// with r = the vehicle radius + the CLI's 1 cm tracking margin. BM_InflateSmoke is the ctest
// smoke run.

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "clutterfly/environment/inflation.h"
#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/primitives.h"
#include "clutterfly/environment/random_fields.h"
#include "clutterfly/geometry/closest_point.h"

namespace env = clutterfly::environment;

namespace {

constexpr double kTrackingMargin = 0.01;
constexpr int kSamples = 100000;

// A room of rotated boxes (as make_fields.py's 'boxes', in C++).
env::Environment Boxes(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  env::Environment e;
  e.name = "boxes_" + std::to_string(seed);
  e.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2.5, 1.5, 1.2));
  e.vehicle_radius = 0.06;
  for (int i = 0; i < 12; ++i) {
    const Eigen::Vector3d c(0.4 + 1.7 * u(rng), 1.5 * u(rng), 1.2 * u(rng));
    const Eigen::Vector3d s(0.05 + 0.35 * u(rng), 0.05 + 0.35 * u(rng), 0.05 + 0.35 * u(rng));
    const Eigen::Vector3d rpy(u(rng) - 0.5, u(rng) - 0.5, 6.2 * u(rng) - 3.1);
    e.obstacles.push_back(env::MakeBox("box_" + std::to_string(i), c, s, rpy));
  }
  return e;
}

std::vector<env::Environment> Fields() {
  std::vector<env::Environment> fields;
  for (const char* c : {"forest", "poles11", "strings", "walls"}) fields.push_back(env::LoadEnvironment(c));
  env::RandomForestOptions f;
  f.num_poles = 40;
  f.seed = 1;
  fields.push_back(env::GenerateRandomForest(f));
  fields.back().name = "random_forest_40";
  env::RandomStringFieldOptions s;
  s.num_strings = 40;
  s.seed = 1;
  fields.push_back(env::GenerateRandomStringField(s));
  fields.back().name = "random_strings_40";
  fields.push_back(Boxes(1));
  if (const char* extra = std::getenv("CLUTTERFLY_INFLATION_FIELDS")) {
    std::istringstream in(extra);
    std::string path;
    while (in >> path) {
      fields.push_back(env::LoadEnvironment(path));
      fields.back().name = path.substr(path.find_last_of('/') + 1);
    }
  }
  return fields;
}

struct Sample {
  std::vector<Eigen::Vector3d> points;
  std::vector<bool> exact_free;
};

Sample SampleBounds(const env::Environment& e, double r) {
  Sample s;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::AlignedBox3d> boxes;
  for (const auto& o : e.obstacles) {
    Eigen::AlignedBox3d b = o.hull.BoundingBox();
    boxes.emplace_back(b.min().array() - r, b.max().array() + r);
  }
  for (int i = 0; i < kSamples; ++i) {
    const Eigen::Vector3d x = e.bounds.min() + Eigen::Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(e.bounds.sizes());
    bool free = true;
    for (std::size_t k = 0; k < e.obstacles.size() && free; ++k) {
      if (!boxes[k].contains(x)) continue;
      free = clutterfly::geometry::ClosestPointInHull(e.obstacles[k].hull.vertices(), x).distance > r;
    }
    s.points.push_back(x);
    s.exact_free.push_back(free);
  }
  return s;
}

void Inflate(benchmark::State& state, const env::Environment& e, env::InflationOptions options) {
  const double r = e.vehicle_radius + kTrackingMargin;
  std::vector<env::Obstacle> inflated;
  for (auto _ : state) {
    inflated = env::InflateObstacles(e.obstacles, r, options);
    benchmark::DoNotOptimize(inflated);
  }
  double planes = 0, vertices = 0;
  for (const auto& o : inflated) {
    planes += o.halfspaces.num_faces();
    vertices += o.hull.num_vertices();
  }
  state.counters["obstacles"] = static_cast<double>(e.obstacles.size());
  state.counters["planes"] = planes;
  state.counters["vertices"] = vertices;
  if (state.range(0) == 0) return;  // the smoke run skips the Monte Carlo
  static std::map<std::string, Sample> samples;
  auto it = samples.find(e.name);
  if (it == samples.end()) it = samples.emplace(e.name, SampleBounds(e, r)).first;
  const Sample& s = it->second;
  int free = 0, exact = 0;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    bool f = true;
    for (const auto& o : inflated) {
      if (o.halfspaces.Contains(s.points[i])) {
        f = false;
        break;
      }
    }
    free += f;
    exact += s.exact_free[i];
  }
  state.counters["free"] = static_cast<double>(free) / kSamples;
  state.counters["exact_free"] = static_cast<double>(exact) / kSamples;
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  static const std::vector<env::Environment> fields = Fields();
  const std::vector<std::pair<std::string, env::InflationOptions>> methods = {
      {"faces", {env::InflationMethod::kFaces, 0.15}},
      {"bevel_0.15", {env::InflationMethod::kBevel, 0.15}},
      {"bevel_0.05", {env::InflationMethod::kBevel, 0.05}}};
  benchmark::RegisterBenchmark("BM_InflateSmoke/forest", [](benchmark::State& st) {
    Inflate(st, fields[0], env::InflationOptions{});
  })->Arg(0)->Unit(benchmark::kMicrosecond);
  for (const auto& e : fields) {
    for (const auto& [name, options] : methods) {
      const env::Environment* ep = &e;
      const env::InflationOptions o = options;
      benchmark::RegisterBenchmark(("BM_Inflate/" + e.name + "/" + name).c_str(),
                                   [ep, o](benchmark::State& st) { Inflate(st, *ep, o); })
          ->Arg(1)
          ->Unit(benchmark::kMicrosecond);
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
