#!/usr/bin/env python3
"""Issue 15, Must show: a restarted Taylor bar (FE, R/5, interrupted at 40 us) against the
uninterrupted run, max difference of every output field.

Runs the shipped case (cases/taylor_bar/case.toml: R/5, 80 us, frames every 10 us) with the FE
reference twice, at the same thread count (the energy sums are OpenMP reductions whose last bits
depend on it, docs/DEVELOPING.md):
  whole/   uninterrupted;
  part/    with --checkpoint-interval 40e-6, sent SIGINT as soon as its 40 us checkpoint exists (the
           run finishes the step, writes the last frame, a checkpoint and summary.json with status
           "interrupted", exits 130: issue 15 item 5), then continued by `sphfem run --restart part`.
Both run at once (1 thread each on a 2-core machine). Then prints, for every history.csv column, every
point field (and the points) of every VTU frame and every non-timing number of summary.json, the
max |whole - restarted| and the count of values compared. Exit 0 when all are 0 (the restart is
bitwise, as tests/regression/*checkpoint_restart* assert on short runs), 1 otherwise.

    scripts/restart_taylor_fe.py [--build build] [--out outputs/restart_taylor_fe] [--threads 1]
                                 [--set KEY=VALUE ...]   (e.g. --set time.end=20e-6 for a quick look)
Needs python3 with vtk (Debian python3-vtk9, /usr/bin/python3) and numpy. Several minutes on 2 cores.
"""
import argparse
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np
from vtk import vtkXMLUnstructuredGridReader
from vtk.util.numpy_support import vtk_to_numpy

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# summary.json keys that measure the run, not its results (tests/common/restart_test.h is_timing_key)
TIMING = {"wall_s", "setup_s", "step_s", "step_cpu_s", "output_s", "threads", "peak_rss_bytes", "machine"}


def is_timing(key):
    return key in TIMING or key.startswith("ns_per") or key.startswith("cpu_ns_per")


def read_csv(path):
    with open(path) as f:
        cols = f.readline().strip().split(",")
        rows = [[float(c) for c in line.split(",")] for line in f if line.strip()]
    return cols, np.array(rows)


def frames(pvd):
    base = os.path.dirname(pvd)
    return [(float(d.get("timestep")), os.path.join(base, d.get("file"))) for d in ET.parse(pvd).iter("DataSet")]


def vtu_fields(path):
    r = vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    g = r.GetOutput()
    out = {"points": vtk_to_numpy(g.GetPoints().GetData())}
    pd = g.GetPointData()
    for i in range(pd.GetNumberOfArrays()):
        out[pd.GetArrayName(i)] = vtk_to_numpy(pd.GetArray(i))
    return out


def numbers(j, prefix=""):
    if isinstance(j, dict):
        for k, v in j.items():
            if not is_timing(k):
                yield from numbers(v, f"{prefix}{k}.")
    elif isinstance(j, list):
        for i, v in enumerate(j):
            yield from numbers(v, f"{prefix}{i}.")
    elif isinstance(j, (int, float)) and not isinstance(j, bool):
        yield prefix[:-1], float(j)


def max_diff(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return math.inf
    same_nan = np.isnan(a) & np.isnan(b)
    d = np.where(same_nan, 0.0, np.abs(a - b))
    return float(np.max(d)) if d.size else 0.0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", default="outputs/restart_taylor_fe")
    ap.add_argument("--threads", default="1")
    ap.add_argument("--set", action="append", default=[])
    a = ap.parse_args()
    exe = os.path.abspath(os.path.join(a.build, "bin", "sphfem"))
    case = os.path.join(ROOT, "cases", "taylor_bar", "case.toml")
    out = os.path.abspath(a.out)
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    whole, part = os.path.join(out, "whole"), os.path.join(out, "part")
    base = [exe, "run", case, "--solver", "fem", "--threads", a.threads, "--quiet"]
    for s in a.set:
        base += ["--set", s]
    log = open(os.path.join(out, "runs.log"), "w")
    t0 = time.time()
    pw = subprocess.Popen(base + ["--out", whole], stdout=log, stderr=log)
    pp = subprocess.Popen(base + ["--out", part, "--checkpoint-interval", "40e-6"], stdout=log, stderr=log)
    state = os.path.join(part, "fem", "checkpoint", "state.bin")
    while not os.path.exists(state) and pp.poll() is None:
        time.sleep(0.05)
    pp.send_signal(signal.SIGINT)
    rc = pp.wait()
    with open(os.path.join(part, "summary.json")) as f:
        cut = json.load(f)["fem"]
    print(f"part: exit {rc} (130 expected), status {cut['status']}: {cut.get('error', '')}")
    if rc != 130:
        sys.exit(f"the interrupted run exited {rc}, not 130 (see {out}/runs.log)")
    rc = subprocess.call([exe, "run", "--restart", part, "--solver", "fem", "--threads", a.threads, "--quiet"],
                         stdout=log, stderr=log)
    if rc != 0:
        sys.exit(f"the restart exited {rc} (see {out}/runs.log)")
    if pw.wait() != 0:
        sys.exit(f"the uninterrupted run failed (see {out}/runs.log)")
    print(f"runs done in {time.time() - t0:.0f} s wall ({a.threads} thread(s) each)\n")

    rows = []  # (what, quantity, values compared, max |diff|)
    cw, hw = read_csv(os.path.join(whole, "fem", "history.csv"))
    cp, hp = read_csv(os.path.join(part, "fem", "history.csv"))
    if cw != cp or hw.shape != hp.shape:
        sys.exit(f"history.csv: columns or rows differ ({hw.shape} vs {hp.shape})")
    for i, c in enumerate(cw):
        rows.append(("history.csv", c, hw.shape[0], max_diff(hw[:, i], hp[:, i])))
    fw, fp = frames(os.path.join(whole, "fem", "frames", "fem.pvd")), frames(os.path.join(part, "fem", "frames", "fem.pvd"))
    if [t for t, _ in fw] != [t for t, _ in fp]:
        sys.exit(f"frame times differ: {[t for t, _ in fw]} vs {[t for t, _ in fp]}")
    per_field = {}
    for (t, w), (_, p) in zip(fw, fp):
        vw, vp = vtu_fields(w), vtu_fields(p)
        if set(vw) != set(vp):
            sys.exit(f"{w}: fields {sorted(vw)} vs {sorted(vp)}")
        for k in vw:
            n, d = per_field.get(k, (0, 0.0))
            per_field[k] = (n + vw[k].size, max(d, max_diff(vw[k], vp[k])))
    for k, (n, d) in per_field.items():
        rows.append((f"frames ({len(fw)}, t = {fw[0][0]:g} .. {fw[-1][0]:g} s)", k, n, d))
    with open(os.path.join(whole, "summary.json")) as f:
        sw = dict(numbers(json.load(f)["fem"]))
    with open(os.path.join(part, "summary.json")) as f:
        sp = dict(numbers(json.load(f)["fem"]))
    if set(sw) != set(sp):
        sys.exit(f"summary.json keys differ: {sorted(set(sw) ^ set(sp))}")
    rows.append(("summary.json", "every non-timing number", len(sw), max(abs(sw[k] - sp[k]) for k in sw)))

    print("| output | quantity | values | max abs diff |")
    print("|---|---|---|---|")
    for what, q, n, d in rows:
        print(f"| {what} | {q} | {n} | {d:.3g} |")
    bad = [r for r in rows if r[3] != 0.0]
    print(f"\n{len(rows)} quantities, {len(bad)} not bitwise equal")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
