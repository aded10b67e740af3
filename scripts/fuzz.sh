#!/usr/bin/env bash
# Build the libFuzzer targets (fuzz/) with clang 14 and run each for a given time.
#
#   bash scripts/fuzz.sh [--time SECONDS] [--jobs N] [--build DIR] [target ...]
#
#   targets     urdf scenario impact (default: all three, one after the other: on a
#               2-core machine they would only compete)
#   --time      seconds per target (default 60; the issue's acceptance run is 600)
#   --jobs      parallel build jobs (default 2); the fuzzing itself is one process
#   --build     build directory (default build-fuzz)
#   --build-only  build the targets, do not run them
#
# Installs clang-14 and libclang-rt-14-dev (libFuzzer's runtime, which
# --no-install-recommends leaves out) when missing: the fuzzers are optional, so
# scripts/install-deps.sh does not. The library is compiled with ASan + UBSan and
# coverage instrumentation (-fsanitize=address,undefined,fuzzer-no-link), the targets
# link libFuzzer. Each target starts from its seed corpus fuzz/corpus/<t>/ (read only)
# and the past reproducers fuzz/regressions/<t>/ (both read only) and keeps what it
# learns in <build>/corpus/<t>/; a crash, leak or timeout leaves its
# input in <build>/artifacts/<t>/ and the script exits non-zero. Once fixed, copy the
# reproducer to fuzz/regressions/<t>/: tests/test_fuzz_replay.cpp replays it forever.
# libFuzzer's final statistics (executions, coverage) are printed per target and saved
# in <build>/fuzz-<t>.log.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds=60
jobs=2
dir="$root/build-fuzz"
targets=()
build_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --time) seconds="$2"; shift ;;
    --jobs) jobs="$2"; shift ;;
    --build) dir="$2"; shift ;;
    --build-only) build_only=1 ;;
    -h|--help) sed -n '2,25p' "$0"; exit 0 ;;
    urdf|scenario|impact) targets+=("$1") ;;
    *) echo "fuzz.sh: unknown argument $1 (targets: urdf scenario impact)" >&2; exit 2 ;;
  esac
  shift
done
[ ${#targets[@]} -gt 0 ] || targets=(urdf scenario impact)
case "$dir" in /*) ;; *) dir="$root/$dir" ;; esac

# clang 14 with libFuzzer's runtime.
if ! command -v clang++-14 >/dev/null || ! ls /usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then
  echo "fuzz.sh: installing clang-14 and libclang-rt-14-dev"
  SUDO=""
  [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends clang-14 libclang-rt-14-dev >/dev/null
fi

flags="-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g"
cmake -S "$root" -B "$dir" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14 \
  -DCMAKE_CXX_FLAGS="$flags" -DJUGGLER_BUILD_FUZZERS=ON \
  -DJUGGLER_BUILD_TESTS=OFF -DJUGGLER_BUILD_EXAMPLES=OFF -DJUGGLER_BUILD_BENCHMARKS=OFF >/dev/null
build_targets=()
for t in "${targets[@]}"; do build_targets+=("fuzz_$t"); done
cmake --build "$dir" -j"$jobs" --target "${build_targets[@]}"
[ "$build_only" = 0 ] || exit 0

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
status=0
for t in "${targets[@]}"; do
  mkdir -p "$dir/corpus/$t" "$dir/artifacts/$t"
  echo "== fuzz_$t for $seconds s"
  # -timeout (per input): a URDF or a scenario of max_len bytes parses in well under a
  # second, so 10 s is a hang; a solve is bounded by ~1 ms (docs/bad_input.md), ~10x that
  # with the sanitizers and coverage, so 1 s is a lost work bound. -rss_limit_mb: a leak
  # or a runaway allocation; -max_len: URDF and scenario texts up to 64 KB.
  max_len=65536
  timeout=10
  if [ "$t" = impact ]; then max_len=256; timeout=1; fi
  if ! "$dir/fuzz/fuzz_$t" "$dir/corpus/$t" "$root/fuzz/corpus/$t" "$root/fuzz/regressions/$t" -dict="$root/fuzz/$t.dict" \
      -max_total_time="$seconds" -timeout="$timeout" -rss_limit_mb=2048 -max_len="$max_len" -print_final_stats=1 \
      -artifact_prefix="$dir/artifacts/$t/" 2>&1 | tee "$dir/fuzz-$t.log" | grep -E "^(#[0-9]+[[:space:]]+(INITED|DONE)|stat::|==[0-9]+==|SUMMARY|fuzz_|Done|INFO: Seed)"; then
    :
  fi
  if grep -qE "ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|SUMMARY: |invariant broken|deadly signal" "$dir/fuzz-$t.log"; then
    echo "fuzz.sh: fuzz_$t FAILED: see $dir/fuzz-$t.log and $dir/artifacts/$t/" >&2
    status=1
  fi
done
exit $status
