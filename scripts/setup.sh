#!/usr/bin/env bash
# Installs the Debian packages flextune needs, and nothing when they are all present.
# Safe to run repeatedly; needs root (or sudo) only when something is missing.
set -euo pipefail

packages=(
  build-essential cmake
  libeigen3-dev          # Eigen 3.4: plant matrices, network
  libsundials-dev        # SUNDIALS 6.4: CVODE, ARKODE
  libnlopt-cxx-dev       # NLopt 2.7 C++ API
  libceres-dev           # Ceres 2.1: Levenberg-Marquardt, gradient problems
  libcli11-dev           # command line
  nlohmann-json3-dev     # JSON files
  libbenchmark-dev       # Google Benchmark
  libopenmpi-dev openmpi-bin  # Open MPI 4.1: the MPI evaluation farm (optional component)
  gnuplot-nox            # plots (PNG/SVG)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "flextune setup: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
