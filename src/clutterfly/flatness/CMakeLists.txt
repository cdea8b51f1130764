clutterfly_add_module(flatness
  SOURCES flat_outputs.cc flatness.cc
  DEPS clutterfly::model clutterfly::trajectory)

clutterfly_add_test(flatness_test
  SOURCES test/flatness_test.cc
  DEPS clutterfly::flatness)
