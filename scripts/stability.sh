#!/usr/bin/env bash
# Stability studies of issue 7 item 4, for the report: runs the Stability* tests of the
# verification suite (seconds each: Courant sweeps, jitter, tension, hourglass) and of the heavy
# suite (minutes: 100-period drift, finer Courant sweeps, Taylor bar, resolution studies) with
# SPHFEM_STABILITY_OUT=${OUTPUTS:-outputs}/stability, where they write courant_sweep.json, long_run.json,
# tension.json, jitter.json and hourglass.json, then scripts/state_courant_sweep.py (the solvers' stable
# step from the current state at several safety factors on shipped cases: state_courant_sweep.json);
# reports/stability.py draws them.
#   scripts/stability.sh [--force] [--quick]      BUILD=dir selects the build (default build/)
#   --quick   the verification tests only;  --force   rerun even when results exist
# Needs the verification_tests and heavy_tests executables (make build). Results of a failing test
# are still written; the exit status is the tests' (non-zero when any failed).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
OUT=$(mkdir -p "${OUTPUTS:-outputs}" && cd "${OUTPUTS:-outputs}" && pwd)/stability  # OUTPUTS as in validate.sh
FORCE=0 QUICK=0
for a in "$@"; do
  case $a in
    --force) FORCE=1 ;;
    --quick) QUICK=1 ;;
    *) echo "stability: unknown option $a (expected --force, --quick)" >&2; exit 2 ;;
  esac
done
mkdir -p "$OUT"
status=0
run_suite() {  # run_suite LABEL
  local exe=$BUILD/bin/$1_tests marker=$OUT/.done_$1
  if [ "$FORCE" = 0 ] && [ -f "$marker" ]; then
    echo "stability: $1 studies already done, reusing $OUT (--force reruns)"
    return
  fi
  if [ ! -x "$exe" ]; then
    echo "stability: $exe not found (cmake --build $BUILD --target $1_tests)" >&2
    status=1
    return
  fi
  local abs
  abs=$(cd "$(dirname "$exe")" && pwd)/$(basename "$exe")
  echo "stability: running the $1 Stability* tests (results in $OUT)"
  # In the suite's ctest working directory, so the runs' scratch output lands where ctest puts it.
  if (cd "$BUILD/tests" && SPHFEM_STABILITY_OUT="$OUT" OMP_NUM_THREADS=${OMP_NUM_THREADS:-1} \
        "$abs" --gtest_filter='Stability*'); then
    date -Iseconds > "$marker"
  else
    echo "stability: some $1 stability tests failed (results kept)" >&2
    status=1
  fi
}
run_suite verification
[ "$QUICK" = 1 ] || run_suite heavy
# Courant sweeps of the state-based stable step on shipped cases (issue 13): state_courant_sweep.json.
sweep=(python3 scripts/state_courant_sweep.py --binary "$BUILD/bin/sphfem" --out "$(dirname "$OUT")")
[ "$QUICK" = 1 ] && sweep+=(--quick)
[ "$FORCE" = 1 ] && sweep+=(--force)
echo "stability: Courant sweeps of the state-based stable step (${sweep[*]})"
"${sweep[@]}" || status=1
exit $status
