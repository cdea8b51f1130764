clutterfly_add_module(control
  SOURCES attitude_controller.cc lqr.cc cascade.cc tvlqr.cc
  DEPS clutterfly::flatness clutterfly::model clutterfly::trajectory)

clutterfly_add_test(control_test
  SOURCES test/control_test.cc
  DEPS clutterfly::control)
