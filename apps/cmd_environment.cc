// `clutterfly courses` and `clutterfly env show`.

#include <cstdio>
#include <limits>
#include <memory>

#include <fmt/format.h>

#include "cli.h"
#include "clutterfly/environment/loaders.h"
#include "clutterfly/environment/mission.h"
#include "clutterfly/environment/text.h"
#include "commands.h"

namespace clutterfly::cli {
namespace {

using Json = nlohmann::ordered_json;

Json SummaryJson(const environment::EnvironmentSummary& s) {
  auto clearance = [](double c) { return std::isfinite(c) ? Json(c) : Json(nullptr); };
  return {{"name", s.name},
          {"obstacles", s.num_obstacles},
          {"faces", s.num_faces},
          {"vertices", s.num_vertices},
          {"bounds", {{"min", JsonVector(s.bounds.min())}, {"max", JsonVector(s.bounds.max())}}},
          {"vehicle_radius_m", s.vehicle_radius},
          {"start", JsonVector(s.start)},
          {"goal", JsonVector(s.goal)},
          {"waypoints", s.num_waypoints},
          {"seeds", s.num_seeds},
          {"start_clearance_m", clearance(s.start_clearance)},
          {"start_nearest_obstacle", s.start_nearest_obstacle},
          {"goal_clearance_m", clearance(s.goal_clearance)},
          {"goal_nearest_obstacle", s.goal_nearest_obstacle},
          {"min_obstacle_size_m", s.min_obstacle_size},
          {"max_obstacle_size_m", s.max_obstacle_size}};
}

void PrintSummary(const environment::EnvironmentSummary& s, const environment::Environment& env) {
  using environment::FormatVector;
  auto clearance = [](double c, const std::string& nearest) {
    if (!std::isfinite(c)) return std::string("no obstacle");
    return "clearance " + Metres(c) + " from the inflated '" + nearest + "'";
  };
  std::printf("%s\n", s.name.c_str());
  std::printf("  obstacles       %d (%d faces, %d vertices), sizes %s to %s\n", s.num_obstacles,
              s.num_faces, s.num_vertices, Metres(s.min_obstacle_size).c_str(),
              Metres(s.max_obstacle_size).c_str());
  std::printf("  bounds          %s to %s m\n", FormatVector(s.bounds.min()).c_str(),
              FormatVector(s.bounds.max()).c_str());
  std::printf("  vehicle radius  %s\n", Metres(s.vehicle_radius).c_str());
  std::printf("  start           %s, %s\n", FormatVector(s.start).c_str(),
              clearance(s.start_clearance, s.start_nearest_obstacle).c_str());
  std::printf("  goal            %s, %s\n", FormatVector(s.goal).c_str(),
              clearance(s.goal_clearance, s.goal_nearest_obstacle).c_str());
  std::printf("  waypoints       %d", s.num_waypoints);
  for (const auto& w : env.waypoints) std::printf(" %s", FormatVector(w).c_str());
  std::printf("\n  extra seeds     %d\n", s.num_seeds);
}

}  // namespace

void AddCoursesCommand(CLI::App& root, std::vector<Command>* commands) {
  auto* cmd = root.add_subcommand("courses", "List the built-in courses (the paper's four)");
  auto flags = std::make_shared<CommonFlags>();
  AddCommonFlags(cmd, flags.get());
  commands->push_back({"courses", cmd, [flags]() {
    Json list = Json::array();
    if (!flags->json) std::printf("%-9s %9s %7s  %s\n", "course", "obstacles", "faces", "description");
    for (const auto& c : environment::ListCourses()) {
      const environment::Environment env = environment::LoadEnvironment(c.name);
      const auto s = environment::SummarizeEnvironment(env);
      if (flags->json) {
        list.push_back({{"name", c.name}, {"description", c.description},
                        {"obstacles", s.num_obstacles}, {"faces", s.num_faces}});
      } else {
        std::printf("%-9s %9d %7d  %s\n", c.name.c_str(), s.num_obstacles, s.num_faces,
                    c.description.c_str());
      }
    }
    if (flags->json) PrintJson({{"courses", list}});
    return kSuccess;
  }});
}

void AddEnvCommand(CLI::App& root, std::vector<Command>* commands) {
  auto* env_cmd = root.add_subcommand("env", "Inspect environments (courses, YAML or URDF files)");
  env_cmd->require_subcommand(1);
  auto* show = env_cmd->add_subcommand(
      "show", "Summarize an environment: obstacles, faces, bounds, radius, start/goal clearance; "
              "exits 2 if it cannot be planned in");
  struct Args {
    CommonFlags common;
    EnvironmentFlags env;
    std::string spec;
  };
  auto args = std::make_shared<Args>();
  show->add_option("ENV", args->spec, "Course name (see 'clutterfly courses'), YAML or URDF file")
      ->required();
  AddEnvironmentFlags(show, &args->env);
  AddCommonFlags(show, &args->common);
  commands->push_back({"env show", show, [args]() {
    environment::Environment env =
        environment::LoadEnvironment(args->spec, ParseLoadOptions(args->env));
    environment::ApplyOverrides(ParseOverrides(args->env), &env);
    const auto summary = environment::SummarizeEnvironment(env);
    std::string problem;
    try {
      environment::ValidateEnvironment(env);
    } catch (const std::invalid_argument& e) {
      problem = e.what();
    }
    if (args->common.json) {
      Json j = SummaryJson(summary);
      j["valid"] = problem.empty();
      j["problem"] = problem.empty() ? Json(nullptr) : Json(problem);
      PrintJson(j);
    } else {
      PrintSummary(summary, env);
      std::printf("  status          %s\n", problem.empty() ? "valid: ready to plan" : "invalid");
    }
    if (!problem.empty()) throw std::invalid_argument(problem);
    return kSuccess;
  }});
}

}  // namespace clutterfly::cli
