# The planner: assignment of pieces to regions (tight formulation, own branch-and-bound),
# polish, certificate, and the top-level API.
clutterfly_add_module(planning
  SOURCES
    region_graph.cc
    assignment.cc
    certificate.cc
    safety_certificate.cc
    planner.cc
    pipeline.cc
  DEPS clutterfly::geometry clutterfly::environment clutterfly::regions clutterfly::trajectory
       clutterfly::optimization clutterfly::sos)

clutterfly_add_test(planning_test
  SOURCES
    test/assignment_test.cc
    test/certificate_test.cc
  DEPS clutterfly::planning)

clutterfly_add_test(planner_pipeline_test
  SOURCES test/planner_test.cc
  DEPS clutterfly::planning)

# Courses end to end, random fields up to 100 regions, and the formulations side by side
# (bench/results/planning.md). Bonmin (EPL) joins the comparison when it is installed.
clutterfly_add_benchmark(planning_bench
  SOURCES ${PROJECT_SOURCE_DIR}/bench/planning_bench.cc
  DEPS clutterfly::planning clutterfly::environment clutterfly::regions
  SMOKE_FILTER Smoke)
if(TARGET planning_bench AND TARGET PkgConfig::BONMIN)
  target_sources(planning_bench PRIVATE ${PROJECT_SOURCE_DIR}/src/clutterfly/sos/test/bonmin_oracle.cc)
  target_link_libraries(planning_bench PRIVATE PkgConfig::BONMIN)
  target_compile_definitions(planning_bench PRIVATE CLUTTERFLY_PLANNING_BENCH_BONMIN=1)
endif()
