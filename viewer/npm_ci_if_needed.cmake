# cmake -DNPM=<npm> -DVIEWER_DIR=<viewer/> -P npm_ci_if_needed.cmake
# Runs `npm ci` in viewer/ only when node_modules is missing (or older than the lock
# file), so an installed tree builds offline.
set(_stamp ${VIEWER_DIR}/node_modules/.package-lock.json)
set(_need FALSE)
foreach(f three/package.json urdf-loader/package.json .bin/esbuild)
  if(NOT EXISTS ${VIEWER_DIR}/node_modules/${f})
    set(_need TRUE)
  endif()
endforeach()
if(NOT _need AND ${VIEWER_DIR}/package-lock.json IS_NEWER_THAN ${_stamp})
  set(_need TRUE)
endif()
if(_need)
  message(STATUS "viewer: installing the pinned npm packages (npm ci in ${VIEWER_DIR})")
  execute_process(COMMAND ${NPM} ci --no-audit --no-fund --loglevel=error
                  WORKING_DIRECTORY ${VIEWER_DIR} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "viewer: `npm ci` failed in ${VIEWER_DIR} (exit ${rc}). Run "
            "`bash scripts/install-deps.sh` with the npm registry reachable, or configure with "
            "-DJUGGLER_BUILD_VIEWER=OFF (runs then write no replay page).")
  endif()
endif()
