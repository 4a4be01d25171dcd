#!/usr/bin/env bash
# The whole test suite built with AddressSanitizer (leak detection on) and UndefinedBehavior-
# Sanitizer halting at the first report (CMake option OCP_SANITIZE), in its own build directory
# (default build-sanitize; OCP_SANITIZE_BUILD_DIR). docs/sanitizers.md says what is suppressed
# and why. Exit status: ctest's.
#   scripts/sanitize.sh [ctest arguments...]     e.g. -R Mavlink
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${OCP_SANITIZE_BUILD_DIR:-$here/build-sanitize}"
bash "$here/scripts/install_deps.sh"
bash "$here/scripts/mcap_js_setup.sh"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release -DOCP_SANITIZE=ON -DOCP_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j "${OCP_JOBS:-$(nproc)}"
# Fast DDS 2.9 frees its statistics reader's buffers with a delete that does not match their
# new (new-delete-type-mismatch at participant shutdown, inside libfastrtps): not ours to fix.
export ASAN_OPTIONS="detect_leaks=1:new_delete_type_mismatch=0:abort_on_error=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:${UBSAN_OPTIONS:-}"
export LSAN_OPTIONS="suppressions=$here/scripts/lsan.supp:${LSAN_OPTIONS:-}"
cd "$build"
ctest --output-on-failure -j "${OCP_JOBS:-$(nproc)}" --timeout 900 "$@"
