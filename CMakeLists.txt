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

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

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
if(CLUTTERFLY_BUILD_FUZZERS AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt")
  add_subdirectory(fuzz)
endif()
