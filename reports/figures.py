"""Figures of the validation report (matplotlib, Agg backend; reads only JSON/CSV).

Conventions (style.md): simulations are solid lines (SPH) -- the FE reference is drawn dash-dot
with open markers so the two stay distinguishable in print and for colour-blind readers --,
analytic solutions dashed, experiments as markers; axes carry units; every figure's title or
caption carries its error metric.
"""
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import matplotlib.tri as mtri  # noqa: E402
import numpy as np  # noqa: E402

from report_data import finite, select  # noqa: E402

plt.rcParams.update({"font.size": 11, "axes.grid": True, "grid.alpha": 0.3, "savefig.dpi": 130,
                     "legend.fontsize": 9, "figure.constrained_layout.use": True})

SPH = dict(ls="-", lw=2.0)
FE = dict(ls="-.", lw=1.6, marker="s", mfc="none", ms=5)
SOLVER_STYLE = {"sph": SPH, "fem": FE, "sph_vs_fem": dict(ls="--", lw=1.6, marker="o", ms=5)}
SOLVER_LABEL = {"sph": "CSPH", "fem": "FE (Q1 hex)", "sph_vs_fem": "CSPH vs FE (same nodes)"}
TIME_COLOURS = ["#1b6ca8", "#d1495b", "#2e8b57", "#8e44ad", "#e67e22"]


def pct(x):
    """A fraction as a percentage with sensible digits."""
    v = 100.0 * x
    return f"{v:.2f} %" if v >= 0.01 else f"{v:.1e} %"


def _save(fig, path):
    fig.savefig(path)
    plt.close(fig)
    return path


def centrelines(cl, metrics, path, case_title):
    """Fig. 6 analogue: centreline x-pos against y-pos at the compare times, SPH against FE."""
    times = sorted(set(cl["time_s"]))
    has_fe = "fem_x_m" in cl
    fig, ax = plt.subplots(figsize=(7.0, 6.8))
    per_time = {round(t["time_s"], 9): t for t in (metrics or {}).get("centreline", {}).get("times", [])}
    for k, t in enumerate(times):
        rows = select(cl, time_s=t)
        c = TIME_COLOURS[k % len(TIME_COLOURS)]
        ax.plot(rows["sph_x_m"], rows["sph_y_m"], color=c, label=f"CSPH, t = {t:g} s", **SPH)
        if has_fe:
            m = per_time.get(round(t, 9), {})
            err = f" (max {pct(m['max_rel_length'])} L)" if finite(m.get("max_rel_length")) else ""
            ax.plot(rows["fem_x_m"], rows["fem_y_m"], color=c, markevery=max(1, len(rows["fem_x_m"]) // 12),
                    label=f"FE, t = {t:g} s{err}", **FE)
    ax.set_xlabel("x-pos (m)")
    ax.set_ylabel("y-pos (m)")
    ax.set_aspect("equal", adjustable="datalim")
    if has_fe and metrics and "centreline" in metrics and finite(metrics["centreline"].get("max_rel_length")):
        sub = (f"max centreline distance {pct(metrics['centreline']['max_rel_length'])} of L, "
               f"RMS {pct(metrics['centreline']['rms_rel_length'])} of L (L = {metrics.get('length_m', 0):g} m)")
    else:
        sub = "FE reference not run: CSPH only"
    ax.set_title(f"{case_title}: centreline, CSPH vs FE\n{sub}", fontsize=11)
    ax.legend(loc="upper left", ncol=1)
    return _save(fig, path)


def tip_history(tip, metrics, path, case_title):
    """Tip displacement against time: the component that moves most (x for the cylinder, y for the
    Taylor bar), SPH against FE."""
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    t = tip["time_s"]
    comp = max("xyz", key=lambda c: max(abs(v) for v in tip[f"sph_tip_{c}_m"]))
    ax.plot(t, tip[f"sph_tip_{comp}_m"], color="C0", label="CSPH", **SPH)
    if f"fem_tip_{comp}_m" in tip:
        ax.plot(t, tip[f"fem_tip_{comp}_m"], color="C3", markevery=max(1, len(t) // 15), label="FE", **FE)
        th = (metrics or {}).get("tip_history", {})
        sub = (f"max |u_SPH - u_FE| = {th.get('max_distance_m', float('nan')):.3g} m "
               f"({pct(th.get('max_rel', float('nan')))} of max |u_FE|)")
    else:
        sub = "FE reference not run"
    small = max(t) < 1e-3
    if small:
        ax.lines[0].set_xdata(np.array(t) * 1e6)
        for line in ax.lines[1:]:
            line.set_xdata(np.array(t) * 1e6)
        ax.relim()
        ax.autoscale_view()
    ax.set_xlabel("time t (µs)" if small else "time t (s)")
    ax.set_ylabel(f"tip displacement u_{comp} (m)")
    ax.set_title(f"{case_title}: tip displacement\n{sub}", fontsize=11)
    ax.legend()
    return _save(fig, path)


def midplane(mp, field, path, title, unit, label):
    """Fig. 4 analogue: a scalar field on the mid-plane section, SPH beside FE at the same times,
    one colour scale for all panels."""
    times = sorted(set(mp["time_s"]))
    solvers = [s for s in ("sph", "fem") if f"{s}_{field}" in mp]
    vals = [v for s in solvers for v in mp[f"{s}_{field}"] if finite(v)]
    vmin, vmax = (min(vals), max(vals)) if vals else (0.0, 1.0)
    if vmax <= vmin:
        vmax = vmin + 1e-12
    fig, axes = plt.subplots(len(solvers), len(times), figsize=(3.0 * len(times) + 1.2, 3.6 * len(solvers)),
                             squeeze=False, sharex=True, sharey=True)
    mappable = None
    errors = []
    # Small bodies (the Taylor bar) are drawn in mm so the tick labels stay legible.
    extent = max(max(mp["Y_m"]) - min(mp["Y_m"]), max(mp["X_m"]) - min(mp["X_m"]))
    scale, unit_len = (1e3, "mm") if extent < 0.1 else (1.0, "m")
    for j, t in enumerate(times):
        rows = select(mp, time_s=t)
        X, Y = np.array(rows["X_m"]), np.array(rows["Y_m"])
        tri_ref = mtri.Triangulation(X, Y)  # topology from the reference section (convex: no bridging)
        for i, s in enumerate(solvers):
            ax = axes[i][j]
            tri = mtri.Triangulation(scale * np.array(rows[f"{s}_x_m"]), scale * np.array(rows[f"{s}_y_m"]),
                                     tri_ref.triangles)
            mappable = ax.tripcolor(tri, np.array(rows[f"{s}_{field}"]), shading="gouraud", vmin=vmin, vmax=vmax,
                                    cmap="viridis")
            ax.set_aspect("equal")
            ax.set_title(f"{SOLVER_LABEL[s]}, t = {t * 1e6:g} µs" if t < 1e-3 else f"{SOLVER_LABEL[s]}, t = {t:g} s",
                         fontsize=10)
            if i == len(solvers) - 1:
                ax.set_xlabel(f"x ({unit_len})")
            if j == 0:
                ax.set_ylabel(f"y ({unit_len})")
        if len(solvers) == 2:
            a, b = np.array(rows[f"sph_{field}"]), np.array(rows[f"fem_{field}"])
            if np.max(np.abs(b)) > 0:
                errors.append(np.max(np.abs(a - b)) / np.max(np.abs(b)))
    fig.colorbar(mappable, ax=axes, label=f"{label} ({unit})" if unit else label, shrink=0.85)
    sub = (f"max mid-plane |SPH - FE| = {pct(max(errors))} of max FE value" if errors
           else "FE reference not run")
    fig.suptitle(f"{title}\n{sub}", fontsize=11)
    return _save(fig, path)


def _spacing_ticks(ax, errors_csv):
    """Label the x axis at the study's spacings only (log axes otherwise crowd their minor labels)."""
    hs = sorted(set(errors_csv["spacing_m"]))
    ax.set_xticks(hs)
    ax.set_xticklabels([f"{h:g}" for h in hs])
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())


def convergence(conv, errors_csv, metric_keys, path, title):
    """Log-log error against spacing per solver with the least-squares slope of the finest levels."""
    fig, axes = plt.subplots(1, len(metric_keys), figsize=(4.6 * len(metric_keys), 4.2), squeeze=False)
    orders = conv.get("orders", {})
    for ax, (key, label) in zip(axes[0], metric_keys):
        for s in ("sph", "fem", "sph_vs_fem"):
            rows = select(errors_csv, solver=s, metric=key)
            if not rows["_rows"]:
                continue
            h, e = np.array(rows["spacing_m"]), np.array(rows["error"])
            ok = e > 0
            if not ok.any():
                continue
            o = orders.get(s, {}).get(key, {}).get("order")
            lab = SOLVER_LABEL[s] + (f" (slope {o:.2f})" if finite(o) else "")
            st = dict(SOLVER_STYLE[s])
            st.setdefault("marker", "o")
            line, = ax.loglog(h[ok], e[ok], label=lab, **st)
            if finite(o) and ok.sum() >= 2:
                hs = np.sort(h[ok])[:3]
                es = e[ok][np.argsort(h[ok])][:3]
                c = np.exp(np.mean(np.log(es) - o * np.log(hs)))
                hh = np.array([hs.min() * 0.8, hs.max() * 1.25])
                ax.loglog(hh, c * hh ** o, ls=":", color=line.get_color(), lw=1.2)
        ax.set_xlabel("node spacing h (m)")
        ax.set_ylabel(label)
        _spacing_ticks(ax, errors_csv)
        ax.set_title(key, fontsize=10)
        ax.legend(fontsize=8)
    ref = conv.get("reference", {}).get("note", "")
    fig.suptitle(f"{title}\n{ref}; dotted: least-squares fit over the finest three levels", fontsize=10)
    return _save(fig, path)


def runtime_vs_error(conv, errors_csv, key, label, path, title):
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for s in ("sph", "fem"):
        rows = select(errors_csv, solver=s, metric=key)
        if not rows["_rows"]:
            continue
        w, e, h = np.array(rows["wall_s"]), np.array(rows["error"]), np.array(rows["spacing_m"])
        ok = (e > 0) & (w > 0)
        if not ok.any():
            continue
        ax.loglog(w[ok], e[ok], label=SOLVER_LABEL[s], **dict(SOLVER_STYLE[s], marker=SOLVER_STYLE[s].get("marker", "o")))
        for wi, ei, hi in zip(w[ok], e[ok], h[ok]):
            ax.annotate(f"h = {hi:g} m", (wi, ei), textcoords="offset points", xytext=(5, 4), fontsize=8)
    machine = ""
    for r in conv.get("runs", []):
        machine = r.get("machine", machine)
    ax.margins(x=0.2, y=0.15)
    ax.set_xlabel("wall-clock time of the run (s)")
    ax.set_ylabel(label)
    ax.set_title(f"{title}: run time against error\n{machine}", fontsize=9)
    ax.legend()
    return _save(fig, path)


def conservation(histories, summary, path, title):
    """Energy (components and relative error) and momentum against time for each solver."""
    fig, axes = plt.subplots(2, 2, figsize=(11.0, 7.2))
    for s, h in histories.items():
        st = SOLVER_STYLE[s]
        t = np.array(h["time_s"])
        E = np.array(h["total_J"])
        E0 = E[0] if E[0] != 0 else 1.0
        mark = max(1, len(t) // 15)
        axes[0][0].plot(t, h["kinetic_J"], color="C0", markevery=mark, label=f"{SOLVER_LABEL[s]} kinetic", **st)
        axes[0][0].plot(t, h["strain_J"], color="C1", markevery=mark, label=f"{SOLVER_LABEL[s]} strain", **st)
        if max(abs(v) for v in h["plastic_dissipation_J"]) > 0:
            axes[0][0].plot(t, h["plastic_dissipation_J"], color="C4", markevery=mark,
                            label=f"{SOLVER_LABEL[s]} plastic", **st)
        axes[0][0].plot(t, E, color="k", markevery=mark, label=f"{SOLVER_LABEL[s]} total", **st)
        err = summary.get(s, {}).get("energy_error_rel", float("nan"))
        axes[0][1].plot(t, (E - E[0]) / abs(E0), color="C2" if s == "sph" else "C3", markevery=mark,
                        label=f"{SOLVER_LABEL[s]} (max {err:.2e})", **st)
        axes[1][0].plot(t, h["momentum_x_kg_m_s"], color="C0", markevery=mark, label=f"{SOLVER_LABEL[s]} p_x", **st)
        axes[1][0].plot(t, h["momentum_y_kg_m_s"], color="C1", markevery=mark, label=f"{SOLVER_LABEL[s]} p_y", **st)
        axes[1][1].plot(t, h["angular_momentum_z_kg_m2_s"], color="C5", markevery=mark,
                        label=f"{SOLVER_LABEL[s]} L_z", **st)
    axes[0][0].set_ylabel("energy (J)")
    axes[0][1].set_ylabel("(E(t) - E(0)) / E(0)  (-)")
    axes[1][0].set_ylabel("linear momentum (kg m/s)")
    axes[1][1].set_ylabel("angular momentum L_z (kg m²/s)")
    for ax in axes.flat:
        ax.set_xlabel("time t (s)")
        ax.legend(fontsize=7.5, ncol=2, loc="best", framealpha=0.7)
    axes[0][1].set_title("total energy error (leap-frog: bounded, no drift)", fontsize=10)
    axes[1][0].set_title("momentum (changes only through the fixed base)", fontsize=10)
    fig.suptitle(title, fontsize=11)
    return _save(fig, path)


def not_run_png(path, text):
    fig, ax = plt.subplots(figsize=(5, 1.6))
    ax.axis("off")
    ax.text(0.5, 0.5, text, ha="center", va="center", fontsize=12)
    return _save(fig, path)
