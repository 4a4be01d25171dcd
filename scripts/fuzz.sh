#!/usr/bin/env bash
# Short libFuzzer runs of the fuzz targets in fuzz/ (clang, -fsanitize=fuzzer,address,undefined):
#   scripts/fuzz.sh [SECONDS]     each target for SECONDS (default 30) from a seed corpus
# Exit status non-zero when a target crashes, leaks or trips a sanitizer; the crashing input is
# left in the printed directory.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-30}"
out="$(mktemp -d)"
trap 'rm -rf "$out/bin"' EXIT
mkdir -p "$out/bin" "$out/mavlink_corpus"
cxx="${OCP_FUZZ_CXX:-clang++}"
flags=(-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -I"$here")
"$cxx" "${flags[@]}" "$here/fuzz/mavlink_parser_fuzz.cpp" "$here/components/mavlink/mavlink.cpp" -lcrypto -o "$out/bin/mavlink_parser_fuzz"
# Seeds: valid frames (a first byte for the piece size, then frames) so the fuzzer starts inside
# the format.
printf '\x05\xfd\x09\x00\x00\x00\x01\x01\x00\x00\x00\x00\x00\x00\x00\x01\x0c\x00\x00\x03\x00\x00' > "$out/mavlink_corpus/seed_heartbeat"
echo "fuzz: mavlink_parser_fuzz for ${seconds} s (artifacts in $out)"
(cd "$out" && "$out/bin/mavlink_parser_fuzz" -max_total_time="$seconds" -max_len=4096 -print_final_stats=1 \
   -artifact_prefix="$out/" "$out/mavlink_corpus" 2>&1 | tail -n 12)
ls "$out"/crash-* "$out"/leak-* "$out"/timeout-* >/dev/null 2>&1 && { echo "fuzz: a crashing input is in $out" >&2; exit 1; }
echo "fuzz: no crash"
