# report: the offline HTML report (three.js + plotly.js inlined at report time).

set(report_template_cc ${CMAKE_CURRENT_BINARY_DIR}/report_template.cc)
set(report_template_files
  ${CMAKE_CURRENT_SOURCE_DIR}/template/report.html
  ${CMAKE_CURRENT_SOURCE_DIR}/template/report.css
  ${CMAKE_CURRENT_SOURCE_DIR}/template/report.js)
add_custom_command(
  OUTPUT ${report_template_cc}
  COMMAND ${CMAKE_COMMAND}
    -DOUTPUT=${report_template_cc}
    -DHTML=${CMAKE_CURRENT_SOURCE_DIR}/template/report.html
    -DCSS=${CMAKE_CURRENT_SOURCE_DIR}/template/report.css
    -DJS=${CMAKE_CURRENT_SOURCE_DIR}/template/report.js
    -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_template.cmake
  DEPENDS ${report_template_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_template.cmake
  COMMENT "report: embedding the HTML template"
  VERBATIM)

clutterfly_add_module(report
  SOURCES
    polytope_mesh.cc
    report.cc
    report_builder.cc
    ${report_template_cc}
  DEPS clutterfly::io clutterfly::environment clutterfly::geometry clutterfly::simulation
       clutterfly::flatness nlohmann_json::nlohmann_json fmt::fmt)
target_compile_definitions(clutterfly_report PRIVATE
  CLUTTERFLY_REPORT_ASSETS_DIR="${PROJECT_SOURCE_DIR}/report_assets/node_modules")

clutterfly_add_test(report_test
  SOURCES
    test/polytope_mesh_test.cc
    test/report_test.cc
    test/sample_report.cc
    test/report_boxes_test.cc
    test/report_limits_test.cc
  DEPS clutterfly::report clutterfly::geometry)
