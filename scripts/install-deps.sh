#!/usr/bin/env bash
# Installs every build, test and benchmark dependency from Debian 12 packages (as root).
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends \
  build-essential cmake git ca-certificates \
  libeigen3-dev libnlopt-dev libnlopt-cxx-dev liborocos-kdl-dev liburdfdom-dev \
  libgtest-dev libgmock-dev libbenchmark-dev libboost-dev libceres-dev \
  libyaml-cpp-dev gnuplot-nox python3-scipy \
  python3-dev pybind11-dev python3-pybind11 python3-numpy python3-pytest \
  python3-distributed python3-tqdm python3-matplotlib >/dev/null
# MuJoCo 2.2.2 for the optional juggler::mujoco module (docs/mujoco.md)
$SUDO apt-get install -y -qq --no-install-recommends libmujoco-dev >/dev/null

# --- viewer (docs/replay.md) ----------------------------------------------------
# Debian's chromium for the browser test of the replay page; node with its own npm (the
# image's; Debian's nodejs and npm only where node is absent: Debian's npm conflicts with
# the image's node); the viewer's npm packages as pinned in viewer/package-lock.json,
# installed only when missing or older than the lock file.
$SUDO apt-get install -y -qq --no-install-recommends chromium >/dev/null
if ! command -v node >/dev/null 2>&1; then
  $SUDO apt-get install -y -qq --no-install-recommends nodejs npm >/dev/null
fi
viewer="$(cd "$(dirname "${BASH_SOURCE[0]}")/../viewer" && pwd)"
if [ ! -f "$viewer/node_modules/.package-lock.json" ] || [ "$viewer/package-lock.json" -nt "$viewer/node_modules/.package-lock.json" ] \
   || [ ! -e "$viewer/node_modules/.bin/esbuild" ] || [ ! -d "$viewer/node_modules/playwright-core" ]; then
  (cd "$viewer" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
fi
# --- end viewer ---------------------------------------------------------------------------
