#!/usr/bin/env bash
# Installs the node packages of the MCAP cross-check (tests/mcap_js: @mcap/core and friends,
# pinned by package-lock.json) into tests/mcap_js/node_modules. Idempotent: does nothing when
# node_modules already matches the lock file. Without node or npm it says so and succeeds (the
# cross-check test then skips itself with the same message), unless OCP_REQUIRE_INDEPENDENT_CHECKS=1
# (CI): then both fail. install_deps.sh installs Debian's nodejs and npm when node is missing.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dir="$here/tests/mcap_js"
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  if [ "${OCP_REQUIRE_INDEPENDENT_CHECKS:-0}" = 1 ]; then
    echo "mcap_js_setup: node/npm not found, and OCP_REQUIRE_INDEPENDENT_CHECKS=1" >&2
    exit 1
  fi
  echo "mcap_js_setup: node/npm not found: the MCAP cross-check against @mcap/core will be skipped" >&2
  exit 0
fi
stamp="$dir/node_modules/.ocp-installed-lock"
if [ -f "$stamp" ] && cmp -s "$stamp" "$dir/package-lock.json"; then
  exit 0
fi
echo "mcap_js_setup: npm ci in tests/mcap_js" >&2
(cd "$dir" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
cp "$dir/package-lock.json" "$stamp"
