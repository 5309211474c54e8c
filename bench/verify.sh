#!/usr/bin/env bash
# Benchmark of `microtiles verify` (src/analysis/verify.cpp): decompose the larger bundled scenes in the four
# conventions, verify each decomposition, and print one table row per (scene, convention).
#
#   bench/verify.sh                      # keep tower courthouse castle_wing spaceship sculptures castle
#   bench/verify.sh keep tower           # scene names from data/ ...
#   bench/verify.sh path/to/mesh.off     # ... or paths to mesh files
#
# Per scene and convention (flags: none, --oriented, --reflections, --oriented --reflections):
#   microtiles decompose SCENE FLAGS -o $BENCH_OUT/NAME-CONV $BENCH_ARGS
#   microtiles verify SCENE $BENCH_OUT/NAME-CONV --samples $VERIFY_SAMPLES --json
# The table shows the verify time (the decompose time beside it), the discrete samples (the ones
# that exercise P_T, completeness and classes), how many were not decidable, and pass / FAIL
# (verify exit 1) / exit N (anything else). The script exits 1 if any row is not "pass".
#
# Environment:
#   MICROTILES_CLI  the CLI (default: build-verify/microtiles, else build/microtiles; built if missing)
#   BENCH_OUT       output root (default: /tmp/bench-verify); each run's stdout/stderr are kept there
#   BENCH_ARGS      extra options for decompose (e.g. "--r 1/4")
#   VERIFY_SAMPLES  samples per verify (default 1000)
#   VERIFY_ARGS     extra options for verify (e.g. "--seed 7" or "--cross-check")
#   BENCH_TIMEOUT   per-command time limit in seconds (default: none; needs coreutils timeout)
set -u -o pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${BENCH_OUT:-/tmp/bench-verify}"
SAMPLES="${VERIFY_SAMPLES:-1000}"
DEFAULT_SCENES=(keep tower courthouse castle_wing spaceship sculptures castle)
CONVENTIONS=("" "--oriented" "--reflections" "--oriented --reflections")

if [[ -n "${MICROTILES_CLI:-}" ]]; then
    CLI="$MICROTILES_CLI"
elif [[ -x "$ROOT/build-verify/microtiles" ]]; then
    CLI="$ROOT/build-verify/microtiles"
else
    CLI="$ROOT/build/microtiles"
    if [[ ! -x "$CLI" ]]; then
        echo "bench: $CLI missing, building it" >&2
        (cd "$ROOT" &&
         cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >&2 &&
         cmake --build build -j2 --target microtiles_cli >&2) ||
            { echo "bench: build failed" >&2; exit 2; }
    fi
fi
if [[ ! -x "$CLI" ]] && ! command -v "$CLI" >/dev/null 2>&1; then
    echo "bench: CLI '$CLI' not found or not executable" >&2
    exit 2
fi

if [[ $# -gt 0 ]]; then SCENES=("$@"); else SCENES=("${DEFAULT_SCENES[@]}"); fi
read -r -a DEC_EXTRA <<< "${BENCH_ARGS:-}"
read -r -a VER_EXTRA <<< "${VERIFY_ARGS:-}"
TIMEOUT=()
if [[ -n "${BENCH_TIMEOUT:-}" ]]; then TIMEOUT=(timeout "$BENCH_TIMEOUT"); fi

now() { date +%s.%N; }
mkdir -p "$OUT" || exit 2
ROWS=()  # per row: name convention decompose-rc decompose-seconds verify-rc verify-seconds json-file
for scene in "${SCENES[@]}"; do
    if [[ -f "$scene" ]]; then
        path="$scene"
        name="$(basename "$scene")"; name="${name%.*}"
    else
        name="$scene"
        path="$ROOT/data/$scene.off"
    fi
    for conv in "${CONVENTIONS[@]}"; do
        read -r -a FLAGS <<< "$conv"
        tag="$(echo "${conv:-default}" | tr -d '-' | tr ' ' '+')"
        dir="$OUT/$name-$tag"
        echo "bench: $name $tag" >&2
        if [[ ! -f "$path" ]]; then
            ROWS+=("$name" "$tag" "missing" 0 "-" 0 /dev/null)
            continue
        fi
        t0=$(now)
        "${TIMEOUT[@]}" "$CLI" decompose "$path" "${FLAGS[@]}" -o "$dir" "${DEC_EXTRA[@]}" \
            >"$dir.decompose.stdout" 2>"$dir.decompose.stderr" </dev/null
        drc=$?
        t1=$(now)
        vrc="-"
        t2=$t1
        if [[ $drc -eq 0 ]]; then
            "${TIMEOUT[@]}" "$CLI" verify "$path" "$dir" --samples "$SAMPLES" --json "${VER_EXTRA[@]}" \
                >"$dir.verify.json" 2>"$dir.verify.stderr" </dev/null
            vrc=$?
            t2=$(now)
        fi
        ROWS+=("$name" "$tag" "$drc" "$(awk "BEGIN{print $t1 - $t0}")" "$vrc" "$(awk "BEGIN{print $t2 - $t1}")" "$dir.verify.json")
    done
done

python3 - "$SAMPLES" "${ROWS[@]}" <<'PY'
import json, sys

samples, args = sys.argv[1], sys.argv[2:]
head = ["scene", "convention", "samples", "discrete", "not decidable", "verify s", "decompose s", "result"]
rows, bad = [], False
for i in range(0, len(args), 7):
    name, tag, drc, ds, vrc, vs, out = args[i:i + 7]
    if drc != "0":
        rows.append([name, tag, samples, "-", "-", "-", "-", "decompose " + ("missing" if drc == "missing" else "exit " + drc)])
        bad = True
        continue
    try:
        with open(out, encoding="utf-8") as f:
            j = json.load(f)
    except (OSError, ValueError):
        j = None
    if vrc not in ("0", "1") or j is None:
        rows.append([name, tag, samples, "-", "-", "%.2f" % float(vs), "%.2f" % float(ds), "exit " + vrc])
        bad = True
        continue
    result = "pass" if vrc == "0" else "FAIL (" + ", ".join(
        k for k, v in j["checks"].items() if v["failed"] > 0) + ")"
    bad = bad or vrc != "0"
    rows.append([name, tag, str(j["samples"]), str(j["checks"]["soundness"]["checked"]), str(j["not_decidable"]),
                 "%.2f" % float(vs), "%.2f" % float(ds), result])
w = [max(len(r[k]) for r in [head] + rows) for k in range(len(head))]
line = lambda r: " | ".join(r[k].ljust(w[k]) if k < 2 or k == len(r) - 1 else r[k].rjust(w[k]) for k in range(len(r)))
print(line(head))
print("-+-".join("-" * x for x in w))
for r in rows:
    print(line(r))
sys.exit(1 if bad else 0)
PY
