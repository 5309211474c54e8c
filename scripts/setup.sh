#!/usr/bin/env bash
# Installs the Debian 12 packages microtiles needs (as root, or through sudo).
set -euo pipefail
pkgs=(cmake g++ make libcgal-dev libgmp-dev libmpfr-dev libeigen3-dev libboost-dev catch2
      nlohmann-json3-dev libcli11-dev libstb-dev libtbb-dev libbenchmark-dev libtcmalloc-minimal4)
missing=()
for p in "${pkgs[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
