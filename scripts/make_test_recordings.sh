#!/usr/bin/env bash
# Regenerates the recordings in tests/data/recordings from their descriptors (run after a
# change that alters what the recorded components publish; the tests say when).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ocp="${OCP_BUILD_DIR:-$here/build}/ocp_core/cli/ocp"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
"$ocp" launch "$here/tests/data/record_tracker.yaml" --single-process --out "$out" -q --domain 79
cp "$out/tracker_run.mcap" "$here/tests/data/recordings/tracker_run.mcap"
ls -l "$here/tests/data/recordings"
