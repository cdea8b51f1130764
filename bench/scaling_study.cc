// Scaling study (issue 7, item 3): planning time per stage of planning::PlanThroughEnvironment
// against the number of obstacles (random forests and random string fields, 5 to 1000
// obstacles) and against the region budget (5 to 100 regions at a fixed field).
//
// Writes <out-dir>/scaling.md (tables, command, machine) and <svg-dir>/scaling.svg,
// <svg-dir>/scaling_regions.svg (log-log plots drawn by bench/svg_plot.h).
//
// Time: every run is timed with the process CPU clock and the wall clock. The pipeline reports
// the wall time of each stage; a sampler thread records the process CPU time (less its own)
// every millisecond during the run, and the CPU time of a stage is read off that record at the
// stage's wall-clock boundaries. Segmentation runs with one thread so that CPU time measures
// the work, whatever the load of the (shared) machine.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <time.h>

#include "clutterfly/environment/mission.h"
#include "clutterfly/environment/random_fields.h"
#include "clutterfly/planning/pipeline.h"
#include "clutterfly/regions/seeding.h"
#include "svg_plot.h"

namespace {

using namespace clutterfly;
using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------------------------------------
// Options.

struct StudyOptions {
  bool quick{false};
  std::string out_dir{"."};
  std::string svg_dir;  // empty: out_dir
  int seeds{3};
  int big_seeds{-1};  // seeds at or above `big_from` obstacles; -1: same as seeds
  int big_from{500};
  double time_limit{20.0};
  int extra_pieces{-1};  // PlannerOptions::extra_pieces_per_leg; -1: the planner's default
  std::vector<int> obstacle_counts{5, 10, 20, 50, 100, 200, 500, 1000};
  std::vector<int> region_budgets{5, 10, 20, 50, 100};
  int region_sweep_obstacles{100};
  std::vector<std::string> kinds{"forest", "strings"};
  bool obstacle_sweep{true};
  bool region_sweep{true};
  // Field sizing: the obstacle box grows so that the density stays fixed (see Describe()).
  double forest_density{10.0};   // poles per m^2 of footprint
  double string_density{10.0};   // strings per m^2 of cross-section
  std::vector<std::string> growths{"isotropic", "lateral"};  // obstacle sweep (see ObstacleBox())
  // Segmentation in the obstacle sweep.
  int max_regions{40};
  double regions_per_metre{20.0};  // if > 0: max_regions = max(max_regions, ceil(this * side))
  int samples{4000};
  double samples_per_cubic_metre{100.0};  // if > 0: samples = max(samples, this * volume)
  double coverage_target{0.8};
  int repair_regions{12};           // max_repair_regions
  double repair_fraction{0.5};      // if > 0: max_repair_regions = max(repair_regions, this * budget)
  // Segmentation in the region sweep (the budget must bind).
  double region_sweep_coverage{1.0};
  std::uint32_t first_seed{1};
  std::string command;
};

[[noreturn]] void Usage(int code) {
  std::fprintf(code == 0 ? stdout : stderr,
               "usage: scaling_study [--quick] [--out-dir DIR] [--svg-dir DIR] [--seeds N]\n"
               "                     [--big-seeds N] [--big-from N] [--time-limit S]\n"
               "                     [--extra-pieces N]\n"
               "                     [--obstacles 5,10,...] [--regions 5,10,...]\n"
               "                     [--region-sweep-obstacles N] [--kinds forest,strings]\n"
               "                     [--no-obstacle-sweep] [--no-region-sweep]\n"
               "                     [--forest-density D] [--string-density D]\n"
               "                     [--growth isotropic,lateral]\n"
               "                     [--max-regions N] [--regions-per-metre X]\n"
               "                     [--samples N] [--samples-per-m3 X] [--coverage F]\n"
               "                     [--repair-regions N] [--repair-fraction F] [--first-seed N]\n"
               "Writes OUT/scaling.md, SVG/scaling.svg and SVG/scaling_regions.svg.\n");
  std::exit(code);
}

std::vector<int> ParseInts(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(std::stoi(item));
  }
  return out;
}

std::vector<std::string> ParseWords(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

StudyOptions ParseOptions(int argc, char** argv) {
  StudyOptions o;
  for (int i = 0; i < argc; ++i) o.command += (i ? " " : "") + std::string(argv[i]);
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "scaling_study: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--help" || a == "-h") Usage(0);
      else if (a == "--quick") o.quick = true;
      else if (a == "--out-dir") o.out_dir = next();
      else if (a == "--svg-dir") o.svg_dir = next();
      else if (a == "--seeds") o.seeds = std::stoi(next());
      else if (a == "--big-seeds") o.big_seeds = std::stoi(next());
      else if (a == "--big-from") o.big_from = std::stoi(next());
      else if (a == "--time-limit") o.time_limit = std::stod(next());
      else if (a == "--extra-pieces") o.extra_pieces = std::stoi(next());
      else if (a == "--obstacles") o.obstacle_counts = ParseInts(next());
      else if (a == "--regions") o.region_budgets = ParseInts(next());
      else if (a == "--region-sweep-obstacles") o.region_sweep_obstacles = std::stoi(next());
      else if (a == "--kinds") o.kinds = ParseWords(next());
      else if (a == "--no-obstacle-sweep") o.obstacle_sweep = false;
      else if (a == "--no-region-sweep") o.region_sweep = false;
      else if (a == "--forest-density") o.forest_density = std::stod(next());
      else if (a == "--string-density") o.string_density = std::stod(next());
      else if (a == "--growth") o.growths = ParseWords(next());
      else if (a == "--max-regions") o.max_regions = std::stoi(next());
      else if (a == "--regions-per-metre") o.regions_per_metre = std::stod(next());
      else if (a == "--samples") o.samples = std::stoi(next());
      else if (a == "--samples-per-m3") o.samples_per_cubic_metre = std::stod(next());
      else if (a == "--coverage") o.coverage_target = std::stod(next());
      else if (a == "--repair-regions") o.repair_regions = std::stoi(next());
      else if (a == "--repair-fraction") o.repair_fraction = std::stod(next());
      else if (a == "--first-seed") o.first_seed = static_cast<std::uint32_t>(std::stoul(next()));
      else {
        std::fprintf(stderr, "scaling_study: unknown option %s\n", a.c_str());
        Usage(2);
      }
    } catch (const std::logic_error&) {
      std::fprintf(stderr, "scaling_study: bad value for %s\n", a.c_str());
      std::exit(2);
    }
  }
  if (o.quick) {
    o.obstacle_counts = {5, 10};
    o.region_budgets = {5};
    o.region_sweep_obstacles = 10;
    o.seeds = 1;
    o.big_seeds = 1;
    o.time_limit = std::min(o.time_limit, 5.0);
  }
  if (o.svg_dir.empty()) o.svg_dir = o.out_dir;
  for (const std::string& g : o.growths) {
    if (g != "isotropic" && g != "lateral") {
      std::fprintf(stderr, "scaling_study: --growth takes isotropic and/or lateral, not %s\n",
                   g.c_str());
      std::exit(2);
    }
  }
  if (o.big_seeds < 0) o.big_seeds = o.seeds;
  for (const std::string& k : o.kinds) {
    if (k != "forest" && k != "strings") {
      std::fprintf(stderr, "scaling_study: unknown field kind %s (forest, strings)\n", k.c_str());
      std::exit(2);
    }
  }
  if (o.seeds < 1 || o.big_seeds < 1 || !(o.time_limit > 0) || !(o.forest_density > 0) ||
      !(o.string_density > 0)) {
    std::fprintf(stderr, "scaling_study: --seeds, --time-limit and densities must be positive\n");
    std::exit(2);
  }
  return o;
}

// ---------------------------------------------------------------------------------------------
// CPU time.

double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Records (wall, process CPU less the sampler's own) every millisecond while alive.
class CpuSampler {
 public:
  CpuSampler() : t0_(Clock::now()), cpu0_(ProcessCpuSeconds()) {
    thread_ = std::thread([this] {
      while (!stop_.load()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        const double wall = std::chrono::duration<double>(Clock::now() - t0_).count();
        const double own = ThreadCpuSeconds();
        const double cpu = ProcessCpuSeconds() - cpu0_ - own;
        std::lock_guard<std::mutex> lock(mutex_);
        samples_.push_back({wall, cpu});
        own_ = own;
      }
    });
  }
  ~CpuSampler() { Stop(); }

  // Stops sampling; returns (wall, CPU) of the whole interval.
  std::pair<double, double> Stop() {
    if (thread_.joinable()) {
      const double wall = std::chrono::duration<double>(Clock::now() - t0_).count();
      const double cpu = ProcessCpuSeconds() - cpu0_;
      stop_.store(true);
      thread_.join();
      std::lock_guard<std::mutex> lock(mutex_);
      end_ = {wall, std::max(0.0, cpu - own_)};
      // Samples the thread took after the end was read do not belong to the interval.
      while (!samples_.empty() && samples_.back().first >= wall) samples_.pop_back();
      for (auto& s : samples_) s.second = std::min(s.second, end_.second);
      samples_.push_back(end_);
    }
    return end_;
  }

  // CPU seconds at wall time t since the start, interpolated linearly between samples.
  double CpuAt(double t) const {
    std::lock_guard<std::mutex> lock(mutex_);
    double w0 = 0.0, c0 = 0.0;
    for (const auto& [w, c] : samples_) {
      if (w >= t) {
        if (w <= w0) return c;
        return c0 + (c - c0) * (t - w0) / (w - w0);
      }
      w0 = w;
      c0 = c;
    }
    return c0;
  }

 private:
  Clock::time_point t0_;
  double cpu0_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::vector<std::pair<double, double>> samples_;
  double own_{0.0};
  std::pair<double, double> end_{0.0, 0.0};
  std::thread thread_;
};

// ---------------------------------------------------------------------------------------------
// Fields and runs.

// Stages in pipeline order; "layout" is the untimed part of PlanTrajectory before the
// assignment (region graph, piece layout, problem set-up).
const std::vector<std::string> kStages = {"inflation", "layout", "segmentation", "assignment",
                                          "polish", "certificate", "total"};
constexpr int kNumStages = 7;
// Stages shorter than this (wall seconds) are not split by the CPU record (see RunOne()).
constexpr double kShortStage = 2e-3;
enum StageIndex { kInflation, kLayout, kSegmentation, kAssignment, kPolish, kCertificate, kTotal };
// Plot/table order (pipeline order).
const std::vector<int> kStageOrder = {kInflation, kSegmentation, kLayout, kAssignment, kPolish,
                                      kCertificate, kTotal};

// The box the obstacles fill. "isotropic": a forest of n poles fills an L x L x 1 m box and a
// string field an L x L x L box, L = max(1 m, sqrt(n / density)), so the inflated obstacles
// cover a fixed fraction and the route (along x) grows as L. "lateral": the box is 1 m long
// along the route and grows across it (forest 1 x W x 1 m, W = max(1, n / density); strings
// 1 x W x W, W = max(1, sqrt(1 + 3 n / density) - 1), which keeps the strings' volume fraction
// of the isotropic 1 m cube), so the route stays 1 m long and the extra obstacles lie beside it.
Eigen::AlignedBox3d ObstacleBox(const std::string& kind, const std::string& growth, int n,
                                const StudyOptions& o) {
  const bool forest = kind == "forest";
  const double density = forest ? o.forest_density : o.string_density;
  if (growth == "isotropic") {
    const double L = std::max(1.0, std::sqrt(n / density));
    return Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d(L, L, forest ? 1.0 : L));
  }
  const double W = forest ? std::max(1.0, n / density)
                          : std::max(1.0, std::sqrt(1.0 + 3.0 * n / density) - 1.0);
  return Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d(1.0, W, forest ? 1.0 : W));
}

environment::Environment MakeField(const std::string& kind, const std::string& growth, int n,
                                   std::uint32_t seed, const StudyOptions& o) {
  if (kind == "forest") {
    environment::RandomForestOptions f;
    f.num_poles = n;
    f.region = ObstacleBox(kind, growth, n, o);
    f.seed = seed;
    return environment::GenerateRandomForest(f);
  }
  environment::RandomStringFieldOptions s;
  s.num_strings = n;
  s.region = ObstacleBox(kind, growth, n, o);
  s.seed = seed;
  return environment::GenerateRandomStringField(s);
}

struct Run {
  std::string sweep;  // "obstacles" or "regions"
  std::string kind;
  std::string growth;
  int obstacles{0};
  Eigen::Vector3d box{0, 0, 0};  // size of the obstacle box
  int budget{0};
  int samples{0};
  std::uint32_t seed{0};
  // Outcome.
  std::string status;
  bool certified{false};
  bool hit_time_limit{false};
  bool polished{false};
  std::string note;
  int regions{0}, pieces{0}, binaries{0}, nodes{0};
  double gap{0.0};
  double wall[kNumStages]{};
  double cpu[kNumStages]{};
};

Run RunOne(const std::string& sweep, const std::string& kind, const std::string& growth, int n,
           std::uint32_t seed, int budget, int samples, double coverage, const StudyOptions& o) {
  Run r;
  r.sweep = sweep;
  r.kind = kind;
  r.growth = growth;
  r.obstacles = n;
  r.budget = budget;
  r.samples = samples;
  r.seed = seed;
  environment::Environment env = MakeField(kind, growth, n, seed, o);
  r.box = ObstacleBox(kind, growth, n, o).sizes();
  planning::PipelineOptions po;
  po.segmentation.num_threads = 1;
  po.segmentation.max_regions = budget;
  po.segmentation.samples = samples;
  po.segmentation.coverage_target = coverage;
  po.segmentation.random_seed = seed;
  po.segmentation.max_repair_regions =
      o.repair_fraction > 0
          ? std::max(o.repair_regions, static_cast<int>(std::ceil(o.repair_fraction * budget)))
          : o.repair_regions;
  po.planner.time_limit = o.time_limit;
  if (o.extra_pieces >= 0) po.planner.extra_pieces_per_leg = o.extra_pieces;
  try {
    environment::ValidateEnvironment(env);
  } catch (const std::invalid_argument& e) {
    r.status = "invalid";
    r.note = e.what();
    return r;
  }
  planning::PipelineResult res;
  std::pair<double, double> whole;
  CpuSampler sampler;
  try {
    res = planning::PlanThroughEnvironment(env, po);
    whole = sampler.Stop();
  } catch (const std::exception& e) {
    whole = sampler.Stop();
    r.status = "exception";
    r.note = e.what();
    r.wall[kTotal] = whole.first;
    r.cpu[kTotal] = whole.second;
    return r;
  }
  const planning::PlanStatistics& st = res.plan.stats;
  r.status = planning::ToString(res.plan.status);
  r.certified = res.plan.status == planning::PlanStatus::kOptimal ||
                res.plan.status == planning::PlanStatus::kFeasible;
  r.hit_time_limit = st.assignment.seconds >= o.time_limit;
  r.polished = st.polish.polished;
  r.regions = static_cast<int>(res.regions.size());
  r.pieces = st.num_pieces;
  r.binaries = st.assignment.binaries;
  r.nodes = st.assignment.nodes;
  r.gap = r.certified ? st.assignment.gap : std::numeric_limits<double>::quiet_NaN();
  if (res.plan.disconnection != planning::Disconnection::kNone) {
    // Why the regions do not connect the route: the same segmentation again (the pipeline drops
    // its report), outside the timed call.
    const regions::SegmentationResult seg = regions::SegmentFreeSpaceWithReport(
        res.inflated_obstacles, env.bounds, regions::SeedsOf(env), po.segmentation);
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "segmentation: route %s, coverage %.2f, regions %d explicit + %d coverage + %d "
                  "repair (repair cap %d); ",
                  seg.route_connected ? "connected" : "NOT connected", seg.coverage,
                  seg.explicit_regions, seg.heuristic_regions, seg.repair_regions,
                  po.segmentation.max_repair_regions);
    r.note = buf + res.plan.message;
  } else if (!r.certified) {
    r.note = res.plan.message;
  } else if (!st.polish.polished && !st.polish.message.empty()) {
    r.note = st.polish.message;
  }
  if (res.plan.status == planning::PlanStatus::kFeasible && !r.hit_time_limit) {
    // Neither the time nor the node limit: the branch-and-bound ended with relaxations that
    // failed, whose parents' bounds it keeps (optimization/branch_and_bound.h).
    r.note = "gap left by failed relaxations (no limit reached)" +
             (r.note.empty() ? std::string() : "; " + r.note);
  }
  // Wall-clock boundaries of the stages, relative to the start of the call. The planner's
  // stages are consecutive and end with the call; what precedes the assignment is the layout.
  const double total = whole.first;
  const double b_infl = std::min(res.inflation_seconds, total);
  const double b_seg = std::min(b_infl + res.segmentation_seconds, total);
  const double b_cert = std::max(b_seg, total - st.certificate_seconds);
  const double b_polish = std::max(b_seg, b_cert - st.polish.seconds);
  const double b_assign = std::max(b_seg, b_polish - st.assignment.seconds);
  const double bounds[6] = {0.0, b_infl, b_seg, b_assign, b_polish, b_cert};
  const int stage_of[5] = {kInflation, kSegmentation, kLayout, kAssignment, kPolish};
  for (int k = 0; k < 5; ++k) {
    r.wall[stage_of[k]] = bounds[k + 1] - bounds[k];
    r.cpu[stage_of[k]] = sampler.CpuAt(bounds[k + 1]) - sampler.CpuAt(bounds[k]);
  }
  r.wall[kCertificate] = total - b_cert;
  r.cpu[kCertificate] = whole.second - sampler.CpuAt(b_cert);
  r.wall[kTotal] = total;
  r.cpu[kTotal] = whole.second;
  for (double& c : r.cpu) c = std::max(0.0, c);
  // The pipeline runs on one thread here (checked: the call's CPU time does not exceed its wall
  // time), so no stage can use more CPU than wall time; the sampled record can say so for
  // stages shorter than its 1 ms step.
  if (whole.second <= whole.first) {
    for (int k = 0; k < kNumStages; ++k) r.cpu[k] = std::min(r.cpu[k], r.wall[k]);
  }
  // Under two steps of the record the interpolated split is mostly noise: such a stage gets its
  // wall time times the CPU share of the whole call.
  const double share = whole.first > 0 ? std::min(1.0, whole.second / whole.first) : 1.0;
  for (int k = 0; k < kTotal; ++k) {
    if (r.wall[k] < kShortStage) r.cpu[k] = r.wall[k] * share;
  }
  return r;
}

// ---------------------------------------------------------------------------------------------
// Summaries.

double Median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

struct Group {
  std::string kind;
  std::string growth;
  int x{0};  // obstacles or budget
  std::vector<const Run*> runs;
};

std::vector<Group> GroupRuns(const std::vector<Run>& runs, const std::string& sweep) {
  std::vector<Group> groups;
  for (const Run& r : runs) {
    if (r.sweep != sweep) continue;
    const int x = sweep == "obstacles" ? r.obstacles : r.budget;
    auto it = std::find_if(groups.begin(), groups.end(),
                           [&](const Group& g) {
                             return g.kind == r.kind && g.growth == r.growth && g.x == x;
                           });
    if (it == groups.end()) {
      groups.push_back(Group{r.kind, r.growth, x, {}});
      it = groups.end() - 1;
    }
    it->runs.push_back(&r);
  }
  return groups;
}

// Median over the runs that reached the stage (a run that stopped earlier did not run it: its
// zero would pull the median down); the total is over all runs.
double GroupStageMedian(const Group& g, int stage, bool cpu) {
  std::vector<double> v;
  for (const Run* r : g.runs) {
    if (stage != kTotal && !(r->wall[stage] > 0)) continue;
    v.push_back(cpu ? r->cpu[stage] : r->wall[stage]);
  }
  return Median(v);
}

// Median total over the runs that returned a certified trajectory (NaN if none did).
double GroupCertifiedTotal(const Group& g, bool cpu) {
  std::vector<double> v;
  for (const Run* r : g.runs) {
    if (r->certified) v.push_back(cpu ? r->cpu[kTotal] : r->wall[kTotal]);
  }
  return Median(v);
}

std::string StatusCounts(const Group& g) {
  std::map<std::string, int> counts;
  int limit = 0;
  for (const Run* r : g.runs) {
    ++counts[r->status];
    if (r->hit_time_limit) ++limit;
  }
  std::string s;
  for (const auto& [k, v] : counts) s += (s.empty() ? "" : ", ") + std::to_string(v) + " " + k;
  if (limit) s += " (" + std::to_string(limit) + " at the time limit)";
  return s;
}

std::string Fmt(double v, const char* f = "%.3g") {
  if (!std::isfinite(v)) return "-";
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string Seconds(double v) {
  if (!std::isfinite(v)) return "-";
  if (v < 1e-3) return Fmt(v * 1e6, "%.0f us");
  if (v < 1.0) return Fmt(v * 1e3, "%.1f ms");
  return Fmt(v, "%.2f s");
}

// Least-squares slope of log(y) against log(x) over the points with x in [lo, hi] and y > 0.
double LogLogSlope(const std::vector<std::pair<double, double>>& pts, double lo, double hi) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (const auto& [x, y] : pts) {
    if (x < lo || x > hi || !(y > 0) || !std::isfinite(y)) continue;
    const double lx = std::log(x), ly = std::log(y);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
    ++n;
  }
  if (n < 2) return std::numeric_limits<double>::quiet_NaN();
  const double d = n * sxx - sx * sx;
  return d > 0 ? (n * sxy - sx * sy) / d : std::numeric_limits<double>::quiet_NaN();
}

// ---------------------------------------------------------------------------------------------
// Machine description.

std::string ReadFirstLine(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto p = line.find(':');
      return p == std::string::npos ? line : line.substr(p + 2);
    }
  }
  return "unknown CPU";
}

std::string LoadAverage() {
  std::stringstream ss(ReadFirstLine("/proc/loadavg"));
  std::string a, b, c;
  ss >> a >> b >> c;
  return a + " " + b + " " + c;
}

std::string GitRevision() {
#ifdef CLUTTERFLY_SOURCE_DIR
  const std::string cmd = std::string("git -C '") + CLUTTERFLY_SOURCE_DIR +
                          "' describe --always --dirty 2>/dev/null";
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[128] = {0};
    const bool ok = std::fgets(buf, sizeof buf, p) != nullptr;
    pclose(p);
    if (ok) {
      std::string s(buf);
      while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
      return s;
    }
  }
#endif
  return "unknown";
}

// Tracked files under src/ with uncommitted changes (the planner is edited concurrently).
std::string DirtySources() {
  std::string out;
#ifdef CLUTTERFLY_SOURCE_DIR
  const std::string cmd = std::string("git -C '") + CLUTTERFLY_SOURCE_DIR +
                          "' status --porcelain --untracked-files=no -- src 2>/dev/null";
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[512];
    while (std::fgets(buf, sizeof buf, p) != nullptr) {
      std::string line(buf);
      while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
      if (line.size() > 3) out += (out.empty() ? "" : ", ") + line.substr(3);
    }
    pclose(p);
  }
#endif
  return out;
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", std::gmtime(&t));
  return buf;
}

// ---------------------------------------------------------------------------------------------
// Output.

const char* StageColor(int stage) {
  switch (stage) {
    case kInflation: return "#8c564b";
    case kSegmentation: return "#1f77b4";
    case kLayout: return "#7f7f7f";
    case kAssignment: return "#d62728";
    case kPolish: return "#2ca02c";
    case kCertificate: return "#9467bd";
    default: return "#000000";
  }
}

std::string PanelTitle(const std::string& kind, const std::string& growth) {
  std::string t = kind == "forest" ? "random forests" : "random string fields";
  return t + (growth == "isotropic" ? ", box grows, route grows" : ", box grows beside a 1 m route");
}

// One panel per (growth, field kind) present in the sweep, in a grid of `columns`.
std::string PlotSweep(const std::vector<Run>& runs, const std::string& sweep,
                      const std::vector<std::string>& growths, const StudyOptions& o,
                      const std::string& title, const std::string& xlabel) {
  std::vector<bench::SvgPanel> panels;
  const std::vector<Group> groups = GroupRuns(runs, sweep);
  for (const std::string& growth : growths) {
    for (const std::string& kind : o.kinds) {
      bench::SvgPanel panel;
      panel.title = PanelTitle(kind, growth);
      if (sweep == "regions") {
        panel.title = (kind == "forest" ? "random forest, " : "random string field, ") +
                      std::to_string(o.region_sweep_obstacles) + " obstacles";
      }
      panel.x_label = xlabel;
      panel.y_label = "CPU seconds (median over seeds)";
      for (int stage : kStageOrder) {
        bench::SvgSeries s;
        s.label = stage == kTotal ? "total (certified)" : kStages[stage];
        s.key = kStages[stage];
        s.color = StageColor(stage);
        if (stage == kTotal) s.dash = "6,3";
        for (const Group& g : groups) {
          if (g.kind != kind || g.growth != growth) continue;
          // The total line: runs that returned a certified trajectory (over all runs, fast
          // failures would put it under the stages).
          s.points.push_back({static_cast<double>(g.x), stage == kTotal
                                                            ? GroupCertifiedTotal(g, true)
                                                            : GroupStageMedian(g, stage, true)});
          bool failed = false;
          for (const Run* r : g.runs) failed = failed || r->hit_time_limit || !r->certified;
          s.hollow.push_back(failed);
        }
        panel.series.push_back(std::move(s));
      }
      panels.push_back(std::move(panel));
    }
  }
  return bench::RenderLogLogSvg(
      title, panels, static_cast<int>(o.kinds.size()), 1e-5,
      "Open marker: at least one run of that point returned no certified trajectory or used the "
      "whole time limit. Stages under 10 us are not drawn. Data: bench/results/scaling.md.");
}

double GroupIntMedian(const Group& g, int Run::*field) {
  std::vector<double> v;
  for (const Run* r : g.runs) v.push_back(r->*field);
  return Median(v);
}

void WriteSummary(std::ostream& md, const std::vector<Run>& runs, const std::string& sweep) {
  const std::vector<Group> groups = GroupRuns(runs, sweep);
  const bool obs = sweep == "obstacles";
  md << "| field | " << (obs ? "growth | obstacles | obstacle box [m]" : "region budget")
     << " | runs | status | regions | pieces | binaries | nodes | worst gap |";
  for (int s : kStageOrder) md << ' ' << kStages[s] << " |";
  md << " total wall | total, certified runs | total wall, certified runs |\n|---|"
     << (obs ? "---|---:|---:|" : "---:|") << "---:|---|---:|---:|---:|---:|---:|";
  for (size_t s = 0; s < kStageOrder.size(); ++s) md << "---:|";
  md << "---:|---:|---:|\n";
  for (const Group& g : groups) {
    double worst_gap = std::numeric_limits<double>::quiet_NaN();
    for (const Run* r : g.runs) {
      if (std::isfinite(r->gap)) worst_gap = std::isfinite(worst_gap) ? std::max(worst_gap, r->gap) : r->gap;
    }
    md << "| " << g.kind << " | ";
    if (obs) md << g.growth << " | ";
    md << g.x << " | ";
    if (obs) {
      const Eigen::Vector3d& b = g.runs.front()->box;
      md << Fmt(b.x(), "%.3g") << " x " << Fmt(b.y(), "%.3g") << " x " << Fmt(b.z(), "%.3g")
         << " | ";
    }
    md << g.runs.size() << " | " << StatusCounts(g) << " | "
       << Fmt(GroupIntMedian(g, &Run::regions), "%g") << " | "
       << Fmt(GroupIntMedian(g, &Run::pieces), "%g") << " | "
       << Fmt(GroupIntMedian(g, &Run::binaries), "%g") << " | "
       << Fmt(GroupIntMedian(g, &Run::nodes), "%g") << " | "
       << (std::isfinite(worst_gap) ? Fmt(100 * worst_gap, "%.2f %%") : "-") << " |";
    for (int s : kStageOrder) md << ' ' << Seconds(GroupStageMedian(g, s, true)) << " |";
    md << ' ' << Seconds(GroupStageMedian(g, kTotal, false)) << " | "
       << Seconds(GroupCertifiedTotal(g, true)) << " | " << Seconds(GroupCertifiedTotal(g, false))
       << " |\n";
  }
}

void WriteRuns(std::ostream& md, const std::vector<Run>& runs) {
  md << "| sweep | field | growth | obstacles | budget | samples | seed | status | regions | "
        "pieces | binaries | nodes | gap |";
  for (int s : kStageOrder) md << ' ' << kStages[s] << " CPU / wall |";
  md << " note |\n|---|---|---|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|";
  for (size_t s = 0; s < kStageOrder.size(); ++s) md << "---:|";
  md << "---|\n";
  for (const Run& r : runs) {
    std::string status = r.status;
    if (r.hit_time_limit) status += " (time limit)";
    std::string note = r.note;
    for (char& c : note) {
      if (c == '|' || c == '\n') c = ' ';
    }
    if (note.size() > 140) note = note.substr(0, 137) + "...";
    md << "| " << r.sweep << " | " << r.kind << " | " << r.growth << " | " << r.obstacles << " | "
       << r.budget << " | " << r.samples << " | " << r.seed << " | " << status << " | " << r.regions << " | " << r.pieces << " | "
       << r.binaries << " | " << r.nodes << " | "
       << (std::isfinite(r.gap) ? Fmt(100 * r.gap, "%.2f %%") : "-") << " |";
    for (int s : kStageOrder) md << ' ' << Seconds(r.cpu[s]) << " / " << Seconds(r.wall[s]) << " |";
    md << ' ' << note << " |\n";
  }
}

void WriteExponents(std::ostream& md, const std::vector<Run>& runs, const StudyOptions& o) {
  const std::vector<Group> groups = GroupRuns(runs, "obstacles");
  md << "| field | growth | range of obstacles |";
  for (int s : kStageOrder) md << ' ' << kStages[s] << " |";
  md << "\n|---|---|---|";
  for (size_t s = 0; s < kStageOrder.size(); ++s) md << "---:|";
  md << '\n';
  const std::vector<std::pair<double, double>> ranges = {{5, 50}, {50, 1000}, {5, 1000}};
  for (const std::string& growth : o.growths) {
    for (const std::string& kind : o.kinds) {
      for (const auto& [lo, hi] : ranges) {
        md << "| " << kind << " | " << growth << " | " << lo << " - " << hi << " |";
        for (int s : kStageOrder) {
          std::vector<std::pair<double, double>> pts;
          for (const Group& g : groups) {
            if (g.kind == kind && g.growth == growth) {
              pts.push_back({static_cast<double>(g.x), s == kTotal ? GroupCertifiedTotal(g, true)
                                                                   : GroupStageMedian(g, s, true)});
            }
          }
          md << ' ' << Fmt(LogLogSlope(pts, lo, hi), "%.2f") << " |";
        }
        md << '\n';
      }
    }
  }
}

// What happened in a run, in words (for the findings).
std::string Outcome(const Run& r) {
  if (r.hit_time_limit) return r.certified ? "certified at the time limit" : "time limit";
  if (r.status == "feasible") return "certified, gap left by failed relaxations";
  if (r.certified) return "certified";
  if (r.note.find("route NOT connected") != std::string::npos) {
    return "regions do not connect start and goal";
  }
  if (r.status == "infeasible" && r.note.find("no assignment") != std::string::npos) {
    return "no assignment with the layout's pieces";
  }
  if (r.status == "numerical error") return "relaxations failed (numerical error)";
  return r.status;
}

void WriteFindings(std::ostream& md, const std::vector<Run>& runs, const std::string& sweep,
                   const std::vector<std::string>& growths, const StudyOptions& o) {
  const std::vector<Group> groups = GroupRuns(runs, sweep);
  const bool obs = sweep == "obstacles";
  for (const std::string& growth : growths) {
    for (const std::string& kind : o.kinds) {
      std::map<std::string, int> outcomes;
      int total = 0, certified = 0;
      int all_certified_up_to = -1;
      bool broken = false;
      std::string dominant, failures;
      struct Span {
        int first, last, stage;
      };
      std::vector<Span> spans;
      for (const Group& g : groups) {
        if (g.kind != kind || g.growth != growth) continue;
        int ok = 0;
        std::map<std::string, int> here;
        for (const Run* r : g.runs) {
          ++total;
          ++outcomes[Outcome(*r)];
          if (r->certified) {
            ++certified;
            ++ok;
          } else {
            ++here[Outcome(*r)];
          }
        }
        if (ok == static_cast<int>(g.runs.size()) && !broken) all_certified_up_to = g.x;
        if (ok < static_cast<int>(g.runs.size())) {
          broken = true;
          std::string h;
          for (const auto& [k, v] : here) h += (h.empty() ? "" : ", ") + std::to_string(v) + " " + k;
          failures += (failures.empty() ? "" : "; ") + std::to_string(g.x) + ": " + h;
        }
        int best = -1;
        double best_t = -1;
        for (int st : kStageOrder) {
          if (st == kTotal) continue;
          const double t = GroupStageMedian(g, st, true);
          if (std::isfinite(t) && t > best_t) {
            best_t = t;
            best = st;
          }
        }
        if (best >= 0) {
          if (!spans.empty() && spans.back().stage == best) {
            spans.back().last = g.x;
          } else {
            spans.push_back({g.x, g.x, best});
          }
        }
      }
      for (const Span& sp : spans) {
        dominant += (dominant.empty() ? "" : ", ") + std::to_string(sp.first) +
                    (sp.last != sp.first ? "-" + std::to_string(sp.last) : "") + ": " +
                    kStages[sp.stage];
      }
      if (total == 0) continue;
      md << "* **" << kind << (obs ? ", " + growth : "") << "**: " << certified << " of " << total
         << " runs certified (";
      bool first = true;
      for (const auto& [k, v] : outcomes) {
        md << (first ? "" : ", ") << v << " " << k;
        first = false;
      }
      md << "). ";
      if (all_certified_up_to >= 0) {
        md << "Every run certified up to " << all_certified_up_to
           << (obs ? " obstacles" : " regions") << ". ";
      }
      if (!failures.empty()) md << "Runs without a trajectory, by " << (obs ? "size" : "budget") << ": " << failures << ". ";
      md << "Costliest stage (median CPU) by " << (obs ? "size" : "budget") << ": " << dominant
         << ".\n";
    }
  }
}

void WriteFile(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::filesystem::rename(tmp, path);
}

int SamplesFor(const StudyOptions& o, const Eigen::AlignedBox3d& box) {
  if (o.samples_per_cubic_metre > 0) {
    // The bounds: the obstacle box and the approach of 0.3 m before and after it along x.
    const Eigen::Vector3d b = box.sizes() + Eigen::Vector3d(0.6, 0, 0);
    return std::max(o.samples, static_cast<int>(std::ceil(o.samples_per_cubic_metre * b.prod())));
  }
  return o.samples;
}

int BudgetFor(const StudyOptions& o, const Eigen::AlignedBox3d& box) {
  if (o.regions_per_metre > 0) {
    return std::max(o.max_regions,
                    static_cast<int>(std::ceil(o.regions_per_metre * box.sizes().x())));
  }
  return o.max_regions;
}

}  // namespace

int main(int argc, char** argv) {
  const StudyOptions o = ParseOptions(argc, argv);
  const std::string load_before = LoadAverage();
  const std::string started = UtcNow();
  const auto t_start = Clock::now();
  const double cpu_start = ProcessCpuSeconds();
  std::vector<Run> runs;
  auto report = [&](const Run& r) {
    std::fprintf(stderr,
                 "[%s %s] %-7s n=%-4d budget=%-3d seed=%u: %s%s, %d regions, %d pieces, "
                 "CPU %.2f s (seg %.2f, assign %.2f, polish %.2f, cert %.2f), wall %.2f s %s\n",
                 r.sweep.c_str(), r.growth.c_str(), r.kind.c_str(), r.obstacles, r.budget, r.seed, r.status.c_str(),
                 r.hit_time_limit ? " (time limit)" : "", r.regions, r.pieces, r.cpu[kTotal],
                 r.cpu[kSegmentation], r.cpu[kAssignment], r.cpu[kPolish], r.cpu[kCertificate],
                 r.wall[kTotal], r.note.c_str());
  };
  try {
    if (o.obstacle_sweep) {
      for (const std::string& growth : o.growths) {
        for (const std::string& kind : o.kinds) {
          for (int n : o.obstacle_counts) {
            const int seeds = n >= o.big_from ? o.big_seeds : o.seeds;
            const Eigen::AlignedBox3d box = ObstacleBox(kind, growth, n, o);
            for (int k = 0; k < seeds; ++k) {
              runs.push_back(RunOne("obstacles", kind, growth, n, o.first_seed + k,
                                    BudgetFor(o, box), SamplesFor(o, box), o.coverage_target, o));
              report(runs.back());
            }
          }
        }
      }
    }
    if (o.region_sweep) {
      for (const std::string& kind : o.kinds) {
        const int n = o.region_sweep_obstacles;
        const Eigen::AlignedBox3d box = ObstacleBox(kind, "isotropic", n, o);
        for (int budget : o.region_budgets) {
          for (int k = 0; k < o.seeds; ++k) {
            runs.push_back(RunOne("regions", kind, "isotropic", n, o.first_seed + k, budget,
                                  SamplesFor(o, box), o.region_sweep_coverage, o));
            report(runs.back());
          }
        }
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scaling_study: %s\n", e.what());
    return 1;
  }
  const double study_wall = std::chrono::duration<double>(Clock::now() - t_start).count();
  const double study_cpu = ProcessCpuSeconds() - cpu_start;

  std::ostringstream md;
  md << "# Scaling study: planning time per stage against obstacles and regions (issue 7)\n\n";
  md << "Written by `bench/scaling_study.cc` (" << (o.quick ? "quick mode, " : "") << started
     << ", " << Fmt(study_wall / 60, "%.1f") << " min wall, " << Fmt(study_cpu / 60, "%.1f")
     << " min CPU).\n\n";
  md << "Command:\n\n    " << o.command << "\n\n";
  md << "Machine: " << CpuModel() << ", " << std::thread::hardware_concurrency()
     << " logical cores, shared with other engineers' builds (load average " << load_before
     << " at the start, " << LoadAverage() << " at the end); g++ " << __VERSION__
#ifdef NDEBUG
     << ", Release (NDEBUG)"
#else
     << ", **assertions on (not a Release build)**"
#endif
     << "; source " << GitRevision();
  if (const std::string dirty = DirtySources(); !dirty.empty()) {
    md << " with uncommitted changes in " << dirty;
  }
  md << ".\n\n";
  md << "Plots: `docs/scaling.svg` (time per stage against obstacles) and "
        "`docs/scaling_regions.svg` (against the region budget); see docs/scaling.md.\n\n";
  md << "## Set-up\n\n";
  auto seeds_text = [&](int seeds) {
    return seeds == 1 ? std::to_string(o.first_seed)
                      : std::to_string(o.first_seed) + " to " +
                            std::to_string(o.first_seed + seeds - 1);
  };
  md << "* Fields: `environment::GenerateRandomForest` (poles of radius 1 to 3 cm spanning the "
        "box's height) and `environment::GenerateRandomStringField` (strings 2 to 3 mm thick, "
        "wall to wall at random directions), vehicle radius 6 cm, field seeds "
     << seeds_text(o.seeds);
  if (o.big_seeds != o.seeds) {
    md << " (" << seeds_text(o.big_seeds) << " from " << o.big_from << " obstacles up)";
  }
  md << ". Start and goal lie 15 cm outside the obstacle box, on its centre line along x.\n";
  md << "* Field size: the obstacle box grows with the count so that the density stays fixed ("
     << Fmt(o.forest_density, "%g") << " poles per m^2 of footprint: inflated poles cover about "
     << Fmt(100 * 0.0202 * o.forest_density, "%.0f") << " % of it; "
     << Fmt(o.string_density, "%g")
     << " strings per m^2 of a cube's cross-section: inflated strings fill about "
     << Fmt(100 * 0.0079 * o.string_density, "%.0f")
     << " % of the volume; below 10 obstacles the box stays a 1 m cube). Two ways:\n"
        "  * **isotropic** (box and route grow): forest L x L x 1 m, strings L x L x L, L = "
        "max(1 m, sqrt(n / density)): 10 m at 1000 obstacles, so the route crosses about L / 1 m "
        "as many obstacles as in a 1 m box;\n"
        "  * **lateral** (box grows beside a fixed 1 m route): forest 1 x W x 1 m, W = max(1 m, "
        "n / density) (100 m at 1000 poles); strings 1 x W x W, W = max(1 m, sqrt(1 + 3 n / "
        "density) - 1) (16.3 m at 1000 strings), which keeps the strings' volume fraction; the "
        "obstacles near the route stay about as many, the others only cost work.\n";
  md << "* Pipeline: `planning::PlanThroughEnvironment`, tight formulation, default planner "
        "options except `time_limit = "
     << Fmt(o.time_limit, "%g")
     << " s` (wall clock, assignment branch-and-bound only; the polish and the certificate have "
        "no limit)"
     << (o.extra_pieces >= 0 ? " and `extra_pieces_per_leg = " + std::to_string(o.extra_pieces) + "`"
                             : std::string())
     << ". Segmentation: `num_threads = 1`, `random_seed` = the field's seed, `"
        "coverage_target = "
     << Fmt(o.coverage_target, "%g") << "`, `max_regions = max(" << o.max_regions;
  if (o.regions_per_metre > 0) {
    md << ", ceil(" << Fmt(o.regions_per_metre, "%g") << " per m x box length along the route)";
  }
  md << ")`, `max_repair_regions = max(" << o.repair_regions;
  if (o.repair_fraction > 0) md << ", " << Fmt(o.repair_fraction, "%g") << " max_regions";
  md << ")`, `samples = max(" << o.samples;
  if (o.samples_per_cubic_metre > 0) {
    md << ", " << Fmt(o.samples_per_cubic_metre, "%g") << " per m^3 of the bounds";
  }
  md << ")` (the defaults are 40 regions, 12 repair regions and 4000 samples: too few for a 10 m "
        "route). Region sweep: the isotropic field with "
     << o.region_sweep_obstacles << " obstacles, `max_regions` = the budget, `coverage_target = "
     << Fmt(o.region_sweep_coverage, "%g")
     << "` (so that the budget, not the coverage, stops the segmentation), other options as "
        "above.\n";
  md << "* When the regions do not connect start and goal, the segmentation is run again outside "
        "the timed call (`SegmentFreeSpaceWithReport`, same options) to say why in the note: "
        "coverage, regions per stage, whether the route was connected.\n";
  md << "* Time: CPU time of the process (`CLOCK_PROCESS_CPUTIME_ID`, less the sampler thread's "
        "own) and wall time. The pipeline reports each stage's wall time; the stage's CPU time is "
        "read at the same wall-clock boundaries from a record of the process CPU time taken every "
        "millisecond. `layout` is the part of `PlanTrajectory` before the assignment (region "
        "graph, piece layout), timed as the remainder. Every call ran on one thread (its CPU "
        "time never exceeded its wall time), so a stage's CPU time is capped at its wall time; "
        "a stage shorter than 2 ms (inflation and layout at small sizes) is not split by the "
        "record (its 1 ms step would make that noise) but gets its wall time times the CPU share "
        "of the whole call. The wall times are exact. The tables give CPU time "
        "unless they say wall; the median of a stage is over the runs that reached it (a run that "
        "stopped earlier has no time for it), the median total over all runs and, in its own "
        "columns and in the plots, over the runs that returned a certified trajectory.\n";
  md << "* Statuses are the planner's (`optimal`, `feasible`, `infeasible`, `time limit`, "
        "`certificate failed`, `numerical error`); \"at the time limit\" marks runs whose "
        "assignment used the whole limit. No run is dropped: failures keep their times (in the "
        "plots, an open marker means at least one run at that size did not return a certified "
        "trajectory or hit the limit).\n\n";
  if (o.obstacle_sweep) {
    md << "## Time per stage against the number of obstacles (median CPU over seeds)\n\n";
    WriteSummary(md, runs, "obstacles");
    md << "\nFitted exponents (least-squares slope of log median CPU time against log obstacles; "
          "1 = linear; total: the runs that returned a certified trajectory, as in the plots):\n\n";
    WriteExponents(md, runs, o);
    md << "\nFindings (computed from the runs):\n\n";
    WriteFindings(md, runs, "obstacles", o.growths, o);
    md << '\n';
  }
  if (o.region_sweep) {
    md << "## Time per stage against the region budget (median CPU over seeds)\n\n";
    WriteSummary(md, runs, "regions");
    md << "\nFindings (computed from the runs):\n\n";
    WriteFindings(md, runs, "regions", {"isotropic"}, o);
    md << '\n';
  }
  md << "## Every run\n\n";
  WriteRuns(md, runs);
  try {
    namespace fs = std::filesystem;
    WriteFile(fs::path(o.out_dir) / "scaling.md", md.str());
    if (o.obstacle_sweep) {
      WriteFile(fs::path(o.svg_dir) / "scaling.svg",
                PlotSweep(runs, "obstacles", o.growths, o,
                          "Planning time per stage against obstacles", "obstacles"));
    }
    if (o.region_sweep) {
      WriteFile(fs::path(o.svg_dir) / "scaling_regions.svg",
                PlotSweep(runs, "regions", {"isotropic"}, o,
                          "Planning time per stage against the region budget",
                          "region budget (max_regions)"));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scaling_study: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "scaling_study: wrote %s/scaling.md and the plots in %s (%.1f s)\n",
               o.out_dir.c_str(), o.svg_dir.c_str(), study_wall);
  return 0;
}
