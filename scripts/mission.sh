#!/usr/bin/env bash
# The README's first command: installs what is missing, builds `ocp`, runs a mission.
#   scripts/mission.sh [descriptor.yaml] [ocp launch options...]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/scripts/install_deps.sh"
bash "$here/scripts/build.sh" --target ocp >/dev/null
descriptor="${1:-$here/deployments/demo_feedback.yaml}"
shift || true
exec "${OCP_BUILD_DIR:-$here/build}/ocp_core/cli/ocp" launch "$descriptor" "$@"
