# The planning formulations and the planner: piece layout on the region graph, the tight
# assignment (own branch-and-bound over own QP/SOCP), the paper's MISOCP, the sum-of-squares
# polish and the chain programs they share (built on optimization/'s SDP front end), the
# certificate, and the top-level API.
clutterfly_add_module(planning
  SOURCES
    chain_spec.cc
    chain_basis.cc
    chain_program.cc
    interval_sos.cc
    polish.cc
    time_allocation.cc
    dense_cone_qp.cc
    paper_misocp.cc
    region_graph.cc
    assignment.cc
    certificate.cc
    dynamic_limits.cc
    planner.cc
    pipeline.cc
  DEPS clutterfly::geometry clutterfly::environment clutterfly::regions clutterfly::trajectory
       clutterfly::optimization Threads::Threads)

clutterfly_add_test(planning_test
  SOURCES
    test/assignment_test.cc
    test/certificate_test.cc
    test/dynamic_limits_test.cc
    test/interval_sos_test.cc
    test/chain_basis_test.cc
    test/dense_cone_qp_test.cc
  DEPS clutterfly::planning)

clutterfly_add_test(planner_pipeline_test
  SOURCES test/planner_test.cc
  DEPS clutterfly::planning)

# DSDP (Debian libdsdp-dev, Argonne licence) as an independent SDP solver, tests only.
find_path(DSDP_INCLUDE_DIR dsdp/dsdp5.h)
find_library(DSDP_LIBRARY NAMES dsdp)
set(POLISH_TEST_SOURCES test/polish_test.cc test/time_allocation_test.cc test/oracles.cc)
if(DSDP_INCLUDE_DIR AND DSDP_LIBRARY)
  list(APPEND POLISH_TEST_SOURCES test/dsdp_oracle.cc)
endif()
clutterfly_add_test(polish_test
  SOURCES ${POLISH_TEST_SOURCES}
  DEPS clutterfly::planning)
if(TARGET polish_test AND DSDP_INCLUDE_DIR AND DSDP_LIBRARY)
  target_include_directories(polish_test PRIVATE ${DSDP_INCLUDE_DIR})
  target_link_libraries(polish_test PRIVATE ${DSDP_LIBRARY} ${LAPACK_LIBRARIES} ${BLAS_LIBRARIES} m)
  target_compile_definitions(polish_test PRIVATE CLUTTERFLY_HAVE_DSDP=1)
endif()

clutterfly_add_test(paper_misocp_test
  SOURCES test/paper_misocp_test.cc test/oracles.cc
  DEPS clutterfly::planning)

# Bonmin (EPL) as an oracle for the branch-and-bound, tests only.
if(TARGET PkgConfig::BONMIN)
  clutterfly_add_test(bonmin_oracle_test
    SOURCES test/bonmin_oracle_test.cc test/bonmin_oracle.cc test/oracles.cc
    DEPS clutterfly::planning PkgConfig::BONMIN)
endif()

# The SOS programs: polish and paper MISOCP against their solvers (bench/results/sos.md).
clutterfly_add_benchmark(sos_bench
  SOURCES ${PROJECT_SOURCE_DIR}/bench/sos_bench.cc
  DEPS clutterfly::planning
  SMOKE_FILTER Smoke)
if(TARGET sos_bench AND TARGET PkgConfig::BONMIN)
  target_sources(sos_bench PRIVATE test/bonmin_oracle.cc)
  target_link_libraries(sos_bench PRIVATE PkgConfig::BONMIN)
  target_compile_definitions(sos_bench PRIVATE CLUTTERFLY_SOS_BENCH_BONMIN=1)
endif()

# Courses end to end, random fields up to 100 regions, and the formulations side by side
# (bench/results/planning.md). Bonmin (EPL) joins the comparison when it is installed.
clutterfly_add_benchmark(planning_bench
  SOURCES ${PROJECT_SOURCE_DIR}/bench/planning_bench.cc
  DEPS clutterfly::planning clutterfly::environment clutterfly::regions
  SMOKE_FILTER Smoke)
if(TARGET planning_bench AND TARGET PkgConfig::BONMIN)
  target_sources(planning_bench PRIVATE test/bonmin_oracle.cc)
  target_link_libraries(planning_bench PRIVATE PkgConfig::BONMIN)
  target_compile_definitions(planning_bench PRIVATE CLUTTERFLY_PLANNING_BENCH_BONMIN=1)
endif()
