#!/usr/bin/env bash
# Redraws the replay screenshots the README and docs/replay.md show, with the browser test
# itself (tests/browser/replay_test.cjs): docs/figures/replay_case1.png,
# replay_case3-paper.png and replay_baxter.png.
#   bash tests/browser/screenshots.sh [BUILD_DIR]     (default: build)
# Needs node, the viewer's npm packages and Debian's chromium (scripts/install-deps.sh).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
cmake --build "$build" -j2 --target replay_case replay_synthetic juggler_viewer >/dev/null
out="$build/tests/browser/replays" shots="$(mktemp -d)"
"$build/examples/replay_case" 1 --out "$out" --viewer "$build/viewer" >/dev/null
"$build/examples/replay_case" 3 --paper --out "$out" --viewer "$build/viewer" >/dev/null
"$build/tests/browser/replay_synthetic" --out "$out/synthetic-20min" --viewer "$build/viewer" >/dev/null
baxter="$root/examples/robot/baxter.urdf"
"$build/tests/browser/replay_synthetic" --urdf "$baxter" --minutes 0.25 --out "$out/baxter" --viewer "$build/viewer" >/dev/null
mesh="$root/tests/browser/data/mesh_arm/mesh_arm.urdf"
"$build/tests/browser/replay_synthetic" --urdf "$mesh" --minutes 0.1 --out "$out/mesh_arm" --viewer "$build/viewer" >/dev/null
node "$root/tests/browser/replay_test.cjs" --replays "$out" --shots "$shots" --viewer-src "$root/viewer" \
  --urdf "$root/examples/robot/semi_humanoid.urdf" --baxter-urdf "$baxter" --mesh-urdf "$mesh"
for f in replay_case1.png replay_case3-paper.png replay_baxter.png; do
  [ -f "$shots/$f" ] && cp "$shots/$f" "$root/docs/figures/$f"
done
rm -rf "$shots"
echo "screenshots: $root/docs/figures/replay_case1.png replay_case3-paper.png replay_baxter.png"
