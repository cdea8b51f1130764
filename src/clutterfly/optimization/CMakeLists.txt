clutterfly_add_module(optimization
  SOURCES qp.cc sparse_ldl.cc branch_and_bound.cc)

clutterfly_add_test(optimization_test
  SOURCES test/qp_test.cc test/sparse_ldl_test.cc test/branch_and_bound_test.cc
  DEPS clutterfly::optimization)
