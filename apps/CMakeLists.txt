# The `clutterfly` command line, built into <build>/apps/clutterfly.
add_executable(clutterfly
  main.cc
  cli.cc
  workflow.cc
  cmd_environment.cc
  cmd_flight.cc
  cmd_regions.cc)
target_compile_features(clutterfly PRIVATE cxx_std_20)
target_compile_options(clutterfly PRIVATE ${CLUTTERFLY_WARNINGS})
target_link_libraries(clutterfly PRIVATE
  clutterfly::report clutterfly::io clutterfly::simulation clutterfly::environment
  clutterfly::model clutterfly::regions CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
set_target_properties(clutterfly PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

if(CLUTTERFLY_BUILD_TESTS)
  # Runs the built binary: exit codes, one-line errors, --json, no partial files.
  clutterfly_add_test(cli_test
    SOURCES test/cli_test.cc test/run_cli.cc
    DEPS clutterfly::io nlohmann_json::nlohmann_json)
  target_compile_definitions(cli_test PRIVATE CLUTTERFLY_CLI="$<TARGET_FILE:clutterfly>")
  add_dependencies(cli_test clutterfly)
endif()
