# Every third-party dependency, found once. All come from Debian packages installed by
# scripts/setup.sh. Licences: see README.md (no GPL library is linked into the product).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)

# qhull (reentrant C interface, libqhull_r).
find_path(QHULL_R_INCLUDE_DIR libqhull_r/libqhull_r.h REQUIRED)
find_library(QHULL_R_LIBRARY NAMES qhull_r REQUIRED)
if(NOT TARGET Qhull::qhull_r_c)
  add_library(Qhull::qhull_r_c UNKNOWN IMPORTED)
  set_target_properties(Qhull::qhull_r_c PROPERTIES
    IMPORTED_LOCATION "${QHULL_R_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${QHULL_R_INCLUDE_DIR}")
endif()

find_package(yaml-cpp REQUIRED)
if(NOT TARGET yaml-cpp::yaml-cpp)
  add_library(yaml-cpp::yaml-cpp INTERFACE IMPORTED)
  target_link_libraries(yaml-cpp::yaml-cpp INTERFACE yaml-cpp)
endif()
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)

# CSDP (libsdp-dev): C library, no CMake config.
find_path(CSDP_INCLUDE_DIR csdp/declarations.h REQUIRED)
find_library(CSDP_LIBRARY NAMES sdp REQUIRED)
find_package(BLAS REQUIRED)
find_package(LAPACK REQUIRED)
if(NOT TARGET Csdp::csdp)
  add_library(Csdp::csdp UNKNOWN IMPORTED)
  set_target_properties(Csdp::csdp PROPERTIES
    IMPORTED_LOCATION "${CSDP_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${CSDP_INCLUDE_DIR}/csdp"
    INTERFACE_COMPILE_DEFINITIONS "NOSHORTS;USEGETTIME"
    INTERFACE_LINK_LIBRARIES "${LAPACK_LIBRARIES};${BLAS_LIBRARIES};m")
endif()

# LCM (LGPL, dynamically linked): lcm-gen generates the message types.
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_program(LCM_GEN_EXECUTABLE lcm-gen REQUIRED)

pkg_check_modules(OMPL REQUIRED IMPORTED_TARGET ompl)
pkg_check_modules(FCL REQUIRED IMPORTED_TARGET fcl)
find_package(Ceres REQUIRED)
# Bonmin (EPL): used only as an independent oracle in tests, never in the product.
pkg_check_modules(BONMIN IMPORTED_TARGET bonmin)

if(CLUTTERFLY_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(CLUTTERFLY_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
