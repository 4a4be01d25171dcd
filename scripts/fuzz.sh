#!/usr/bin/env bash
# Short libFuzzer runs of the fuzz targets in fuzz/ (clang, -fsanitize=fuzzer,address,undefined):
#   scripts/fuzz.sh [SECONDS] [TARGET...]   each target (default: all) for SECONDS (default 30;
#                                           0: only load the corpus and report its coverage)
# OCP_FUZZ_CORPUS=DIR keeps each target's corpus in DIR/<target> (seeded once, grown by every
# run) instead of a temporary directory.
# Targets: mavlink_parser_fuzz (the MAVLink streaming parser), yaml_fuzz (the descriptor loader's
# YAML layer), mcap_reader_fuzz (the MCAP reader and its recovery scan), idl_cdr_fuzz (the
# IDL-text CDR decoder behind `ocp echo`). Seed corpora: a valid MAVLink frame, the shipped and
# the bad descriptors, the test recordings, the IDL files and a zero payload. Exit status non-zero
# when a target crashes, leaks, hangs or trips a sanitizer; the input is left in the printed
# directory (keep it as a test case).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-30}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(mavlink_parser_fuzz yaml_fuzz mcap_reader_fuzz idl_cdr_fuzz)
out="$(mktemp -d)"
trap 'rm -rf "$out/bin"' EXIT
mkdir -p "$out/bin"
cxx="${OCP_FUZZ_CXX:-clang++}"
flags=(-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -I"$here" -I"$here/ocp_core/include")
status=0
for t in "${targets[@]}"; do
  corpus="${OCP_FUZZ_CORPUS:+$OCP_FUZZ_CORPUS/$t}"
  corpus="${corpus:-$out/${t}_corpus}"
  mkdir -p "$corpus"
  opts=()
  case "$t" in
    mavlink_parser_fuzz)
      "$cxx" "${flags[@]}" "$here/fuzz/mavlink_parser_fuzz.cpp" "$here/components/mavlink/mavlink.cpp" -lcrypto -o "$out/bin/$t"
      # A first byte for the piece size, then a HEARTBEAT frame: the fuzzer starts inside the format.
      printf '\x05\xfd\x09\x00\x00\x00\x01\x01\x00\x00\x00\x00\x00\x00\x00\x01\x0c\x00\x00\x03\x00\x00' > "$corpus/seed_heartbeat"
      opts=(-max_len=4096) ;;
    yaml_fuzz)
      "$cxx" "${flags[@]}" "$here/fuzz/yaml_fuzz.cpp" "$here/ocp_core/src/config_node.cpp" "$here/ocp_core/src/error.cpp" \
        -lyaml-cpp -o "$out/bin/$t"
      cp "$here"/deployments/*.yaml "$here"/tests/data/bad_descriptors/*.yaml "$corpus/"
      opts=(-max_len=16384) ;;
    mcap_reader_fuzz)
      "$cxx" "${flags[@]}" "$here/fuzz/mcap_reader_fuzz.cpp" "$here"/ocp_core/src/mcap_{records,reader,verify,writer}.cpp \
        -lzstd -o "$out/bin/$t"
      for f in "$here"/tests/data/recordings/*.mcap; do
        cp "$f" "$corpus/"
        head -c 4096 "$f" > "$corpus/head_$(basename "$f")"   # an unfinished file: the recovery scan
      done
      opts=(-max_len=262144) ;;
    idl_cdr_fuzz)
      "$cxx" "${flags[@]}" "$here/fuzz/idl_cdr_fuzz.cpp" "$here/ocp_core/src/idl_cdr.cpp" -o "$out/bin/$t"
      export OCP_FUZZ_IDL_DIR="$here/idl"
      for f in "$here"/idl/*.idl; do { printf '\x01'; cat "$f"; } > "$corpus/text_$(basename "$f")"; done
      # An even first byte picks a struct; then an encapsulation header and zeros.
      for i in 0 2 4 6 8 10 12 14; do { printf "\\x$(printf %02x "$i")\x00\x01\x00\x00"; head -c 600 /dev/zero; } > "$corpus/cdr_$i"; done
      opts=(-max_len=8192) ;;
    *) echo "fuzz: unknown target $t" >&2; exit 2 ;;
  esac
  echo "fuzz: $t for ${seconds} s (corpus $corpus, artifacts in $out)"
  budget=(-max_total_time="$seconds")
  [ "$seconds" -gt 0 ] || budget=(-runs=0)
  if ! (cd "$out" && "$out/bin/$t" "${budget[@]}" -timeout=20 -rss_limit_mb=2048 "${opts[@]}" \
          -print_final_stats=1 -artifact_prefix="$out/${t}-" "$corpus" > "$out/$t.log" 2>&1); then
    status=1
  fi
  # The last coverage line (edges, features, corpus units/bytes) and the final statistics.
  grep -E 'cov: [0-9]+' "$out/$t.log" | tail -n 1 || true
  tail -n 8 "$out/$t.log"
  if ls "$out/${t}-"crash-* "$out/${t}-"leak-* "$out/${t}-"timeout-* "$out/${t}-"oom-* >/dev/null 2>&1; then
    echo "fuzz: $t: a failing input is in $out" >&2
    status=1
  fi
done
[ "$status" -eq 0 ] && echo "fuzz: no crash"
exit "$status"
