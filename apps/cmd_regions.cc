// `clutterfly regions`: IRIS free-space segmentation of an environment.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include <fmt/format.h>

#include "cli.h"
#include "planning_glue.h"
#include "clutterfly/environment/environment.h"
#include "clutterfly/io/atomic_file.h"
#include "clutterfly/regions/region_set_io.h"
#include "clutterfly/regions/seeding.h"
#include "commands.h"

namespace clutterfly::cli {

void AddRegionsCommand(CLI::App& root, std::vector<Command>* commands) {
  auto* cmd = root.add_subcommand(
      "regions", "Grow IRIS obstacle-free convex regions (start, goal, waypoints, --seed points, "
                 "then the farthest-free-point heuristic) and save them for 'plan --regions'");
  struct Args {
    CommonFlags common;
    EnvironmentFlags env;
    std::string spec;
    std::string out;
    int max_regions{40};
    double coverage{0.8};
    int threads{0};
    double tracking_margin{0.01};
    std::string inflation{planning::PlanSettings{}.inflation};
    double inflation_tolerance{planning::PlanSettings{}.inflation_tolerance};
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("ENV", a->spec, "Course name, YAML or URDF file")->required();
  AddEnvironmentFlags(cmd, &a->env);
  cmd->add_option("-o,--out", a->out, "Write the regions (JSON, docs/regions.md)");
  cmd->add_option("--max-regions", a->max_regions, "Most regions to grow")->capture_default_str();
  cmd->add_option("--coverage", a->coverage, "Stop at this fraction of the free space covered")
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "Worker threads (0: all cores); the result does not depend on it")
      ->capture_default_str();
  cmd->add_option("--tracking-margin", a->tracking_margin,
                  "Inflate the obstacles by the vehicle radius plus this (m); use the same value "
                  "as 'plan --tracking-margin' (default there too)")
      ->capture_default_str();
  AddInflationFlags(cmd, &a->inflation, &a->inflation_tolerance);
  AddCommonFlags(cmd, &a->common);
  commands->push_back({"regions", cmd, [a]() {
    if (!(a->tracking_margin >= 0.0) || !std::isfinite(a->tracking_margin)) {
      throw std::invalid_argument("--tracking-margin: expected a distance >= 0 in metres");
    }
    if (a->threads < 0) throw std::invalid_argument("--threads: expected 0 (all cores) or a positive count");
    environment::InflationOptions inflation;
    inflation.method = environment::ParseInflationMethod(a->inflation);
    inflation.tolerance = a->inflation_tolerance;
    try {
      environment::ValidateInflationOptions(inflation);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--inflation-tolerance: ") + e.what());
    }
    Progress progress(a->common.quiet);
    const environment::Environment env = LoadEnvironmentWithFlags(a->spec, a->env);
    regions::SegmentationOptions o;
    o.max_regions = a->max_regions;
    o.coverage_target = a->coverage;
    o.num_threads = a->threads;
    inflation.num_threads = a->threads;  // the inflation's workers too (same result)
    o.progress = [&progress, &o](const regions::SegmentationProgress& p) {
      progress.Fraction(p.coverage, o.coverage_target,
                        fmt::format("{} regions, {:.0f} % covered{}", p.regions, 100 * p.coverage,
                                    p.connected ? ", connected" : ""));
    };
    progress.Stage(fmt::format("growing IRIS regions in {} ({} obstacles inflated by {} + {} tracking margin)",
                               env.name, env.obstacles.size(), Metres(env.vehicle_radius),
                               Metres(a->tracking_margin)));
    const auto t0 = std::chrono::steady_clock::now();
    const auto inflated =
        environment::InflateObstacles(env.obstacles, env.vehicle_radius + a->tracking_margin, inflation);
    const regions::RegionSet set =
        regions::SegmentFreeSpace(inflated, env.bounds, regions::SeedsOf(env), o);
    const double seconds = SecondsSince(t0);
    progress.Finish();
    if (!a->out.empty()) io::WriteFileAtomically(a->out, regions::RegionSetToJson(set));
    if (a->common.json) {
      nlohmann::ordered_json list = nlohmann::ordered_json::array();
      for (int i = 0; i < set.size(); ++i) {
        const auto& r = set.region(i);
        list.push_back({{"seed", JsonVector(r.seed)}, {"seed_kind", r.seed_kind},
                        {"faces", r.polytope.num_faces()}, {"ellipsoid_volume_m3", r.ellipsoid.Volume()},
                        {"neighbors", set.neighbors(i)}});
      }
      PrintJson({{"environment", env.name}, {"regions", set.size()},
                 {"overlaps", set.overlaps().size()}, {"time_s", seconds},
                 {"written", a->out.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(a->out)},
                 {"list", list}});
    } else {
      std::printf("%d regions, %zu overlapping pairs, in %s\n", set.size(), set.overlaps().size(),
                  Seconds(seconds).c_str());
      std::printf("  %3s  %-8s %5s %14s  %s\n", "#", "seed", "faces", "ellipsoid m^3", "neighbours");
      for (int i = 0; i < set.size(); ++i) {
        const auto& r = set.region(i);
        std::string neighbours;
        for (int j : set.neighbors(i)) neighbours += (neighbours.empty() ? "" : " ") + std::to_string(j);
        std::printf("  %3d  %-8s %5d %14.4f  %s\n", i, r.seed_kind.c_str(), r.polytope.num_faces(),
                    r.ellipsoid.Volume(), neighbours.c_str());
      }
      if (!a->out.empty()) std::printf("wrote %s\n", a->out.c_str());
    }
    return kSuccess;
  }});
}

}  // namespace clutterfly::cli
