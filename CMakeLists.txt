cmake_minimum_required(VERSION 3.16)
project(juggler VERSION 0.2.0 LANGUAGES CXX
        DESCRIPTION "Dual-hand nonprehensile ball juggling: ball model, LM, batting, SE(3) planning, CLIK")

# ---------------------------------------------------------------------------
# Options
option(JUGGLER_BUILD_TESTS "Build the unit and integration tests" ON)
option(JUGGLER_BUILD_EXAMPLES "Build the example programs" ON)
option(JUGGLER_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(JUGGLER_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(JUGGLER_NLS_PLAIN_KERNELS "Levenberg-Marquardt QR/Givens kernels in plain Eigen (no Eigen::internal packet code)" OFF)
option(JUGGLER_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
include(JugglerDependencies)   # find_package of every dependency, with clear messages

set(JUGGLER_WARNING_FLAGS -Wall -Wextra -Wpedantic)
if(JUGGLER_WARNINGS_AS_ERRORS)
  list(APPEND JUGGLER_WARNING_FLAGS -Werror)
endif()

# ---------------------------------------------------------------------------
# Library targets, one per module (docs/architecture.md): the build holds the layers. A
# module is compiled when it has sources under src/<dir>/ and header-only (INTERFACE)
# otherwise; it links only the modules it may use, and ctest `layers` (scripts/check_layers.py)
# fails when a module's headers or sources include a module it does not link:
#   juggler::core        scalar aliases, Jet, SO(3), status and validation (Eigen)
#   juggler::ball        aerodynamics, reset map, flight integration (core)
#   juggler::nls         Levenberg-Marquardt, robust losses, covariance (core)
#   juggler::planning    minimum-acceleration SE(3) segments and trajectories (core)
#   juggler::batting     the per-impact computation (ball, nls, NLopt)
#   juggler::robot       URDF -> KDL tree loader, kinematics, CLIK; implements juggling's MotionCheck (juggling, KDL; urdfdom private)
#   juggler::estimation  ball-state estimation from camera frames, identification (ball, nls)
#   juggler::juggling    the two-paddle loop, its schedule and collaborators (batting, planning)
#   juggler::viz         the output layer: crash-safe files and folders, CSV, numbers, gnuplot (core)
#   juggler::runtime     the code a robot runs: executive, camera pipeline, ball sources (docs/runtime.md)
#   juggler::sim         the plant: the simulated world, robot and sensors driving the executive
#   juggler::config      scenarios: the schema, parsing, assembly (yaml-cpp private)
#   juggler::study       Monte-Carlo sweeps; juggler::replay the browser replay writer
#   juggler::mujoco      optional: the MuJoCo world, model generated from the robot (robot, viz, nls; MuJoCo private)
#   juggler::juggler     everything
# Orocos KDL's config only sets variables (no imported target, and no include path for
# its headers' Eigen dependency): wrap it in a target that carries both.
find_library(JUGGLER_KDL_LIBRARY NAMES ${orocos_kdl_LIBRARIES} orocos-kdl)
find_path(JUGGLER_KDL_INCLUDE_DIR kdl/tree.hpp)
if(NOT JUGGLER_KDL_LIBRARY OR NOT JUGGLER_KDL_INCLUDE_DIR)
  message(FATAL_ERROR "juggler: Orocos KDL library or headers not found. On Debian 12: apt-get install liborocos-kdl-dev")
endif()
add_library(juggler_kdl INTERFACE)
add_library(juggler::kdl ALIAS juggler_kdl)
set_target_properties(juggler_kdl PROPERTIES EXPORT_NAME kdl)
target_include_directories(juggler_kdl SYSTEM INTERFACE ${JUGGLER_KDL_INCLUDE_DIR})
target_link_libraries(juggler_kdl INTERFACE ${JUGGLER_KDL_LIBRARY} Eigen3::Eigen)

set(JUGGLER_MODULE_TARGETS "")
# The layer table (module: the modules it links, directly or not) for ctest `layers`.
set(JUGGLER_LAYERS_FILE ${CMAKE_CURRENT_BINARY_DIR}/juggler_layers.txt)
file(WRITE ${JUGGLER_LAYERS_FILE} "")
# juggler_add_module(<name> DIRS <src subfolders> [DEPS <public>] [PRIVATE_DEPS <private>])
function(juggler_add_module name)
  cmake_parse_arguments(M "" "" "DIRS;DEPS;PRIVATE_DEPS" ${ARGN})
  # the modules reachable from this one: its own, and those of every juggler_ dependency
  set(reach ${M_DIRS})
  foreach(d ${M_DEPS} ${M_PRIVATE_DEPS})
    if(d MATCHES "^juggler_(.*)$")
      set(dep ${CMAKE_MATCH_1})
      if(DEFINED JUGGLER_REACH_${dep})
        list(APPEND reach ${JUGGLER_REACH_${dep}})
      endif()
    endif()
  endforeach()
  list(REMOVE_DUPLICATES reach)
  set(JUGGLER_REACH_${name} ${reach} PARENT_SCOPE)
  string(REPLACE ";" " " reach_text "${reach}")
  foreach(d ${M_DIRS})
    file(APPEND ${JUGGLER_LAYERS_FILE} "${d}: ${reach_text}\n")
  endforeach()
  set(srcs "")
  foreach(d ${M_DIRS})
    file(GLOB s CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${d}/*.cpp)
    list(APPEND srcs ${s})
  endforeach()
  set(t juggler_${name})
  if(srcs)
    add_library(${t} ${srcs})
    target_link_libraries(${t} PUBLIC ${M_DEPS} PRIVATE ${M_PRIVATE_DEPS})
    target_compile_options(${t} PRIVATE ${JUGGLER_WARNING_FLAGS})
    set_target_properties(${t} PROPERTIES OUTPUT_NAME juggler_${name})
  else()
    add_library(${t} INTERFACE)
    target_link_libraries(${t} INTERFACE ${M_DEPS})
  endif()
  add_library(juggler::${name} ALIAS ${t})
  set_target_properties(${t} PROPERTIES EXPORT_NAME ${name})
  set(JUGGLER_MODULE_TARGETS ${JUGGLER_MODULE_TARGETS} ${t} PARENT_SCOPE)
endfunction()

juggler_add_module(core DIRS core DEPS Eigen3::Eigen)
get_target_property(_core_type juggler_core TYPE)
if(_core_type STREQUAL "INTERFACE_LIBRARY")
  set(_vis INTERFACE)
else()
  set(_vis PUBLIC)
endif()
target_include_directories(juggler_core ${_vis}
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(juggler_core ${_vis} cxx_std_17)
set_source_files_properties(src/core/version.cpp PROPERTIES
  COMPILE_DEFINITIONS JUGGLER_VERSION_STRING="${PROJECT_VERSION}")
juggler_add_module(ball DIRS ball DEPS juggler_core)
juggler_add_module(nls DIRS nls DEPS juggler_core)
if(JUGGLER_NLS_PLAIN_KERNELS)
  target_compile_definitions(juggler_nls INTERFACE JUGGLER_NLS_PLAIN_KERNELS=1)
endif()
juggler_add_module(planning DIRS planning DEPS juggler_core)
juggler_add_module(batting DIRS batting DEPS juggler_ball juggler_nls NLopt::nlopt)
juggler_add_module(estimation DIRS estimation DEPS juggler_ball juggler_nls)
juggler_add_module(juggling DIRS juggling DEPS juggler_batting juggler_planning)
juggler_add_module(robot DIRS robot DEPS juggler_juggling juggler_kdl PRIVATE_DEPS urdfdom::urdfdom_model)
juggler_add_module(viz DIRS viz DEPS juggler_core)  # output layer: files, folders, CSV, gnuplot (docs/bad_input.md)
juggler_add_module(runtime DIRS runtime DEPS juggler_juggling juggler_robot juggler_estimation)  # the code a robot runs (docs/runtime.md)
juggler_add_module(sim DIRS sim DEPS juggler_runtime juggler_juggling juggler_robot juggler_estimation juggler_viz)  # the plant (docs/runtime.md)
juggler_add_module(config DIRS config DEPS juggler_sim PRIVATE_DEPS yaml-cpp)  # scenarios: parsing, the schema, assembly
juggler_add_module(study DIRS study DEPS juggler_config PRIVATE_DEPS yaml-cpp)  # Monte-Carlo sweeps (docs/sweep.md)
juggler_add_module(replay DIRS replay DEPS juggler_config juggler_viz)  # the browser replay writer (docs/replay.md)
# Build trees find the shipped scenarios and robot in the source tree (sim::data_file);
# installed programs find them under share/juggler.
target_compile_definitions(juggler_config PRIVATE JUGGLER_SOURCE_EXAMPLES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/examples")
# MuJoCo's world (docs/mujoco.md): on when find_package(mujoco CONFIG) found it
# (cmake/JugglerDependencies.cmake), off otherwise.
if(TARGET mujoco::mujoco)
  juggler_add_module(mujoco DIRS mujoco DEPS juggler_robot juggler_viz juggler_nls PRIVATE_DEPS mujoco::mujoco)
  message(STATUS "juggler: MuJoCo ${mujoco_VERSION} found: building juggler::mujoco")
else()
  message(STATUS "juggler: MuJoCo not found (Debian 12: apt-get install libmujoco-dev): juggler::mujoco is off")
endif()

add_library(juggler_all INTERFACE)
add_library(juggler::juggler ALIAS juggler_all)
set_target_properties(juggler_all PROPERTIES EXPORT_NAME juggler)
target_link_libraries(juggler_all INTERFACE ${JUGGLER_MODULE_TARGETS})

# ---------------------------------------------------------------------------
# Install and export: find_package(juggler CONFIG REQUIRED) from an install prefix
# and from the build tree.
set(JUGGLER_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/juggler)
install(DIRECTORY include/juggler DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS ${JUGGLER_MODULE_TARGETS} juggler_all juggler_kdl
        EXPORT jugglerTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT jugglerTargets NAMESPACE juggler:: DESTINATION ${JUGGLER_CMAKE_DIR})
export(EXPORT jugglerTargets NAMESPACE juggler:: FILE ${CMAKE_CURRENT_BINARY_DIR}/jugglerTargets.cmake)
configure_package_config_file(cmake/jugglerConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/jugglerConfig.cmake INSTALL_DESTINATION ${JUGGLER_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/jugglerConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/jugglerConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/jugglerConfigVersion.cmake
              cmake/JugglerDependencies.cmake
        DESTINATION ${JUGGLER_CMAKE_DIR})
configure_file(cmake/JugglerDependencies.cmake ${CMAKE_CURRENT_BINARY_DIR}/JugglerDependencies.cmake COPYONLY)

# --- viewer (docs/replay.md): the browser replay page --------------------------
# viewer/ bundles the page's script with esbuild (npm packages pinned in its lock file);
# write_replay (src/replay/replay.cpp) finds the bundle in the build tree or the install
# prefix, and works without it (it then says what to build).
find_program(JUGGLER_NODE node)
find_program(JUGGLER_NPM npm)
if(JUGGLER_NODE AND JUGGLER_NPM)
  set(_juggler_viewer_default ON)
else()
  set(_juggler_viewer_default OFF)
endif()
option(JUGGLER_BUILD_VIEWER "Bundle the browser replay page (viewer/, needs node and npm)" ${_juggler_viewer_default})
set_source_files_properties(src/replay/replay.cpp PROPERTIES COMPILE_DEFINITIONS
  "JUGGLER_VIEWER_BUILD_DIR=\"${CMAKE_BINARY_DIR}/viewer\";JUGGLER_VIEWER_INSTALL_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/juggler/viewer\"")
if(JUGGLER_BUILD_VIEWER)
  add_subdirectory(viewer)
endif()
# --- end viewer ---------------------------------------------------------------------------

# ---------------------------------------------------------------------------
if(JUGGLER_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(JUGGLER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(JUGGLER_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(JUGGLER_BUILD_FUZZERS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()

# --- python (docs/python.md): the `juggler` Python module --------------------------
# After the tests (its pytest tests register with ctest). ON by default when Debian's
# /usr/bin/python3 (with headers) and pybind11 are found; the module's sources are in python/.
include(python/JugglerPython.cmake)
option(JUGGLER_BUILD_PYTHON "Build the juggler Python module (pybind11)" ${JUGGLER_PYTHON_FOUND})
if(JUGGLER_BUILD_PYTHON)
  add_subdirectory(python)
endif()
# --- end python -------------------------------------------------------------------------------

# The docs' snippets (README.md, docs/): each block is its examples/snippets/ file, and each
# program runs and prints the figure its doc says (scripts/check_snippets.py).
if(JUGGLER_BUILD_TESTS AND JUGGLER_BUILD_EXAMPLES AND JUGGLER_BUILD_PYTHON)
  add_test(NAME doc_snippets COMMAND ${JUGGLER_PYTHON3} ${CMAKE_SOURCE_DIR}/scripts/check_snippets.py --run ${CMAKE_BINARY_DIR})
  set_tests_properties(doc_snippets PROPERTIES PASS_REGULAR_EXPRESSION "RESULT snippets checked=[1-9][0-9]* ran=[1-9][0-9]* failures=0" TIMEOUT 600)
elseif(JUGGLER_BUILD_TESTS)
  add_test(NAME doc_snippets COMMAND ${JUGGLER_PYTHON3} ${CMAKE_SOURCE_DIR}/scripts/check_snippets.py)
  set_tests_properties(doc_snippets PROPERTIES PASS_REGULAR_EXPRESSION "RESULT snippets checked=[1-9][0-9]* ran=0 failures=0")
endif()
