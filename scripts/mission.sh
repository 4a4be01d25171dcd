#!/usr/bin/env bash
# The README's first command: installs what is missing, builds `ocp`, flies a mission.
#   scripts/mission.sh [descriptor.yaml] [ocp launch options...]
# Default: deployments/popup_avoidance.yaml (the paper's pop-up obstacle avoidance: SR-ESMF +
# SPP + NMPC round a 30 m cylinder placed 200 m ahead; in lockstep, the simulator, the flight
# computer and the payload in three processes). Derivative tables, when the mission writes
# them (deployments/aero_estimation.yaml), are printed after the run. Components write their reports (the estimators' derivative tables and
# histories) to out/<deployment>/<instance>.<file>; add `--trace out/x` to also keep every
# published sample (topic + CDR hex per line, one file per process).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/scripts/install_deps.sh"
bash "$here/scripts/build.sh" --target ocp >/dev/null
descriptor="${1:-$here/deployments/popup_avoidance.yaml}"
shift || true
name="$(basename "$descriptor" .yaml)"
out="${OCP_OUT_DIR:-$here/out}/$name"
mkdir -p "$out"
"${OCP_BUILD_DIR:-$here/build}/ocp_core/cli/ocp" launch "$descriptor" --out "$out" "$@"
for table in "$out"/*.derivatives.md; do
  [ -e "$table" ] || continue
  echo; echo "$(basename "$table" .derivatives.md): derivatives at the end of the flight ($table)"; cat "$table"
done
shopt -s nullglob
files=("$out"/*)
if [ ${#files[@]} -gt 0 ]; then
  echo; echo "outputs: ${files[*]}"
else
  echo; echo "outputs: none (this mission's components write no report; $out is empty)"
fi
