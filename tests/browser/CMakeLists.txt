# The replay page (docs/replay.md): the writer's unit test, and the browser test that
# opens case-1, case-3 (paper timing), a 20-minute synthetic, a Baxter and a PR2 replay in headless
# Debian chromium driven by playwright-core (viewer/node_modules). Without node, the
# bundle or chromium the browser test reports itself skipped.
add_executable(test_replay test_replay.cpp)
target_link_libraries(test_replay PRIVATE juggler::replay GTest::gtest GTest::gtest_main)
target_compile_options(test_replay PRIVATE ${JUGGLER_WARNING_FLAGS})
gtest_discover_tests(test_replay DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 120)

add_executable(replay_synthetic replay_synthetic.cpp)
target_link_libraries(replay_synthetic PRIVATE juggler::replay)
target_compile_options(replay_synthetic PRIVATE ${JUGGLER_WARNING_FLAGS})
target_compile_definitions(replay_synthetic PRIVATE JUGGLER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# The page's time model (viewer/src/track.js) in node's own test runner.
if(JUGGLER_NODE)
  add_test(NAME viewer_track COMMAND ${JUGGLER_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/track_test.mjs)
endif()

find_program(JUGGLER_CHROMIUM NAMES chromium chromium-browser)
set(_why "")
set(_node_version 0)
if(JUGGLER_NODE)
  execute_process(COMMAND ${JUGGLER_NODE} --version OUTPUT_VARIABLE _node_version OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  string(REGEX REPLACE "^v" "" _node_version "${_node_version}")
endif()
if(NOT JUGGLER_BUILD_VIEWER OR NOT TARGET juggler_viewer)
  set(_why "the viewer bundle is not built (JUGGLER_BUILD_VIEWER is OFF: needs node and npm)")
elseif(NOT JUGGLER_NODE)
  set(_why "node not found")
elseif(NOT _node_version VERSION_GREATER_EQUAL 20)
  set(_why "node ${_node_version} is older than 20 (playwright-core 1.66 needs node >= 20)")
elseif(NOT JUGGLER_CHROMIUM)
  set(_why "chromium not found (Debian: apt-get install chromium, or bash scripts/install-deps.sh)")
elseif(NOT TARGET replay_case OR NOT TARGET run_scenario)
  set(_why "the examples replay_case and run_scenario are not built (JUGGLER_BUILD_EXAMPLES is OFF)")
endif()

if(_why)
  message(STATUS "juggler: browser test of the replay page skipped: ${_why}")
  add_test(NAME browser_replay COMMAND sh -c "echo 'browser_replay SKIPPED: ${_why}'; exit 77")
  set_tests_properties(browser_replay PROPERTIES SKIP_RETURN_CODE 77)
else()
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/replays)
  set(_viewer ${CMAKE_BINARY_DIR}/viewer)
  add_test(NAME browser_replay_case1 COMMAND replay_case 1 --out ${_out} --viewer ${_viewer})
  add_test(NAME browser_replay_case3_paper COMMAND replay_case 3 --paper --out ${_out} --viewer ${_viewer})
  add_test(NAME browser_replay_synthetic COMMAND replay_synthetic --out ${_out}/synthetic-20min --viewer ${_viewer})
  set(_setup browser_replay_case1 browser_replay_case3_paper browser_replay_synthetic)
  # A public URDF whose package:// meshes are not shipped: the page's fallback shapes.
  set(_baxter ${CMAKE_SOURCE_DIR}/examples/robot/baxter.urdf)
  add_test(NAME browser_replay_baxter
           COMMAND replay_synthetic --urdf ${_baxter} --minutes 0.25 --out ${_out}/baxter --viewer ${_viewer})
  list(APPEND _setup browser_replay_baxter)
  # Embedded meshes: a small arm whose STL files ship beside its URDF (one not shipped).
  set(_mesh_arm ${CMAKE_CURRENT_SOURCE_DIR}/data/mesh_arm/mesh_arm.urdf)
  add_test(NAME browser_replay_mesh_arm
           COMMAND replay_synthetic --urdf ${_mesh_arm} --minutes 0.1 --out ${_out}/mesh_arm --viewer ${_viewer})
  list(APPEND _setup browser_replay_mesh_arm)
  # PR2 (placeholder inertias: 0.1 kg, I = 0.01): its skipped inertia boxes must not hide
  # the paddles or the ball.
  set(_pr2 ${CMAKE_SOURCE_DIR}/examples/robot/pr2.urdf)
  add_test(NAME browser_replay_pr2
           COMMAND run_scenario ${CMAKE_SOURCE_DIR}/examples/scenarios/pr2_case1.yaml --no-figures --out ${_out})
  set_tests_properties(browser_replay_pr2 PROPERTIES ENVIRONMENT "JUGGLER_VIEWER_DIR=${_viewer}")
  list(APPEND _setup browser_replay_pr2)
  set_tests_properties(${_setup} PROPERTIES FIXTURES_SETUP juggler_replays TIMEOUT 300)
  add_test(NAME browser_replay
           COMMAND ${JUGGLER_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/replay_test.cjs
                   --replays ${_out} --shots ${CMAKE_CURRENT_BINARY_DIR}/screenshots
                   --viewer-src ${CMAKE_SOURCE_DIR}/viewer --chromium ${JUGGLER_CHROMIUM}
                   --urdf ${CMAKE_SOURCE_DIR}/examples/robot/semi_humanoid.urdf --baxter-urdf ${_baxter} --mesh-urdf ${_mesh_arm} --pr2-urdf ${_pr2})
  set_tests_properties(browser_replay PROPERTIES FIXTURES_REQUIRED juggler_replays TIMEOUT 180)
endif()
