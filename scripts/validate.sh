#!/usr/bin/env bash
# The main job: run the default validation cases (reusing finished runs unless --force) and
# regenerate reports/out/index.html from their JSON/CSV outputs.
#   scripts/validate.sh [--force]
#   BUILD=dir (default build), OUTPUTS=dir (default outputs), REPORT_OUT=dir (default reports/out)
# Steps: the cases with both solvers (fem when this build has deal.II), `sphfem compare` on each,
# the convergence studies, then reports/make_report.py. Every run made here gets a
# <run>/<solver>/provenance.json with the source commit, for the report.
set -euo pipefail
cd "$(dirname "$0")/.."
FORCE=0
[ "${1:-}" = "--force" ] && FORCE=1
BUILD=${BUILD:-build}
BIN=$BUILD/bin/sphfem
OUT=${OUTPUTS:-outputs}
REPORT_OUT=${REPORT_OUT:-reports/out}
mkdir -p "$OUT"
[ -x "$BIN" ] || { echo "validate: $BIN not found (build first: make build)" >&2; exit 1; }

COMMIT=$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)
if [ -n "$(git status --porcelain --untracked-files=no 2>/dev/null)" ]; then COMMIT="$COMMIT+dirty"; fi

# stamp DIR SOLVER: provenance of a run made by this script (kept when the run is reused).
stamp() {
  [ -d "$1/$2" ] || return 0
  printf '{"commit": "%s", "made_by": "scripts/validate.sh", "date": "%s"}\n' "$COMMIT" "$(date -Iseconds)" \
    > "$1/$2/provenance.json"
}

# Does this sphfem have the deal.II FE solver? (A build without it answers --solver fem with
# "built without deal.II".)
FEM=""
fem_available() {
  if [ -z "$FEM" ]; then
    local probe
    probe=$(mktemp -d)
    if "$BIN" run cases/oscillating_cylinder/case.toml --solver fem --max-steps 0 --quiet --out "$probe" \
         --set discretisation.spacing=0.32 >"$probe/log" 2>&1; then
      FEM=yes
    else
      FEM=no
      grep -q "without deal.II" "$probe/log" || { echo "validate: fem probe failed:" >&2; cat "$probe/log" >&2; }
    fi
    rm -rf "$probe"
  fi
  [ "$FEM" = yes ]
}

run_case() {  # run_case NAME SOLVER [--set ...]
  local name=$1 solver=$2; shift 2
  local dir="$OUT/$name"
  if [ "$solver" = fem ] && ! fem_available; then
    echo "validate: $name (fem) not run: this sphfem was built without deal.II"
    return
  fi
  if [ "$FORCE" = 0 ] && [ -f "$dir/summary.json" ] && grep -q "\"$solver\"" "$dir/summary.json"; then
    echo "validate: $name ($solver) already done, reusing $dir"
    return
  fi
  "$BIN" run "cases/$name/case.toml" --solver "$solver" --out "$dir" "$@"
  stamp "$dir" "$solver"
}

compare_case() {  # compare_case NAME: SPH against FE (or SPH alone when FE is missing) -> metrics.json
  local dir="$OUT/$1"
  [ -d "$dir/sph" ] || { echo "validate: $1 has no SPH output, compare skipped"; return; }
  "$BIN" compare "$dir"
}

converge_case() {  # converge_case NAME LEVELS COARSEST_SPACING [--set ...]: sphfem converge, both solvers
  local name=$1 levels=$2 h0=$3; shift 3
  local dir="$OUT/convergence/$name" solver=sph
  if fem_available; then solver=both; fi
  local force=()
  [ "$FORCE" = 1 ] && force=(--force)
  "$BIN" converge "cases/$name/case.toml" --levels "$levels" --solver "$solver" --out "$dir" \
    --set "discretisation.spacing=$h0" "$@" "${force[@]}"
  for level in "$dir"/level_*; do
    for s in sph fem; do
      [ -f "$level/$s/provenance.json" ] || stamp "$level" "$s"
    done
  done
}

run_case oscillating_cylinder sph
run_case taylor_bar sph
# The FE reference exists only in builds that found deal.II.
run_case taylor_bar fem
run_case oscillating_cylinder fem
# Fluids (issue 6): the 2-D dam break against Martin & Moyce and the 3-D dam break past a cylinder
# at its default resolution (a few minutes on 2 cores; figures from reports/fluids.py).
if grep -q '^SPHFEM_WITH_FLUIDS:BOOL=ON' "$BUILD/CMakeCache.txt" 2>/dev/null; then
  run_case dam_break_2d sph
  run_case dam_break_cylinder sph
  # The analytic checks of the fluid report section (under a minute together on 1 core).
  run_case hydrostatic_column sph
  run_case poiseuille sph
  run_case taylor_green sph
else
  echo "validate: fluid cases not run: this build has SPHFEM_WITH_FLUIDS=OFF"
fi
compare_case oscillating_cylinder
compare_case taylor_bar
# Convergence: h = 0.16, 0.08, 0.04 m (357, 2394, 17138 nodes) over the whole 1.5 s (centreline
# times 0.5, 1.0, 1.5 s); errors against the finest FE run, observed orders, Richardson values, run
# time per level (about 4 CPU-minutes in all, most of it the finest FE level).
converge_case oscillating_cylinder 3 0.16
# Taylor bar: R/2.5 and R/5 (1066, 6292 nodes; about 2 CPU-minutes), errors against the R/5 FE run,
# for the run-time-against-error plot. The three-level study with R/10 (about 50 CPU-minutes) is
# the heavy test tests/heavy/test_taylor_convergence.cpp.
converge_case taylor_bar 2 0.00128

# Time to solution (issue 13 item 4): the two studies above, reused (the defaults of
# `sphfem bench --time-to-solution` are these studies), as wall time, steps, step range and headline
# errors of each run -> $OUT/bench/time_to_solution.json, the report's time-to-solution fronts.
"$BIN" bench --time-to-solution --studies "$OUT/convergence" --out "$OUT/bench" $([ "$FORCE" = 1 ] && echo --force) \
  || echo "validate: sphfem bench --time-to-solution failed (see above)"

# Stability stress tests (issue 7): Courant limits, long run, tension, jitter, hourglass (reused unless --force).
BUILD=$BUILD bash scripts/stability.sh $([ "$FORCE" = 1 ] && echo --force) || echo "validate: stability studies failed (see above)"

# Run time and memory of the three solvers at two sizes, 1 and 2 threads (issue 7; about a minute;
# reused unless --force): the report's performance figure.
if [ "$FORCE" = 1 ] || [ ! -f "$OUT/bench/bench.json" ]; then
  "$BIN" bench --out "$OUT/bench" || echo "validate: sphfem bench failed (see above)"
fi

PY=$(grep -E '^SPHFEM_PYTHON:FILEPATH=' "$BUILD/CMakeCache.txt" | cut -d= -f2 || true)
if [ -z "$PY" ]; then
  echo "validate: no python3 with matplotlib and numpy (apt-get install python3-matplotlib python3-numpy)" >&2
  exit 1
fi
# Manufactured solutions (issue 12): TL-SPH space studies (box with the prescribed layer, layer 2h,
# a free face with the exact traction, the cylinder node set; 4 spacings each) and the temporal study
# -> $OUT/mms/sph_mms.json (about 10 CPU-minutes; finished levels reused unless --force).
"$PY" scripts/mms_study.py --bin "$BIN" --out "$OUT/mms" $([ "$FORCE" = 1 ] && echo --force) \
  || echo "validate: MMS study failed (see above)"
# The FE reference's MMS studies (box, free top, cylinder, full integration, J2 elastic branch, time;
# about 15 CPU-minutes) -> $OUT/mms/fem_mms.json, reused unless --force (tests/heavy/fem_mms_convergence_test.cpp).
if [ -x "$BUILD/bin/heavy_tests" ] && { [ "$FORCE" = 1 ] || [ ! -f "$OUT/mms/fem_mms.json" ]; }; then
  MMS_OUT=$(mkdir -p "$OUT/mms" && cd "$OUT/mms" && pwd)
  (cd "$BUILD/tests" && SPHFEM_MMS_OUT="$MMS_OUT" OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} \
     ../bin/heavy_tests --gtest_filter='FemMmsConvergence.*') || echo "validate: FE MMS study failed (see above)"
fi
"$PY" reports/make_report.py --outputs "$OUT" --out "$REPORT_OUT"
