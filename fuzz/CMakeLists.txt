# libFuzzer targets for every input parser (docs/fuzzing.md; run them with scripts/fuzz.sh).
# Needs clang: configure a separate build directory with -DCMAKE_CXX_COMPILER=clang++
# -DCLUTTERFLY_BUILD_FUZZERS=ON and instrument the libraries too (scripts/fuzz.sh passes
# -fsanitize=fuzzer-no-link,address,undefined for the whole build directory).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CLUTTERFLY_BUILD_FUZZERS needs clang (libFuzzer); got ${CMAKE_CXX_COMPILER_ID}. "
                      "Configure with -DCMAKE_CXX_COMPILER=clang++ (scripts/fuzz.sh does).")
endif()

add_custom_target(clutterfly_fuzzers)

# clutterfly_add_fuzzer(NAME SOURCE DEPS ...): only when every dependency target exists, so the
# list can name parsers that land later.
function(clutterfly_add_fuzzer NAME)
  cmake_parse_arguments(ARG "" "SOURCE" "DEPS" ${ARGN})
  foreach(dep IN LISTS ARG_DEPS)
    if(NOT TARGET ${dep})
      message(STATUS "fuzz: skipping ${NAME} (no target ${dep})")
      return()
    endif()
  endforeach()
  add_executable(${NAME} ${ARG_SOURCE})
  target_compile_features(${NAME} PRIVATE cxx_std_20)
  target_include_directories(${NAME} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${NAME} PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
  target_link_options(${NAME} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${NAME} PRIVATE ${ARG_DEPS})
  set_target_properties(${NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  add_dependencies(clutterfly_fuzzers ${NAME})
endfunction()

clutterfly_add_fuzzer(fuzz_yaml_environment SOURCE fuzz_yaml_environment.cc DEPS clutterfly::environment)
clutterfly_add_fuzzer(fuzz_urdf_environment SOURCE fuzz_urdf_environment.cc DEPS clutterfly::environment)
clutterfly_add_fuzzer(fuzz_sdf_environment SOURCE fuzz_sdf_environment.cc DEPS clutterfly::environment)
clutterfly_add_fuzzer(fuzz_trajectory_json SOURCE fuzz_trajectory_json.cc DEPS clutterfly::io)
clutterfly_add_fuzzer(fuzz_crazyswarm_csv SOURCE fuzz_crazyswarm_csv.cc DEPS clutterfly::io)
clutterfly_add_fuzzer(fuzz_poly4d SOURCE fuzz_poly4d.cc DEPS clutterfly::io)
clutterfly_add_fuzzer(fuzz_sampled_csv SOURCE fuzz_sampled_csv.cc DEPS clutterfly::io)
clutterfly_add_fuzzer(fuzz_lcm_trajectory SOURCE fuzz_lcm_trajectory.cc DEPS clutterfly::io)
clutterfly_add_fuzzer(fuzz_vehicle_yaml SOURCE fuzz_vehicle_yaml.cc DEPS clutterfly::model)
clutterfly_add_fuzzer(fuzz_regions_json SOURCE fuzz_regions_json.cc DEPS clutterfly::regions)
# Meshes (assimp) and their convex decomposition.
clutterfly_add_fuzzer(fuzz_mesh SOURCE fuzz_mesh.cc DEPS clutterfly::environment)

# Writes the seed corpus of the generated formats (JSON, CSV, poly4d, LCM); not a fuzzer.
if(TARGET clutterfly::io AND TARGET clutterfly::regions)
  add_executable(fuzz_make_corpus make_corpus.cc)
  target_compile_features(fuzz_make_corpus PRIVATE cxx_std_20)
  target_link_options(fuzz_make_corpus PRIVATE -fsanitize=address,undefined)
  target_link_libraries(fuzz_make_corpus PRIVATE clutterfly::io clutterfly::regions)
  set_target_properties(fuzz_make_corpus PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endif()
# Point clouds and OctoMap maps (environment/point_cloud.h, octomap_map.h).
clutterfly_add_fuzzer(fuzz_point_cloud SOURCE fuzz_point_cloud.cc DEPS clutterfly::environment)
clutterfly_add_fuzzer(fuzz_octomap SOURCE fuzz_octomap.cc DEPS clutterfly::environment)
