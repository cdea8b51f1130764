# The third-party libraries the clutterfly libraries link, as imported targets. Included by
# Dependencies.cmake for the build and by the installed clutterflyConfig.cmake (so a project that
# calls find_package(clutterfly CONFIG) gets the same targets, Csdp::csdp and Qhull::qhull_r_c
# included). Debian packages: see scripts/setup.sh.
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

# LCM (LGPL, dynamically linked).
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)

pkg_check_modules(OMPL REQUIRED IMPORTED_TARGET ompl)
pkg_check_modules(FCL REQUIRED IMPORTED_TARGET fcl)
find_package(Ceres REQUIRED)

# zlib inflates the model part of 3MF archives to find its unit (environment/mesh_obstacles.h).
find_package(ZLIB REQUIRED)
