#!/usr/bin/env bash
# Runs libFuzzer harnesses of tests/fuzz one after the other (make fuzz; docs/DEVELOPING.md).
#   scripts/fuzz.sh --build build-fuzz --seconds 60 fuzz_case_reader fuzz_tolerances ...
# Each starts from its committed seeds, tests/fuzz/corpus/<harness>/ (read only), and grows a working
# corpus in BUILD/fuzz/corpus/<harness>/ (kept between runs). A crash leaves its input in
# BUILD/fuzz/crashes/ and fails the script: fix the code, then add the input to the committed corpus
# and to a unit test (tests/unit/test_readers_fuzzed.cpp). Runs under nice -n 10.
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-fuzz
seconds=60
harnesses=()
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) harnesses+=("$1"); shift ;;
  esac
done
[ ${#harnesses[@]} -gt 0 ] || { echo "fuzz.sh: name at least one harness" >&2; exit 2; }
mkdir -p "$build/fuzz/crashes"
# The harnesses write each input to a scratch file in TMPDIR (fuzz_common.h): in memory, libFuzzer
# runs ~20x more inputs per second than on this disk.
if [ -z "${TMPDIR:-}" ] && [ -d /dev/shm ] && [ -w /dev/shm ]; then export TMPDIR=/dev/shm; fi
status=0
for h in "${harnesses[@]}"; do
  bin="$build/bin/$h"
  [ -x "$bin" ] || { echo "fuzz.sh: no $bin (make fuzz builds it)" >&2; exit 2; }
  work="$build/fuzz/corpus/$h"
  mkdir -p "$work"
  log="$build/fuzz/$h.log"
  echo "fuzz.sh: $h for ${seconds} s (log $log)"
  # -timeout: an input that takes 10 s is a finding (a reader must not hang); -rss_limit_mb: as one.
  # LeakSanitizer on: libFuzzer then reports an input that leaks as a crash.
  start=$(date +%s)
  if ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
     nice -n 10 "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
       -artifact_prefix="$build/fuzz/crashes/$h-" "$work" "tests/fuzz/corpus/$h" > "$log" 2>&1; then
    echo "fuzz.sh: $h: no crash in $(( $(date +%s) - start )) s, $(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$') inputs, corpus $(ls "$work" | wc -l) files"
  else
    echo "fuzz.sh: $h FAILED (crash input in $build/fuzz/crashes/):"
    grep -E "ERROR|SUMMARY|threw|abort|Test unit written" "$log" | head -20 || true
    status=1
  fi
done
exit $status
