#pragma once
/** @file
Reading environments: the YAML format (docs/environment_format.md), URDF through urdfdom, and
the built-in courses (the paper's four obstacle fields, compiled into the library from
data/courses/<name>.yaml).

Loaders check what the file says (syntax, types, finite numbers, positive sizes, solid hulls) and
name the file, the element and the line in every error. They do not check the mission against
the obstacles (start inside an obstacle, obstacles outside the bounds): apply command-line
overrides first, then call ValidateEnvironment() (mission.h). LoadEnvironment() with overrides
does all three. */

#include <optional>
#include <string>
#include <vector>

#include "clutterfly/environment/environment.h"

namespace clutterfly::environment {

/** Vehicle radius used when a file gives none (metres): the Crazyflie is 92 mm rotor to rotor,
so its rotors lie within 46 mm of the centre; 60 mm adds 14 mm for propeller tips and markers. */
inline constexpr double kDefaultVehicleRadius = 0.06;

/** Margin (metres) between the obstacles' bounding box and the default world bounds. */
inline constexpr double kDefaultBoundsMargin = 0.25;

/** Defaults for what a file does not say (all of a URDF's mission; any of a YAML file's):
- bounds: the bounding box of all obstacle vertices grown by kDefaultBoundsMargin on every side
  (the unit cube if there is no obstacle);
- start / goal: on the bounds' x-mid-line at mid height, kDefaultBoundsMargin / 2 inside the -x
  and +x faces of the bounds (so outside the obstacles' bounding box);
- vehicle_radius: kDefaultVehicleRadius; no waypoints, no seeds. */
void FillMissionDefaults(Environment* environment, bool has_bounds, bool has_start,
                         bool has_goal, bool has_radius);

/** Parses the YAML environment format from a file. `name` becomes the file path as given.
Relative mesh paths are resolved against the file's folder.
@throws std::invalid_argument "FILE:LINE:COLUMN: ELEMENT: what was found; what was expected" for
syntax errors, unknown keys, unknown geometry types, wrong types, non-finite numbers, sizes or
radius <= 0, duplicate obstacle names, degenerate hulls, unreadable meshes or files. */
[[nodiscard]] Environment LoadYamlEnvironment(const std::string& path,
                                              const LoadOptions& options = {});

/** As LoadYamlEnvironment() on text; `source_name` names it in messages and becomes `name`;
relative mesh paths are resolved against `base_directory`. */
[[nodiscard]] Environment ParseYamlEnvironment(const std::string& text,
                                               const std::string& source_name,
                                               const std::string& base_directory = ".",
                                               const LoadOptions& options = {});

/** The plain reader of ParseYamlEnvironment() alone (yaml_loader.cc): the environment of a
document whose obstacles are one flow map a line, or nullopt where it leaves the text to
yaml-cpp (any other form, and every document with a problem). For tests. */
[[nodiscard]] std::optional<Environment> ParsePlainYamlEnvironment(
    const std::string& text, const std::string& source_name,
    const std::string& base_directory = ".", const LoadOptions& options = {});

/** Reads every link's <collision> geometry (box, cylinder along local z, sphere, mesh), or its
<visual> geometry when the link has no <collision>, placed by its <origin> and the chain of
joints from the root link (usually "world") at the zero configuration: every joint, fixed or
not, contributes its <origin> (revolute, continuous and prismatic joints at position 0, planar
and floating joints at zero displacement; the robot as drawn). Mesh filenames are resolved by
ResolveResourceUri() (package://, model://, file://, relative to the URDF's folder) and read by
LoadMeshObstacles(). Mission fields get the defaults of FillMissionDefaults(). Obstacle names:
the link name, with "_<i>" appended when a link has several collision (or visual) elements.
@throws std::invalid_argument "FILE[:LINE]: ELEMENT: ..." for malformed XML (with line), an
invalid URDF (urdfdom's message), a URI that resolves to nothing (the package or file missing,
with the folders searched), a mesh that cannot be read, non-positive sizes, degenerate hulls. */
[[nodiscard]] Environment LoadUrdfEnvironment(const std::string& path,
                                              const LoadOptions& options = {});

/** As LoadUrdfEnvironment() on text. */
[[nodiscard]] Environment ParseUrdfEnvironment(const std::string& text,
                                               const std::string& source_name,
                                               const std::string& base_directory = ".",
                                               const LoadOptions& options = {});

/** Reads an SDFormat file (.sdf or .world) through libsdformat: the first <world>, or the file's
<model> when it has no world. Every link's <collision> geometry of every model, nested models
and <include>d models (model:// and package:// URIs found by ResolveResourceUri()) included,
static or not, is placed in the world frame as the file poses it (SDFormat's frame semantics:
relative_to, nested frames; links where the file puts them, i.e. joints at their initial
position). Box, cylinder (along local z), sphere, capsule and ellipsoid become containing
polytopes (as in primitives.h), meshes go through LoadMeshObstacles() with their <scale>; a
plane becomes a kPlaneSlabThickness thick box under the plane, reaching kPlaneSlabMargin beyond
the default bounds on every side (the default bounds are the other obstacles', extended to reach
the plane's point nearest their centre, plus kDefaultBoundsMargin, when they do not);
heightmaps are refused. Links without collision elements are skipped (SDFormat worlds carry
collision geometry wherever something is solid). Mission fields get the defaults of
FillMissionDefaults(). Obstacle names: "MODEL::...::LINK::COLLISION" (SDFormat's scoped names).
@throws std::invalid_argument "FILE[:LINE]: ..." for every error libsdformat reports (malformed
XML, schema violations, an unknown model), a URI that resolves to nothing (the folders searched),
a file with neither world nor model, non-positive sizes, heightmaps, unreadable meshes. */
[[nodiscard]] Environment LoadSdfEnvironment(const std::string& path,
                                             const LoadOptions& options = {});

/** As LoadSdfEnvironment() on text; `source_name` names it in messages and becomes `name`;
relative URIs are resolved against `base_directory`. */
[[nodiscard]] Environment ParseSdfEnvironment(const std::string& text,
                                              const std::string& source_name,
                                              const std::string& base_directory = ".",
                                              const LoadOptions& options = {});

/** Thickness (metres) of the box an SDFormat <plane> becomes, below the plane. */
inline constexpr double kPlaneSlabThickness = 0.5;

/** How far (metres) the box of an SDFormat <plane> reaches beyond the default bounds of the other
obstacles, on every side, so that bounds set with --bounds a little wider still have the floor. */
inline constexpr double kPlaneSlabMargin = 10.0;

/** A built-in course. */
struct CourseInfo {
  std::string name;
  /** One line from the course file's `description`. */
  std::string description;
};

/** The built-in courses in order of difficulty: forest, walls, poles11, strings. */
[[nodiscard]] std::vector<CourseInfo> ListCourses();

/** The YAML text of a built-in course.
@throws std::invalid_argument if there is no such course (the message lists them). */
[[nodiscard]] const std::string& BuiltinCourseYaml(const std::string& name);

/** Loads a built-in course by name, or a file by path: ".yaml"/".yml" as YAML, ".urdf" as URDF,
".sdf"/".world" as SDFormat.
@throws std::invalid_argument as the loaders, or if the argument is neither a course name nor a
file with one of those extensions. `options` (validated by ValidateLoadOptions()) are recorded
in the result's `load_options`. */
[[nodiscard]] Environment LoadEnvironment(const std::string& course_name_or_path,
                                          const LoadOptions& options = {});

}  // namespace clutterfly::environment
