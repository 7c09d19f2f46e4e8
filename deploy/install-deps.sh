#!/usr/bin/env bash
# Installs the Debian packages vgm needs to build, test and benchmark.
# Idempotent: when every package is already present it only checks, in well under a second.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libceres-dev libopencv-dev
  libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc
  libsqlite3-dev sqlite3 libmodbus-dev libsodium-dev libpng-dev
  qt6-base-dev
  libcli11-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  python3 python3-numpy python3-mrcal
  systemd  # systemd-analyze verifies deploy/systemd's units in the tests
  openssl  # deploy/make-certs.sh: the TLS certificates of the stack and its tests
)
# Extra packages a script needs beyond these (deploy/fuzz.sh: clang and its fuzzer runtime).
PACKAGES+=("$@")

missing=()
for p in "${PACKAGES[@]}"; do
  # dpkg-query is fast and works without an apt list.
  status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
  [ "$status" = "installed" ] || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} missing package(s): ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: not root and no sudo; install as root: ${missing[*]}" >&2; exit 1; }
  SUDO=sudo
fi
export DEBIAN_FRONTEND=noninteractive
if ! $SUDO apt-get update -qq; then
  echo "install-deps: 'apt-get update' failed: check the network or the apt sources" >&2
  exit 1
fi
if ! $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/tmp/vgm-install-deps.log 2>&1; then
  echo "install-deps: 'apt-get install' failed for: ${missing[*]}" >&2
  tail -n 20 /tmp/vgm-install-deps.log >&2
  exit 1
fi
echo "install-deps: done"
