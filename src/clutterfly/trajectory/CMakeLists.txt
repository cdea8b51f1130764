clutterfly_add_module(trajectory
  SOURCES bernstein.cc polynomial_roots.cc piecewise_polynomial.cc)

clutterfly_add_test(trajectory_test
  SOURCES test/bernstein_test.cc test/piecewise_polynomial_test.cc
  DEPS clutterfly::trajectory)
