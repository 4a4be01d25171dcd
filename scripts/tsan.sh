#!/usr/bin/env bash
# ThreadSanitizer on the multi-threaded tests: the real-time executor's rate groups, the
# launcher's supervision and output threads, the clock protocol, the MAVLink link's threads,
# the recorder and the secured runs (CMake option OCP_TSAN, its own build directory: default
# build-tsan, OCP_TSAN_BUILD_DIR). Fast DDS is not instrumented; scripts/tsan.supp holds what
# is suppressed for it, docs/sanitizers.md why. Exit status: ctest's.
#   scripts/tsan.sh [ctest arguments...]    default: -R with the multi-threaded suites
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${OCP_TSAN_BUILD_DIR:-$here/build-tsan}"
bash "$here/scripts/install_deps.sh"
bash "$here/scripts/mcap_js_setup.sh"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release -DOCP_TSAN=ON -DOCP_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j "${OCP_JOBS:-$(nproc)}"
export TSAN_OPTIONS="suppressions=$here/scripts/tsan.supp:halt_on_error=1:second_deadlock_stack=1:${TSAN_OPTIONS:-}"
cd "$build"
if [ $# -eq 0 ]; then
  set -- -R '^(Distributed|Recording|Security|Hil|Mavlink|TargetPursuit\.OverMavlink|Cli|Lockstep|InputPort)'
fi
ctest --output-on-failure -j "${OCP_JOBS:-$(nproc)}" --timeout 1800 "$@"
