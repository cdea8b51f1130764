# A project of its own that uses an installed clutterfly:
#   cmake --install build --prefix /opt/clutterfly
#   cmake -S examples/cpp -B /tmp/example -G Ninja -DCMAKE_PREFIX_PATH=/opt/clutterfly
#   cmake --build /tmp/example && /tmp/example/plan_course strings
cmake_minimum_required(VERSION 3.22)
project(clutterfly_example LANGUAGES C CXX)

find_package(clutterfly 0.1 CONFIG REQUIRED)

add_executable(plan_course plan_course.cc)
target_compile_features(plan_course PRIVATE cxx_std_20)
target_link_libraries(plan_course PRIVATE clutterfly::planning clutterfly::io clutterfly::environment)
