# libFuzzer targets (docs/bad_input.md): fuzz_urdf, fuzz_scenario, fuzz_impact, one per entry of
# fuzz_entries.h. Needs clang (Debian: clang-14 and libclang-rt-14-dev, which
# --no-install-recommends leaves out); scripts/fuzz.sh installs them, configures a build
# with -DJUGGLER_BUILD_FUZZERS=ON and the sanitizer and coverage flags for the whole
# library (CMAKE_CXX_FLAGS: -fsanitize=address,undefined,fuzzer-no-link), and runs each
# target with its seed corpus (corpus/<target>/) and dictionary (<target>.dict).
# The ordinary test suite replays every corpus and regression file without clang
# (tests/test_fuzz_replay.cpp).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "juggler: JUGGLER_BUILD_FUZZERS needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}. "
                      "Run scripts/fuzz.sh, or configure with -DCMAKE_CXX_COMPILER=clang++-14.")
endif()
if(NOT CMAKE_CXX_FLAGS MATCHES "fuzzer-no-link")
  message(WARNING "juggler: CMAKE_CXX_FLAGS has no -fsanitize=fuzzer-no-link: the library is not coverage-instrumented "
                  "and the fuzzers run blind (scripts/fuzz.sh sets it)")
endif()

foreach(target urdf scenario impact)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE juggler::juggler)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer ${JUGGLER_WARNING_FLAGS})
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
