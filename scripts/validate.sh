#!/usr/bin/env bash
# The main job: run the default validation cases (reusing finished runs unless --force) and
# regenerate reports/out/index.html from their JSON/CSV outputs.
#   scripts/validate.sh [--force] [--cases NAME[,NAME...]]
#   BUILD=dir (default build), OUTPUTS=dir (default outputs), REPORT_OUT=dir (default reports/out)
# `sphfem validate` (apps/cmd_validate.cpp) runs this script from an install: it sets SPHFEM_BIN
# (itself), SPHFEM_DATA_DIR (<prefix>/share/sphfem, apps/install_paths.h) and SPHFEM_PYTHON, and
# the script then works in the caller's directory instead of the source tree.
# Steps: the cases with both solvers (fem when this build has deal.II), `sphfem compare` on each,
# the convergence studies, then reports/make_report.py. --cases runs only the named shipped cases
# (both solvers where both run, compare for solids), external result sets (outputs/external/,
# docs/outputs.md) and the report, without the studies. Every run made here gets a
# <run>/<solver>/provenance.json with the source commit, for the report.
set -euo pipefail
FORCE=0
ONLY=""
while [ $# -gt 0 ]; do
  case $1 in
    --force) FORCE=1 ;;
    --cases) ONLY=${2:?--cases needs a comma-separated list of case names}; shift ;;
    --cases=*) ONLY=${1#--cases=} ;;
    *) echo "validate: unknown option $1 (expected --force, --cases NAME[,NAME...])" >&2; exit 2 ;;
  esac
  shift
done
if [ -n "${SPHFEM_BIN:-}" ]; then
  BIN=$SPHFEM_BIN
  DATA=${SPHFEM_DATA_DIR:?SPHFEM_DATA_DIR must be set with SPHFEM_BIN}
else
  cd "$(dirname "$0")/.."
  BUILD=${BUILD:-build}
  BIN=$BUILD/bin/sphfem
  DATA=.
fi
BUILD=${BUILD:-build}
CASES=$DATA/cases
OUT=${OUTPUTS:-outputs}
REPORT_OUT=${REPORT_OUT:-reports/out}
mkdir -p "$OUT"
[ -x "$BIN" ] || { echo "validate: $BIN not found (build first: make build)" >&2; exit 1; }
if [ -n "$ONLY" ]; then
  for name in ${ONLY//,/ }; do
    [ -f "$CASES/$name/case.toml" ] || { echo "validate: --cases $name: no $CASES/$name/case.toml (expected one of: $(ls "$CASES" | tr '\n' ' '))" >&2; exit 2; }
  done
fi

if [ "$DATA" = . ]; then
  COMMIT=$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)
  if [ -n "$(git status --porcelain --untracked-files=no 2>/dev/null)" ]; then COMMIT="$COMMIT+dirty"; fi
else
  COMMIT="installed ($BIN; build commit in summary.json)"
fi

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
    if "$BIN" run "$CASES/oscillating_cylinder/case.toml" --solver fem --max-steps 0 --quiet --out "$probe" \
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

# Does this sphfem have the fluid solver? (Asked of the binary: an install has no CMake cache.)
fluids_available() {
  local probe rc=0
  probe=$(mktemp -d)
  "$BIN" run "$CASES/hydrostatic_column/case.toml" --max-steps 0 --quiet --out "$probe" >"$probe/log" 2>&1 || rc=$?
  rm -rf "$probe"
  [ "$rc" = 0 ]
}

is_fluid() { grep -q '^physics = "fluid"' "$CASES/$1/case.toml"; }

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
  "$BIN" run "$CASES/$name/case.toml" --solver "$solver" --out "$dir" "$@"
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
  "$BIN" converge "$CASES/$name/case.toml" --levels "$levels" --solver "$solver" --out "$dir" \
    --set "discretisation.spacing=$h0" "$@" "${force[@]}"
  for level in "$dir"/level_*; do
    for s in sph fem; do
      [ -f "$level/$s/provenance.json" ] || stamp "$level" "$s"
    done
  done
}

score_external() {  # every $OUT/external/<code>/<case>/source.toml against $OUT/<case> (docs/outputs.md)
  # The report's two synthetic external sets (issue 16), as .pvd/.vtp and as .csv (made again with
  # --force): our SPH run of the oscillating cylinder resampled on a jittered cloud, and our
  # dam_break_2d fluid particles each carried with a fixed jitter (compare/score.h).
  local f d c interval
  for c in oscillating_cylinder dam_break_2d; do
    [ -d "$OUT/$c/sph" ] || continue
    interval=()
    [ "$c" = oscillating_cylinder ] && interval=(--frame-interval 0.05)
    for f in vtp csv; do
      d="$OUT/external/synthetic_$f/$c"
      if [ "$FORCE" = 1 ] || [ ! -f "$d/source.toml" ]; then
        "$BIN" score --synthetic "$OUT/$c" --format "$f" "${interval[@]}" \
          --label "synthetic_$f" --out "$d" || echo "validate: synthetic $f set of $c not made (see above)"
      fi
    done
  done
  local src dir
  for src in "$OUT"/external/*/*/source.toml; do
    [ -f "$src" ] || continue
    dir=$(dirname "$src")
    "$BIN" score --source "$src" --reference "$OUT/$(basename "$dir")" --out "$dir/score" \
      || echo "validate: scoring $dir failed (see above)"
  done
}

find_python() {
  PY=${SPHFEM_PYTHON:-$(grep -E '^SPHFEM_PYTHON:FILEPATH=' "$BUILD/CMakeCache.txt" 2>/dev/null | cut -d= -f2 || true)}
  if [ -z "$PY" ]; then
    echo "validate: no python3 with matplotlib and numpy (apt-get install python3-matplotlib python3-numpy)" >&2
    exit 1
  fi
}

if [ -n "$ONLY" ]; then  # --cases: the named cases, their comparison and the report, no studies
  for name in ${ONLY//,/ }; do
    run_case "$name" sph
    if ! is_fluid "$name"; then
      run_case "$name" fem
      compare_case "$name"
    fi
  done
  score_external
  find_python
  "$PY" "$DATA/reports/make_report.py" --outputs "$OUT" --out "$REPORT_OUT"
  exit 0
fi

run_case oscillating_cylinder sph
run_case taylor_bar sph
# The FE reference exists only in builds that found deal.II.
run_case taylor_bar fem
run_case oscillating_cylinder fem
# Fluids (issue 6): the 2-D dam break against Martin & Moyce and the 3-D dam break past a cylinder
# at its default resolution (a few minutes on 2 cores; figures from reports/fluids.py).
if fluids_available; then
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
score_external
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
# They are test executables of a build tree, which an install does not have.
if [ "$DATA" = . ]; then
  BUILD=$BUILD bash "$DATA/scripts/stability.sh" $([ "$FORCE" = 1 ] && echo --force) || echo "validate: stability studies failed (see above)"
else
  echo "validate: stability studies not run (they are test executables of a build tree: make validate)"
fi

# Run time and memory of the three solvers at two sizes, 1 and 2 threads (issue 7; about a minute;
# reused unless --force): the report's performance figure.
if [ "$FORCE" = 1 ] || [ ! -f "$OUT/bench/bench.json" ]; then
  "$BIN" bench --out "$OUT/bench" || echo "validate: sphfem bench failed (see above)"
fi

find_python
# MPI (issue 14): the identity table (cylinder 0.16 m and Taylor bar R/2.5 on 1-4 ranks against 1 rank,
# both solvers) and strong scaling at 1 / 2 ranks x 1 thread against 1 rank x 2 threads on the cylinder
# at 0.04 m (about 3 minutes on 2 cores; reused unless --force) -> $OUT/mpi/{identity,scaling}.json,
# tables of the report's performance section. Without mpirun or an MPI build it records why it skipped.
"$PY" "$DATA/scripts/mpi_study.py" --bin "$BIN" --cases "$CASES" --out "$OUT/mpi" \
  --solvers "sph$(fem_available && echo ,fem)" $([ "$FORCE" = 1 ] && echo --force) \
  || echo "validate: MPI study failed (see above)"
# Manufactured solutions (issue 12): TL-SPH space studies (box with the prescribed layer, layer 2h,
# a free face with the exact traction, the cylinder node set; 4 spacings each) and the temporal study
# -> $OUT/mms/sph_mms.json (about 10 CPU-minutes; finished levels reused unless --force).
"$PY" "$DATA/scripts/mms_study.py" --bin "$BIN" --out "$OUT/mms" $([ "$FORCE" = 1 ] && echo --force) \
  || echo "validate: MMS study failed (see above)"
# The FE reference's MMS studies (box, free top, cylinder, full integration, J2 elastic branch, time;
# about 15 CPU-minutes) -> $OUT/mms/fem_mms.json, reused unless --force (tests/heavy/fem_mms_convergence_test.cpp).
if [ "$DATA" = . ] && [ -x "$BUILD/bin/heavy_tests" ] && { [ "$FORCE" = 1 ] || [ ! -f "$OUT/mms/fem_mms.json" ]; }; then
  MMS_OUT=$(mkdir -p "$OUT/mms" && cd "$OUT/mms" && pwd)
  (cd "$BUILD/tests" && SPHFEM_MMS_OUT="$MMS_OUT" OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} \
     ../bin/heavy_tests --gtest_filter='FemMmsConvergence.*') || echo "validate: FE MMS study failed (see above)"
fi
"$PY" "$DATA/reports/make_report.py" --outputs "$OUT" --out "$REPORT_OUT"
