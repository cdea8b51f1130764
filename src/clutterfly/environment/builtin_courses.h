#pragma once
// Internal: the built-in courses' YAML text, compiled in from data/courses/*.yaml by the
// module's CMakeLists.txt (generated builtin_courses.cc).

#include <string>
#include <vector>

namespace clutterfly::environment::internal {

struct BuiltinCourse {
  std::string name;
  std::string yaml;
};

const std::vector<BuiltinCourse>& BuiltinCourses();

}  // namespace clutterfly::environment::internal
