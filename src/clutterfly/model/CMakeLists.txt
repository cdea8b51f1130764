clutterfly_add_module(model
  SOURCES vehicle.cc vehicle_yaml.cc rotation.cc motor.cc rigid_body.cc require.cc
  DEPS yaml-cpp::yaml-cpp)

clutterfly_add_test(model_test
  SOURCES test/model_test.cc
  DEPS clutterfly::model)
