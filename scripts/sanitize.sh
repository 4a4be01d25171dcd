#!/usr/bin/env bash
# The test suite built with sanitizers, in a build directory of its own:
#   scripts/sanitize.sh [ctest arguments...]   AddressSanitizer (leak detection on) and
#       UndefinedBehaviorSanitizer halting at the first report (CMake option OCP_SANITIZE), every
#       test; build-sanitize (OCP_SANITIZE_BUILD_DIR).     e.g. scripts/sanitize.sh -R Mavlink
#   scripts/tsan.sh [ctest arguments...]       ThreadSanitizer (OCP_TSAN) on the multi-threaded
#       suites; build-tsan (OCP_TSAN_BUILD_DIR).
# docs/sanitizers.md says what is suppressed and why. Exit status: ctest's.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
kind="${OCP_SANITIZER:-address}"
if [ "$kind" = thread ]; then
  build="${OCP_TSAN_BUILD_DIR:-$here/build-tsan}"
  option=-DOCP_TSAN=ON
else
  build="${OCP_SANITIZE_BUILD_DIR:-$here/build-sanitize}"
  option=-DOCP_SANITIZE=ON
fi
bash "$here/scripts/install_deps.sh"
bash "$here/scripts/mcap_js_setup.sh"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release "$option" -DOCP_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j "${OCP_JOBS:-$(nproc)}"
# Fast DDS 2.9 frees its statistics reader's buffers with a delete that does not match their
# new (new-delete-type-mismatch at participant shutdown, inside libfastrtps): not ours to fix.
export ASAN_OPTIONS="detect_leaks=1:new_delete_type_mismatch=0:abort_on_error=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:${UBSAN_OPTIONS:-}"
export LSAN_OPTIONS="suppressions=$here/scripts/lsan.supp:${LSAN_OPTIONS:-}"
export TSAN_OPTIONS="suppressions=$here/scripts/tsan.supp:halt_on_error=1:second_deadlock_stack=1:${TSAN_OPTIONS:-}"
cd "$build"
if [ "$kind" = thread ] && [ $# -eq 0 ]; then
  # The suites with threads of their own or processes that have them: the real-time executor
  # (rate groups), the launcher (supervision, output), the clock protocol, the MAVLink links,
  # the recorder, the secured runs; the ports and the lockstep executor beside them, and a
  # mission whose ticks the lockstep executor shares among threads (clock.threads).
  set -- -R '^(Distributed|Recording|Security|Hil|Mavlink|TargetPursuit\.OverMavlink|Cli|Lockstep|InputPort|PopupAvoidance\.SharingTicks)'
fi
ctest --output-on-failure -j "${OCP_JOBS:-$(nproc)}" --timeout 1800 "$@"
