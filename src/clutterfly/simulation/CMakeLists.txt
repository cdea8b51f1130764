clutterfly_add_module(simulation
  SOURCES estimator.cc metrics.cc plant.cc simulator.cc onboard_simulator.cc flights.cc max_speed.cc
          limits_search.cc  # the limits search of maxspeed (issue 14): needs planning's re-timing
  DEPS clutterfly::planning clutterfly::control clutterfly::flatness clutterfly::model clutterfly::geometry
       clutterfly::trajectory Threads::Threads)

clutterfly_add_test(simulation_test
  SOURCES test/simulation_test.cc test/plant_test.cc test/onboard_simulator_test.cc
          test/limits_search_test.cc
  DEPS clutterfly::simulation clutterfly::verification)

clutterfly_add_benchmark(simulation_bench
  SOURCES ${PROJECT_SOURCE_DIR}/bench/simulation_bench.cc
  DEPS clutterfly::simulation
  SMOKE_FILTER Smoke)
