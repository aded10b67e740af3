# Finds every dependency the way its Debian package exports itself, with a clear message
# naming the package to install when one is missing. Used by the project build and by
# the installed jugglerConfig.cmake (so consumers get the same imported targets).
include_guard(GLOBAL)

macro(_juggler_require pkg debian)
  find_package(${pkg} ${ARGN} QUIET)
  if(NOT ${pkg}_FOUND)
    message(FATAL_ERROR "juggler: dependency '${pkg}' not found. On Debian 12: apt-get install ${debian}")
  endif()
endmacro()

_juggler_require(Eigen3 libeigen3-dev 3.4 NO_MODULE)
_juggler_require(NLopt libnlopt-dev)
_juggler_require(orocos_kdl liborocos-kdl-dev)
_juggler_require(urdfdom liburdfdom-dev)

_juggler_require(yaml-cpp libyaml-cpp-dev)   # the scenario loader of juggler::config and the sweeps of juggler::study

# Optional: MuJoCo (Debian 12: libmujoco-dev 2.2.2) for juggler::mujoco (docs/mujoco.md).
# Without it the module is off and everything else builds as before.
find_package(mujoco CONFIG QUIET)
if(TARGET mujoco::mujoco)
  # Debian's libmujoco-dev 2.2.2 names /usr/include/libqhull_r/ among its include folders
  # without depending on the package that holds it (CMake then refuses the target): keep
  # only the folders that exist (MuJoCo's public headers need no qhull).
  get_target_property(_juggler_mujoco_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
  set(_juggler_mujoco_keep "")
  foreach(_d IN LISTS _juggler_mujoco_inc)
    if(EXISTS "${_d}")
      list(APPEND _juggler_mujoco_keep "${_d}")
    endif()
  endforeach()
  set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_juggler_mujoco_keep}")
endif()
