clutterfly_add_module(optimization
  SOURCES qp.cc)

clutterfly_add_test(optimization_test
  SOURCES test/qp_test.cc
  DEPS clutterfly::optimization)
