#!/usr/bin/env bash
# The README's first command: installs what is missing, builds `ocp`, flies a mission.
#   scripts/mission.sh [descriptor.yaml] [ocp launch options...]
# Default: deployments/waypoint_flight.yaml (the SeaScan bow-tie flight, 5 min, in lockstep,
# the simulator and the flight computer in two processes). Every published sample is written to
# out/<deployment>/trace.<process> (topic + CDR hex per line); components write their reports
# (an estimator's derivative table, say) to out/<deployment>/<instance>.<file>.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/scripts/install_deps.sh"
bash "$here/scripts/build.sh" --target ocp >/dev/null
descriptor="${1:-$here/deployments/waypoint_flight.yaml}"
shift || true
name="$(basename "$descriptor" .yaml)"
out="${OCP_OUT_DIR:-$here/out}/$name"
mkdir -p "$out"
"${OCP_BUILD_DIR:-$here/build}/ocp_core/cli/ocp" launch "$descriptor" --trace "$out/trace" --out "$out" "$@"
echo "outputs: $(ls "$out"/trace* | tr '\n' ' ')"
echo "  one line per published sample: topic, CDR payload in hex (decode with the IDL in idl/)"
