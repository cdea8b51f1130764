# Verification: exact collision checks written apart from the planner's certificate.
# Core: Eigen + the trajectory type only. FCL is the independent, sampled cross-check.
# environment::Obstacle and geometry::VPolytope appear in the interface through their inline
# accessors only, so the library needs no link to those modules.
set(_verification_deps clutterfly::trajectory)

clutterfly_add_module(verification
  SOURCES hull_distance.cc clearance.cc sampled_check.cc
  DEPS ${_verification_deps})
target_link_libraries(clutterfly_verification PRIVATE PkgConfig::FCL)

clutterfly_add_test(verification_test
  SOURCES test/hull_distance_test.cc test/clearance_test.cc test/sampled_check_test.cc
  DEPS clutterfly::verification clutterfly::geometry PkgConfig::FCL)
