// Geometry benchmarks: conversions, inflation, small LPs and nearest points over the strings
// course and a random field of 1000 obstacles. Every family has a "Smoke" variant on a tiny
// problem that ctest runs so the benchmark cannot rot.

#include <limits>
#include <random>
#include <vector>

#include <Eigen/Dense>
#include <benchmark/benchmark.h>

#include "clutterfly/environment/inflation.h"
#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/primitives.h"
#include "clutterfly/environment/random_fields.h"
#include "clutterfly/geometry/closest_point.h"
#include "clutterfly/geometry/hpolytope.h"
#include "clutterfly/geometry/lp.h"
#include "clutterfly/geometry/vpolytope.h"

namespace {

using clutterfly::environment::Obstacle;
namespace env = clutterfly::environment;
namespace geo = clutterfly::geometry;

// Obstacle sets by argument: 0 = one cube (smoke), 1 = the strings course (26 obstacles),
// 2 = random forest + string field of 1000 obstacles (500 each, seed 1).
const std::vector<Obstacle>& Obstacles(int which) {
  static const std::vector<Obstacle> cube = {
      env::MakeBox("cube", Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones())};
  static const std::vector<Obstacle> strings = env::LoadEnvironment("strings").obstacles;
  static const std::vector<Obstacle> field = [] {
    env::RandomForestOptions f;
    f.num_poles = 500;
    f.seed = 1;
    env::RandomStringFieldOptions s;
    s.num_strings = 500;
    s.seed = 1;
    std::vector<Obstacle> all = env::GenerateRandomForest(f).obstacles;
    const std::vector<Obstacle> more = env::GenerateRandomStringField(s).obstacles;
    all.insert(all.end(), more.begin(), more.end());
    return all;
  }();
  return which == 0 ? cube : which == 1 ? strings : field;
}

void SetObstacleCounters(benchmark::State& state, const std::vector<Obstacle>& obstacles) {
  state.counters["obstacles"] = static_cast<double>(obstacles.size());
  state.counters["per_obstacle"] = benchmark::Counter(
      static_cast<double>(obstacles.size()),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_VToH(benchmark::State& state) {
  const std::vector<Obstacle>& obstacles = Obstacles(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    for (const Obstacle& o : obstacles) benchmark::DoNotOptimize(o.hull.ToHPolytope());
  }
  SetObstacleCounters(state, obstacles);
}

void BM_HToV(benchmark::State& state) {
  const std::vector<Obstacle>& obstacles = Obstacles(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    for (const Obstacle& o : obstacles) benchmark::DoNotOptimize(o.halfspaces.ToVPolytope());
  }
  SetObstacleCounters(state, obstacles);
}

// Baseline for H -> V: enumerate every triple of faces, solve the 3 x 3 system and keep the
// feasible intersection points (what a direct implementation without qhull does).
Eigen::Matrix3Xd BruteForceVertices(const geo::HPolytope& H) {
  std::vector<Eigen::Vector3d> vertices;
  const int m = H.num_faces();
  for (int i = 0; i < m; ++i)
    for (int j = i + 1; j < m; ++j)
      for (int k = j + 1; k < m; ++k) {
        Eigen::Matrix3d M;
        M << H.A().row(i), H.A().row(j), H.A().row(k);
        const Eigen::PartialPivLU<Eigen::Matrix3d> lu(M);
        if (std::abs(lu.determinant()) < 1e-12) continue;
        const Eigen::Vector3d x = lu.solve(Eigen::Vector3d(H.b()[i], H.b()[j], H.b()[k]));
        if (H.MaxViolation(x) <= 1e-9) vertices.push_back(x);
      }
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(vertices.size()));
  for (std::size_t i = 0; i < vertices.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = vertices[i];
  return out;
}

void BM_HToVBruteForce(benchmark::State& state) {
  const std::vector<Obstacle>& obstacles = Obstacles(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    for (const Obstacle& o : obstacles) benchmark::DoNotOptimize(BruteForceVertices(o.halfspaces));
  }
  SetObstacleCounters(state, obstacles);
}

void BM_Inflate(benchmark::State& state) {
  const std::vector<Obstacle>& obstacles = Obstacles(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(env::InflateObstacles(obstacles, 0.06));
  SetObstacleCounters(state, obstacles);
}

// Building the obstacles from their primitives (qhull hull + facets), for scale.
void BM_MakeObstacles(benchmark::State& state) {
  const std::vector<Obstacle>& obstacles = Obstacles(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    for (const Obstacle& o : obstacles) benchmark::DoNotOptimize(env::MakeObstacle(o.name, o.hull.vertices()));
  }
  SetObstacleCounters(state, obstacles);
}

// Small LPs: the Chebyshev ball of a polytope with m faces tangent to the unit sphere.
geo::HPolytope TangentPolytope(int m) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::MatrixX3d A(m, 3);
  for (int i = 0; i < m; ++i) A.row(i) = Eigen::RowVector3d(n(rng), n(rng), n(rng)).normalized();
  return geo::HPolytope(A, Eigen::VectorXd::Ones(m));
}

void BM_ChebyshevBall(benchmark::State& state) {
  const geo::HPolytope H = TangentPolytope(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(H.ChebyshevBall());
  state.counters["faces"] = static_cast<double>(state.range(0));
}

void BM_IntersectsCourse(benchmark::State& state) {
  // Every pair of inflated obstacles of a set (one LP per pair).
  const std::vector<Obstacle> inflated =
      env::InflateObstacles(Obstacles(static_cast<int>(state.range(0))), 0.06);
  for (auto _ : state) {
    int count = 0;
    for (std::size_t i = 0; i < inflated.size(); ++i)
      for (std::size_t j = i + 1; j < inflated.size(); ++j)
        count += inflated[i].halfspaces.Intersects(inflated[j].halfspaces) ? 1 : 0;
    benchmark::DoNotOptimize(count);
  }
  state.counters["pairs"] = static_cast<double>(inflated.size() * (inflated.size() - 1) / 2);
}

// Nearest points: Wolfe on n random points vs the exact HPolytope::Distance (active set) on the
// hull's faces, and the brute-force subset enumeration as a baseline.
Eigen::Matrix3Xd Cloud(int n) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix3Xd P(3, n);
  for (int j = 0; j < n; ++j) P.col(j) = Eigen::Vector3d(3 + u(rng), u(rng), u(rng));
  return P;
}

void BM_MinimumNormPoint(benchmark::State& state) {
  const Eigen::Matrix3Xd P = Cloud(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(geo::MinimumNormPoint(P));
  state.counters["points"] = static_cast<double>(P.cols());
}

double BruteForceNearest(const Eigen::Matrix3Xd& P) {
  const int n = static_cast<int>(P.cols());
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    best = std::min(best, P.col(i).norm());
    for (int j = i + 1; j < n; ++j) {
      const Eigen::Vector3d d = P.col(j) - P.col(i);
      const double t = -P.col(i).dot(d) / d.squaredNorm();
      if (t > 0 && t < 1) best = std::min(best, (P.col(i) + t * d).norm());
      for (int k = j + 1; k < n; ++k) {
        Eigen::Matrix<double, 3, 2> E;
        E << d, P.col(k) - P.col(i);
        const Eigen::Vector2d w = (E.transpose() * E).ldlt().solve(-E.transpose() * P.col(i));
        if (w.minCoeff() > 0 && w.sum() < 1) best = std::min(best, (P.col(i) + E * w).norm());
      }
    }
  }
  return best;
}

void BM_MinimumNormPointBruteForce(benchmark::State& state) {
  const Eigen::Matrix3Xd P = Cloud(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(BruteForceNearest(P));
  state.counters["points"] = static_cast<double>(P.cols());
}

void BM_HPolytopeDistance(benchmark::State& state) {
  const geo::HPolytope H = geo::VPolytope(Cloud(static_cast<int>(state.range(0)))).ToHPolytope();
  for (auto _ : state) benchmark::DoNotOptimize(H.Distance(Eigen::Vector3d::Zero()));
  state.counters["faces"] = H.num_faces();
}

void BM_Smoke_VToH(benchmark::State& state) { BM_VToH(state); }
void BM_Smoke_HToV(benchmark::State& state) { BM_HToV(state); }
void BM_Smoke_Inflate(benchmark::State& state) { BM_Inflate(state); }
void BM_Smoke_Lp(benchmark::State& state) { BM_ChebyshevBall(state); }
void BM_Smoke_Wolfe(benchmark::State& state) { BM_MinimumNormPoint(state); }

BENCHMARK(BM_VToH)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HToV)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HToVBruteForce)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Inflate)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MakeObstacles)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ChebyshevBall)->Arg(10)->Arg(100)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IntersectsCourse)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MinimumNormPoint)->Arg(10)->Arg(30)->Arg(1000)->Arg(100000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MinimumNormPointBruteForce)->Arg(10)->Arg(30)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HPolytopeDistance)->Arg(30)->Arg(1000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Smoke_VToH)->Arg(0);
BENCHMARK(BM_Smoke_HToV)->Arg(0);
BENCHMARK(BM_Smoke_Inflate)->Arg(0);
BENCHMARK(BM_Smoke_Lp)->Arg(8);
BENCHMARK(BM_Smoke_Wolfe)->Arg(8);

}  // namespace

BENCHMARK_MAIN();
