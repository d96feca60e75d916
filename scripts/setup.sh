#!/usr/bin/env bash
# Installs objrec's build and test dependencies from Debian 12 packages.
# Idempotent and non-interactive; works as root or through sudo.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libpcl-dev libeigen3-dev libflann-dev libnanoflann-dev
  libopencv-dev libopencv-contrib-dev
  cyclonedds-dev cyclonedds-tools
  libddsc0debian openssl          # Cyclone's DDS Security plugins (libddsc0debian/libdds_security_*.so); make-security.sh
  libsqlite3-dev sqlite3
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libspdlog-dev libtbb-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  valgrind                        # the XCDR2 regression test runs objrec-service under memcheck
  iproute2                        # the fleet test across network namespaces (ip netns, veth)
  libembree-dev
)
# `setup.sh --fuzz` also installs what scripts/fuzz.sh needs (clang with libFuzzer and the sanitizer runtimes);
# the normal GCC build never needs them.
if [ "${1:-}" = "--fuzz" ]; then
  PACKAGES+=(clang-14 libclang-rt-14-dev)
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup.sh: need root or sudo to install packages" >&2; exit 1; }
  SUDO="sudo"
fi

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup.sh: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

echo "setup.sh: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends -qq "${missing[@]}"
