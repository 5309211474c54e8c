#!/usr/bin/env bash
# Voxel baseline against the exact engine (issue 3): seconds of each method on the bundled scenes,
# measured in the same run on the same machine, and the ratio voxel/exact at resolutions 128, 512.
#
#   bench/voxel_vs_exact.sh                   # box_2x3x5 seven_boxes l_prism wedge keep tower castle
#   bench/voxel_vs_exact.sh keep tower        # scene names from data/ (or mesh paths)
#
# Environment: MICROTILES_CLI (default build/microtiles), BENCH_OUT (default /tmp/bench-voxel),
# BENCH_ARGS (extra options for both methods, e.g. "--r-rel 0.016"; default: the paper's r),
# BENCH_TIMEOUT (seconds per run, default 600: a run that takes longer shows "timeout"),
# BENCH_RESOLUTIONS (default "128 512"), BENCH_THREADS (default 1).
# Seconds are the engines' own "total" (reading the mesh and writing files excluded).
set -u -o pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${BENCH_OUT:-/tmp/bench-voxel}"
CLI="${MICROTILES_CLI:-$ROOT/build/microtiles}"
if [[ ! -x "$CLI" ]]; then
    (cd "$ROOT" && cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >&2 &&
     cmake --build build -j2 --target microtiles_cli >&2) || { echo "bench: build failed" >&2; exit 2; }
fi
TIMEOUT="${BENCH_TIMEOUT:-600}"
read -r -a RES <<< "${BENCH_RESOLUTIONS:-128 512}"
read -r -a EXTRA <<< "${BENCH_ARGS:-}"
THREADS="${BENCH_THREADS:-1}"
if [[ $# -gt 0 ]]; then SCENES=("$@"); else SCENES=(box_2x3x5 seven_boxes l_prism wedge keep tower castle); fi
mkdir -p "$OUT" || exit 2

# run NAME ARGS...: prints the engine's total seconds, "timeout" or "fail(rc)".
run() {
    local name="$1"; shift
    timeout "$TIMEOUT" "$CLI" "$@" --json --threads "$THREADS" "${EXTRA[@]}" \
        >"$OUT/$name.stdout" 2>"$OUT/$name.stderr" </dev/null
    local rc=$?
    if [[ $rc -eq 124 ]]; then echo "timeout"; return; fi
    if [[ $rc -ne 0 ]]; then echo "fail($rc)"; return; fi
    python3 -c 'import json,sys; print("%.3f" % json.load(open(sys.argv[1]))["seconds"]["total"])' "$OUT/$name.stdout"
}

header="scene exact_s"
for n in "${RES[@]}"; do header+=" voxel${n}_s ratio${n}"; done
LINES=("$header")
for scene in "${SCENES[@]}"; do
    if [[ -f "$scene" ]]; then path="$scene"; name="$(basename "${scene%.*}")"; else name="$scene"; path="$ROOT/data/$scene.off"; fi
    echo "bench: $name exact" >&2
    ex="$(run "$name.exact" decompose "$path" -o "$OUT/$name.exact")"
    line="$name $ex"
    for n in "${RES[@]}"; do
        echo "bench: $name voxel $n" >&2
        vx="$(run "$name.voxel$n" voxel "$path" --resolution "$n" -o "$OUT/$name.voxel$n")"
        ratio="-"
        if [[ "$ex" =~ ^[0-9.]+$ && "$vx" =~ ^[0-9.]+$ ]]; then
            ratio="$(python3 -c "import sys; e,v=float(sys.argv[1]),float(sys.argv[2]); print('%.2f' % (v/e) if e > 0 else '-')" "$ex" "$vx")"
        fi
        line+=" $vx $ratio"
    done
    LINES+=("$line")
done
printf '%s\n' "${LINES[@]}" | column -t
