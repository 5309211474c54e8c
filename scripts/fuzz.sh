#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/, issue 28) in build-fuzz/ with clang and
# -fsanitize=fuzzer,address,undefined, then runs each target for SECONDS (default 60):
#   scripts/fuzz.sh [SECONDS]
# Seeds: tests/fuzz/corpus/TARGET, tests/fuzz/regressions/TARGET and, for the mesh readers,
# data/ and tests/data/. The growing corpus stays in build-fuzz/corpus/TARGET; findings (crash-*,
# timeout-*, oom-*, leak-*) go to build-fuzz/findings/TARGET/: minimise one with
#   build-fuzz/fuzz_TARGET -minimize_crash=1 -runs=10000 FILE
# and keep it as tests/fuzz/regressions/TARGET/NAME (test_io replays it in every build).
# Exit status: 0 when no target found anything, 1 otherwise. Needs clang and libFuzzer
# 16 or later (Debian: apt-get install -y clang-16 libfuzzer-16-dev; MICROTILES_FUZZ_CXX picks one).
set -euo pipefail

secs=${1:-60}
root=$(cd "$(dirname "$0")/.." && pwd)
build=${MICROTILES_FUZZ_BUILD:-$root/build-fuzz}
jobs=${MICROTILES_FUZZ_JOBS:-2}
targets=(${MICROTILES_FUZZ_TARGETS:-off obj ply stl features decomposition tiles_ply rational})

# clang 16 or later: clang 14 cannot compile lambdas that capture structured bindings (src/).
cxx=${MICROTILES_FUZZ_CXX:-}
if [[ -z $cxx ]]; then
  for c in clang++-19 clang++-18 clang++-17 clang++-16 clang++; do
    if command -v "$c" >/dev/null; then cxx=$c; break; fi
  done
fi
if [[ -z $cxx ]]; then
  echo "error: clang++ not found (apt-get install -y clang-16 libfuzzer-16-dev)" >&2
  exit 2
fi
# MICROTILES_FUZZ_SKIP_BUILD=1 runs the binaries already in the build (a shared checkout whose
# sources others are editing would rebuild the library for every target).
if [[ ${MICROTILES_FUZZ_SKIP_BUILD:-0} != 1 ]]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$cxx" \
    -DMICROTILES_FUZZ=ON -DMICROTILES_TCMALLOC=OFF >/dev/null
  cmake --build "$build" -j"$jobs" --target "${targets[@]/#/fuzz_}"
fi

export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
total=0
found=0
rm -rf "$build/findings"
# CORE writes Core_Diagnostics into the working directory: keep it in the build.
mkdir -p "$build/fuzz-run"
cd "$build/fuzz-run"
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t"
  findings="$build/findings/$t"
  mkdir -p "$corpus" "$findings"
  seeds=()
  for d in "$root/tests/fuzz/corpus/$t" "$root/tests/fuzz/regressions/$t"; do
    [[ -d $d ]] && seeds+=("$d")
  done
  dict=()
  max_len=4096
  case $t in
    off | obj | ply | stl | features) seeds+=("$root/data" "$root/tests/data"); dict=(-dict="$root/tests/fuzz/mesh.dict") ;;
    tiles_ply) dict=(-dict="$root/tests/fuzz/mesh.dict"); max_len=8192 ;;
    decomposition) dict=(-dict="$root/tests/fuzz/json.dict"); max_len=32768 ;;
  esac
  log="$build/fuzz-$t.log"
  echo "== fuzz_$t: ${secs}s"
  # -rss_limit_mb 2048 (an allocation that follows a header instead of the data is a finding) and
  # -timeout 30 s: issue 28's 10 s for a small input, times the sanitizers' slowdown.
  set +e
  "$build/fuzz_$t" -max_total_time="$secs" -timeout=30 -rss_limit_mb=2048 -max_len="$max_len" \
    -print_final_stats=1 -artifact_prefix="$findings/" "${dict[@]}" "$corpus" "${seeds[@]}" >"$log" 2>&1
  status=$?
  set -e
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  runs=${runs:-0}
  total=$((total + runs))
  # slow-unit-* (over 10 s, but within the timeout) are reported, not counted as findings.
  n=$(find "$findings" -type f ! -name 'slow-unit-*' | wc -l)
  slow=$(find "$findings" -type f -name 'slow-unit-*' | wc -l)
  echo "   executions: $runs, exit status: $status, findings: $n, slow units (> 10 s): $slow (log: $log)"
  if [[ $status -ne 0 || $n -gt 0 ]]; then
    found=1
    grep -m3 -E 'ERROR|SUMMARY|internal error|invariant|runtime error' "$log" || true
  fi
done
echo "total executions: $total"
if [[ $found -ne 0 ]]; then
  echo "findings in $build/findings/" >&2
  exit 1
fi
echo "no findings"
