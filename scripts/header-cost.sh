#!/usr/bin/env bash
# Compile cost of the installed headers: CPU time (user + sys, seconds) of one translation
# unit compiled at -O2 with the project's flags (C++17, -Wall -Wextra -Wpedantic, Eigen as
# a system include), the way a consumer of the installed package compiles.
#
#   scripts/header-cost.sh                  every header under include/juggler alone, sorted
#   scripts/header-cost.sh --all            one TU including ALL installed headers (the
#                                           README figure)
#   scripts/header-cost.sh --all --exclude juggling,sim
#                                           the same without the headers of those modules
#   scripts/header-cost.sh --use ...        add a trivial use of the default instantiations
#                                           (impact solver, flights, planner) to each TU that
#                                           includes the header the use needs
#   scripts/header-cost.sh --repeat 3 ...   fastest of 3 compiles (the machine is shared)
#   scripts/header-cost.sh --ggc ...        also print the compiler's garbage-collected
#                                           allocation (MB, from -ftime-report): the same
#                                           for every run, so a before/after comparison
#                                           survives a loaded machine
#   scripts/header-cost.sh planning/hermite.h ball/rk4.h
#                                           only these headers
#   scripts/header-cost.sh --include DIR ...
#                                           the headers under DIR/juggler instead of
#                                           include/juggler (e.g. an older checkout's)
#
# Environment: CXX (default c++), EXTRA_FLAGS (appended to the compile line).
set -euo pipefail
cd "$(dirname "$0")/.."

cxx=${CXX:-c++}
repeat=1
mode=each
use=0
ggc=0
exclude=""
headers=()
inc=include
while [ $# -gt 0 ]; do
  case "$1" in
    --all) mode=all ;;
    --use) use=1 ;;
    --ggc) ggc=1 ;;
    --repeat) repeat=$2; shift ;;
    --exclude) exclude=$2; shift ;;
    --include) inc=$2; shift ;;
    -h|--help) sed -n '2,26p' "$0"; exit 0 ;;
    -*) echo "header-cost.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
    *) headers+=("$1") ;;
  esac
  shift
done
if ! [[ "$repeat" =~ ^[1-9][0-9]*$ ]]; then
  echo "header-cost.sh: --repeat expects a positive integer, got '$repeat'" >&2
  exit 2
fi

eigen_flags=$(pkg-config --cflags-only-I eigen3 2>/dev/null || echo "-I/usr/include/eigen3")
flags=(-std=c++17 -O2 -DNDEBUG -fPIE -Wall -Wextra -Wpedantic "-I$inc" ${eigen_flags//-I/-isystem } ${EXTRA_FLAGS:-})

if [ ${#headers[@]} -eq 0 ]; then
  while IFS= read -r h; do
    h=${h#"$inc"/juggler/}
    skip=0
    for d in ${exclude//,/ }; do
      [[ "$h" == "$d"/* ]] && skip=1
    done
    [ $skip -eq 0 ] && headers+=("$h")
  done < <(find "$inc"/juggler -name '*.h' | LC_ALL=C sort)
fi

# A trivial use of the default instantiations, per header that declares them: these are
# what a consumer calls, so they show whether a header makes its user compile the solver
# (an `extern template` keeps that out of the consumer's TU).
declare -A uses
uses[ball/dopri5.h]='
juggler::ball::FlightResult use_dopri5(const juggler::ball::BallState& x) {
  return juggler::ball::integrate_dopri5(juggler::ball::FlightModel<>(), x, 0.0, 0.5);
}'
uses[ball/velocity_sensitivity.h]='
juggler::ball::FlightStatus use_fixed_dv(const juggler::ball::BallState& x, juggler::ball::BallState& y, juggler::Mat3& P, juggler::Mat3& V) {
  return juggler::ball::integrate_dopri5_fixed_dv(juggler::ball::FlightModel<>(), x, 0.5, 25, y, &P, &V);
}'
uses[batting/impact_solver.h]='
juggler::batting::ImpactStatus use_solver(const juggler::ball::BallState& x, juggler::batting::ImpactPlan& plan) {
  auto solver = juggler::batting::make_default_impact_solver();
  return solver.solve(x, 0.3, 0.5, juggler::Vec3::Zero(), plan);
}'
uses[planning/paddle_trajectory.h]='
juggler::planning::PlanStatus use_trajectory(const juggler::planning::MotionState& a, const juggler::planning::MotionState& b, juggler::planning::MotionSample& s) {
  juggler::planning::PaddleTrajectory t;
  t.reset(0.0, a);
  t.append(b, 0.5);
  return t.sample(0.25, s);
}'
uses[planning/min_accel_segment.h]='
juggler::planning::PlanStatus use_segment(const juggler::planning::MotionState& a, const juggler::planning::MotionState& b, juggler::planning::MotionSample& s) {
  juggler::planning::MinAccelSegment seg;
  seg.plan(a, b, 0.5);
  return seg.sample(0.25, s);
}'
uses[planning/riemannian_cubic.h]='
juggler::planning::CubicBvpResult use_cubic(const juggler::Quat& a, const juggler::Quat& b, const juggler::Vec3& w) {
  juggler::planning::RiemannianCubic c;
  return c.solve(a, w, b, w, 0.5);
}'

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# cost <source> -> prints the fastest user+sys seconds over $repeat compiles (and, with
# --ggc, a tab and the GGC allocation in MB of one more compile with -ftime-report, whose
# own timers would distort the seconds)
cost() {
  local best=""
  for ((i = 0; i < repeat; i++)); do
    if ! /usr/bin/time -f '%U %S' -o "$tmp/time" "$cxx" "${flags[@]}" -c "$1" -o "$tmp/out.o" 2> "$tmp/err"; then
      echo "header-cost.sh: compiling $1 failed:" >&2
      cat "$tmp/err" >&2
      return 1
    fi
    local t
    t=$(awk 'END { printf "%.2f", $1 + $2 }' "$tmp/time")
    if [ -z "$best" ] || awk -v a="$t" -v b="$best" 'BEGIN { exit !(a < b) }'; then best=$t; fi
  done
  if [ $ggc -eq 1 ]; then
    "$cxx" "${flags[@]}" -ftime-report -c "$1" -o "$tmp/out.o" 2> "$tmp/err"
    best="$best	$(awk '/^ TOTAL/ { m = $NF; u = substr(m, length(m)); v = substr(m, 1, length(m) - 1);
      printf "%.0f", u == "k" ? v / 1024 : (u == "G" ? v * 1024 : (u == "M" ? v : m / 1048576)) }' "$tmp/err")"
  fi
  echo "$best"
}

# source <file> <headers...>: the TU including the headers (and their uses with --use)
source_of() {
  local f=$1
  shift
  : > "$f"
  for h in "$@"; do echo "#include <juggler/$h>" >> "$f"; done
  if [ $use -eq 1 ]; then
    for h in "$@"; do
      if [ -n "${uses[$h]:-}" ]; then echo "${uses[$h]}" >> "$f"; fi
    done
  fi
}

if [ "$mode" = all ]; then
  source_of "$tmp/all.cpp" "${headers[@]}"
  label="all ${#headers[@]} installed headers"
  [ -n "$exclude" ] && label="$label (without ${exclude//,/, })"
  [ $use -eq 1 ] && label="$label, with uses"
  if [ $ggc -eq 1 ]; then
    read -r secs mb < <(cost "$tmp/all.cpp")
    printf '%s s\t%s MB GGC\t%s (user + sys, -O2)\n' "$secs" "$mb" "$label"
  else
    printf '%s s\t%s (user + sys, -O2)\n' "$(cost "$tmp/all.cpp")" "$label"
  fi
  exit 0
fi

{
  for h in "${headers[@]}"; do
    source_of "$tmp/one.cpp" "$h"
    printf '%s\t%s\n' "$(cost "$tmp/one.cpp")" "$h"
  done
} | sort -rn
