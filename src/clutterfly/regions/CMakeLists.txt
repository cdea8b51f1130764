clutterfly_add_module(regions
  SOURCES mvie.cc iris.cc region_set.cc region_set_io.cc seeding.cc
  DEPS clutterfly::geometry clutterfly::environment nlohmann_json::nlohmann_json Threads::Threads)

clutterfly_add_test(regions_iris_test
  SOURCES test/iris_test.cc
  DEPS clutterfly::regions)
