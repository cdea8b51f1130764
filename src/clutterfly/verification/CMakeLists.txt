# Verification: exact collision checks written apart from the planner's certificate.
# Core: Eigen + the trajectory type only. FCL is the independent, sampled cross-check.
set(_verification_deps clutterfly::trajectory)
foreach(_dep geometry environment)
  if(TARGET clutterfly::${_dep})
    list(APPEND _verification_deps clutterfly::${_dep})
  endif()
endforeach()

clutterfly_add_module(verification
  SOURCES hull_distance.cc clearance.cc sampled_check.cc
  DEPS ${_verification_deps})
target_link_libraries(clutterfly_verification PRIVATE PkgConfig::FCL)

clutterfly_add_test(verification_test
  SOURCES test/hull_distance_test.cc test/clearance_test.cc test/sampled_check_test.cc
  DEPS clutterfly::verification PkgConfig::FCL)
