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
