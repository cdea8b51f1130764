clutterfly_add_module(simulation
  SOURCES estimator.cc metrics.cc simulator.cc max_speed.cc
  DEPS clutterfly::control clutterfly::flatness clutterfly::model clutterfly::geometry
       clutterfly::trajectory Threads::Threads)

clutterfly_add_test(simulation_test
  SOURCES test/simulation_test.cc
  DEPS clutterfly::simulation)
