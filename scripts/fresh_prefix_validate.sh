#!/usr/bin/env bash
# Issue 16 Must-show: an install into a fresh prefix, then `sphfem validate` run from that prefix
# only. Run by hand (the full validation takes long: an hour or more on 2 shared cores), not by CI
# (CI runs the short form, scripts/install_check.sh: one case and the report).
#   scripts/fresh_prefix_validate.sh [WORK] [-- validate options]    BUILD=dir (default build)
# WORK (default: a new mktemp -d) receives prefix/ (the install), run/ (the working directory of
# `sphfem validate`: its outputs/ and reports/out/), trace (file-system calls) and result.txt.
# Give an existing WORK to go on with its outputs (finished runs are reused, as `sphfem validate`
# does); the prefix is always installed afresh.
# "From that prefix only": the run starts in WORK/run with PATH=/usr/bin:/bin, no SPHFEM_* variable,
# and every file-system call of sphfem and its children (validate.sh, python3, the FE plugin) is
# traced (strace -f -e trace=%file); the check fails if any names the source tree or the build tree,
# or if an output (case.resolved.toml, summary.json, score.json, the report) names either.
# Exit 0 when validate succeeded and nothing read the source tree.
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$(pwd)
BUILD=$(cd "${BUILD:-build}" && pwd)
WORK=${1:-}
[ $# -gt 0 ] && shift
[ "${1:-}" = "--" ] && shift
[ -n "$WORK" ] || WORK=$(mktemp -d /tmp/sphfem-fresh.XXXXXX)
mkdir -p "$WORK/run"
WORK=$(cd "$WORK" && pwd)
case "$WORK" in "$SRC"/*|"$BUILD"/*) echo "fresh_prefix_validate: WORK must lie outside $SRC and $BUILD" >&2; exit 2 ;; esac
command -v strace >/dev/null || { echo "fresh_prefix_validate: needs strace (apt-get install strace)" >&2; exit 2; }

rm -rf "$WORK/prefix"
cmake --install "$BUILD" --prefix "$WORK/prefix" >/dev/null
start=$(date +%s)
rc=0
(cd "$WORK/run" && env -i HOME="$HOME" PATH=/usr/bin:/bin LANG=C.UTF-8 OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}" \
   strace -f -qq -e trace=%file -o "$WORK/trace" nice -n "${NICE:-10}" "$WORK/prefix/bin/sphfem" validate "$@") \
  > "$WORK/validate.log" 2>&1 || rc=$?
took=$(( $(date +%s) - start ))

# What named the source or build tree: the traced calls, then the outputs.
grep -F -e "\"$SRC/" -e "\"$SRC\"" -e "\"$BUILD/" -e "\"$BUILD\"" "$WORK/trace" > "$WORK/trace.source_tree" || true
grep -rlF -e "$SRC/" -e "$BUILD/" "$WORK/run" --include='*.toml' --include='*.json' --include='*.html' \
  --include='*.csv' > "$WORK/outputs.source_tree" 2>/dev/null || true
calls=$(wc -l < "$WORK/trace")
hits=$(wc -l < "$WORK/trace.source_tree")
files=$(wc -l < "$WORK/outputs.source_tree")
{
  echo "fresh_prefix_validate: $(date -Iseconds)"
  echo "prefix:     $WORK/prefix (installed from $BUILD)"
  echo "validate:   sphfem validate $* in $WORK/run: exit $rc after $took s (nice ${NICE:-10}, OMP_NUM_THREADS=${OMP_NUM_THREADS:-1})"
  echo "traced:     $calls file-system calls; naming $SRC or $BUILD: $hits (list: $WORK/trace.source_tree)"
  echo "outputs:    files naming $SRC or $BUILD: $files (list: $WORK/outputs.source_tree)"
  echo "report:     $(ls "$WORK/run/reports/out/index.html" 2>/dev/null || echo missing)"
  echo "last lines of validate.log:"
  tail -5 "$WORK/validate.log"
} | tee "$WORK/result.txt"
[ "$rc" = 0 ] && [ "$hits" = 0 ] && [ "$files" = 0 ] && [ -f "$WORK/run/reports/out/index.html" ]
