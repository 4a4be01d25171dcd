#!/usr/bin/env bash
# Shows that a change preserves behaviour: every mission's outputs (derivative tables, history
# CSVs, every recorded topic but health) are byte-identical between two builds, and the golden
# recordings of tests/data/recordings are what the build records again.
#
#   scripts/same_outputs.sh digest BUILD_DIR OUT_DIR   run the missions with BUILD_DIR's `ocp`;
#                                                      writes OUT_DIR/digest.txt
#   scripts/same_outputs.sh [REF]                      builds REF (default: HEAD) in a git
#                                                      worktree, digests both, diffs; exit 0 same
#
# The missions: every descriptor in deployments/ and the recorded simulator and tracker runs of
# tests/data, each in one process, recording every topic except /ocp/health (its task timings
# are wall-clock measurements). Text artefacts are compared by SHA-256; recordings per topic by
# tests/mcap_js/digest.mjs (message count, SHA-256 of log time, publish time and bytes), so
# the descriptor stored as metadata may change while the messages may not.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

# name|descriptor (relative to the source tree)|extra `ocp launch` arguments (shell-quoted),
# one mission per line.
missions() {
  local src="$1" f
  for f in "$src"/deployments/*.yaml; do echo "$(basename "$f" .yaml)|deployments/$(basename "$f")|"; done
  echo "ground_and_target|tests/data/ground_and_target.yaml|"
  echo "record_tracker|tests/data/record_tracker.yaml|"
  echo "true_aileron_failure|deployments/aileron_failure.yaml|--set 'components.sim.params.failures=[{at_s: 152, channel: aileron, kind: effectiveness, value: 0.5}]' --set components.spf.params.input_fault.at_s=-1"
  echo "target_pursuit_seed7|deployments/target_pursuit.yaml|--set seed=7"
  echo "esmf_wind_seed3|deployments/esmf_waypoint_flight.yaml|--set seed=3 --set stop.after_s=60"
}

digest() {
  local build="$1" out="$2" src="$3"
  local ocp="$build/ocp_core/cli/ocp"
  mkdir -p "$out"
  : > "$out/digest.txt"
  local domain=150 name file extra
  while IFS='|' read -r name file extra; do
    domain=$((domain + 1))
    rm -rf "${out:?}/$name"
    local args=()
    eval "args=($extra)"  # the list's arguments, shell-quoted
    "$ocp" launch "$src/$file" --single-process -q --domain "$domain" --out "$out/$name" \
      --set 'record={topics: ["*"], exclude: [/ocp/health], file: all.mcap}' "${args[@]}" > "$out/$name.log" 2>&1 ||
      { echo "same_outputs: $name failed (see $out/$name.log)" >&2; return 1; }
    (cd "$out/$name" && find . -type f | sort | while read -r a; do
      case "$a" in
        *.mcap) node "$here/tests/mcap_js/digest.mjs" "$a" /ocp/health | sed "s|^|$name/$a |" ;;
        *) echo "$name/$a $(sha256sum "$a" | cut -d' ' -f1)" ;;
      esac
    done) >> "$out/digest.txt"
  done < <(missions "$src")
  echo "same_outputs: $(wc -l < "$out/digest.txt") artefacts and topics digested in $out/digest.txt" >&2
}

# The golden recordings of tests/data/recordings, made again from their descriptors by BUILD_DIR's
# `ocp` (as scripts/make_test_recordings.sh does), must hold the same messages bit for bit.
golden() {
  local build="$1" out="$2"
  rm -rf "${out:?}/golden"
  "$build/ocp_core/cli/ocp" launch "$here/tests/data/record_tracker.yaml" --single-process -q --domain 79 \
    --out "$out/golden" > "$out/golden.log" 2>&1 || { echo "same_outputs: record_tracker failed" >&2; return 1; }
  node "$here/tests/mcap_js/digest.mjs" "$out/golden/tracker_run.mcap" > "$out/golden/made.txt"
  node "$here/tests/mcap_js/digest.mjs" "$here/tests/data/recordings/tracker_run.mcap" > "$out/golden/stored.txt"
  if diff "$out/golden/stored.txt" "$out/golden/made.txt" >&2; then
    echo "same_outputs: tests/data/recordings/tracker_run.mcap made again: the same messages" >&2
  else
    echo "same_outputs: tests/data/recordings/tracker_run.mcap differs from a new recording (< stored, > new)" >&2
    return 1
  fi
}

bash "$here/scripts/mcap_js_setup.sh"
if [ "${1:-}" = digest ]; then
  digest "$2" "$3" "$here"
  golden "$2" "$3"
  exit 0
fi

ref="${1:-HEAD}"
work="${OCP_SAME_DIR:-$here/build-same}"
mkdir -p "$work"
if [ ! -d "$work/src/.git" ] && [ ! -f "$work/src/.git" ]; then
  git -C "$here" worktree add --detach "$work/src" "$ref" >/dev/null
else
  git -C "$work/src" checkout --detach -q "$(git -C "$here" rev-parse "$ref")"
fi
OCP_BUILD_DIR="$work/build" bash "$work/src/scripts/build.sh" --target ocp >/dev/null
bash "$here/scripts/build.sh" --target ocp >/dev/null
digest "$work/build" "$work/before" "$work/src"
digest "${OCP_BUILD_DIR:-$here/build}" "$work/after" "$here"
golden "${OCP_BUILD_DIR:-$here/build}" "$work/after"
if diff "$work/before/digest.txt" "$work/after/digest.txt"; then
  echo "same_outputs: identical to $ref ($(wc -l < "$work/after/digest.txt") artefacts and topics)"
else
  echo "same_outputs: outputs differ from $ref (lines above: < $ref, > this tree)" >&2
  exit 1
fi
