# Baseline: OMPL RRT* + unconstrained minimum-snap smoothing (Richter, Bry and Roy 2013), the
# sampling-based pipeline the paper compares itself with.
# environment::Environment is used through its header (a plain struct) only.
set(_baseline_deps clutterfly::trajectory clutterfly::geometry clutterfly::verification)

clutterfly_add_module(baseline
  SOURCES min_snap.cc rrt_star_min_snap.cc comparison.cc
  DEPS ${_baseline_deps})
target_link_libraries(clutterfly_baseline PRIVATE PkgConfig::OMPL)

clutterfly_add_test(baseline_test
  SOURCES test/min_snap_test.cc test/rrt_star_min_snap_test.cc test/comparison_test.cc
  DEPS clutterfly::baseline)

if(TARGET clutterfly::environment AND TARGET clutterfly::planning)
  clutterfly_add_benchmark(baseline_bench
    SOURCES ${PROJECT_SOURCE_DIR}/bench/baseline_bench.cc
    DEPS clutterfly::baseline clutterfly::environment clutterfly::planning
    SMOKE_FILTER "BM_Smoke|BM_HullDistance/8$")
endif()

# Scaling study (issue 7, item 3): time per pipeline stage against obstacles and regions. A plain
# program (not a Google Benchmark), beside the benchmarks in <build>/bench; its quick mode is a
# smoke test, and a second test checks the files it wrote (never any time).
if(CLUTTERFLY_BUILD_BENCHMARKS AND TARGET clutterfly::environment AND TARGET clutterfly::planning)
  add_executable(scaling_study ${PROJECT_SOURCE_DIR}/bench/scaling_study.cc)
  target_compile_features(scaling_study PRIVATE cxx_std_20)
  target_compile_options(scaling_study PRIVATE ${CLUTTERFLY_WARNINGS})
  target_link_libraries(scaling_study PRIVATE clutterfly::planning clutterfly::environment Threads::Threads)
  target_compile_definitions(scaling_study PRIVATE CLUTTERFLY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(scaling_study PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  if(CLUTTERFLY_BUILD_TESTS)
    set(_scaling_quick_dir ${CMAKE_CURRENT_BINARY_DIR}/scaling_quick)
    add_test(NAME scaling_study_smoke
      COMMAND scaling_study --quick --out-dir ${_scaling_quick_dir})
    set_tests_properties(scaling_study_smoke PROPERTIES LABELS smoke TIMEOUT 300
      FIXTURES_SETUP scaling_quick_output)
    # The files exist; each SVG starts with <svg and has one polyline per stage in each panel.
    set(_stages "inflation segmentation layout assignment polish certificate total")
    add_test(NAME scaling_study_output
      COMMAND sh -c "set -e; d='${_scaling_quick_dir}'; grep -q '^# Scaling study' \"$d/scaling.md\"; for f in \"$d/scaling.svg\" \"$d/scaling_regions.svg\"; do head -c 4 \"$f\" | grep -q '^<svg'; tail -n 1 \"$f\" | grep -q '</svg>'; for s in ${_stages}; do test \"$(grep -c \"<polyline data-series=\\\"$s\\\"\" \"$f\")\" -ge 2; done; done")
    set_tests_properties(scaling_study_output PROPERTIES LABELS smoke TIMEOUT 60
      FIXTURES_REQUIRED scaling_quick_output)
  endif()
endif()
