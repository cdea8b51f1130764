#include "cli.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include <fmt/format.h>

#include "clutterfly/environment/loaders.h"
#include "clutterfly/io/atomic_file.h"

namespace clutterfly::cli {

void AddCommonFlags(CLI::App* command, CommonFlags* flags) {
  command->add_flag("-q,--quiet", flags->quiet, "No progress on stderr (errors are still printed)");
  command->add_flag("--json", flags->json, "Print the result as JSON on stdout");
}

Progress::Progress(bool quiet) : quiet_(quiet), tty_(::isatty(STDERR_FILENO) != 0) {}

void Progress::Stage(const std::string& text) {
  if (quiet_) return;
  Finish();
  stage_ = text;
  last_quarter_ = -1;
  std::fprintf(stderr, "%s ...\n", text.c_str());
  std::fflush(stderr);
}

void Progress::Fraction(double done, double total, const std::string& detail) {
  if (quiet_ || !(total > 0.0)) return;
  const double f = std::clamp(done / total, 0.0, 1.0);
  if (tty_) {
    const auto now = std::chrono::steady_clock::now();
    if (live_ && f < 1.0 && now - last_draw_ < std::chrono::milliseconds(100)) return;
    last_draw_ = now;
    constexpr int kWidth = 28;
    const int filled = static_cast<int>(std::round(f * kWidth));
    std::string bar(filled, '#');
    bar.append(kWidth - filled, '.');
    std::fprintf(stderr, "\r  [%s] %3d%% %s\033[K", bar.c_str(), static_cast<int>(100 * f),
                 detail.c_str());
    live_ = true;
  } else {
    const int quarter = static_cast<int>(std::floor(4 * f));
    if (quarter == last_quarter_) return;
    last_quarter_ = quarter;
    std::fprintf(stderr, "  %3d%% %s\n", 25 * quarter, detail.c_str());
  }
  std::fflush(stderr);
}

void Progress::Note(const std::string& text) {
  if (quiet_) return;
  Finish();
  std::fprintf(stderr, "  %s\n", text.c_str());
  std::fflush(stderr);
}

void Progress::Finish() {
  if (live_) {
    std::fprintf(stderr, "\n");
    live_ = false;
  }
}

void AddEnvironmentFlags(CLI::App* command, EnvironmentFlags* flags) {
  command->add_option("--start", flags->start, "Start position X,Y,Z in metres (overrides the file)");
  command->add_option("--goal", flags->goal, "Goal position X,Y,Z in metres (overrides the file)");
  command->add_option("--via", flags->via, "Waypoint X,Y,Z in metres, in order; repeat for more "
                                           "(replaces the file's waypoints)")
      ->allow_extra_args(false);
  command->add_flag("--no-via", flags->no_via, "Ignore the file's waypoints");
  command->add_option("--bounds", flags->bounds,
                      "World bounds XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX in metres (overrides the file)");
  command->add_option("--radius", flags->radius, "Vehicle radius in metres (overrides the file)");
  command->add_option("--seed", flags->seeds, "Extra IRIS seed X,Y,Z in metres; repeat for more")
      ->allow_extra_args(false);
  command->add_option("--package-path", flags->package_paths,
                      "Folder searched for package:// and model:// URIs (before ROS_PACKAGE_PATH, "
                      "GAZEBO_MODEL_PATH, SDF_PATH); repeat for more")
      ->allow_extra_args(false);
  command->add_option("--mesh-scale", flags->mesh_scale,
                      "Scale of mesh files without units (OBJ, PLY, STL), e.g. 0.001 for mm");
  command->add_option("--decomposition-tolerance", flags->decomposition_tolerance,
                      "Metres by which the convex pieces of a non-convex mesh may exceed it "
                      "(default 0.02)");
  command->add_option("--voxel", flags->voxel,
                      "Voxel edge in metres for point clouds (default 0.1)");
  command->add_option("--unknown", flags->unknown,
                      "Unknown space of occupancy maps: occupied (default) or free");
}

environment::LoadOptions ParseLoadOptions(const EnvironmentFlags& flags,
                                          const environment::LoadOptions& base) {
  environment::LoadOptions o = base;
  auto positive = [](const std::optional<double>& value, const char* flag, const char* unit) {
    if (value && (!std::isfinite(*value) || *value <= 0.0)) {
      throw std::invalid_argument(fmt::format("{}: {}{}, expected a positive number", flag,
                                              *value, unit));
    }
    return value;
  };
  if (!flags.package_paths.empty()) {
    // Absolute, so that a plan's record still finds them from another working directory.
    std::vector<std::string> paths;
    for (const std::string& p : flags.package_paths) {
      if (p.empty()) throw std::invalid_argument("--package-path: an empty folder name");
      paths.push_back(std::filesystem::absolute(p).lexically_normal().string());
    }
    paths.insert(paths.end(), o.package_paths.begin(), o.package_paths.end());
    o.package_paths = std::move(paths);
  }
  if (positive(flags.mesh_scale, "--mesh-scale", "")) o.mesh_scale = *flags.mesh_scale;
  if (positive(flags.decomposition_tolerance, "--decomposition-tolerance", " m")) {
    o.decomposition_tolerance = *flags.decomposition_tolerance;
  }
  if (positive(flags.voxel, "--voxel", " m")) o.voxel_size = *flags.voxel;
  if (!flags.unknown.empty()) o.unknown = environment::ParseUnknownSpace(flags.unknown, "--unknown");
  return o;
}

environment::EnvironmentOverrides ParseOverrides(const EnvironmentFlags& flags) {
  environment::EnvironmentOverrides o;
  if (!flags.start.empty()) o.start = environment::ParseVector3(flags.start, "--start");
  if (!flags.goal.empty()) o.goal = environment::ParseVector3(flags.goal, "--goal");
  if (!flags.via.empty() || flags.no_via) {
    std::vector<Eigen::Vector3d> via;
    for (const auto& v : flags.via) via.push_back(environment::ParseVector3(v, "--via"));
    o.waypoints = via;
  }
  if (!flags.bounds.empty()) o.bounds = environment::ParseBounds(flags.bounds, "--bounds");
  if (flags.radius) {
    if (!std::isfinite(*flags.radius) || *flags.radius <= 0.0) {
      throw std::invalid_argument("--radius: " + fmt::format("{}", *flags.radius) +
                                  " m, expected a positive vehicle radius in metres");
    }
    o.vehicle_radius = *flags.radius;
  }
  for (const auto& s : flags.seeds) o.seeds.push_back(environment::ParseVector3(s, "--seed"));
  return o;
}

environment::Environment LoadEnvironmentWithFlags(const std::string& spec,
                                                  const EnvironmentFlags& flags) {
  return environment::LoadValidEnvironment(spec, ParseOverrides(flags), ParseLoadOptions(flags));
}

void PrintJson(const nlohmann::ordered_json& j) {
  std::cout << j.dump(2) << std::endl;
}

nlohmann::ordered_json JsonVector(const Eigen::Vector3d& v) {
  return nlohmann::ordered_json::array({v.x(), v.y(), v.z()});
}

std::string Num(double value, int digits) {
  if (!std::isfinite(value)) return value > 0 ? "inf" : (value < 0 ? "-inf" : "nan");
  return fmt::format("{:.{}g}", value, digits);
}

std::string Seconds(double s) {
  if (!std::isfinite(s)) return Num(s);
  if (s == 0.0) return "0 s";
  if (std::abs(s) < 1e-3) return fmt::format("{:.0f} us", s * 1e6);
  if (std::abs(s) < 1.0) return fmt::format("{:.3g} ms", s * 1e3);
  return fmt::format("{:.3g} s", s);
}

std::string Metres(double m) {
  if (!std::isfinite(m)) return Num(m);
  if (m == 0.0) return "0 m";
  if (std::abs(m) < 1e-4) return fmt::format("{:.3g} um", m * 1e6);
  if (std::abs(m) < 0.01) return fmt::format("{:.2f} mm", m * 1e3);
  if (std::abs(m) < 1.0) return fmt::format("{:.2f} cm", m * 1e2);
  return fmt::format("{:.3f} m", m);
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string OneLine(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  }
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

int RunCommand(const std::string& command, const std::function<int()>& body) {
  const std::string prefix = "clutterfly " + command + ": ";
  auto report = [&](const std::string& kind, const std::string& what) {
    std::fflush(stdout);
    std::fprintf(stderr, "%s%s%s\n", prefix.c_str(), kind.c_str(), OneLine(what).c_str());
  };
  try {
    // Test hook (docs/cli.md): lets the test suite check how an unexpected exception is reported.
    if (std::getenv("CLUTTERFLY_TEST_INTERNAL_ERROR") != nullptr) {
      throw std::logic_error("CLUTTERFLY_TEST_INTERNAL_ERROR is set (test hook)");
    }
    return body();
  } catch (const CommandError& e) {
    report("error: ", e.what());
    return e.code();
  } catch (const std::exception& e) {
    // What the library throws, by kind: bad input (files, values), a trajectory the flatness map
    // cannot fly, or else a bug.
    if (dynamic_cast<const io::FileError*>(&e) != nullptr ||
        dynamic_cast<const std::invalid_argument*>(&e) != nullptr) {
      report("error: ", e.what());
      return kBadInput;
    }
    if (dynamic_cast<const std::domain_error*>(&e) != nullptr) {
      report("error: the trajectory cannot be flown: ", e.what());
      return kFlightFailed;
    }
    report("internal error: ", e.what());
    return kInternalError;
  }
}

}  // namespace clutterfly::cli
