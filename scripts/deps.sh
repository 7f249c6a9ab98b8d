#!/usr/bin/env bash
# Installs the Debian packages the project needs, only those that are missing.
# Usage: scripts/deps.sh [build|test|run|all]
set -euo pipefail
pkgs=(cmake make g++ pkg-config libeigen3-dev libyaml-cpp-dev libcli11-dev
      libgtest-dev libgmock-dev libbenchmark-dev libmujoco-dev libmujoco-samples
      libpng-dev libegl-dev libegl1 libegl-mesa0 libgl1-mesa-dri ffmpeg
      python3 python3-numpy python3-matplotlib python3-dev python3-pybind11 python3-pytest
      libjs-three libjs-dygraphs chromium
      slurm-wlm munge)  # slurm-wlm + munge: the one-node Slurm of scripts/slurm_local.sh (campaign tests)
if [ "${1:-}" = "fuzz" ]; then pkgs+=(clang libclang-rt-14-dev); fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then exit 0; fi
echo "deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
