# Thin example programs over the library: examples/<name>.cpp, with what they share in
# examples/support/ (flags, tables, gnuplot figures: not part of the library).
add_library(juggler_example_support STATIC support/support.cpp)
target_link_libraries(juggler_example_support PUBLIC juggler::config juggler::replay)
target_include_directories(juggler_example_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(juggler_example_support PRIVATE ${JUGGLER_WARNING_FLAGS})

file(GLOB JUGGLER_EXAMPLE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${JUGGLER_EXAMPLE_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  if(name MATCHES "^mujoco_" AND NOT TARGET juggler::mujoco)
    continue()  # the MuJoCo programs need juggler::mujoco (docs/mujoco.md)
  endif()
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE juggler::juggler juggler_example_support)
  target_compile_options(${name} PRIVATE ${JUGGLER_WARNING_FLAGS})
endforeach()

# Installed: the scenario runner and the case studies, with the robot and the scenarios
# (share/juggler/), found without the source tree.
install(TARGETS run_scenario case_studies juggler_sweep RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The robots: the case-study robot and the public URDFs with their licences (robot/README.md).
install(FILES robot/semi_humanoid.urdf robot/baxter.urdf robot/ur5_robot.urdf robot/panda.urdf
              robot/pr2.urdf robot/romeo.urdf robot/README.md robot/SHA256SUMS
        DESTINATION ${CMAKE_INSTALL_DATADIR}/juggler/robot)
install(DIRECTORY robot/licenses DESTINATION ${CMAKE_INSTALL_DATADIR}/juggler/robot)
file(GLOB JUGGLER_SHIPPED_SCENARIOS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/*.yaml)
install(FILES ${JUGGLER_SHIPPED_SCENARIOS} DESTINATION ${CMAKE_INSTALL_DATADIR}/juggler/scenarios)
# The patterns the README and docs/timing.md run (scenarios/patterns/*.yaml).
install(DIRECTORY scenarios/patterns DESTINATION ${CMAKE_INSTALL_DATADIR}/juggler/scenarios FILES_MATCHING PATTERN "*.yaml")

# The docs' code snippets as complete programs (README.md, docs/: each snippet block is the
# text of one of these files, scripts/check_snippets.py checks both): snippet_<name>.
file(GLOB JUGGLER_SNIPPET_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/snippets/*.cpp)
foreach(src ${JUGGLER_SNIPPET_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(snippet_${name} ${src})
  target_link_libraries(snippet_${name} PRIVATE juggler::juggler)
  target_compile_options(snippet_${name} PRIVATE ${JUGGLER_WARNING_FLAGS})
  set_target_properties(snippet_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/snippets)
endforeach()
