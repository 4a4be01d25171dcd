#!/usr/bin/env bash
# Configures and builds the project in ./build (or $OCP_BUILD_DIR). Arguments are passed to
# `cmake --build` (e.g. --target ocp). OCP_BUILD_TYPE (default Release, -O2 without debug
# information; RelWithDebInfo to debug) applies when the directory is first configured.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${OCP_BUILD_DIR:-$here/build}"
jobs="${OCP_JOBS:-$(nproc)}"
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE="${OCP_BUILD_TYPE:-Release}" >/dev/null
fi
cmake --build "$build" -j "$jobs" "$@"
