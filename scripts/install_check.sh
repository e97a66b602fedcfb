#!/usr/bin/env bash
# CI step of issue 16 item 3: install a build into a fresh temporary prefix and run one shipped case
# and the report from there, in a directory outside the source tree, with nothing of the source tree
# on the way (the run must resolve its case from <prefix>/share/sphfem, apps/install_paths.h).
#   scripts/install_check.sh [--package | --package-only | --package-structure]   BUILD=dir (default build)
#   --package       also build the Debian package from a SPHFEM_NATIVE=OFF build tree (BUILD_DEB,
#                   default build-deb; the sphfem target only: the libraries and the FE plugin, no
#                   tests, no bench), check it with dpkg-deb -I / -c (Depends: the shared libraries'
#                   Debian packages by dpkg-shlibdeps, deal.II among them, and python3-matplotlib,
#                   python3-numpy; every file under /usr; no -march=native), unpack it and run the
#                   same check from the unpacked /usr (the release package; a second Release build)
#   --package-only  that package check alone
#   --package-structure  the CI stage (.ci/run): the same package checks without the second build.
#                   cpack must refuse the -march=native tree BUILD; with the override
#                   CPACK_SPHFEM_STRUCTURE_CHECK=ON it packages BUILD into a scratch directory, and that
#                   package's Depends, file list and run from the unpacked /usr are checked as above; a
#                   SPHFEM_NATIVE=OFF tree is configured (not built) to check that no -march=native is in
#                   its compile commands. What it leaves out: compiling that tree (the same sources,
#                   without -march=native; scripts/gold_spread.sh builds it, build-nonative)
# Needs strace (scripts/install-deps.sh). Exit 0 when every check holds; the failing check is named otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$(pwd)
BUILD=${BUILD:-build}
BUILD_DEB=${BUILD_DEB:-build-deb}
PACKAGE=0
INSTALL=1
case "${1:-}" in
  "") ;;
  --package) PACKAGE=1 ;;
  --package-only) PACKAGE=1; INSTALL=0 ;;
  --package-structure) PACKAGE=2; INSTALL=0 ;;
  *) echo "install_check: unknown option $1 (expected --package, --package-only or --package-structure)" >&2; exit 2 ;;
esac
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
fail() { echo "install_check: FAIL: $*" >&2; exit 1; }

# check PREFIX LABEL: run the case and the report of the install under PREFIX.
check() {
  local prefix=$1 label=$2 run="$WORK/run-$2"
  mkdir -p "$run"
  [ -x "$prefix/bin/sphfem" ] || fail "$label: no $prefix/bin/sphfem"
  for f in share/sphfem/cases/taylor_bar/case.toml share/sphfem/reports/make_report.py \
           share/sphfem/scripts/validate.sh share/doc/sphfem/README.md share/doc/sphfem/outputs.md; do
    [ -f "$prefix/$f" ] || fail "$label: $prefix/$f not installed"
  done
  # The smallest shipped case (2500 particles, 200 steps; seconds) through `sphfem validate`, then
  # `sphfem report` again on the same outputs, both from $run. Every file-system call of the
  # validation (sphfem, validate.sh, python3) is traced: none may name the source tree, which the
  # binary knows (its build-tree fallback, apps/install_paths.h) but an install must not use.
  # OLDPWD (this script's cd from the source tree) is dropped: bash stats it at start-up.
  (cd "$run" && env -u SPHFEM_DATA_DIR -u OLDPWD OMP_NUM_THREADS=1 strace -f -qq -e trace=%file -o "$run.trace" \
     "$prefix/bin/sphfem" validate --cases taylor_green) || fail "$label: sphfem validate --cases taylor_green"
  if grep -F -e "\"$SRC/" -e "\"$SRC\"" "$run.trace" > "$run.source"; then
    fail "$label: the validation from $prefix touched the source tree $SRC: $(head -3 "$run.source")"
  fi
  grep -qF "\"$prefix/share/sphfem/cases/taylor_green/case.toml\"" "$run.trace" \
    || fail "$label: the trace does not show the case read from $prefix (is strace tracing?)"
  grep -q "^# Resolved from $prefix/share/sphfem/cases/taylor_green/case.toml" "$run/outputs/taylor_green/case.resolved.toml" \
    || fail "$label: the run did not read its case from $prefix/share/sphfem ($(head -1 "$run/outputs/taylor_green/case.resolved.toml"))"
  # `sphfem bench` with its default case (named cases/... relative to the data directory): from an
  # install in another directory it must find the installed case (a real bug found by the full
  # fresh-prefix validate: bench and bench --time-to-solution looked for ./cases/).
  (cd "$run" && env -u SPHFEM_DATA_DIR OMP_NUM_THREADS=1 "$prefix/bin/sphfem" bench --solvers sph --spacings 0.16,0.08 \
     --threads 1 --steps 2 --repeat 1 --out bench > bench.log 2>&1) \
    || fail "$label: sphfem bench with its default case: $(tail -3 "$run/bench.log")"
  grep -qF "\"$prefix/share/sphfem/cases/oscillating_cylinder/case.toml\"" "$run/bench/bench.json" \
    || fail "$label: sphfem bench did not run the installed default case ($(grep -o '"case": *"[^"]*"' "$run/bench/bench.json"))"
  rm -rf "$run/reports"
  (cd "$run" && "$prefix/bin/sphfem" report) || fail "$label: sphfem report"
  grep -q "taylor_green" "$run/reports/out/index.html" || fail "$label: the report does not show taylor_green"
  # A data directory without cases/ is refused with exit 2 and the expected layout.
  local rc=0
  (cd "$run" && SPHFEM_DATA_DIR="$run" "$prefix/bin/sphfem" report >/dev/null 2>"$run/err") || rc=$?
  [ "$rc" = 2 ] && grep -q "expected a directory holding cases/" "$run/err" \
    || fail "$label: SPHFEM_DATA_DIR without cases/ gave exit $rc: $(cat "$run/err")"
  echo "install_check: $label: validate and report from $prefix: ok ($(wc -l < "$run.trace") file-system calls traced, none in $SRC)"
}

start=$(date +%s)
if [ "$INSTALL" = 1 ]; then
  cmake --install "$BUILD" --prefix "$WORK/prefix" >/dev/null
  check "$WORK/prefix" install
fi

if [ "$PACKAGE" != 0 ]; then
  cmake -S "$SRC" -B "$BUILD_DEB" -DCMAKE_BUILD_TYPE=Release -DSPHFEM_NATIVE=OFF -DSPHFEM_BUILD_TESTS=OFF \
    -DSPHFEM_BUILD_BENCH=OFF >/dev/null
  if [ "$PACKAGE" = 1 ]; then
    cmake --build "$BUILD_DEB" -j "${JOBS:-2}" --target sphfem >/dev/null
    (cd "$BUILD_DEB" && cpack -G DEB >/dev/null)
    deb=$(ls -t "$BUILD_DEB"/sphfem_*.deb | head -1)
  else
    # The refusal first: a package of a -march=native tree runs only on CPUs like this one.
    grep -q -- "-march=native" "$BUILD/compile_commands.json" || fail "$BUILD is not a -march=native tree (SPHFEM_NATIVE=ON expected)"
    if (cd "$BUILD" && cpack -G DEB -B "$WORK/refused" > "$WORK/refusal.log" 2>&1); then
      fail "cpack packaged the -march=native tree $BUILD without refusing"
    fi
    grep -q "SPHFEM_NATIVE=ON (-march=native)" "$WORK/refusal.log" || fail "cpack's refusal does not say why: $(tail -3 "$WORK/refusal.log")"
    (cd "$BUILD" && cpack -G DEB -B "$WORK/pkg" -D CPACK_SPHFEM_STRUCTURE_CHECK=ON >/dev/null)
    deb=$(ls -t "$WORK"/pkg/sphfem_*.deb | head -1)
  fi
  echo "install_check: $deb"
  dpkg-deb -I "$deb" > "$WORK/deb.info"
  grep -E "^ (Package|Version|Architecture|Depends):" "$WORK/deb.info"
  depends=$(dpkg-deb -f "$deb" Depends)
  # What the binary and the plugin link (dpkg-shlibdeps) and what the scripts need.
  for dep in python3-matplotlib python3-numpy python3 bash libdeal.ii libvtk9 libfmt libgomp1; do
    echo "$depends" | tr ',' '\n' | grep -q "^ *$dep" || fail "package Depends lacks $dep: $depends"
  done
  dpkg-deb -c "$deb" | awk '{print $6}' > "$WORK/deb.files"
  outside=$(grep -v -E '^\./(usr(/.*)?)?$' "$WORK/deb.files" || true)
  [ -z "$outside" ] || fail "package files outside /usr: $outside"
  for f in ./usr/bin/sphfem ./usr/lib/sphfem/libsphfem_fem_plugin.so ./usr/share/sphfem/cases/taylor_bar/case.toml \
           ./usr/share/sphfem/scripts/validate.sh ./usr/share/sphfem/reports/make_report.py ./usr/share/doc/sphfem/README.md; do
    grep -qx "$f" "$WORK/deb.files" || fail "package lacks $f"
  done
  echo "install_check: package: $(wc -l < "$WORK/deb.files") entries, all under /usr; Depends ok"
  if grep -q -- "-march=native" "$BUILD_DEB/compile_commands.json"; then fail "$BUILD_DEB (SPHFEM_NATIVE=OFF) still compiles with -march=native"; fi
  dpkg-deb -x "$deb" "$WORK/deb"
  check "$WORK/deb/usr" package
fi
echo "install_check: passed in $(( $(date +%s) - start )) s"
