#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test through CTest.
#   ./test.sh             the suite (under 30 minutes on 2 cores), then 10 s of each reader's fuzzer
#   ./test.sh --full      also the long sweeps (label "full")
#   ./test.sh --sanitize  the suite built with AddressSanitizer + UBSan, in build-sanitize/
set -euo pipefail
cd "$(dirname "$0")"
mode=default
for a in "$@"; do
  case "$a" in
    --full) mode=full ;;
    --sanitize) mode=sanitize ;;
    -h|--help) sed -n 2,5p "$0"; exit 0 ;;
    *) echo "unknown option: $a" >&2; exit 2 ;;
  esac
done
if [ "$mode" = sanitize ]; then
  scripts/setup.sh build-sanitize -DHEXCONFORM_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHEXCONFORM_BENCH=OFF
  # Leaks are errors, except the known ones of the system's X11/GL stack (tests/lsan.supp).
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  export LSAN_OPTIONS="suppressions=$PWD/tests/lsan.supp:print_suppressions=0"
  exec ctest --test-dir build-sanitize --output-on-failure -j "$(nproc)" -LE full
fi
scripts/setup.sh build
if [ "$mode" = full ]; then
  exec ctest --test-dir build --output-on-failure -j "$(nproc)"
fi
# Fuzz smoke first: each reader's libFuzzer target for 10 s (longer runs: bench/fuzz.sh SECONDS),
# so that CTest's summary is the last thing printed.
if command -v clang++ >/dev/null; then
  bench/fuzz.sh "${HC_FUZZ_SECONDS:-10}"
else
  echo "test.sh: clang++ missing, fuzz smoke skipped (scripts/setup.sh installs it)"
fi
exec ctest --test-dir build --output-on-failure -j "$(nproc)" -LE full
