// Environment benchmarks: loading the built-in courses (YAML and URDF), generating random fields
// and summarizing. "Smoke" variants run in ctest.

#include <string>

#include <benchmark/benchmark.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mesh_obstacles.h"
#include "clutterfly/environment/mission.h"
#include "clutterfly/environment/random_fields.h"

namespace {

namespace env = clutterfly::environment;

const char* const kCourses[] = {"forest", "walls", "poles11", "strings"};

void BM_LoadBuiltinYaml(benchmark::State& state) {
  const std::string name = kCourses[state.range(0)];
  for (auto _ : state) benchmark::DoNotOptimize(env::LoadEnvironment(name));
  state.SetLabel(name);
}

void BM_LoadUrdf(benchmark::State& state) {
  const std::string path = std::string(CLUTTERFLY_DATA_DIR) + "/courses/" + kCourses[state.range(0)] + ".urdf";
  for (auto _ : state) benchmark::DoNotOptimize(env::LoadEnvironment(path));
  state.SetLabel(kCourses[state.range(0)]);
}

void BM_RandomForest(benchmark::State& state) {
  env::RandomForestOptions o;
  o.num_poles = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(env::GenerateRandomForest(o));
}

void BM_RandomStringField(benchmark::State& state) {
  env::RandomStringFieldOptions o;
  o.num_strings = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(env::GenerateRandomStringField(o));
}

void BM_ValidateAndSummarize(benchmark::State& state) {
  const env::Environment e = env::LoadEnvironment(kCourses[state.range(0)]);
  for (auto _ : state) {
    env::ValidateEnvironment(e);
    benchmark::DoNotOptimize(env::SummarizeEnvironment(e));
  }
  state.SetLabel(kCourses[state.range(0)]);
}

// Meshes: reading data/meshes/room.obj and decomposing its two solids (the hollow room with its
// door, the table) at a tolerance of range(0) millimetres; range(1) = 1 turns the file by a fixed
// rotation first (no face parallel to an axis). Counters: pieces, largest concavity estimate.
void BM_DecomposeRoomMesh(benchmark::State& state) {
  const env::MeshFile file =
      env::ReadMeshFile(std::string(CLUTTERFLY_DATA_DIR) + "/meshes/room.obj", 1.0);
  clutterfly::geometry::TriangleMesh mesh = file.mesh;
  if (state.range(1) == 1) {
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    mesh.vertices = r * mesh.vertices;
  }
  env::LoadOptions options;
  options.decomposition_tolerance = 1e-3 * static_cast<double>(state.range(0));
  env::MeshDecompositionStats stats;
  for (auto _ : state) {
    benchmark::DoNotOptimize(env::MeshToObstacles("room", mesh, "room.obj", options, &stats));
  }
  state.counters["pieces"] = stats.pieces;
  state.counters["excess_mm"] = 1e3 * stats.max_excess;
  state.counters["triangles"] = static_cast<double>(mesh.triangles.size());
}

// A larger mesh: range(0) copies of room.obj's table side by side in one file's worth of
// triangles (separate solids), at 20 mm.
void BM_DecomposeTables(benchmark::State& state) {
  const env::MeshFile file =
      env::ReadMeshFile(std::string(CLUTTERFLY_DATA_DIR) + "/meshes/room.obj", 1.0);
  std::vector<int> first;
  const std::vector<clutterfly::geometry::TriangleMesh> parts =
      clutterfly::geometry::ConnectedComponents(file.mesh, &first);
  const clutterfly::geometry::TriangleMesh& table = parts.back();
  std::vector<clutterfly::geometry::TriangleMesh> copies(static_cast<std::size_t>(state.range(0)), table);
  std::vector<const clutterfly::geometry::TriangleMesh*> pointers;
  for (std::size_t i = 0; i < copies.size(); ++i) {
    copies[i].vertices.row(0).array() += 1.0 * static_cast<double>(i);
    pointers.push_back(&copies[i]);
  }
  const clutterfly::geometry::TriangleMesh mesh = clutterfly::geometry::MergeMeshes(pointers);
  env::LoadOptions options;
  env::MeshDecompositionStats stats;
  for (auto _ : state) {
    benchmark::DoNotOptimize(env::MeshToObstacles("tables", mesh, "tables", options, &stats));
  }
  state.counters["pieces"] = stats.pieces;
  state.counters["triangles"] = static_cast<double>(mesh.triangles.size());
}

void BM_Smoke_Load(benchmark::State& state) { BM_LoadBuiltinYaml(state); }
void BM_Smoke_DecomposeRoom(benchmark::State& state) { BM_DecomposeRoomMesh(state); }
void BM_Smoke_Urdf(benchmark::State& state) { BM_LoadUrdf(state); }
void BM_Smoke_Random(benchmark::State& state) { BM_RandomForest(state); }

BENCHMARK(BM_LoadBuiltinYaml)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LoadUrdf)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RandomForest)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RandomStringField)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ValidateAndSummarize)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DecomposeRoomMesh)
    ->ArgsProduct({{5, 10, 20, 50, 100}, {0, 1}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DecomposeTables)->Arg(1)->Arg(10)->Arg(40)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Smoke_DecomposeRoom)->Args({100, 0})->Iterations(1);
BENCHMARK(BM_Smoke_Load)->Arg(0);
BENCHMARK(BM_Smoke_Urdf)->Arg(0);
BENCHMARK(BM_Smoke_Random)->Arg(3);

}  // namespace

BENCHMARK_MAIN();
