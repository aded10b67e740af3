#!/usr/bin/env bash
# Build and run the test suite under AddressSanitizer + UndefinedBehaviorSanitizer
# (gcc, -O1 -g, -fsanitize=address,undefined -fno-sanitize-recover=undefined: the first
# undefined behaviour aborts the test, it is never just printed).
#
#   bash scripts/sanitize.sh [--subset] [--jobs N] [build-dir]
#
#   build-dir   default build-asan (relative to the repository root)
#   --subset    only the tests of the code that reads untrusted input or runs on the
#               real-time path: the URDF loader, CLIK, the simulator (with the juggling
#               loop and its LM), the scenarios, the impact solver and the fuzz corpus
#               replay (the README's test command runs this mode; about 15 min on 2 cores
#               from scratch, see docs/bad_input.md). Without it: every test program and ctest.
#   --jobs N    parallel build jobs (default 2)
#
# Suppressions: none. LeakSanitizer runs with ASAN_OPTIONS=detect_leaks=1 and no
# suppression file; if a third-party library ever needs one it goes in
# scripts/sanitizer-suppressions/ with the reason, and this comment lists it.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
subset=0
jobs=2
dir=""
while [ $# -gt 0 ]; do
  case "$1" in
    --subset) subset=1 ;;
    --jobs) jobs="$2"; shift ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    -*) echo "sanitize.sh: unknown option $1" >&2; exit 2 ;;
    *) dir="$1" ;;
  esac
  shift
done
dir="${dir:-build-asan}"
case "$dir" in /*) ;; *) dir="$root/$dir" ;; esac

san="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
# Through the environment, so that the packaging test's consumer project (configured by
# ctest from scratch) is built with the same flags.
export CXXFLAGS="$san"
export LDFLAGS="-fsanitize=address,undefined"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_init_order=1:detect_stack_use_after_return=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"

# RelWithDebInfo with its flags replaced: -O1 -g1 (line tables: the reports name files and
# lines; full -g took 735 s instead of 481 s to build the subset), assertions on.
cmake -S "$root" -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DJUGGLER_BUILD_BENCHMARKS=OFF -DJUGGLER_BUILD_EXAMPLES=OFF -DJUGGLER_BUILD_FUZZERS=OFF >/dev/null

start=$(date +%s)
if [ "$subset" = 1 ]; then
  tests=""
  for t in test_urdf test_clik test_sim test_scenario test_batting test_fuzz_replay; do
    [ -f "$root/tests/$t.cpp" ] && tests="$tests $t"
  done
  echo "sanitize.sh: building$tests"
  # One aggregate target (tests/CMakeLists.txt: juggler_sanitize_subset, the same list):
  # Makefiles build a list of --target goals one after the other, this in parallel.
  cmake --build "$dir" -j"$jobs" --target juggler_sanitize_subset
  built=$(date +%s)
  failed=""
  for t in $tests; do
    echo "== $t"
    if ! (cd "$dir/tests" && "./$t" --gtest_brief=1); then failed="$failed $t"; fi
  done
  end=$(date +%s)
  echo "sanitize.sh: build $((built - start)) s, tests $((end - built)) s"
  if [ -n "$failed" ]; then
    echo "sanitize.sh: FAILED under ASan+UBSan:$failed" >&2
    exit 1
  fi
  echo "sanitize.sh: all of$tests pass under ASan+UBSan"
else
  cmake --build "$dir" -j"$jobs"
  built=$(date +%s)
  ctest --test-dir "$dir" --output-on-failure -j"$jobs"
  end=$(date +%s)
  echo "sanitize.sh: build $((built - start)) s, tests $((end - built)) s; the whole suite passes under ASan+UBSan"
fi
