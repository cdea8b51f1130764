#pragma once
/** @file
What every `clutterfly` subcommand shares: exit codes, the one-line error, progress on stderr,
--json output, and the environment flags (--start, --goal, --via, --bounds, --radius, --seed). */

#include <chrono>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "clutterfly/environment/environment.h"
#include "clutterfly/environment/mission.h"

namespace clutterfly::cli {

/** Process exit codes (docs/cli.md). */
enum ExitCode : int {
  kSuccess = 0,
  /** A bug: an exception nobody expected. */
  kInternalError = 1,
  /** A file, flag or value was wrong (unreadable or malformed file, unknown course, NaN, start
  inside an obstacle, unwritable output). */
  kBadInput = 2,
  /** No trajectory exists: the goal (or a waypoint, or the start) is unreachable through the
  free space. */
  kInfeasible = 3,
  /** The time limit passed before a certified trajectory was found. */
  kTimeLimit = 4,
  /** The planner's trajectory failed the independent safety certificate. */
  kCertificateFailed = 5,
  /** The simulated flight failed its checks: collision, divergence, tracking error above the
  bound, or (maxspeed) no duration met the bounds. */
  kFlightFailed = 6,
  /** The regions grown did not connect the route and no proof says the free space does not
  (exit 3 is proven): more regions (--max-regions) or samples may connect it. */
  kRouteNotConnected = 7,
};

/** An error with the exit code it maps to. The message is one line. */
class CommandError : public std::runtime_error {
 public:
  CommandError(int code, const std::string& message) : std::runtime_error(message), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

/** Flags every command has. */
struct CommonFlags {
  bool quiet{false};
  bool json{false};
};

/** Adds --quiet and --json to a subcommand. */
void AddCommonFlags(CLI::App* command, CommonFlags* flags);

/** Renders progress on stderr: one line per stage; fractions as a live bar on a terminal and as
a few lines otherwise. Silent with --quiet. */
class Progress {
 public:
  explicit Progress(bool quiet);
  /** A new stage ("planning", "simulating run 2/5"); ends the previous one. */
  void Stage(const std::string& text);
  /** done/total of the current stage (seconds, nodes, ...); `detail` is appended. */
  void Fraction(double done, double total, const std::string& detail = "");
  /** A finished stage with its result ("regions: 14 in 0.031 s"). */
  void Note(const std::string& text);
  /** Ends the live line, if any. */
  void Finish();
  bool quiet() const { return quiet_; }

 private:
  bool quiet_;
  bool tty_;
  bool live_{false};
  std::string stage_;
  int last_quarter_{-1};
  std::chrono::steady_clock::time_point last_draw_{};
};

/** The environment flags of a command. */
struct EnvironmentFlags {
  std::string start;
  std::string goal;
  std::vector<std::string> via;
  std::string bounds;
  std::optional<double> radius;
  std::vector<std::string> seeds;
  bool no_via{false};
  // How the file is read (environment::LoadOptions); unset members keep the base's value.
  std::vector<std::string> package_paths;
  std::optional<double> mesh_scale;
  std::optional<double> decomposition_tolerance;
  std::optional<double> voxel;
  std::string unknown;
};

/** Adds --start, --goal, --via (repeatable), --no-via, --bounds, --radius and --seed
(repeatable) to `command`. */
void AddEnvironmentFlags(CLI::App* command, EnvironmentFlags* flags);

/** The overrides the flags ask for. @throws std::invalid_argument naming the flag. */
environment::EnvironmentOverrides ParseOverrides(const EnvironmentFlags& flags);

/** `base` with what the loading flags (--package-path, --mesh-scale, --decomposition-tolerance,
--voxel, --unknown) ask for: --package-path folders come before the base's.
@throws std::invalid_argument naming the flag. */
environment::LoadOptions ParseLoadOptions(const EnvironmentFlags& flags,
                                          const environment::LoadOptions& base = {});

/** Loads a course name or YAML/URDF file, applies the flags and validates.
@throws std::invalid_argument as environment::LoadValidEnvironment(). */
environment::Environment LoadEnvironmentWithFlags(const std::string& spec,
                                                  const EnvironmentFlags& flags);

/** Prints `j` (2-space indented) on stdout. */
void PrintJson(const nlohmann::ordered_json& j);

/** [x, y, z] for JSON. */
nlohmann::ordered_json JsonVector(const Eigen::Vector3d& v);

/** A number with `digits` significant digits for human output. */
std::string Num(double value, int digits = 4);

/** Seconds as "12 ms" / "1.23 s". */
std::string Seconds(double seconds);

/** Metres as "12.3 mm" / "4.56 cm" / "1.20 m". */
std::string Metres(double metres);

/** Wall-clock seconds since `start`. */
double SecondsSince(std::chrono::steady_clock::time_point start);

/** One line: newlines and tabs replaced by spaces. */
std::string OneLine(std::string text);

/** Runs `body`, turning exceptions into exit codes with a one-line message on stderr prefixed
with "clutterfly <command>: ". */
int RunCommand(const std::string& command, const std::function<int()>& body);

}  // namespace clutterfly::cli
