# Every third-party dependency, found once. All come from Debian packages installed by
# scripts/setup.sh. Licences: see README.md (no GPL library is linked into the product).
# What the libraries link (also what the installed CMake package finds again):
include(${CMAKE_CURRENT_LIST_DIR}/LibraryDependencies.cmake)
find_package(CLI11 REQUIRED)
# SDFormat worlds (libsdformat-dev; brings ignition-math6): linked only by the plugin that the
# environment library opens on the first .sdf/.world load (environment/sdf_plugin.h); neither
# this nor assimp is needed by the installed package.
find_package(sdformat12 REQUIRED)
# assimp (BSD; libassimp-dev) reads the mesh files (environment/mesh_obstacles.h): linked only by
# the plugin the environment library opens on the first mesh file (environment/mesh_plugin.h).
find_package(assimp REQUIRED)

# lcm-gen generates the LCM message types at build time.
find_program(LCM_GEN_EXECUTABLE lcm-gen REQUIRED)
# Bonmin (EPL): used only as an independent oracle in tests, never in the product.
pkg_check_modules(BONMIN IMPORTED_TARGET bonmin)
# OctoMap (BSD): writes the .bt/.ot trees the map reader is tested against (and the benchmark map).
find_package(octomap REQUIRED)

if(CLUTTERFLY_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(CLUTTERFLY_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
