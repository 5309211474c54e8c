#!/usr/bin/env bash
# Growth with repetition (issue 25): grids of translated copies of data/keep.off (1, 2, 4, ... 64)
# and 1 and 4 copies of data/castle.off, each decomposed once; one table row per scene.
#
#   bench/scaling.sh                 # keeps 1..64, castles 1 and 4
#   SCALING_KEEPS="1 2 4" SCALING_CASTLES="" bench/scaling.sh
#
# Columns: copies, triangles, engine seconds per stage (from the --json summary), wall seconds,
# peak RSS (GNU time), bytes of decomposition.json and of tiles.ply, and the growth factor of
# seconds and of JSON bytes against the row with half the copies.
#
# Environment:
#   MICROTILES_CLI    the CLI (default build/microtiles)
#   SCALING_OUT       where the scenes and outputs go (default build/scaling)
#   SCALING_TIMEOUT   per-scene limit in seconds (default 900)
#   SCALING_ARGS      decompose options for the keeps (default "--r 1/4 --threads 2"); the castles
#                     use one r for every copy count (the single castle's default, 4 digits)
set -u -o pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CLI="${MICROTILES_CLI:-$ROOT/build/microtiles}"
OUT="${SCALING_OUT:-$ROOT/build/scaling}"
TIMEOUT="${SCALING_TIMEOUT:-900}"
KEEPS="${SCALING_KEEPS:-1 2 4 8 16 32 64}"
CASTLES="${SCALING_CASTLES-1 4}"
ARGS="${SCALING_ARGS:---r 1/4 --threads 2}"
[[ -x "$CLI" ]] || { echo "scaling: CLI '$CLI' not found (build it: cmake --build build --target microtiles_cli)" >&2; exit 2; }
[[ -x /usr/bin/time ]] || { echo "scaling: needs GNU time (/usr/bin/time, Debian package 'time')" >&2; exit 2; }
mkdir -p "$OUT"

# K x L copies of MESH on an integer grid, spaced by the bounding box plus 3 (exact: integer
# translations of the file's own decimal coordinates are written as exact sums by Python's Fraction).
grid() {  # grid MESH COPIES OUTFILE
    /usr/bin/python3 - "$1" "$2" "$3" <<'PY'
import sys
from fractions import Fraction
mesh, copies, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
tok = open(mesh).read().split()
assert tok[0] == 'OFF'
nv, nf = int(tok[1]), int(tok[2])
vals = tok[4:4 + 3 * nv]
V = [tuple(Fraction(v) for v in vals[3 * i:3 * i + 3]) for i in range(nv)]
rest = tok[4 + 3 * nv:]
F, k = [], 0
for _ in range(nf):
    n = int(rest[k]); F.append([int(x) for x in rest[k + 1:k + 1 + n]]); k += 1 + n
lo = [min(v[c] for v in V) for c in range(3)]
hi = [max(v[c] for v in V) for c in range(3)]
step = [int(hi[c] - lo[c]) + 4 for c in range(2)]  # an integer >= width + 3
K = 1
while K * K < copies: K += 1
cells = [(i, j) for j in range(K) for i in range(K)][:copies]
def text(q): return str(q.numerator) if q.denominator == 1 else f"{q.numerator}/{q.denominator}"
with open(out, 'w') as f:
    f.write(f"OFF\n{nv * copies} {nf * copies} 0\n")
    for (i, j) in cells:
        for v in V:
            f.write(f"{text(v[0] + i * step[0])} {text(v[1] + j * step[1])} {text(v[2])}\n")
    for c in range(copies):
        for face in F:
            f.write(f"{len(face)} " + " ".join(str(x + c * nv) for x in face) + "\n")
PY
}

printf '%-8s %6s %7s | %6s %6s %6s %6s %6s %6s | %7s %8s %9s %9s | %5s %5s\n' \
  scene copies tris cand slip region overl class total wall rss_MB json_MB ply_MB t_x json_x
declare -A prev_t prev_j
run_one() {  # run_one FAMILY COPIES MESH [options...]
    local fam=$1 n=$2 mesh=$3; shift 3
    local dir="$OUT/${fam}_$n"
    rm -rf "$dir"
    local start end
    start=$(date +%s.%N)
    /usr/bin/time -f '%M' -o "$dir.rss" timeout "$TIMEOUT" "$CLI" decompose "$mesh" "$@" -o "$dir" --json \
        > "$dir.json" 2> "$dir.stderr"
    local rc=$?
    end=$(date +%s.%N)
    if [[ $rc -ne 0 ]]; then
        printf '%-8s %6s %7s | failed with exit code %s (timeout %s s; see %s.stderr)\n' "$fam" "$n" - "$rc" "$TIMEOUT" "$dir"
        return
    fi
    local row
    row=$(/usr/bin/python3 - "$dir" "$start" "$end" "${prev_t[$fam]:-}" "${prev_j[$fam]:-}" <<'PY'
import json, os, sys
d, start, end, pt, pj = sys.argv[1:6]
s = json.load(open(d + '.json'))
sec = s['seconds']
rss = int(open(d + '.rss').read().split()[-1]) / 1024
jb = os.path.getsize(d + '/decomposition.json') / 1e6
pb = os.path.getsize(d + '/tiles.ply') / 1e6
wall = float(end) - float(start)
tx = f"{sec['total'] / float(pt):5.2f}" if pt else "    -"
jx = f"{jb / float(pj):5.2f}" if pj else "    -"
print(f"{s['triangles']:7d} | {sec['candidates']:6.2f} {sec['slippage']:6.2f} {sec['regions']:6.2f} "
      f"{sec['overlay']:6.2f} {sec['classes']:6.2f} {sec['total']:6.2f} | {wall:7.2f} {rss:8.0f} {jb:9.2f} {pb:9.2f} | {tx} {jx}")
print(sec['total'], jb)
PY
)
    local last=($(echo "$row" | tail -n 1))
    prev_t[$fam]=${last[0]}
    prev_j[$fam]=${last[1]}
    printf '%-8s %6s %s\n' "$fam" "$n" "$(echo "$row" | head -n 1)"
}

for n in $KEEPS; do
    grid "$ROOT/data/keep.off" "$n" "$OUT/keep_$n.off"
    # shellcheck disable=SC2086
    run_one keep "$n" "$OUT/keep_$n.off" $ARGS
done
# The castles at one r for every copy count: --r-rel would follow the grid's diagonal. r is the
# single castle's default (0.016 of its diagonal) to four digits.
if [[ -n "$CASTLES" ]]; then
    CASTLE_R=$("$CLI" info "$ROOT/data/castle.off" | /usr/bin/python3 -c '
import sys, math
from fractions import Fraction
d2 = next(Fraction(l.split(":")[1].strip()) for l in sys.stdin if l.startswith("diag^2"))
print(f"{0.016 * math.sqrt(d2):.4g}")')
fi
for n in $CASTLES; do
    grid "$ROOT/data/castle.off" "$n" "$OUT/castle_$n.off"
    run_one castle "$n" "$OUT/castle_$n.off" --r "$CASTLE_R" --threads 2
done
