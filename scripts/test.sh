#!/usr/bin/env bash
# The README's second command: installs what is missing, builds everything, runs every test.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/scripts/install_deps.sh"
bash "$here/scripts/mcap_js_setup.sh"
bash "$here/scripts/build.sh"
cd "${OCP_BUILD_DIR:-$here/build}"
ctest --output-on-failure -j "${OCP_JOBS:-$(nproc)}" --timeout 300
