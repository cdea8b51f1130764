clutterfly_add_module(trajectory
  SOURCES piecewise_polynomial.cc)

clutterfly_add_test(trajectory_test
  SOURCES test/piecewise_polynomial_test.cc
  DEPS clutterfly::trajectory)
