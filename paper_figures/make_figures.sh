#!/usr/bin/env bash
# Regenerates the analogues of the paper's figures (Fig. 1, 2, 6, 7, 8) from the scenes in data/
# and writes paper_figures/README.md (figures + a table read from each decomposition.json).
#
#   paper_figures/make_figures.sh [--small] [--out DIR] [--readme FILE] [BUILD_BIN]
#
#   --small       only the smallest scenes (Fig. 1 exemplar, box, L prism): the CI test
#   --out DIR     decompositions and PNGs (default paper_figures/out)
#   --readme FILE the generated markdown (default paper_figures/README.md)
#   BUILD_BIN     the microtiles CLI (default build/microtiles, then `microtiles` on PATH)
#
# Every scene is decomposed with an explicit --r (stated in the table). The voxel baseline panel of
# Fig. 7 is added only when the CLI has a `voxel` subcommand.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
data="$root/data"
small=0
out="$here/out"
readme=""
bin=""
while [ $# -gt 0 ]; do
  case "$1" in
    --small) small=1 ;;
    --out) out="$2"; shift ;;
    --readme) readme="$2"; shift ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    -*) echo "make_figures.sh: unknown option $1" >&2; exit 2 ;;
    *) bin="$1" ;;
  esac
  shift
done
[ -n "$readme" ] || readme="$here/README.md"
if [ -z "$bin" ]; then
  if [ -x "$root/build/microtiles" ]; then bin="$root/build/microtiles"
  else bin="$(command -v microtiles || true)"; fi
fi
if [ -z "$bin" ] || [ ! -x "$bin" ]; then
  echo "make_figures.sh: no microtiles CLI (pass BUILD_BIN)" >&2
  exit 2
fi
mkdir -p "$out"
out="$(cd "$out" && pwd)"

# A `voxel` subcommand exists iff `voxel --help` succeeds and prints the voxel subcommand's own usage
# (CLI11 answers --help of the main program, exit 0, when it does not know the subcommand).
has_voxel=0
voxel_args=()
if vh="$("$bin" voxel --help 2>&1)" && printf '%s\n' "$vh" | grep -q '^Usage: .* voxel'; then
  has_voxel=1
  # a coarser grid than the paper's diag/512 keeps tiles.ply small (tens of MB at 512) and fast
  if printf '%s\n' "$vh" | grep -q -- '--resolution'; then voxel_args=(--resolution 128); fi
fi

manifest="$out/manifest.tsv"
: > "$manifest"

# fig  scene  r  [exact|voxel [VIEWS]]: decompose, render (iso,top unless VIEWS), record one manifest line
#   manifest columns: figure, scene, r, method, decomposition dir, png, extra options
run() {
  local fig="$1" scene="$2" r="$3" method="${4:-exact}" views="${5:-iso,top}"
  local dir="$out/$scene" png="$out/$scene.png" extra=""
  if [ "$method" = voxel ]; then
    dir="$out/$scene-voxel"
    png="$out/$scene-voxel.png"
    echo "== $fig: $scene (voxel baseline, r = $r)"
    mkdir -p "$dir"
    extra="${voxel_args[*]}"
    "$bin" voxel "$data/$scene.off" --r "$r" "${voxel_args[@]}" -o "$dir" > "$dir.log" 2>&1 ||
      { cat "$dir.log" >&2; exit 1; }
  else
    echo "== $fig: $scene (r = $r)"
    mkdir -p "$dir"
    "$bin" decompose "$data/$scene.off" --r "$r" -o "$dir" > "$dir.log" 2>&1 ||
      { cat "$dir.log" >&2; exit 1; }
  fi
  "$bin" render "$dir" -o "$png" --views "$views" --size 960x480 > /dev/null
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$fig" "$scene" "$r" "$method" "$dir" "$png" "$extra" >> "$manifest"
}

if [ "$small" = 1 ]; then
  run "Fig. 1" exemplar 0.25
  run "Fig. 6" box_2x3x5 0.25
  run "Fig. 6" l_prism 0.25
else
  run "Fig. 1" exemplar 0.25
  run "Fig. 2" castle_wing 0.25
  run "Fig. 6" sculptures 0.25 exact iso    # wide, low scenes: one large iso view
  run "Fig. 6" seven_boxes 0.25 exact iso
  run "Fig. 7" castle 0.5731                 # its default r: 0.016 of its diagonal, to 4 digits
  run "Fig. 7" keep 0.25
  run "Fig. 7" staircase 0.25
  run "Fig. 7" courthouse 0.25
  if [ "$has_voxel" = 1 ]; then
    run "Fig. 7" keep 0.25 voxel
    run "Fig. 7" staircase 0.25 voxel
    run "Fig. 7" courthouse 0.25 voxel
  fi
  run "Fig. 8" spaceship 0.25
  run "Fig. 8" cascade1 0.25
  run "Fig. 8" cascade2 0.25
  run "Fig. 8" cascade3 0.25
fi

python3 "$here/figures_readme.py" "$manifest" "$readme" $([ "$has_voxel" = 1 ] || echo --no-voxel)
echo "wrote $readme"
