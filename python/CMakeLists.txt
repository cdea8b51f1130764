# The Python module `clutterfly` (pybind11; docs/python.md). Built into <build>/python/clutterfly
# (put <build>/python on PYTHONPATH, as the tests do) and installed into
# ${CLUTTERFLY_PYTHON_INSTALL_DIR} under the install prefix: with --prefix of a virtual
# environment that is its site-packages.

# Debian's interpreter by default: python3-numpy, python3-pytest and python3-matplotlib are
# installed for it (an interpreter earlier on PATH, e.g. pyenv's, has none of them).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
find_package(pybind11 CONFIG)
if(NOT Python3_FOUND OR NOT Python3_NumPy_FOUND OR NOT pybind11_FOUND)
  message(WARNING "python: no pybind11, Python 3 headers or numpy (scripts/setup.sh installs "
                  "pybind11-dev python3-dev python3-numpy): the Python module is not built")
  return()
endif()
if(NOT TARGET clutterfly::planning)
  message(WARNING "python: no planning module: the Python module is not built")
  return()
endif()

set(CLUTTERFLY_PYTHON_INSTALL_DIR
  "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages"
  CACHE STRING "Where the Python package goes, relative to the install prefix")

pybind11_add_module(_clutterfly
  src/module.cc
  src/environment_py.cc
  src/regions_py.cc
  src/trajectory_py.cc
  src/plan_py.cc
  src/flight_py.cc)
target_compile_features(_clutterfly PRIVATE cxx_std_20)
target_compile_options(_clutterfly PRIVATE ${CLUTTERFLY_WARNINGS})
target_link_libraries(_clutterfly PRIVATE
  clutterfly::planning clutterfly::io clutterfly::report clutterfly::simulation
  clutterfly::flatness clutterfly::environment clutterfly::regions clutterfly::model
  Python3::NumPy fmt::fmt)
set(py_package_dir ${PROJECT_BINARY_DIR}/python/clutterfly)
set_target_properties(_clutterfly PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${py_package_dir})

# The pure-Python part of the package, copied beside the extension at build time.
set(py_sources clutterfly/__init__.py)
set(py_outputs)
foreach(f IN LISTS py_sources)
  add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/python/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${PROJECT_BINARY_DIR}/python/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f})
  list(APPEND py_outputs ${PROJECT_BINARY_DIR}/python/${f})
endforeach()
add_custom_target(clutterfly_python_files DEPENDS ${py_outputs})
add_dependencies(_clutterfly clutterfly_python_files)

install(TARGETS _clutterfly LIBRARY DESTINATION ${CLUTTERFLY_PYTHON_INSTALL_DIR}/clutterfly COMPONENT python)
# The loader plugins (libsdformat, assimp: src/clutterfly/environment/plugin_loader.h), opened on
# the first .sdf/.world or mesh file: in the build tree through the RUNPATH <build>/lib
# (cmake/ClutterflyTargets.cmake), installed as copies beside the extension, found through its
# RUNPATH $ORIGIN (the python component stands alone).
set_target_properties(_clutterfly PROPERTIES INSTALL_RPATH "$ORIGIN")
install(TARGETS ${CLUTTERFLY_LOADER_PLUGINS} LIBRARY DESTINATION ${CLUTTERFLY_PYTHON_INSTALL_DIR}/clutterfly COMPONENT python)
install(FILES ${py_sources} DESTINATION ${CLUTTERFLY_PYTHON_INSTALL_DIR}/clutterfly COMPONENT python)

if(CLUTTERFLY_BUILD_TESTS)
  # pytest through ctest, one entry per test file so that ctest runs them in parallel and
  # reports them with the rest. Label "unit": part of scripts/test.sh.
  file(GLOB py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(t IN LISTS py_tests)
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME python_${name}
      COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python_${name} PROPERTIES LABELS unit TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;CLUTTERFLY_CLI=$<TARGET_FILE:clutterfly>;CLUTTERFLY_SOURCE_DIR=${PROJECT_SOURCE_DIR};OPENBLAS_NUM_THREADS=1;OMP_NUM_THREADS=1")
  endforeach()
endif()

if(CLUTTERFLY_BUILD_TESTS)
  # The Python examples, as a user runs them (the batch with its 100 fields).
  set(py_env "PYTHONPATH=${PROJECT_BINARY_DIR}/python;OPENBLAS_NUM_THREADS=1;OMP_NUM_THREADS=1;MPLBACKEND=Agg")
  add_test(NAME example_python_plan_and_plot
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/plan_and_plot.py strings
            --out ${CMAKE_CURRENT_BINARY_DIR}/plan_and_plot.png)
  add_test(NAME example_python_custom_obstacles
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/custom_obstacles.py)
  add_test(NAME example_python_batch_random_fields
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/batch_random_fields.py --count 100)
  # The binding benchmark's smoke run (label smoke, as the Google Benchmark programs').
  add_test(NAME python_bench_smoke COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/python_bench.py --smoke)
  set_tests_properties(python_bench_smoke PROPERTIES LABELS smoke TIMEOUT 300 ENVIRONMENT "${py_env}")
  set_tests_properties(example_python_plan_and_plot example_python_custom_obstacles
    example_python_batch_random_fields PROPERTIES LABELS unit TIMEOUT 300 ENVIRONMENT "${py_env}")
endif()
