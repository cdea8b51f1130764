# Verification: exact collision checks written apart from the planner's certificate.
# Core: Eigen + the trajectory type only. FCL is the independent, sampled cross-check.
# The checks use the trajectory type and Eigen only (environment::Obstacle and
# geometry::VPolytope through their inline accessors); property_check.cc draws random problems
# from the environment module's generators.
set(_verification_deps clutterfly::trajectory clutterfly::environment)

clutterfly_add_module(verification
  SOURCES hull_distance.cc clearance.cc sampled_check.cc property_check.cc
  DEPS ${_verification_deps})
target_link_libraries(clutterfly_verification PRIVATE PkgConfig::FCL)

clutterfly_add_test(verification_test
  SOURCES test/hull_distance_test.cc test/clearance_test.cc test/sampled_check_test.cc
          test/property_check_test.cc
  DEPS clutterfly::verification clutterfly::geometry PkgConfig::FCL)

# Crashes found by the fuzzers (fuzz/, docs/fuzzing.md), as regression tests of the parsers'
# contracts; the parsers belong to io and model (added after this module, so test for their
# folders rather than their targets).
if(EXISTS "${PROJECT_SOURCE_DIR}/src/clutterfly/io/CMakeLists.txt" AND
   EXISTS "${PROJECT_SOURCE_DIR}/src/clutterfly/model/CMakeLists.txt")
  clutterfly_add_test(verification_parser_regression_test
    SOURCES test/parser_regression_test.cc
    DEPS clutterfly::io clutterfly::model clutterfly::regions)
endif()

# The planning pipeline through the property harness: 20 problems by default, 1000 as LONG.
if(TARGET clutterfly::planning)
  clutterfly_add_test(verification_pipeline_property_test
    SOURCES test/pipeline_property_test.cc
    DEPS clutterfly::verification clutterfly::planning)
  clutterfly_add_test(verification_pipeline_property_long_test LONG
    SOURCES test/pipeline_property_test.cc
    DEPS clutterfly::verification clutterfly::planning)
  if(TARGET verification_pipeline_property_long_test)
    target_compile_definitions(verification_pipeline_property_long_test PRIVATE CLUTTERFLY_PROPERTY_PROBLEMS=1000)
  endif()
endif()
