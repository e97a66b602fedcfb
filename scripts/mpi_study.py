#!/usr/bin/env python3
"""The MPI identity and scaling tables of the report's performance section (issue 14, items 4, 5).

    mpi_study.py --bin BIN --cases DIR --out OUT [--ranks 1,2,3,4] [--mpiexec mpirun] [--solvers sph,fem]
                 [--force] [--repeats 2] [--only identity|scaling] [--runs SUBSTRING]

Identity (item 4): each (case, solver) of IDENTITY_RUNS runs on 1 rank and on every count of --ranks
(`mpirun -np N ... --threads 1`, OMP_NUM_THREADS=1), then every history.csv column and every numeric
summary.json value is compared with the 1-rank run. Per (case, solver, ranks) OUT/identity.json
records the largest relative difference of any history column (|a - b| over the largest |a| of that
column, so a column passing through zero does not divide by zero), of the summary values (|a - b|
over |a|), the count of values that differ at all, and which quantities those are. The design makes
everything but the rank-summed energy figures bitwise (docs/method.md, "MPI"); those carry the
summation-order bound the tests/mpi tests derive (2 (n + n_steps) u D). The tests assert; this
script measures for the table.

Scaling (item 5): the cylinder at 0.04 m for SCALING_STEPS steps, without frames, on 1 rank x 1
thread, 2 ranks x 1 thread and 1 rank x 2 threads, the fastest of --repeats interleaved repetitions
of summary.json's step_s (the time stepping alone: set-up and outputs excluded), with the halo (SPH)
or ghost (FE) bytes per rank per step from the summary's mpi block -> OUT/scaling.json.

--only runs one of the two parts, --runs only the identity runs whose label contains SUBSTRING
(tests/mpi/test_mpi_study.py uses both). Reuses finished runs (a summary.json in place) unless --force. Without an MPI launcher or an MPI
build it writes {"skipped": "<why>"} so the report can say so. Runs only `sphfem run`: works from an
install (scripts/validate.sh calls it with the installed binary and cases).
"""
import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys

# (name, case directory, --set overrides, solvers): the sizes of the tests/mpi identity tests: the
# cylinder at its CI spacing over its whole run, the Taylor bar at R/2.5 (its coarsest study level)
# through impact and the start of the plastic front.
IDENTITY_RUNS = [
    ("oscillating_cylinder 0.16 m, whole run", "oscillating_cylinder", ["discretisation.spacing=0.16"], ("sph", "fem")),
    ("taylor_bar R/2.5, first 10 us", "taylor_bar", ["discretisation.spacing=0.00128", "time.end=10e-6"], ("sph",)),
    ("taylor_bar R/2.5, first 20 us", "taylor_bar", ["discretisation.spacing=0.00128", "time.end=20e-6"], ("fem",)),
]
SCALING_CASE = ("oscillating_cylinder", ["discretisation.spacing=0.04"])
SCALING_STEPS = 300
# summary.json keys that are not results: timings, the machine, the parallel layout.
NOT_RESULTS = ("_s", "ns_per", "cpu_", "rss", "threads", "ranks", "machine", "host", "build", "mpi", "passes")


def is_result_key(key):
    return not any(key.endswith(s) or key.startswith(s) or s in key for s in NOT_RESULTS)


def run(cmd, log):
    with open(log, "w") as f:
        return subprocess.call(cmd, stdout=f, stderr=subprocess.STDOUT)


def sphfem_cmd(a, ranks, threads, case, solver, sets, out, extra=()):
    cmd = [a.bin, "run", os.path.join(a.cases, case, "case.toml"), "--solver", solver, "--threads", str(threads),
           "--out", out, "--set", "output.vtu=false"] + [x for s in sets for x in ("--set", s)] + list(extra)
    if ranks > 0:
        cmd = [a.mpiexec, "--oversubscribe", "--bind-to", "none", "-np", str(ranks), "-x", "OMP_NUM_THREADS=1"] + cmd
    return cmd


def ensure_run(a, ranks, threads, case, solver, sets, out, extra=()):
    """The run's summary for `solver`, running it unless a finished one is in place (or --force)."""
    summary = os.path.join(out, "summary.json")
    if a.force or not os.path.isfile(summary):
        shutil.rmtree(out, ignore_errors=True)
        os.makedirs(os.path.dirname(out), exist_ok=True)
        env_threads = {"OMP_NUM_THREADS": str(threads)}
        os.environ.update(env_threads)
        rc = run(sphfem_cmd(a, ranks, threads, case, solver, sets, out, extra), out + ".log")
        if rc != 0:
            raise RuntimeError(f"{' '.join(sphfem_cmd(a, ranks, threads, case, solver, sets, out, extra))}: exit {rc} "
                               f"(log {out}.log)")
    with open(summary) as f:
        return json.load(f)[solver]


def history(out, solver):
    with open(os.path.join(out, solver, "history.csv")) as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))]
    return rows[0], [[float(x) for x in r] for r in rows[1:] if r]


def compare(ref_out, ref_sum, out, summ, solver):
    head_a, rows_a = history(ref_out, solver)
    head_b, rows_b = history(out, solver)
    if head_a != head_b or len(rows_a) != len(rows_b):
        raise RuntimeError(f"{out}: history.csv has other columns or rows than {ref_out}")
    hist_max, differing = 0.0, set()
    for k, name in enumerate(head_a):
        scale = max(abs(r[k]) for r in rows_a) or 1.0
        d = max(abs(x[k] - y[k]) for x, y in zip(rows_a, rows_b))
        if d != 0.0:
            differing.add(f"history:{name}")
        hist_max = max(hist_max, d / scale)
    sum_max = 0.0
    for key in sorted(ref_sum):
        a, b = ref_sum[key], summ.get(key)
        if not is_result_key(key) or not isinstance(a, (int, float)) or isinstance(a, bool):
            continue
        if not isinstance(b, (int, float)):
            raise RuntimeError(f"{out}: summary.json lacks {solver}.{key}")
        if a != b:
            differing.add(f"summary:{key}")
            sum_max = max(sum_max, abs(a - b) / max(abs(a), 1e-300))
    return {"history_max_rel": hist_max, "summary_max_rel": sum_max, "bitwise": not differing,
            "differing": sorted(differing)}


def identity(a):
    rows = []
    for label, case, sets, solvers in IDENTITY_RUNS:
        if a.runs and a.runs not in label:
            continue
        for solver in solvers:
            if solver not in a.solvers:
                continue
            tag = f"{case}_{solver}_" + ("_".join(s.split("=")[1] for s in sets))
            ref_out = os.path.join(a.out, "identity", f"{tag}_ranks1")
            ref_sum = ensure_run(a, 0, 1, case, solver, sets, ref_out)
            for n in a.ranks:
                if n == 1:
                    continue
                out = os.path.join(a.out, "identity", f"{tag}_ranks{n}")
                summ = ensure_run(a, n, 1, case, solver, sets, out)
                row = {"case": label, "solver": solver, "ranks": n, "nodes": ref_sum.get("n_nodes"),
                       "steps": ref_sum.get("n_steps")}
                row.update(compare(ref_out, ref_sum, out, summ, solver))
                rows.append(row)
                print(f"mpi_study: identity {label} {solver} {n} ranks: history {row['history_max_rel']:.3g}, "
                      f"summary {row['summary_max_rel']:.3g}, differing {row['differing'] or 'none'}")
    return rows


def scaling(a):
    case, sets = SCALING_CASE
    configs = [("1 rank x 1 thread", 0, 1), ("2 ranks x 1 thread", 2, 1), ("1 rank x 2 threads", 0, 2)]
    rows = []
    for solver in a.solvers:
        best = {}
        halo = None
        for rep in range(a.repeats):  # interleaved: the host's drift hits every configuration alike
            for name, ranks, threads in configs:
                out = os.path.join(a.out, "scaling", f"{solver}_{ranks or 1}x{threads}_rep{rep}")
                s = ensure_run(a, ranks, threads, case, solver, sets, out, ["--max-steps", str(SCALING_STEPS)])
                best[name] = min(best.get(name, math.inf), s["step_s"])
                nodes = s.get("n_elements" if solver == "fem" else "n_nodes")
                if ranks > 1:
                    m = s.get("mpi", {})
                    halo = m.get("halo_bytes_per_step_max", m.get("ghost_bytes_per_step_max"))
        t1 = best[configs[0][0]]
        row = {"solver": solver, "case": f"{case} {sets[0].split('=')[1]} m, {SCALING_STEPS} steps", "size": nodes,
               "size_unit": "elements" if solver == "fem" else "particles", "halo_bytes_per_rank_step": halo,
               "step_s": best, "speedup": {k: t1 / v for k, v in best.items()},
               "ns_per_item_step_1x1": 1e9 * t1 / (SCALING_STEPS * nodes)}
        rows.append(row)
        print(f"mpi_study: scaling {solver}: " + ", ".join(f"{k} {v:.3f} s" for k, v in best.items()))
    return rows


def has_mpi(a):
    """Whether `mpirun -np 2 sphfem` runs two ranks (the summary names the rank count)."""
    if not shutil.which(a.mpiexec):
        return f"no MPI launcher '{a.mpiexec}' on PATH"
    probe = os.path.join(a.out, "probe")
    try:
        s = ensure_run(a, 2, 1, "oscillating_cylinder", a.solvers[0], ["discretisation.spacing=0.16"], probe,
                       ["--max-steps", "2"])
    except RuntimeError as e:
        return f"a 2-rank probe run failed: {e}"
    return None if s.get("ranks") == 2 else f"this sphfem is built without MPI (a 2-rank run reports {s.get('ranks')})"


def write_json(path, obj):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=1)
    os.replace(tmp, path)  # whole files only (issue 15)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True, help="the sphfem executable")
    ap.add_argument("--cases", required=True, help="the shipped cases directory")
    ap.add_argument("--out", required=True, help="output directory (identity.json, scaling.json, the runs)")
    ap.add_argument("--ranks", default="1,2,3,4", help="rank counts of the identity table (default 1,2,3,4)")
    ap.add_argument("--solvers", default="sph,fem", help="solvers (default sph,fem; fem needs a deal.II build)")
    ap.add_argument("--mpiexec", default="mpirun")
    ap.add_argument("--repeats", type=int, default=2, help="interleaved repetitions of the scaling runs")
    ap.add_argument("--force", action="store_true", help="run again even where a finished run is in place")
    ap.add_argument("--only", choices=("identity", "scaling"), help="run one part only")
    ap.add_argument("--runs", default="", help="only the identity runs whose label contains this")
    a = ap.parse_args(argv)
    try:
        a.ranks = sorted({int(x) for x in a.ranks.split(",")})
    except ValueError:
        ap.error(f"--ranks {a.ranks}: expected comma-separated positive integers")
    if not a.ranks or a.ranks[0] < 1:
        ap.error(f"--ranks {a.ranks}: expected positive integers")
    a.solvers = [s for s in a.solvers.split(",") if s]
    if any(s not in ("sph", "fem") for s in a.solvers) or not a.solvers:
        ap.error(f"--solvers {','.join(a.solvers)}: expected sph and/or fem")
    if a.repeats < 1:
        ap.error("--repeats: expected a positive integer")
    os.makedirs(a.out, exist_ok=True)
    os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")  # CI runs as root (OpenMPI refuses otherwise)
    os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    why = has_mpi(a)
    if why:
        print(f"mpi_study: skipped: {why}")
        for name in [f"{p}.json" for p in ("identity", "scaling") if a.only in (None, p)]:
            write_json(os.path.join(a.out, name), {"skipped": why})
        return 0
    try:
        if a.only != "scaling":
            write_json(os.path.join(a.out, "identity.json"), {"ranks": a.ranks, "rows": identity(a)})
        if a.only != "identity":
            write_json(os.path.join(a.out, "scaling.json"), {"steps": SCALING_STEPS, "repeats": a.repeats,
                                                             "rows": scaling(a)})
    except RuntimeError as e:
        print(f"mpi_study: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
