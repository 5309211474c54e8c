#!/usr/bin/env bash
# README command 1: install, build in Release, decompose the bundled castle-like scene.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)" --target microtiles_cli
mkdir -p out
build/microtiles decompose "${1:-data/keep.off}" -o out --png --threads "$(nproc)" "${@:2}"
