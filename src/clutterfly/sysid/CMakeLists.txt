# sysid: grey-box system identification of the quadrotor model from flight logs (Ceres).

# Vehicle telemetry message (package clutterfly_station_lcm, shared with the station module),
# generated into ${PROJECT_BINARY_DIR}/generated/clutterfly_station_lcm.
set(sysid_lcm_types vehicle_telemetry_t)
set(sysid_lcm_sources)
set(sysid_lcm_headers)
foreach(type IN LISTS sysid_lcm_types)
  list(APPEND sysid_lcm_sources ${CMAKE_CURRENT_SOURCE_DIR}/lcm/${type}.lcm)
  list(APPEND sysid_lcm_headers ${PROJECT_BINARY_DIR}/generated/clutterfly_station_lcm/${type}.hpp)
endforeach()
add_custom_command(
  OUTPUT ${sysid_lcm_headers}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/generated
  COMMAND ${LCM_GEN_EXECUTABLE} --cpp --cpp-hpath ${PROJECT_BINARY_DIR}/generated ${sysid_lcm_sources}
  DEPENDS ${sysid_lcm_sources}
  COMMENT "lcm-gen: clutterfly_station_lcm telemetry type"
  VERBATIM)
add_custom_target(clutterfly_sysid_lcm_types DEPENDS ${sysid_lcm_headers})

clutterfly_add_module(sysid
  SOURCES
    data_quality.cc
    flight_data.cc
    lcm_log_import.cc
    parameters.cc
    simulation_import.cc
    step_one.cc
    sysid.cc
    sysid_report.cc
  DEPS clutterfly::model clutterfly::simulation clutterfly::io Ceres::ceres yaml-cpp::yaml-cpp
       PkgConfig::LCM)
add_dependencies(clutterfly_sysid clutterfly_sysid_lcm_types clutterfly_lcm_types)

clutterfly_add_test(sysid_test
  SOURCES
    test/synthetic_flight.cc
    test/flight_data_test.cc
    test/step_one_test.cc
    test/sysid_test.cc
    test/simulator_sysid_test.cc
  DEPS clutterfly::sysid clutterfly::control clutterfly::simulation)

clutterfly_add_test(sysid_long_test
  SOURCES test/synthetic_flight.cc test/sysid_long_test.cc
  DEPS clutterfly::sysid clutterfly::control
  LONG)
