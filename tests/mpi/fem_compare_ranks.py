#!/usr/bin/env python3
"""Compares an FE run on N MPI ranks with the 1-rank run of the same case (issue 14 item 4;
tests/mpi/fem_mpi.cmake). Prints the identity-table row and exits 1 on a departure.

Bitwise: every VTU frame (positions, displacement, velocity, the projected F, Cauchy stress and
plastic strain, node_id, cells), the partitioned run's .pvtu frames merged from their pieces by the
compare reader (compare/series.h, through mpi_frames_equal: series_equal.h), every history.csv
column except the three energy sums, and every summary.json value except timings, host, MPI
description and the energy keys.

Energies: the strain energy and the plastic dissipation are sums over cells, which a partitioned
run adds in another order (per rank, then over ranks). For n terms of one sign each order's sum
carries at most (n - 1) u sum|e| of rounding (Higham, Accuracy and Stability, Sec. 4.2; u = 2^-53),
so two orders differ by at most 2 (n - 1) u of the sum. The dissipation is accumulated over the
steps (n_cells terms a step, n_steps steps), hence the bound
    |a - b| <= tol (Pi + D),   tol = 2 (n_cells + n_steps) u,
on strain_J, plastic_dissipation_J and total_J (= K + Pi + D - W, K bitwise), plus in history.csv
one unit of its 13th significant digit on each side (%.12e printing), and tol on the energy errors
of summary.json (energy deviations over a scale >= the total energy). Nothing else may differ.
"""
import json
import math
import os
import re
import subprocess
import sys

U = 2.0 ** -53
ENERGY_COLS = ("strain_J", "plastic_dissipation_J", "total_J")
IGNORED = re.compile(r"(_s$|ns_per|cpu_|rss|machine|^mpi$|^ranks$|^build$|^threads$|passes)")


def load_history(path):
    with open(path) as f:
        rows = [line.rstrip("\n").split(",") for line in f if line.strip()]
    return rows[0], rows[1:]


def main(ref, run, frames_equal):
    failures = []
    s_ref = json.load(open(os.path.join(ref, "summary.json")))["fem"]
    s_run = json.load(open(os.path.join(run, "summary.json")))["fem"]
    tol = 2.0 * (s_ref["n_elements"] + s_ref["n_steps"]) * U
    max_rel = 0.0  # the identity table's number: max relative difference of any compared value

    # VTU frames: bit for bit through the compare reader (the run's pieces merged).
    frames = sorted(f for f in os.listdir(os.path.join(ref, "fem", "frames")) if f.endswith(".vtu"))
    check = subprocess.run([frames_equal, ref, run, "fem"], capture_output=True, text=True)
    print(check.stdout.strip(), check.stderr.strip())
    if check.returncode != 0:
        failures.append(f"frames: {check.stdout.strip()} {check.stderr.strip()}")

    # history.csv
    head_ref, rows_ref = load_history(os.path.join(ref, "fem", "history.csv"))
    head_run, rows_run = load_history(os.path.join(run, "fem", "history.csv"))
    if head_ref != head_run or len(rows_ref) != len(rows_run):
        failures.append("history.csv: other columns or rows")
    else:
        col = {h: k for k, h in enumerate(head_ref)}
        energy_max = 0.0
        for r, (a, b) in enumerate(zip(rows_ref, rows_run)):
            scale = abs(float(a[col["strain_J"]])) + abs(float(a[col["plastic_dissipation_J"]]))
            for h, k in col.items():
                if h in ENERGY_COLS:
                    x, y = float(a[k]), float(b[k])
                    printing = 1e-12 * (abs(x) + abs(y))
                    if abs(x - y) > tol * scale + printing:
                        failures.append(f"history row {r} {h}: {a[k]} vs {b[k]} (bound {tol * scale + printing:.3e})")
                    if x != y:
                        energy_max = max(energy_max, abs(x - y) / max(abs(x), 1e-300))
                elif a[k] != b[k]:
                    failures.append(f"history row {r} {h}: {a[k]} vs {b[k]} (expected identical)")
        max_rel = max(max_rel, energy_max)

    # summary.json
    for key in sorted(set(s_ref) | set(s_run)):
        if IGNORED.search(key):
            continue
        a, b = s_ref.get(key), s_run.get(key)
        if key.startswith("energy") or key.endswith("_J"):
            if not (isinstance(a, float) and isinstance(b, float)):
                failures.append(f"summary {key}: {a} vs {b}")
                continue
            bound = tol if key.endswith("_rel") else tol * max(abs(a), abs(b))
            if abs(a - b) > bound:
                failures.append(f"summary {key}: {a!r} vs {b!r} (bound {bound:.3e})")
            if a != b:
                max_rel = max(max_rel, abs(a - b) / max(abs(a), 1e-300))
        elif a != b:
            failures.append(f"summary {key}: {a!r} vs {b!r} (expected identical)")

    print(f"identity: {run} ranks={s_run.get('ranks')}: frames {len(frames)} bitwise, history/summary bitwise "
          f"except energies; max relative energy difference {max_rel:.3e} (bound tol = {tol:.3e} of Pi + D)")
    for f in failures[:20]:
        print("  FAIL", f)
    return 1 if failures else 0


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit("usage: fem_compare_ranks.py REF_RUN_DIR RUN_DIR MPI_FRAMES_EQUAL")
    sys.exit(main(sys.argv[1], sys.argv[2], sys.argv[3]))
