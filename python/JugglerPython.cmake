# Finds Debian's interpreter and pybind11 for the `juggler` Python module (docs/python.md).
# Included from the top-level CMakeLists.txt before the JUGGLER_BUILD_PYTHON option, whose
# default is ON when both are found. Another python3 may come first on PATH (and lack
# NumPy): the interpreter is /usr/bin/python3 unless Python3_EXECUTABLE says otherwise.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the juggler module")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
set(JUGGLER_PYTHON_FOUND OFF)
if(Python3_FOUND)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG QUIET)
  if(pybind11_FOUND)
    set(JUGGLER_PYTHON_FOUND ON)
  endif()
endif()
