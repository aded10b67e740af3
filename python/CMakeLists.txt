# The `juggler` Python module (docs/python.md): pybind11 bindings of the ball,
# the impact solver and the scenarios, laid out as a package in <build>/python/juggler
# (import it with PYTHONPATH=<build>/python) and installed beside the C++ package.
# (The .py files are copied at configure time: re-run cmake after editing them.)
if(NOT JUGGLER_PYTHON_FOUND)
  message(FATAL_ERROR "juggler: JUGGLER_BUILD_PYTHON needs Python 3 (headers) and pybind11. "
                      "On Debian 12: apt-get install python3-dev pybind11-dev python3-numpy")
endif()

set(JUGGLER_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/juggler)
# One translation unit per area, compiled in parallel: the ball and impact solver, the
# scenarios, the robot (kinematics, CLIK), least squares, the SE(3) planner, the sweep.
# pybind11's defaults (LTO, stripped): no slower to build than NO_EXTRAS here (measured).
pybind11_add_module(juggler_python MODULE src/module.cpp src/sim_bindings.cpp src/robot_bindings.cpp
                    src/nls_bindings.cpp src/planning_bindings.cpp
                    src/sweep_bindings.cpp)
target_link_libraries(juggler_python PRIVATE juggler::juggler)
target_compile_options(juggler_python PRIVATE ${JUGGLER_WARNING_FLAGS})
set_target_properties(juggler_python PROPERTIES
  OUTPUT_NAME _juggler
  LIBRARY_OUTPUT_DIRECTORY ${JUGGLER_PYTHON_PACKAGE_DIR})

set(_py_sources __init__.py run.py scenario.py sweep.py)
foreach(f ${_py_sources})
  configure_file(juggler/${f} ${JUGGLER_PYTHON_PACKAGE_DIR}/${f} COPYONLY)
endforeach()

# Installed under <prefix>/lib/python3.X/dist-packages (on Debian's sys.path for /usr/local).
set(JUGGLER_PYTHON_INSTALL_DIR
    "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where the juggler Python package is installed, relative to the prefix")
install(TARGETS juggler_python LIBRARY DESTINATION ${JUGGLER_PYTHON_INSTALL_DIR}/juggler COMPONENT python)
install(FILES juggler/__init__.py juggler/run.py juggler/scenario.py juggler/sweep.py DESTINATION ${JUGGLER_PYTHON_INSTALL_DIR}/juggler COMPONENT python)

if(JUGGLER_BUILD_TESTS)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest, numpy"
                  RESULT_VARIABLE _juggler_pytest_rc OUTPUT_QUIET ERROR_QUIET)
  set(_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python"
           "JUGGLER_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
           "PYTHONDONTWRITEBYTECODE=1")
  if(TARGET run_scenario)
    list(APPEND _env "JUGGLER_RUN_SCENARIO=$<TARGET_FILE:run_scenario>")
  endif()
  if(_juggler_pytest_rc EQUAL 0)
    add_test(NAME python_bindings
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    # The installed module: installed into a prefix inside the build folder, then imported from there.
    add_test(NAME python_install
             COMMAND ${CMAKE_COMMAND} --install ${CMAKE_BINARY_DIR} --component python
                     --prefix ${CMAKE_BINARY_DIR}/python-prefix)
    set_tests_properties(python_install PROPERTIES FIXTURES_SETUP juggler_python_installed)
    add_test(NAME python_installed_module
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_installed.py
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python_installed_module PROPERTIES FIXTURES_REQUIRED juggler_python_installed
      ENVIRONMENT "JUGGLER_PYTHON_PREFIX_SITE=${CMAKE_BINARY_DIR}/python-prefix/${JUGGLER_PYTHON_INSTALL_DIR};PYTHONDONTWRITEBYTECODE=1")
  else()
    message(STATUS "juggler: pytest or numpy missing for ${Python3_EXECUTABLE}: the Python tests are skipped")
    add_test(NAME python_bindings
             COMMAND ${Python3_EXECUTABLE} -c "import sys; print('skipped: pytest or numpy missing'); sys.exit(77)")
    set_tests_properties(python_bindings PROPERTIES SKIP_RETURN_CODE 77)
  endif()
  set_tests_properties(python_bindings PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 120)
  if(_juggler_pytest_rc EQUAL 0)
    # The calling overhead of one impact plan, Python vs a C++ loop (benchmarks/bench_python.py:
    # RESULT pyplan, ratio <= 2 or the test fails); ~1 s with these batch sizes.
    add_test(NAME python_bench_pyplan
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/benchmarks/bench_python.py --n 500 --repeats 5)
    set_tests_properties(python_bench_pyplan PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 60)
  endif()
endif()
