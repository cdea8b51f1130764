cmake_minimum_required(VERSION 3.22)
project(clutterfly VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the CLI, the tests' numerical work and the benchmarks all want it.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CLUTTERFLY_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CLUTTERFLY_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(CLUTTERFLY_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
option(CLUTTERFLY_LONG_TESTS "Register the long-running property tests with ctest" OFF)
option(CLUTTERFLY_BUILD_PYTHON "Build the Python module (python/; needs pybind11-dev, python3-dev, python3-numpy)" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

include(GNUInstallDirs)
include(cmake/Dependencies.cmake)
include(cmake/ClutterflyTargets.cmake)

if(CLUTTERFLY_BUILD_TESTS)
  enable_testing()
  # Helpers shared by the tests (clutterfly::testing), linked into each by clutterfly_add_test().
  add_subdirectory(src/clutterfly/testing)
endif()

# Modules, in dependency order (each only uses the ones above it).
set(CLUTTERFLY_MODULES
  geometry        # polytopes, ellipsoids, small LPs, closest points
  environment     # obstacles, YAML/URDF loaders, built-in courses, random fields
  regions         # IRIS: separating hyperplanes + maximum-volume inscribed ellipsoid, seeding
  trajectory      # piecewise polynomials in Bernstein form
  optimization    # solvers: QP/SOCP, SDP (CSDP and native back ends), branch-and-bound
  planning        # formulations (assignment, paper MISOCP, SOS polish), planner, certificate
  verification    # exact collision checks written apart from the planner (tests, bench, metrics)
  model           # Crazyflie parameters, rigid-body dynamics, motors, battery
  flatness        # flat outputs -> full state and inputs
  control         # attitude PD, LQR, TVLQR
  simulation      # closed loop: plant + on-board loop + estimator + mocap; metrics; max speed
  baseline        # OMPL RRT* + minimum-snap smoothing (the sampling-based comparison)
  io              # trajectory JSON, Crazyswarm CSV, poly4d, sampled CSV, LCM
  report          # offline HTML report
  sysid           # grey-box system identification from flight logs
  station         # real-time base station over LCM
)
foreach(module IN LISTS CLUTTERFLY_MODULES)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/src/clutterfly/${module}/CMakeLists.txt")
    add_subdirectory(src/clutterfly/${module})
  endif()
endforeach()

if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/apps/CMakeLists.txt")
  add_subdirectory(apps)
endif()
if(CLUTTERFLY_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(CLUTTERFLY_BUILD_FUZZERS AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt")
  add_subdirectory(fuzz)
endif()

# Install: the libraries (above), their public headers and the generated LCM headers, and the
# CMake package: find_package(clutterfly CONFIG) gives clutterfly::<module> (examples/cpp).
install(DIRECTORY src/clutterfly DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT cpp
  FILES_MATCHING PATTERN "*.h"
  PATTERN test EXCLUDE PATTERN testing EXCLUDE)
install(DIRECTORY ${PROJECT_BINARY_DIR}/generated/clutterfly_lcm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  COMPONENT cpp FILES_MATCHING PATTERN "*.hpp")
set(CLUTTERFLY_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/clutterfly)
install(EXPORT clutterflyTargets NAMESPACE clutterfly:: DESTINATION ${CLUTTERFLY_CMAKE_DIR} COMPONENT cpp)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/clutterflyConfig.cmake.in
  ${PROJECT_BINARY_DIR}/clutterflyConfig.cmake INSTALL_DESTINATION ${CLUTTERFLY_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/clutterflyConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/clutterflyConfig.cmake ${PROJECT_BINARY_DIR}/clutterflyConfigVersion.cmake
  cmake/LibraryDependencies.cmake DESTINATION ${CLUTTERFLY_CMAKE_DIR} COMPONENT cpp)

if(CLUTTERFLY_BUILD_TESTS AND TARGET clutterfly::planning)
  # cmake --install into a fresh prefix, then examples/cpp built against it (label unit).
  add_test(NAME install_example_cpp
    COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_install.sh ${PROJECT_BINARY_DIR} ${PROJECT_BINARY_DIR}/install-check)
  set_tests_properties(install_example_cpp PROPERTIES LABELS unit TIMEOUT 600)
endif()
