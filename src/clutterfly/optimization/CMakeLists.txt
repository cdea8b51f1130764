# The solver layer: interior-point QP/SOCP with its own sparse LDL', the SDP front end with its
# CSDP and native interior-point back ends, and a generic best-first branch-and-bound. It builds
# no planning program and knows nothing of quadrotors (the formulations live in planning/).
clutterfly_add_module(optimization
  SOURCES
    qp.cc
    sparse_ldl.cc
    branch_and_bound.cc
    sdp.cc
    sdp_reduce.cc
    sdp_csdp.cc
    sdp_native.cc
  DEPS Csdp::csdp Threads::Threads)

clutterfly_add_test(optimization_test
  SOURCES test/qp_test.cc test/sparse_ldl_test.cc test/branch_and_bound_test.cc
  DEPS clutterfly::optimization)

clutterfly_add_test(sdp_test
  SOURCES test/sdp_test.cc
  DEPS clutterfly::optimization)
if(TARGET sdp_test)
  # Recorded SDPs the tests replay (test/data/README.md).
  target_compile_definitions(sdp_test PRIVATE
    CLUTTERFLY_SDP_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/test/data")
endif()

# The QP and its sparse LDL' kernels on recorded assignment relaxations (bench/results/solvers.md).
clutterfly_add_benchmark(qp_bench
  SOURCES ${PROJECT_SOURCE_DIR}/bench/qp_bench.cc
  DEPS clutterfly::optimization
  SMOKE_FILTER Smoke)
