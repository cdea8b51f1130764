# Sum-of-squares programs through CSDP: SDP builder, interval nonnegativity certificates, the
# fixed-assignment polish and the paper's MISOCP.
if(NOT TARGET clutterfly::geometry OR NOT TARGET clutterfly::trajectory)
  message(STATUS "sos: geometry or trajectory module missing, skipping")
  return()
endif()

clutterfly_add_module(sos
  SOURCES
    sdp.cc
    native_sdp.cc
    interval_sos.cc
    chain_basis.cc
    chain_program.cc
    polynomial_program.cc
    polish.cc
    paper_misocp.cc
  DEPS clutterfly::geometry clutterfly::trajectory Csdp::csdp Threads::Threads)

clutterfly_add_test(sos_test
  SOURCES
    test/sdp_test.cc
    test/interval_sos_test.cc
    test/chain_basis_test.cc
  DEPS clutterfly::sos)
if(TARGET sos_test)
  # Recorded SDPs the tests replay (test/data/README.md).
  target_compile_definitions(sos_test PRIVATE
    CLUTTERFLY_SOS_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/test/data")
endif()

# DSDP (Debian libdsdp-dev, Argonne licence) as an independent SDP solver, tests only.
find_path(DSDP_INCLUDE_DIR dsdp/dsdp5.h)
find_library(DSDP_LIBRARY NAMES dsdp)
set(SOS_POLISH_TEST_SOURCES test/polish_test.cc test/oracles.cc)
if(DSDP_INCLUDE_DIR AND DSDP_LIBRARY)
  list(APPEND SOS_POLISH_TEST_SOURCES test/dsdp_oracle.cc)
endif()
clutterfly_add_test(sos_polish_test
  SOURCES ${SOS_POLISH_TEST_SOURCES}
  DEPS clutterfly::sos)
if(TARGET sos_polish_test AND DSDP_INCLUDE_DIR AND DSDP_LIBRARY)
  target_include_directories(sos_polish_test PRIVATE ${DSDP_INCLUDE_DIR})
  target_link_libraries(sos_polish_test PRIVATE ${DSDP_LIBRARY} ${LAPACK_LIBRARIES} ${BLAS_LIBRARIES} m)
  target_compile_definitions(sos_polish_test PRIVATE CLUTTERFLY_HAVE_DSDP=1)
endif()

clutterfly_add_test(sos_paper_misocp_test
  SOURCES test/paper_misocp_test.cc test/oracles.cc
  DEPS clutterfly::sos)

# Bonmin (EPL) as an oracle for the branch-and-bound, tests only.
if(TARGET PkgConfig::BONMIN)
  clutterfly_add_test(sos_bonmin_test
    SOURCES test/bonmin_oracle_test.cc test/bonmin_oracle.cc test/oracles.cc
    DEPS clutterfly::sos PkgConfig::BONMIN)
endif()

clutterfly_add_benchmark(sos_bench
  SOURCES ${PROJECT_SOURCE_DIR}/bench/sos_bench.cc
  DEPS clutterfly::sos
  SMOKE_FILTER Smoke)
if(TARGET sos_bench AND TARGET PkgConfig::BONMIN)
  target_sources(sos_bench PRIVATE test/bonmin_oracle.cc)
  target_link_libraries(sos_bench PRIVATE PkgConfig::BONMIN)
  target_compile_definitions(sos_bench PRIVATE CLUTTERFLY_SOS_BENCH_BONMIN=1)
endif()
