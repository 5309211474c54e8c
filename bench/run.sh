#!/usr/bin/env bash
# Benchmark runner: decompose the bundled scenes and print one table row per scene.
#
#   bench/run.sh                     # box_2x3x5 seven_boxes l_prism wedge keep castle
#   bench/run.sh castle tower        # scene names from data/ ...
#   bench/run.sh path/to/mesh.off    # ... or paths to mesh files
#
# For each scene it runs
#   build/microtiles decompose SCENE -o $BENCH_OUT/NAME --json $BENCH_ARGS
# and reads the JSON summary printed on stdout. A scene that fails shows its exit code in the
# table; the script carries on and exits 1 at the end if any scene failed.
#
# Environment:
#   MICROTILES_CLI  the CLI to run (default: build/microtiles, built if missing)
#   BENCH_OUT       output root (default: /tmp/bench-out); stdout/stderr of each run are kept
#                   there as NAME.stdout / NAME.stderr
#   BENCH_ARGS      extra options passed to every run (e.g. "--r-rel 0.016")
#   BENCH_TIMEOUT   per-scene time limit in seconds (default: none; needs coreutils timeout)
set -u -o pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${BENCH_OUT:-/tmp/bench-out}"
DEFAULT_SCENES=(box_2x3x5 seven_boxes l_prism wedge keep castle)

if [[ -n "${MICROTILES_CLI:-}" ]]; then
    CLI="$MICROTILES_CLI"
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

read -r -a EXTRA <<< "${BENCH_ARGS:-}"
TIMEOUT=()
if [[ -n "${BENCH_TIMEOUT:-}" ]]; then TIMEOUT=(timeout "$BENCH_TIMEOUT"); fi

mkdir -p "$OUT" || exit 2
ROWS=()      # triples: name rc stdout-file
failed=0
for scene in "${SCENES[@]}"; do
    if [[ -f "$scene" ]]; then
        path="$scene"
        name="$(basename "$scene")"; name="${name%.*}"
    else
        name="$scene"
        path="$ROOT/data/$scene.off"
    fi
    echo "bench: $name" >&2
    if [[ ! -f "$path" ]]; then
        echo "bench: $path: no such scene" >&2
        ROWS+=("$name" "missing" "/dev/null")
        failed=1
        continue
    fi
    mkdir -p "$OUT/$name"
    "${TIMEOUT[@]}" "$CLI" decompose "$path" -o "$OUT/$name" --json "${EXTRA[@]}" \
        >"$OUT/$name.stdout" 2>"$OUT/$name.stderr" </dev/null
    rc=$?
    if [[ $rc -ne 0 ]]; then
        failed=1
        echo "bench: $name failed with exit code $rc (see $OUT/$name.stderr)" >&2
    fi
    ROWS+=("$name" "$rc" "$OUT/$name.stdout")
done

python3 - "${ROWS[@]}" <<'PY' || failed=1
import json, sys

COLS = [("scene", None), ("triangles", "triangles"), ("feature edges", "feature_edges"),
        ("candidates", "candidates"), ("motions", "motions"), ("tiles", "tiles"),
        ("classes", "classes"), ("s candidates", ("seconds", "candidates")),
        ("s regions", ("seconds", "regions")), ("s overlay", ("seconds", "overlay")),
        ("s total", ("seconds", "total"))]


def parse(text):
    """The summary JSON: the whole stdout, else the last line / outermost braces that parse."""
    text = text.strip()
    try:
        return json.loads(text)
    except ValueError:
        pass
    for line in reversed(text.splitlines()):
        line = line.strip()
        if line.startswith("{"):
            try:
                return json.loads(line)
            except ValueError:
                pass
    a, b = text.find("{"), text.rfind("}")
    if 0 <= a < b:
        try:
            return json.loads(text[a:b + 1])
        except ValueError:
            pass
    return None


MISSING = object()


def lookup(d, key):
    """key at top level, else under "stats" (the decomposition.json layout)."""
    path = key if isinstance(key, tuple) else (key,)
    for root in (d, d.get("stats") if isinstance(d, dict) else None):
        cur = root
        for k in path:
            if isinstance(cur, dict) and k in cur:
                cur = cur[k]
            else:
                cur = MISSING
                break
        if cur is not MISSING:
            return cur
    return MISSING


def cell(v, seconds):
    if v is MISSING or v is None:
        return "-"
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, list):          # e.g. a list of classes
        v = len(v)
    if isinstance(v, dict):          # e.g. counts by kind
        if isinstance(v.get("total"), (int, float)):
            v = v["total"]
        else:
            nums = [x for x in v.values() if isinstance(x, (int, float))]
            if not nums:
                return "-"
            v = sum(nums)
    if isinstance(v, float) and (seconds or not v.is_integer()):
        return "%.3f" % v
    if isinstance(v, (int, float)):
        return str(int(v)) if not seconds else "%.3f" % v
    return str(v)


args = sys.argv[1:]
rows = []
bad = False
for i in range(0, len(args), 3):
    name, rc, out = args[i:i + 3]
    if rc != "0":
        status = "missing" if rc == "missing" else "exit %s" % rc
        rows.append([name, status] + ["-"] * (len(COLS) - 2))
        bad = True
        continue
    try:
        with open(out, encoding="utf-8", errors="replace") as f:
            text = f.read()
    except OSError:
        text = ""
    d = parse(text)
    if not isinstance(d, dict):
        status = "no output" if not text.strip() else "bad json"
        rows.append([name, status] + ["-"] * (len(COLS) - 2))
        bad = True
        continue
    rows.append([name] + [cell(lookup(d, key), isinstance(key, tuple)) for _, key in COLS[1:]])

head = [c for c, _ in COLS]
w = [max(len(r[j]) for r in [head] + rows) for j in range(len(COLS))]


def line(r):
    return " | ".join(r[j].ljust(w[j]) if j == 0 else r[j].rjust(w[j]) for j in range(len(r)))


print(line(head))
print("-+-".join("-" * x for x in w))
for r in rows:
    print(line(r))
sys.exit(1 if bad else 0)
PY

exit $failed
