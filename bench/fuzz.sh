#!/usr/bin/env bash
# Builds the readers' libFuzzer targets (clang, ASan + UBSan) in build-fuzz/ and runs each for
# SECONDS on a seed corpus of files our writers produce plus samples/ heads.
#   bench/fuzz.sh [SECONDS=60] [READER...]     readers: stl msh vtu vtk inp medit
# Exit 1 on the first crash/leak/timeout; the reproducer is left in build-fuzz/findings/.
# libFuzzer's per-input timeout is wall-clock time: HC_FUZZ_TIMEOUT (default 60 s) is generous
# so that a niced run on a busy machine reports hangs, not waits for the CPU (rerun a timeout's
# reproducer alone, build-fuzz/fuzz_READER FILE, to tell the two apart).
# Corpora grow in build-fuzz/corpus/<reader>/ and are reused by the next run.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-60}
shift || true
readers=("$@")
[ ${#readers[@]} -eq 0 ] && readers=(stl msh vtu vtk inp medit)
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not found (apt-get install clang libclang-rt-14-dev)" >&2; exit 2; }
B=build-fuzz
if [ ! -f $B/build.ninja ]; then
  CC=clang CXX=clang++ cmake -S . -B $B -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHEXCONFORM_FUZZ=ON \
    -DHEXCONFORM_TESTS=OFF -DHEXCONFORM_BENCH=OFF -DHEXCONFORM_VIEWER=OFF >/dev/null
fi
cmake --build $B -j 2 --target fuzzers >/dev/null
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
seeds=$B/seeds
if [ ! -d $seeds ]; then
  $B/fuzz_seeds $seeds
  # Real surfaces, cut to a few KB so the fuzzer stays fast (a truncated binary STL is a case too).
  for f in samples/*.stl; do head -c 4096 "$f" > "$seeds/stl/$(basename "$f")"; done
fi
# Binary and zlib-compressed .vtu (our writer writes ASCII only): meshio, when installed.
if [ ! -f $seeds/vtu/zlib.vtu ] && python3 -c "import meshio" 2>/dev/null; then
  python3 - "$seeds/vtu" <<'PY' || true
import sys, meshio
m = meshio.read(sys.argv[1] + "/plain.vtu")
meshio.write(sys.argv[1] + "/zlib.vtu", m, binary=True, compression="zlib")
meshio.write(sys.argv[1] + "/base64.vtu", m, binary=True, compression=None)
PY
fi
mkdir -p $B/findings
status=0
for r in "${readers[@]}"; do
  mkdir -p $B/corpus/$r
  log=$B/fuzz_$r.log
  t0=$(date +%s)
  if $B/fuzz_$r -max_total_time="$secs" -max_len=65536 -timeout="${HC_FUZZ_TIMEOUT:-60}" -rss_limit_mb=2048 \
       -artifact_prefix=$B/findings/$r- -print_final_stats=1 $B/corpus/$r $seeds/$r >"$log" 2>&1; then
    echo "fuzz_$r: $(( $(date +%s) - t0 )) s, $(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$') runs, no finding"
  else
    echo "fuzz_$r: FINDING after $(( $(date +%s) - t0 )) s; see $log and $B/findings/" >&2
    grep -m3 -E 'ERROR|runtime error|SUMMARY' "$log" >&2 || true
    status=1
  fi
done
exit $status
