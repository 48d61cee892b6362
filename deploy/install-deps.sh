#!/usr/bin/env bash
# Installs the Debian 12 packages Punctual builds, tests and runs with.
# Idempotent: installs only what is missing, and runs `apt-get update` only
# when something must be installed. Needs root (or sudo) when it installs.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libeigen3-dev
  libpq-dev postgresql postgresql-contrib
  libbox2d-dev
  googletest libgtest-dev libgmock-dev
  libyaml-cpp-dev libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev
  libbenchmark-dev
  cyclonedds-dev cyclonedds-tools
  gnuplot-nox tzdata openssl
  iproute2 iptables
  clang libclang-rt-14-dev
  podman runc debootstrap netavark aardvark-dns catatonit
  libcpp-httplib-dev chromium chromium-driver python3-selenium
  prometheus-cpp-dev libcivetweb-dev prometheus librsvg2-bin
  graphviz
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
