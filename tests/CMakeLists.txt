# One test program per module: tests/test_<module>.cpp. Each links only the narrowest
# library target that holds its module (the table below; unlisted tests link the whole
# library) and GoogleTest; the data they read is the repository's own (data/, examples/robot/).
find_package(GTest REQUIRED)
include(GoogleTest)


file(GLOB JUGGLER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
set(JUGGLER_TEST_TARGETS
  test_core=juggler::core test_jet=juggler::core test_so3=juggler::core test_ball=juggler::ball
  test_flight=juggler::ball test_nls=juggler::nls+juggler::viz test_nls_plain=juggler::nls+juggler::viz test_nist=juggler::nls
  test_planning=juggler::planning test_batting=juggler::batting test_urdf=juggler::robot test_clik=juggler::robot test_clik_sigma=juggler::robot
  test_estimation=juggler::estimation test_camera=juggler::config test_juggling=juggler::juggling
  test_sim=juggler::config test_scenario=juggler::config test_case_studies=juggler::config test_perception=juggler::config
  test_runtime=juggler::config  # the executive and the camera pipeline: no truth, no waiting, bounded queues (docs/runtime.md)
  test_status=juggler::config  # every status enum: names, kCamel, normal outcomes not coded as degradations
  test_timing=juggler::config  # the interval choice, the preview, patterns (docs/timing.md)
  test_patterns=juggler::config  # siteswap, ball-ball contact, clearance (docs/patterns.md)
  test_soak=juggler::config    # long runs, streamed error windows (docs/soak.md)
  test_sweep=juggler::study   # Monte-Carlo sweeps (docs/sweep.md)
  test_identification=juggler::estimation  # online identification (docs/identification.md)
  test_outputs=juggler::config   # the output layer (viz) and the recorder through it (docs/bad_input.md, "Outputs")
  test_mujoco=juggler::mujoco+juggler::config  # only with MuJoCo (docs/mujoco.md)
  test_results=juggler::replay  # the figures a run reports without code (sim/result.h)
  test_examples=juggler_example_support)
foreach(src ${JUGGLER_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  set(target juggler::juggler)
  foreach(pair ${JUGGLER_TEST_TARGETS})
    if(pair MATCHES "^${name}=(.*)$")
      string(REPLACE "+" ";" target "${CMAKE_MATCH_1}")  # a+b: both targets
    endif()
  endforeach()
  set(missing FALSE)
  foreach(t ${target})
    if(NOT TARGET ${t})  # e.g. the examples' support library with examples off
      set(missing TRUE)
    endif()
  endforeach()
  if(missing)
    continue()
  endif()
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${target} GTest::gtest GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${JUGGLER_WARNING_FLAGS})
  target_compile_definitions(${name} PRIVATE
    JUGGLER_DATA_DIR="${CMAKE_SOURCE_DIR}/data"
    JUGGLER_ROBOT_DIR="${CMAKE_SOURCE_DIR}/examples/robot"
    JUGGLER_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    JUGGLER_BINARY_DIR="${CMAKE_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600)
endforeach()
# test_examples also asks the MuJoCo programs for their help when they are built.
if(TARGET test_examples AND TARGET juggler::mujoco)
  target_compile_definitions(test_examples PRIVATE JUGGLER_WITH_MUJOCO=1)
endif()
# test_outputs runs the programs with a hostile output folder (no shell may run).
if(TARGET test_outputs AND TARGET run_scenario AND TARGET juggler_sweep)
  add_dependencies(test_outputs run_scenario juggler_sweep)
endif()

# The tests scripts/sanitize.sh --subset runs (docs/bad_input.md): one target, so that
# Makefiles build the programs in parallel (a list of --target goals is built one after
# the other).
set(JUGGLER_SANITIZE_SUBSET test_urdf test_clik test_clik_sigma test_sim test_scenario test_batting test_fuzz_replay)
add_custom_target(juggler_sanitize_subset)
foreach(t ${JUGGLER_SANITIZE_SUBSET})
  if(TARGET ${t})
    add_dependencies(juggler_sanitize_subset ${t})
  endif()
endforeach()

# A consumer project built against a temporary install, and against the build tree.
add_test(NAME packaging
  COMMAND ${CMAKE_COMMAND}
    -DJUGGLER_BINARY_DIR=${CMAKE_BINARY_DIR}
    -DJUGGLER_CONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/packaging
    -DJUGGLER_SOURCE_DIR=${CMAKE_SOURCE_DIR}
    -DJUGGLER_WORK_DIR=${CMAKE_BINARY_DIR}/packaging-test
    -P ${CMAKE_CURRENT_SOURCE_DIR}/packaging/run_packaging_test.cmake)
set_tests_properties(packaging PROPERTIES TIMEOUT 900)

add_subdirectory(browser)  # replay page: writer unit test and browser test (docs/replay.md)

# The repository reads nothing outside its own tree (README "Your robot, your ball, your
# world"): no tracked file names the sibling data folder or a relative path that leaves it.
find_program(JUGGLER_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT JUGGLER_PYTHON3)
  find_program(JUGGLER_PYTHON3 NAMES python3 REQUIRED)
endif()
add_test(NAME no_outside_paths COMMAND ${JUGGLER_PYTHON3} ${CMAKE_SOURCE_DIR}/scripts/check_paths.py ${CMAKE_SOURCE_DIR})
add_test(NAME no_outside_paths_self_test COMMAND ${JUGGLER_PYTHON3} ${CMAKE_SOURCE_DIR}/scripts/check_paths.py --self-test)
# The layers: no module includes one it does not link (the table comes from CMakeLists.txt).
add_test(NAME layers COMMAND ${JUGGLER_PYTHON3} ${CMAKE_SOURCE_DIR}/scripts/check_layers.py ${CMAKE_SOURCE_DIR} ${JUGGLER_LAYERS_FILE})
set_tests_properties(layers PROPERTIES PASS_REGULAR_EXPRESSION "layers: [0-9]+ modules, [0-9]+ files, 0 offences")
set_tests_properties(no_outside_paths PROPERTIES PASS_REGULAR_EXPRESSION "paths: [0-9]+ files, 0 outside")

# The hostile-input corpus (docs/bad_input.md): fuzz/hostile.py regenerates every bad or
# hostile input of the reliability review into build/hostile and runs each through
# run_scenario, juggler_sweep or the Python module (10 s hang timeout, 2 GiB address
# space); fails on any crash, hang, silent acceptance or wrong verdict and prints
# RESULT fuzz_hostile inputs=... crashes=0 hangs=0 silent=0 worst_s=... (the Python
# inputs are skipped, and said so, when the module is not built).
if(TARGET run_scenario AND TARGET juggler_sweep)
  add_test(NAME fuzz_hostile
           COMMAND ${JUGGLER_PYTHON3} ${CMAKE_SOURCE_DIR}/fuzz/hostile.py ${CMAKE_BINARY_DIR}/hostile --run
                   --bin $<TARGET_FILE_DIR:run_scenario> --python ${CMAKE_BINARY_DIR}/python)
  set_tests_properties(fuzz_hostile PROPERTIES TIMEOUT 900)
endif()

# test_examples runs every example program (--help, an unknown option): build them first.
if(TARGET test_examples)
  foreach(p case_studies run_scenario juggler_sweep perception_study replay_case soak_study mismatch_study timing_study ball_flight)
    if(TARGET ${p})
      add_dependencies(test_examples ${p})
    endif()
  endforeach()
endif()
