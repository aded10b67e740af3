# ctest "packaging": install the built tree into a temporary prefix, then configure, build
# and run the consumer project twice: against the install prefix and against the build
# tree (find_package(juggler CONFIG REQUIRED) must work from both).
foreach(v JUGGLER_BINARY_DIR JUGGLER_CONSUMER_DIR JUGGLER_WORK_DIR)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_packaging_test.cmake: -D${v}=... is required")
  endif()
endforeach()

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "packaging: command failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  message(STATUS "${out}")
endfunction()

file(REMOVE_RECURSE ${JUGGLER_WORK_DIR})
set(prefix ${JUGGLER_WORK_DIR}/prefix)
run(${CMAKE_COMMAND} --install ${JUGGLER_BINARY_DIR} --prefix ${prefix})

# Every shipped scenario the README and docs/ name (examples/scenarios/..., or a bare
# <name>.yaml of that folder or its patterns/) is installed.
if(DEFINED JUGGLER_SOURCE_DIR)
  file(GLOB docs ${JUGGLER_SOURCE_DIR}/README.md ${JUGGLER_SOURCE_DIR}/docs/*.md)
  set(named "")
  foreach(doc ${docs})
    file(READ ${doc} text)
    string(REGEX MATCHALL "[A-Za-z0-9_/]+\\.yaml" found "${text}")
    list(APPEND named ${found})
  endforeach()
  list(REMOVE_DUPLICATES named)
  set(checked 0)
  foreach(n ${named})
    string(REGEX REPLACE "^.*examples/scenarios/" "" rel "${n}")
    if(EXISTS ${JUGGLER_SOURCE_DIR}/examples/scenarios/${rel})
      set(want ${prefix}/share/juggler/scenarios/${rel})
    elseif(EXISTS ${JUGGLER_SOURCE_DIR}/examples/scenarios/patterns/${rel})
      set(want ${prefix}/share/juggler/scenarios/patterns/${rel})
    else()
      continue()  # not a shipped scenario (a user's FILE.yaml)
    endif()
    if(NOT EXISTS ${want})
      message(FATAL_ERROR "packaging: the docs name ${n}, not installed as ${want}")
    endif()
    math(EXPR checked "${checked} + 1")
  endforeach()
  if(checked LESS 20)
    message(FATAL_ERROR "packaging: only ${checked} shipped scenarios found named in the docs (expected >= 20)")
  endif()
  message(STATUS "packaging: ${checked} scenarios named in the docs, all installed")
endif()

# The installed programs find the installed scenarios and robot (share/juggler) without
# the source tree: run the case studies from the prefix, in a folder of their own.
set(rundir ${JUGGLER_WORK_DIR}/installed-run)
file(MAKE_DIRECTORY ${rundir})
execute_process(COMMAND ${prefix}/bin/case_studies --kinematic --no-figures --out ${rundir}/out
                WORKING_DIRECTORY ${rundir} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
string(FIND "${out}" "scenarios from ${prefix}/share/juggler/scenarios" found)
if(NOT rc EQUAL 0 OR found EQUAL -1)
  message(FATAL_ERROR "packaging: the installed case_studies failed (${rc}) or did not use ${prefix}/share/juggler:\n${out}\n${err}")
endif()
string(FIND "${out}" "RESULT case1 impacts=10 " found)
if(found EQUAL -1)
  message(FATAL_ERROR "packaging: the installed case_studies did not juggle case 1:\n${out}")
endif()

# A public robot from the prefix alone: the installed Baxter scenario names its URDF by a
# path relative to itself (../robot/baxter.urdf), which the install keeps.
execute_process(COMMAND ${prefix}/bin/run_scenario ${prefix}/share/juggler/scenarios/baxter_case1.yaml --no-figures
                        --out ${rundir}/baxter
                WORKING_DIRECTORY ${rundir} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
string(FIND "${out}" "RESULT baxter_case1 impacts=10 " found)
string(FIND "${out}" " status=ok" found_ok)
if(NOT rc EQUAL 0 OR found EQUAL -1 OR found_ok EQUAL -1)
  message(FATAL_ERROR "packaging: the installed run_scenario did not juggle Baxter's case 1 from the prefix (${rc}):\n${out}\n${err}")
endif()

foreach(mode install buildtree)
  set(bdir ${JUGGLER_WORK_DIR}/consumer-${mode})
  if(mode STREQUAL "install")
    set(hint -DCMAKE_PREFIX_PATH=${prefix})
  else()
    set(hint -Djuggler_DIR=${JUGGLER_BINARY_DIR})
  endif()
  run(${CMAKE_COMMAND} -S ${JUGGLER_CONSUMER_DIR} -B ${bdir} -DCMAKE_BUILD_TYPE=Release ${hint})
  run(${CMAKE_COMMAND} --build ${bdir} -j2)
  run(${bdir}/juggler_consumer)
  run(${bdir}/juggler_runtime_consumer)
endforeach()
