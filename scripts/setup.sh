#!/usr/bin/env bash
# Installs the Debian 12 packages microtiles needs (as root, or through sudo).
set -euo pipefail
pkgs=(cmake g++ make libcgal-dev libgmp-dev libmpfr-dev libeigen3-dev libboost-dev catch2
      nlohmann-json3-dev libcli11-dev libstb-dev libtbb-dev libbenchmark-dev libtcmalloc-minimal4
      libjs-three chromium  # view.html embeds three.js; ctest viewer_browser drives chromium
      pybind11-dev python3-pybind11 python3-dev python3-numpy python3-pytest)  # the Python module
missing=()
for p in "${pkgs[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
command -v npm >/dev/null 2>&1 || missing+=(nodejs npm)  # a node of another source may be there already
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The viewer test's npm modules (playwright-core, pinned by tests/viewer/package-lock.json; it
# downloads no browser), when they are missing or older than the lock file.
viewer="$(dirname "$0")/../tests/viewer"
if [ ! -f "$viewer/node_modules/.package-lock.json" ] || [ "$viewer/package-lock.json" -nt "$viewer/node_modules/.package-lock.json" ]; then
  npm ci --prefix "$viewer" --no-audit --no-fund --loglevel=error
fi
