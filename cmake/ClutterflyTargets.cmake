# Helpers that give every module the same shape:
#   clutterfly_add_module(NAME SOURCES ... [DEPS ...])      -> library clutterfly_<NAME>, installed
#       and exported as clutterfly::<NAME> (cmake/clutterflyConfig.cmake.in)
#   clutterfly_add_test(NAME SOURCES ... [DEPS ...] [LONG]) -> GoogleTest binary linked with
#       clutterfly::testing (src/clutterfly/testing/test_utils.h), registered with ctest
#   clutterfly_add_benchmark(NAME SOURCES ... [DEPS ...] [SMOKE_FILTER regex])
#       -> Google Benchmark binary; also registered with ctest as a quick smoke run of the
#          benchmarks that match SMOKE_FILTER (default: names containing "Smoke").

# Everything linked in the build tree finds the loader plugins (libsdformat, assimp:
# environment/plugin_loader.h) in <build>/lib through its RUNPATH; CMake replaces that entry with
# INSTALL_RPATH on install.
list(APPEND CMAKE_BUILD_RPATH "${PROJECT_BINARY_DIR}/lib")

set(CLUTTERFLY_WARNINGS -Wall -Wextra -Wpedantic -Wno-unused-parameter)

function(clutterfly_add_module NAME)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(clutterfly_${NAME} ${ARG_SOURCES})
  add_library(clutterfly::${NAME} ALIAS clutterfly_${NAME})
  target_compile_features(clutterfly_${NAME} PUBLIC cxx_std_20)
  target_include_directories(clutterfly_${NAME} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(clutterfly_${NAME} PRIVATE ${CLUTTERFLY_WARNINGS})
  target_link_libraries(clutterfly_${NAME} PUBLIC Eigen3::Eigen ${ARG_DEPS})
  set_target_properties(clutterfly_${NAME} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${NAME})
  install(TARGETS clutterfly_${NAME} EXPORT clutterflyTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT cpp
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT cpp)
endfunction()

function(clutterfly_add_test NAME)
  if(NOT CLUTTERFLY_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "LONG" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${NAME} ${ARG_SOURCES})
  target_compile_features(${NAME} PRIVATE cxx_std_20)
  target_compile_options(${NAME} PRIVATE ${CLUTTERFLY_WARNINGS})
  target_link_libraries(${NAME} PRIVATE ${ARG_DEPS} clutterfly::testing
    GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${NAME} PRIVATE
    CLUTTERFLY_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CLUTTERFLY_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  if(ARG_LONG AND NOT CLUTTERFLY_LONG_TESTS)
    return()
  endif()
  set(label unit)
  if(ARG_LONG)
    set(label long)
  endif()
  gtest_discover_tests(${NAME} DISCOVERY_TIMEOUT 60
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    PROPERTIES LABELS ${label} TIMEOUT 600)
endfunction()

function(clutterfly_add_benchmark NAME)
  if(NOT CLUTTERFLY_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "SMOKE_FILTER" "SOURCES;DEPS" ${ARGN})
  if(NOT ARG_SMOKE_FILTER)
    set(ARG_SMOKE_FILTER "Smoke")
  endif()
  add_executable(${NAME} ${ARG_SOURCES})
  target_compile_features(${NAME} PRIVATE cxx_std_20)
  target_compile_options(${NAME} PRIVATE ${CLUTTERFLY_WARNINGS})
  target_link_libraries(${NAME} PRIVATE ${ARG_DEPS} benchmark::benchmark)
  target_compile_definitions(${NAME} PRIVATE
    CLUTTERFLY_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CLUTTERFLY_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  set_target_properties(${NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  if(CLUTTERFLY_BUILD_TESTS)
    add_test(NAME ${NAME}_smoke
      COMMAND ${NAME} --benchmark_filter=${ARG_SMOKE_FILTER} --benchmark_min_time=0.001)
    set_tests_properties(${NAME}_smoke PROPERTIES LABELS smoke TIMEOUT 300)
  endif()
endfunction()
