"""Stability figures of the validation report (issue 7 item 4; matplotlib Agg; reads only JSON).

    make_stability_figures(outputs_dir, figures_dir) -> [(title, png_path, caption), ...]

Reads outputs_dir/stability/{state_courant_sweep,courant_sweep,long_run,tension,jitter,hourglass}.json,
written by scripts/state_courant_sweep.py (the state-based stable step's sweeps, issue 13) and the
Stability* tests (tests/verification/test_stability.cpp, tests/verification/fem_stability.cpp,
tests/heavy/test_stability_study.cpp) through scripts/stability.sh. A missing file gives no figure;
a figure whose data is missing is skipped. Captions are plain text (the page escapes them) and
carry each figure's numbers. Style (docs/style.md): simulations solid, bounds/analytic dashed.
"""
import json
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

plt.rcParams.update({"font.size": 11, "axes.grid": True, "grid.alpha": 0.3, "savefig.dpi": 130,
                     "legend.fontsize": 9, "figure.constrained_layout.use": True})

COLOURS = ["#1b6ca8", "#d1495b", "#2e8b57", "#8e44ad", "#e67e22", "#555555"]


def _load(outputs_dir, name):
    path = os.path.join(outputs_dir, "stability", name + ".json")
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def _save(fig, figures_dir, name):
    os.makedirs(figures_dir, exist_ok=True)
    path = os.path.join(figures_dir, name)
    fig.savefig(path)
    plt.close(fig)
    return path


def _label(key, entry):
    solver = {"sph": "CSPH", "fem": "FE Q1"}.get(entry.get("solver"), entry.get("solver", "?"))
    case = entry.get("case", key)
    case = {"box": "cantilever 2-D", "oscillating_cylinder": "cylinder 3-D", "taylor_bar": "Taylor bar"}.get(case, case)
    hg = entry.get("hourglass_coefficient", 0.0) or 0.0
    extra = f", hourglass {hg:g}" if hg else ""
    return f"{solver} {case} dx={entry.get('spacing_m', float('nan')):g} m{extra}"


def courant_figure(data, figures_dir):
    """Energy error of every probe against its Courant number; unstable probes at the top."""
    keys = [k for k in sorted(data) if data[k].get("probes")]
    if not keys:
        return None
    fig, ax = plt.subplots(figsize=(7.5, 4.6))
    rows = []
    top = 1.0
    for i, k in enumerate(keys):
        e = data[k]
        c = COLOURS[i % len(COLOURS)]
        st = sorted((p["courant"], max(p["energy_error_rel"], 1e-8)) for p in e["probes"] if p["stable"])
        un = sorted(p["courant"] for p in e["probes"] if not p["stable"])
        if st:
            ax.semilogy([s[0] for s in st], [s[1] for s in st], "-o", color=c, ms=4, label=_label(k, e))
        if un:
            ax.semilogy(un, [top] * len(un), "x", color=c, ms=7)
        ax.axvline(e["courant_stable"], color=c, ls=":", lw=1)
        lin = e.get("courant_linear") or e.get("courant_linear_reference")
        notes = []
        if lin:
            notes.append(f"linearised {lin:.3f}")
        if e.get("courant_element_bound"):
            notes.append(f"element-eigenvalue bound {e['courant_element_bound']:.3f}")
        if e.get("courant_bulk_bound") and e.get("dimension") == 2:
            notes.append(f"bulk-lattice bound {e['courant_bulk_bound']:.2f}")
        if e.get("courant_hourglass_bound") and e.get("hourglass_coefficient", 0) >= 1:
            notes.append(f"checkerboard bound {e['courant_hourglass_bound']:.3f}")
        rows.append(f"{_label(k, e)}: limit {e['courant_stable']:.3f}-{e['courant_unstable']:.3f}"
                    + (f" ({', '.join(notes)})" if notes else ""))
    ax.set_xlabel("Courant number alpha = dt c / l_min [-] (fixed step, reference state)")
    ax.set_ylabel("max |E - E0| / E0 (x: unstable)")
    ax.set_title("Courant-number sweep (fixed time.step, bisection)")
    ax.legend(loc="lower right")
    png = _save(fig, figures_dir, "stability_courant.png")
    caption = ("Bisection on a fixed time step. Unstable: InstabilityError or energy error > bound; dotted lines "
               "mark the largest stable Courant number. " + "; ".join(rows) + ".")
    return ("Stable Courant number per solver and case", png, caption)


def state_courant_figure(data, figures_dir):
    """The sweeps that fix each solver's default safety factor (scripts/state_courant_sweep.py): steps
    and energy balance against alpha, unstable runs marked, the defaults as vertical lines."""
    keys = [k for k in sorted(data or {}) if data[k].get("probes")]
    if not keys:
        return None
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10.5, 4.4))
    rows = []
    for i, k in enumerate(keys):
        e = data[k]
        c = COLOURS[i % len(COLOURS)]
        st = sorted((p["courant"], p["steps"], max(p["energy_balance_error_rel"], 1e-8)) for p in e["probes"]
                    if p["stable"])
        un = sorted(p["courant"] for p in e["probes"] if not p["stable"])
        if st:
            ax.semilogy([x[0] for x in st], [x[1] for x in st], "-o", color=c, ms=4, label=k)
            bx.semilogy([x[0] for x in st], [x[2] for x in st], "-o", color=c, ms=4, label=k)
        if un:
            bx.semilogy(un, [1.0] * len(un), "x", color=c, ms=7)
        lim = f"stable to {e['courant_stable']:g}" + (f", unstable at {e['courant_unstable']:g}"
                                                       if e.get("courant_unstable") else " (all probed stable)")
        rows.append(f"{k}: {lim}")
    for a in (ax, bx):
        a.axvline(0.8, color="k", ls="--", lw=1, label="SPH default 0.8")
        a.axvline(0.5, color="k", ls=":", lw=1, label="FE default 0.5")
        a.set_xlabel("safety factor alpha (time.courant) [-]")
    ax.set_ylabel("steps to time.end")
    bx.set_ylabel("energy balance error (x: unstable)")
    ax.legend(fontsize=8)
    ax.set_title("State-based stable step: cost")
    bx.set_title("... and stability")
    png = _save(fig, figures_dir, "stability_state_courant.png")
    caption = ("Each solver takes dt = alpha x (its stable step of the current state) every step: SPH "
               "alpha beta h0 / sqrt(max_a w_a c_L,a^2) with per-particle operator weights w_a, FE alpha min_e l_e / c_e "
               "(docs/method.md, Time step). Whole runs of "
               "shipped cases; unstable = stopped (det F <= 0, energy blow-up) or energy balance above 10 %. "
               + "; ".join(rows) + ".")
    return ("Courant sweeps of the state-based stable step (the solvers' default safety factors)", png, caption)


def long_run_figure(data, figures_dir):
    e = (data or {}).get("cantilever_2d_100_periods")
    if not e or not e.get("time_s"):
        return None
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    ax.plot(e["time_s"], [1e5 * x for x in e["energy_error_rel"]], "-", lw=0.8, color=COLOURS[0], label="CSPH")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("(E - E0) / E0 [1e-5]")
    ax.set_title(f"Energy error over {e['periods']:.0f} periods (2-D cantilever, Courant {e['courant']:g})")
    ax.legend()
    png = _save(fig, figures_dir, "stability_long_run.png")
    caption = (f"Leap-frog energy error over {e['periods']:.0f} periods ({e['steps']} steps, dx {e['spacing_m']:g} m): "
               f"first 10 periods max {e['first10_max_energy_error_rel']:.2e} (mean {e['first10_mean_energy_error_rel']:.2e}), "
               f"last 10 periods max {e['last10_max_energy_error_rel']:.2e} (mean {e['last10_mean_energy_error_rel']:.2e}): "
               "bounded, no secular drift.")
    return ("Long run: 100 periods", png, caption)


def tension_figure(data, figures_dir):
    if not data:
        return None
    keys = [k for k in ("tension_wendland_c2", "tension_cubic_spline", "compression_wendland_c2") if k in data]
    if not keys:
        return None
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    rows = []
    for i, k in enumerate(keys):
        e = data[k]
        s = e.get("series") or {}
        c = COLOURS[i % len(COLOURS)]
        name = k.replace("_", " ")
        if s.get("time_s"):
            t = [1e3 * x for x in s["time_s"]]
            ax.plot(t, s["ul_min_distance_ratio"], "-", color=c, lw=2, label=f"UL plain SPH, {name}")
            ax.plot(t, s["tl_min_distance_ratio"], "-.", color=c, lw=1.5, label=f"TL corrected, {name}")
            ax.plot(t, s["tl_min_singular_F"], ":", color=c, lw=1, label=f"affine min sigma(F), {name}")
        rows.append(f"{name} (rate {e['strain_rate_1_s']:g}/s, centre strain {e['centre_strain_yy']:.2f}): "
                    f"min distance / dx UL {e['ul_min_distance_ratio']:.3g}, TL {e['tl_min_distance_ratio']:.3f} "
                    f"(affine {e['tl_min_singular_F']:.3f}); stress spread UL {e['ul_stress_spread_rel']:.2f}, "
                    f"TL {e['tl_stress_spread_rel']:.2f}")
    ax.set_xlabel("time [ms]")
    ax.set_ylabel("min inter-particle distance / dx")
    ax.set_ylim(0, 1.05)
    ax.set_title("Bar in strong tension: tensile instability (Swegle et al. 1995)")
    ax.legend(fontsize=7, loc="lower left")
    png = _save(fig, figures_dir, "stability_tension.png")
    caption = "; ".join(rows) + "."
    return ("Tensile instability: updated-Lagrangian plain SPH against total-Lagrangian corrected SPH", png, caption)


def jitter_figure(data, figures_dir):
    e = (data or {}).get("cantilever_2d")
    if not e or not e.get("time_s"):
        return None
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    t = e["time_s"]
    ax.plot(t, e["regular_tip_x_m"], "-", color="k", lw=2, label="regular cloud")
    rows = []
    for i, j in enumerate(e.get("jittered", [])):
        ax.plot(t[:len(j["tip_x_m"])], j["tip_x_m"], "-", color=COLOURS[i % len(COLOURS)], lw=1.2,
                label=f"jitter {j['jitter']:g}, seed {j['seed']}")
        rows.append(f"seed {j['seed']}: period {100 * j['period_deviation_rel']:.1f} % off, first-period tip deviation "
                    f"{100 * j['tip_deviation_first_period_rel']:.0f} % of the amplitude (bound "
                    f"{100 * j['tip_deviation_bound_rel']:.0f} %), energy error {j['energy_error_rel']:.1e}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tip displacement x [m]")
    ax.set_title(f"Jittered initial positions (dx {e['spacing_m']:g} m)")
    ax.legend()
    png = _save(fig, figures_dir, "stability_jitter.png")
    caption = (f"Regular-cloud discretisation error estimate |q(2dx) - q(dx)|: period {100 * e['eps_period']:.1f} %, "
               f"amplitude {100 * e['eps_amplitude']:.1f} %. " + "; ".join(rows) + ".")
    res = data.get("uniform_stress_residual")
    if res:
        caption += " Uniform-stress force residual (integration constraint) " + ", ".join(
            f"{k.replace('_', ' ')}: {v['interior_force_residual_rel']:.2g}" for k, v in sorted(res.items())) + "."
    study = data.get("resolution_study")
    if study:
        caption += " Resolution study, mean |dT/T| (no control / hourglass 1): " + ", ".join(
            f"dx {lv['spacing_m']:g}: {100 * lv['alpha_0']['mean_abs_deviation_rel']:.1f} % / "
            f"{100 * lv['alpha_1']['mean_abs_deviation_rel']:.1f} %" for lv in study["resolutions"]) + "."
    return ("Randomly perturbed initial positions", png, caption)


def hourglass_figures(data, figures_dir):
    out = []
    if not data:
        return out
    dyn = data.get("dynamic_checkerboard")
    if dyn and "alpha_0" in dyn and "alpha_1" in dyn:
        fig, ax = plt.subplots(figsize=(7.5, 3.8))
        for i, k in enumerate(("alpha_0", "alpha_1")):
            e = dyn[k]
            ax.plot([1e3 * x for x in e["time_s"]], [1e6 * x for x in e["modal_displacement_m"]], "-",
                    color=COLOURS[i], lw=1.5, label=f"hourglass coefficient {k.split('_')[1]}")
        a1 = dyn["alpha_1"]
        ax.set_xlabel("time [ms]")
        ax.set_ylabel("checkerboard displacement [um]")
        ax.set_title("Checkerboard (zero-energy) mode on a free box")
        ax.legend()
        png = _save(fig, figures_dir, "stability_hourglass_mode.png")
        caption = (f"Mass-weighted projection of the displacement on the checkerboard pattern. Without control it "
                   f"drifts to {1e6 * dyn['alpha_0']['max_modal_displacement_m']:.0f} um "
                   f"({dyn['amplitude_ratio_uncontrolled_over_controlled']:.0f}x the controlled amplitude); with "
                   f"coefficient 1 it oscillates at {a1.get('omega_measured_rad_s', float('nan')):.0f} rad/s "
                   f"(lattice formula {a1['omega_hg_rad_s']:.0f} rad/s).")
        st = data.get("static_checkerboard")
        if st:
            caption += (f" Static: interior force of the imposed checkerboard {st['alpha_0']['interior_max_acc_m_s2']:.1e} "
                        f"m/s^2 without control (boundary {st['alpha_0']['boundary_max_acc_m_s2']:.1f}); with control "
                        f"{st['alpha_1']['interior_rel_error_vs_lattice_formula']:.1e} relative to the formula.")
        out.append(("Hourglass mode and its control", png, caption))
    acc = data.get("cantilever_accuracy")
    if acc and acc.get("time_s"):
        fig, ax = plt.subplots(figsize=(7.5, 3.8))
        t = acc["time_s"]
        ax.plot(t, acc["plain_tip_x_m"], "-", color="k", lw=2, label="no control")
        rows = []
        for i, c in enumerate(acc.get("controlled", [])):
            ax.plot(t[:len(c["tip_x_m"])], c["tip_x_m"], "-", color=COLOURS[i % len(COLOURS)], lw=1.2,
                    label=f"hourglass {c['alpha']:g}")
            rows.append(f"coefficient {c['alpha']:g}: period {100 * c['period_change_rel']:+.2f} %, first maximum "
                        f"{100 * c['amplitude_change_rel']:+.2f} % (bound {100 * c['bound_rel']:.2f} %), energy error "
                        f"K+U {c['energy_error_K_U']:.1e}, with penalty energy {c['energy_error_K_U_Phi']:.1e}")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("tip displacement x [m]")
        ax.set_title(f"Hourglass control: effect on the cantilever (dx {acc['spacing_m']:g} m)")
        ax.legend()
        png = _save(fig, figures_dir, "stability_hourglass_accuracy.png")
        caption = "; ".join(rows) + "."
        res = data.get("accuracy_vs_resolution")
        if res:
            caption += " Period change with coefficient 1 against dx: " + ", ".join(
                f"{r['spacing_m']:g} m: {100 * r['period_change_rel']:+.2f} %" for r in res["resolutions"]) + "."
        mom = data.get("momentum_2d")
        if mom:
            caption += (f" Momentum drift with control: {mom['momentum_drift_rel']:.1e} (linear), "
                        f"{mom['angular_momentum_drift_rel']:.1e} (angular).")
        out.append(("Hourglass control: accuracy", png, caption))
    return out


def make_stability_figures(outputs_dir, figures_dir):
    """The stability section's figures: a list of (title, png_path, caption)."""
    items = []
    for f in (lambda: state_courant_figure(_load(outputs_dir, "state_courant_sweep"), figures_dir),
              lambda: courant_figure(_load(outputs_dir, "courant_sweep") or {}, figures_dir),
              lambda: long_run_figure(_load(outputs_dir, "long_run"), figures_dir),
              lambda: tension_figure(_load(outputs_dir, "tension"), figures_dir),
              lambda: jitter_figure(_load(outputs_dir, "jitter"), figures_dir)):
        item = f()
        if item:
            items.append(item)
    items.extend(hourglass_figures(_load(outputs_dir, "hourglass"), figures_dir))
    return items


if __name__ == "__main__":
    import sys

    outputs = sys.argv[1] if len(sys.argv) > 1 else "outputs"
    figs = sys.argv[2] if len(sys.argv) > 2 else os.path.join("reports", "out", "figures")
    for title, png, caption in make_stability_figures(outputs, figs):
        print(f"{title}: {png}\n  {caption}")
