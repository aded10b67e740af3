# The replay page's bundle (docs/replay.md): esbuild bundles src/main.js with three.js
# and urdf-loader into one classic IIFE script, beside a copy of replay.html, in
# ${CMAKE_BINARY_DIR}/viewer/ (the folder sim::default_viewer_dir() finds in a build
# tree). `npm ci` runs only when node_modules is missing or older than the lock file, so
# a build with node_modules in place needs no network (scripts/install-deps.sh runs it).
set(JUGGLER_VIEWER_OUT ${CMAKE_BINARY_DIR}/viewer)
set(JUGGLER_VIEWER_BANNER "/*! juggler replay viewer (BSD-3-Clause, docs/replay.md). Bundles three.js 0.187.0 (MIT, Copyright 2010-2026 Three.js Authors) and urdf-loader 0.13.1 (Apache-2.0, github.com/gkjohnson/urdf-loaders). */")
file(GLOB _juggler_viewer_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.js)
add_custom_command(
  OUTPUT ${JUGGLER_VIEWER_OUT}/juggler-viewer.js ${JUGGLER_VIEWER_OUT}/replay.html
  COMMAND ${CMAKE_COMMAND} -DNPM=${JUGGLER_NPM} -DVIEWER_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/npm_ci_if_needed.cmake
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/.bin/esbuild ${CMAKE_CURRENT_SOURCE_DIR}/src/main.js
          --bundle --format=iife --target=es2020 --minify --legal-comments=eof --log-level=warning
          "--banner:js=${JUGGLER_VIEWER_BANNER}"
          --outfile=${JUGGLER_VIEWER_OUT}/juggler-viewer.js
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/replay.html ${JUGGLER_VIEWER_OUT}/replay.html
  DEPENDS ${_juggler_viewer_src} ${CMAKE_CURRENT_SOURCE_DIR}/replay.html
          ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
          ${CMAKE_CURRENT_SOURCE_DIR}/npm_ci_if_needed.cmake
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  COMMENT "Bundling the replay viewer (esbuild: three.js + urdf-loader)"
  VERBATIM)
add_custom_target(juggler_viewer ALL
  DEPENDS ${JUGGLER_VIEWER_OUT}/juggler-viewer.js ${JUGGLER_VIEWER_OUT}/replay.html)
install(FILES ${JUGGLER_VIEWER_OUT}/replay.html ${JUGGLER_VIEWER_OUT}/juggler-viewer.js
        DESTINATION ${CMAKE_INSTALL_DATADIR}/juggler/viewer)
