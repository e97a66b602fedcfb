#!/usr/bin/env python3
"""Courant sweeps of the state-based stable step (issue 13; docs/method.md, "Time step").

Each solid solver takes dt = alpha * (its stable step of the current state) every step; this runs
shipped cases with `--set time.courant=ALPHA` over a list of alpha and records, per run, whether it
reached time.end (status completed, energy error under the run's own blow-up bound and under
--energy-bound), its step count, dt range, energy balance and headline metrics. The largest stable
alpha of each configuration fixes the solver's default (sph::kSphCourant, fem::kFemCourant), which
must run every configuration: outputs/stability/state_courant_sweep.json, drawn by
reports/stability.py. Runs already done (summary.json present) are reused unless --force.

    scripts/state_courant_sweep.py [--binary build/bin/sphfem] [--out outputs] [--threads 2]
                                   [--only KEY ...] [--force] [--quick]
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.dirname(HERE)
TAYLOR = os.path.join(SRC, "cases", "taylor_bar", "case.toml")
CYLINDER = os.path.join(SRC, "cases", "oscillating_cylinder", "case.toml")

# key: (solver, case file, overrides, alphas). The Taylor bar at the study's levels (R/2.5 = 1.28 mm,
# R/5 = 0.64 mm); the oscillating cylinder (3-D neo-Hookean, base fixed) at 0.08 and 0.04 m; the
# elastic bar: the Taylor bar's geometry, copper's elastic constants under the neo-Hookean law
# (elastic_bar_case below), at 227 m/s into the wall: the impact face of the Taylor bar without
# plastic flow, so its surface modes stay those of an elastic body (docs/method.md, "Time step").
ELASTIC_BAR = "elastic_bar"  # written under --out by elastic_bar_case()
CONFIGS = {
    "sph_taylor_bar_R2.5": ("sph", TAYLOR, ["discretisation.spacing=0.00128"], [0.5, 0.8, 1.0, 1.2, 1.4]),
    "sph_taylor_bar_R5": ("sph", TAYLOR, [], [0.8, 1.0, 1.2, 1.3, 1.4]),
    "fem_taylor_bar_R2.5": ("fem", TAYLOR, ["discretisation.spacing=0.00128"], [0.5, 0.8]),
    "fem_taylor_bar_R5": ("fem", TAYLOR, [], [0.5]),
    "sph_cylinder_0.08": ("sph", CYLINDER, [], [0.5, 0.8, 0.9, 0.95, 1.0, 1.1]),
    "sph_cylinder_0.04": ("sph", CYLINDER, ["discretisation.spacing=0.04"], [0.8, 0.9, 1.0]),
    "fem_cylinder_0.08": ("fem", CYLINDER, [], [0.5, 0.8]),
    "sph_elastic_bar_R2.5": ("sph", ELASTIC_BAR, ["discretisation.spacing=0.00128"], [0.5, 0.8, 1.0, 1.2, 1.4]),
    "sph_elastic_bar_R5": ("sph", ELASTIC_BAR, [], [0.8, 0.9, 1.0, 1.1, 1.2]),
}
QUICK = ["sph_taylor_bar_R2.5", "fem_taylor_bar_R2.5", "sph_cylinder_0.08", "fem_cylinder_0.08"]
METRICS = ["final_length_m", "impact_radius_m"]
METRIC_BOUND = 0.05  # a completed run whose headline metrics leave the smallest alpha's by > 5 % is unstable


def run(binary, solver, case, overrides, alpha, out_dir, threads, force):
    summary = os.path.join(out_dir, "summary.json")
    if force or not os.path.exists(summary):
        cmd = [binary, "run", case, "--solver", solver, "--quiet", "--threads", str(threads), "--out", out_dir,
               "--set", f"time.courant={alpha!r}", "--set", "output.vtu=false"]
        for o in overrides:
            cmd += ["--set", o]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode not in (0, 3):  # 3: unstable (a result of the sweep)
            sys.exit(f"state_courant_sweep: {' '.join(cmd)} failed ({r.returncode}):\n{r.stderr}")
    with open(summary) as f:
        return json.load(f)[solver]


def elastic_bar_case(out):
    """The elastic bar: cases/taylor_bar/case.toml with its [material] block replaced by copper's
    elastic constants (E = 117 GPa, nu = 0.35: mu = E / (2 (1 + nu)), K = E / (3 (1 - 2 nu))) under
    the neo-Hookean law; everything else (geometry, 227 m/s, wall, 80 us, kernel) the Taylor bar's."""
    with open(TAYLOR) as f:
        text = f.read()
    start = text.index("[material]")
    end = text.index("[initial]")
    E, nu = 117e9, 0.35
    material = (f"[material]\nmodel = \"neo_hookean\"\ndensity = 8930.0\n"
                f"shear_modulus = {E / (2 * (1 + nu))!r}\nbulk_modulus = {E / (3 * (1 - 2 * nu))!r}\n\n")
    text = text[:start] + material + text[end:]
    text = text.replace('name = "taylor_bar"', 'name = "elastic_bar"')
    path = os.path.join(out, "stability", "elastic_bar.toml")
    with open(path, "w") as f:
        f.write(text)
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--binary", default=os.path.join(SRC, "build", "bin", "sphfem"))
    ap.add_argument("--out", default=os.environ.get("OUTPUTS", os.path.join(SRC, "outputs")))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--energy-bound", type=float, default=0.1,
                    help="energy balance error above which a completed run counts as unstable (10 %%: a stable "
                         "Taylor bar run stays under 4 %%, README)")
    ap.add_argument("--only", nargs="*")
    ap.add_argument("--quick", action="store_true", help="R/2.5 and the 0.08 m cylinder only")
    ap.add_argument("--force", action="store_true")
    a = ap.parse_args()
    keys = a.only or (QUICK if a.quick else list(CONFIGS))
    path = os.path.join(a.out, "stability", "state_courant_sweep.json")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    try:
        with open(path) as f:
            results = json.load(f)
    except (OSError, ValueError):
        results = {}
    elastic_bar = elastic_bar_case(a.out)
    for key in keys:
        solver, case, overrides, alphas = CONFIGS[key]
        if case == ELASTIC_BAR:
            case = elastic_bar
        probes = []
        for alpha in alphas:
            d = os.path.join(a.out, "stability", "state_courant_runs", key, f"courant{alpha:g}")
            s = run(a.binary, solver, case, overrides, alpha, d, a.threads, a.force)
            balance = s.get("energy_balance_error_rel", s.get("energy_error_rel", float("nan")))
            stable = s.get("status") == "completed" and balance <= a.energy_bound
            p = {"courant": alpha, "stable": stable, "status": s.get("status"), "steps": s.get("n_steps"),
                 "dt_first_s": s.get("dt_s"), "dt_min_s": s.get("dt_min_s"), "dt_max_s": s.get("dt_max_s"),
                 "energy_balance_error_rel": balance, "energy_error_rel": s.get("energy_error_rel"),
                 "end_time_s": s.get("end_time_s"), "step_cpu_s": s.get("step_cpu_s"), "wall_s": s.get("wall_s"),
                 "message": s.get("error", "")}
            for m in METRICS:
                if m in s:
                    p[m] = s[m]
            probes.append(p)
            print(f"{key} alpha {alpha:g}: {p['status']}, {p['steps']} steps, dt {p['dt_min_s']:.3e}-"
                  f"{p['dt_max_s']:.3e} s, energy balance {balance:.3e}", flush=True)
        ref = probes[0]  # the smallest alpha
        for i, p in enumerate(probes[1:], start=1):
            off = [m for m in METRICS if m in ref and m in p and abs(p[m] / ref[m] - 1.0) > METRIC_BOUND]
            if p["stable"] and off:
                p["stable"] = False
                p["message"] = f"{', '.join(off)} off by more than {100 * METRIC_BOUND:g} % from alpha {ref['courant']:g}"
            # Held by the accuracy bound: a stable rule's steps fall as alpha grows (about 1 / alpha);
            # more steps than a smaller alpha took means the SPH strain-increment bound
            # (sph/stable_step.h) was cutting the step of a growing oscillation, which it then
            # bounds instead of stopping (energy still drifts: docs/method.md, Time step).
            fewest = min(q["steps"] for q in probes[:i] if q["steps"] is not None) if p["steps"] else None
            if p["stable"] and fewest is not None and p["steps"] > fewest:
                p["stable"] = False
                p["message"] = (f"{p['steps']} steps, more than the {fewest} of a smaller alpha: held by the "
                                "strain-increment bound (an oscillation growing)")
        stable = [p["courant"] for p in probes if p["stable"]]
        unstable = [p["courant"] for p in probes if not p["stable"]]
        name = "elastic_bar" if case == elastic_bar else os.path.basename(os.path.dirname(case))
        results[key] = {"solver": solver, "case": name, "overrides": overrides,
                        "rule": "state-based stable step every step (docs/method.md, Time step)",
                        "courant_stable": max([c for c in stable if not unstable or c < min(unstable)], default=0.0),
                        "courant_unstable": min(unstable) if unstable else None, "probes": probes}
        with open(path, "w") as f:
            json.dump(results, f, indent=1)
    print(f"state_courant_sweep: {path}")


if __name__ == "__main__":
    main()
