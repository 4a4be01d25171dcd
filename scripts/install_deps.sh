#!/usr/bin/env bash
# Installs the Debian 12 packages this project builds with. Idempotent: quiet and fast when
# everything is already there; runs `apt-get update` once only when something is missing.
set -euo pipefail

packages=(
  cmake g++ ccache make
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libeigen3-dev libnlopt-cxx-dev libyaml-cpp-dev libboost-dev nlohmann-json3-dev
  libcli11-dev libspdlog-dev libzstd-dev libssl-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-14-dev
)

# Node.js runs the independent cross-checks (tests/mcap_js: @mcap/core); any node >= 18 on the
# PATH will do, else Debian's.
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  packages+=(nodejs npm)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

[ ${#missing[@]} -eq 0 ] && exit 0

echo "install_deps: installing ${missing[*]}" >&2
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install_deps: done" >&2
