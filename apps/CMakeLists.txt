# The `clutterfly` command line, built into <build>/apps/clutterfly.
add_executable(clutterfly
  main.cc
  cli.cc
  workflow.cc
  cmd_environment.cc
  cmd_flight.cc
  cmd_regions.cc
  cmd_mission.cc)
target_compile_features(clutterfly PRIVATE cxx_std_20)
target_compile_options(clutterfly PRIVATE ${CLUTTERFLY_WARNINGS})
target_link_libraries(clutterfly PRIVATE
  clutterfly::report clutterfly::io clutterfly::simulation clutterfly::environment
  clutterfly::model clutterfly::regions CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
target_link_libraries(clutterfly PRIVATE clutterfly::station clutterfly::sysid)  # cmd_mission.cc
set_target_properties(clutterfly PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
# plan, demo and bench drive the planner; they are built whenever the planning module is.
if(TARGET clutterfly::planning)
  target_sources(clutterfly PRIVATE cmd_plan.cc planning_glue.cc)
  target_link_libraries(clutterfly PRIVATE clutterfly::planning)
  target_compile_definitions(clutterfly PRIVATE CLUTTERFLY_HAVE_PLANNER=1)
else()
  message(WARNING "apps: no planning module: 'clutterfly plan', 'demo' and 'bench' are not built")
endif()

if(CLUTTERFLY_BUILD_TESTS)
  # Runs the built binary: exit codes, one-line errors, --json, no partial files.
  clutterfly_add_test(cli_test
    SOURCES test/cli_test.cc test/run_cli.cc
    DEPS clutterfly::io nlohmann_json::nlohmann_json)
  target_compile_definitions(cli_test PRIVATE CLUTTERFLY_CLI="$<TARGET_FILE:clutterfly>"
    CLUTTERFLY_HAVE_PLANNER=$<BOOL:$<TARGET_EXISTS:clutterfly::planning>>)
  add_dependencies(cli_test clutterfly)
  # sysid, station, simvehicle through the binary; two processes over tcpq:// on 127.0.0.1.
  clutterfly_add_test(mission_cli_test
    SOURCES test/mission_cli_test.cc test/run_cli.cc
    DEPS clutterfly::station clutterfly::sysid clutterfly::io nlohmann_json::nlohmann_json)
  target_compile_definitions(mission_cli_test PRIVATE CLUTTERFLY_CLI="$<TARGET_FILE:clutterfly>")
  add_dependencies(mission_cli_test clutterfly)
endif()

if(CLUTTERFLY_BUILD_TESTS)
  # URDF package:// meshes and SDFormat worlds through the binary (exit 2, the folders searched).
  clutterfly_add_test(robot_files_cli_test
    SOURCES test/robot_files_cli_test.cc test/run_cli.cc
    DEPS nlohmann_json::nlohmann_json)
  target_compile_definitions(robot_files_cli_test PRIVATE CLUTTERFLY_CLI="$<TARGET_FILE:clutterfly>"
    CLUTTERFLY_HAVE_PLANNER=$<BOOL:$<TARGET_EXISTS:clutterfly::planning>>)
  add_dependencies(robot_files_cli_test clutterfly)
  # A plugin built here, copied under the other plugin's name (a library without its entry points).
  target_compile_definitions(robot_files_cli_test PRIVATE
    CLUTTERFLY_SDF_PLUGIN="$<TARGET_FILE:clutterfly_sdformat>")
endif()

if(CLUTTERFLY_BUILD_TESTS)
  # The demo's report in headless Chromium (label "browser"; scripts/setup.sh installs chromium).
  find_package(PNG REQUIRED)
  add_executable(browser_test test/browser_test.cc test/run_cli.cc)
  target_compile_features(browser_test PRIVATE cxx_std_20)
  target_compile_options(browser_test PRIVATE ${CLUTTERFLY_WARNINGS})
  target_link_libraries(browser_test PRIVATE PNG::PNG GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(browser_test PRIVATE
    CLUTTERFLY_CLI="$<TARGET_FILE:clutterfly>"
    CLUTTERFLY_SCREENSHOT="${CMAKE_CURRENT_BINARY_DIR}/report-screenshot.png"
    CLUTTERFLY_HAVE_PLANNER=$<BOOL:$<TARGET_EXISTS:clutterfly::planning>>)
  add_dependencies(browser_test clutterfly)
  add_test(NAME browser COMMAND browser_test)
  set_tests_properties(browser PROPERTIES LABELS browser TIMEOUT 600)
endif()

if(CLUTTERFLY_BUILD_TESTS AND TARGET clutterfly::planning)
  # plan on a mesh file (data/meshes/room.obj): through a door, under a table.
  clutterfly_add_test(mesh_cli_test
    SOURCES test/mesh_cli_test.cc test/run_cli.cc
    DEPS clutterfly::io)
  target_compile_definitions(mesh_cli_test PRIVATE CLUTTERFLY_CLI="$<TARGET_FILE:clutterfly>")
  add_dependencies(mesh_cli_test clutterfly)
endif()
