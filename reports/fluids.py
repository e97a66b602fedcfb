"""Fluid figures of the report (issue 6): dam-break free surfaces at several times (Bonet et al.
2004, Fig. 7 style), the 2-D surge front against Martin & Moyce (1952) with the RMS deviation on the
plot, and, when their outputs exist, the hydrostatic, Poiseuille and Taylor-Green checks.

Reads only JSON/CSV: OUT/<case>/summary.json ("sph" entry), OUT/<case>/sph/history.csv and
OUT/<case>/sph/snapshots/positions_NN.csv, and cases/dam_break_2d/martin_moyce_1952.csv.

    make_fluid_figures(outputs_dir, figures_dir) -> [(title, png_path, caption), ...]
"""
import csv
import json
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
MARTIN_MOYCE = os.path.join(HERE, "..", "cases", "dam_break_2d", "martin_moyce_1952.csv")


def _summary(outputs_dir, case):
    path = os.path.join(outputs_dir, case, "summary.json")
    if not os.path.isfile(path):
        return None
    with open(path) as f:
        j = json.load(f)
    return j.get("sph")


def _history(outputs_dir, case):
    path = os.path.join(outputs_dir, case, "sph", "history.csv")
    if not os.path.isfile(path):
        return None
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]} if rows else None


def _snapshot(outputs_dir, case, entry):
    path = os.path.join(outputs_dir, case, entry["file"])
    if not os.path.isfile(path):
        return None
    return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def martin_moyce():
    """{series a [inch]: (T, Z/a)} from the experimental data file."""
    series = {}
    with open(MARTIN_MOYCE) as f:
        for line in f:
            if line.startswith("#") or line.startswith("series") or not line.strip():
                continue
            a, T, Z = (float(v) for v in line.split(","))
            series.setdefault(a, ([], []))
            series[a][0].append(T)
            series[a][1].append(Z)
    return {a: (np.array(T), np.array(Z)) for a, (T, Z) in series.items()}


def surge_front_rms(T_sph, Z_sph, exp, z_max=4.0):
    """RMS of SPH Z/a (interpolated at the experimental T) minus experiment, over the experimental
    points before the wall impact (Z/a < z_max) and within the simulated time."""
    dev = []
    for T, Z in exp.values():
        keep = (Z < z_max) & (T <= T_sph[-1])
        dev.extend(np.interp(T[keep], T_sph, Z_sph) - Z[keep])
    dev = np.array(dev)
    return (math.sqrt(float(np.mean(dev ** 2))) if dev.size else float("nan")), dev.size


def _surge_front_figure(outputs_dir, figures_dir):
    s = _summary(outputs_dir, "dam_break_2d")
    h = _history(outputs_dir, "dam_break_2d")
    if s is None or h is None or "surge_front_m" not in h:
        return None
    an = s["analysis"]
    a, g, x0 = an["column_width_m"], an["gravity_m_s2"], an.get("column_origin_x_m", 0.0)
    T = h["time_s"] * math.sqrt(2.0 * g / a)
    Z = (h["surge_front_m"] - x0) / a
    exp = martin_moyce()
    rms, npts = surge_front_rms(T, Z, exp)
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    ax.plot(T, Z, "-", color="C0", lw=1.8, label="SPH (dx = a/%d)" % round(a / s["spacing_m"]))
    for (size, (Te, Ze)), mk in zip(sorted(exp.items()), ("o", "s")):
        ax.plot(Te, Ze, mk, mfc="none", color="k", label='Martin & Moyce 1952, a = %g in' % size)
    ext = _external_surge_fronts(ax, outputs_dir)
    tank = an["tank_length_m"] / a
    ax.axhline(tank, color="0.6", ls=":", lw=1)
    t_max = max(4.0, min(T[-1], 8.0))
    ax.text(0.98 * t_max, tank + 0.05, "right wall", color="0.4", fontsize=8, ha="right")  # clear of the legend
    ax.set_xlim(0, t_max)
    ax.set_ylim(1.0, tank + 0.8)
    ax.set_xlabel(r"$T = t\,\sqrt{2g/a}$")
    ax.set_ylabel(r"surge front $Z/a$")
    ax.set_title("2-D dam break: surge front")
    ax.text(0.97, 0.05, "RMS deviation of Z/a = %.3f\n(%d points, Z/a < 4)" % (rms, npts), transform=ax.transAxes,
            ha="right", va="bottom", fontsize=9, bbox=dict(fc="w", ec="0.7"))
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    path = os.path.join(figures_dir, "fluid_surge_front.png")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    caption = ("Surge front Z/a of the 2-D dam break (a = %.3f m, column a x 2a) against the experiments of "
               "Martin & Moyce (1952, Fig. 3). RMS deviation %.3f over the %d experimental points before the "
               "front reaches the right wall; numerical fronts lead the experiment early on, whose release was not "
               "instantaneous." % (a, rms, npts))
    if ext:
        caption += " External result sets (dotted, triangles; scored by sphfem score, front corrected by the half " \
                   "spacing): " + "; ".join("%s (external) RMS %.3f" % e for e in ext) + "."
    return ("Dam break: surge front against Martin & Moyce", path, caption)


def _external_surge_fronts(ax, outputs_dir):
    """Draws the scored external sets of dam_break_2d (reports/external.py); [(code, RMS)]."""
    try:
        import external
    except ImportError:
        return []
    out = []
    for j, (code, T, Z, s) in enumerate(external.surge_front_sets(outputs_dir)):
        ax.plot(T, Z, color="C%d" % (j + 1), label="%s (external)" % code, **external.EXTERNAL)
        out.append((code, s.get("surge_front", {}).get("rms_Z_over_a") or float("nan")))
    return out


def _panels_2d(outputs_dir, figures_dir):
    s = _summary(outputs_dir, "dam_break_2d")
    if s is None:
        return None
    snaps = s["analysis"].get("snapshots", [])
    data = [(e["time_s"], _snapshot(outputs_dir, "dam_break_2d", e)) for e in snaps]
    data = [(t, d) for t, d in data if d is not None]
    if not data:
        return None
    an = s["analysis"]
    a, g = an["column_width_m"], an["gravity_m_s2"]
    L = an["tank_length_m"]
    n = len(data)
    cols = min(n, 4)
    rows = int(math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3.2 * rows), squeeze=False, constrained_layout=True)
    pmax = max(np.percentile(d[:, 5], 99) for _, d in data) or 1.0
    for k, (t, d) in enumerate(data):
        ax = axes[k // cols][k % cols]
        sc = ax.scatter(d[:, 1] / a, d[:, 2] / a, c=d[:, 5], s=1.0, cmap="viridis", vmin=0, vmax=pmax, lw=0)
        ax.set_xlim(0, L / a)
        ax.set_ylim(0, 4.0)
        ax.set_aspect("equal")
        ax.set_title("t = %.2f s (T = %.2f)" % (t, t * math.sqrt(2 * g / a)), fontsize=9)
        ax.tick_params(labelsize=7)
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].axis("off")
    fig.colorbar(sc, ax=axes, shrink=0.8, label="pressure [Pa]")
    path = os.path.join(figures_dir, "fluid_dam_break_2d_panels.png")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return ("Dam break (2-D): free surface at several times", path,
            "Fluid particles of the 2-D dam break (x/a, y/a) coloured by pressure at the snapshot times: collapse, "
            "surge along the floor, impact on the right wall and run-up (cf. Bonet et al. 2004, Fig. 7).")


def _panels_3d(outputs_dir, figures_dir):
    s = _summary(outputs_dir, "dam_break_cylinder")
    if s is None:
        return None
    an = s["analysis"]
    data = [(e["time_s"], _snapshot(outputs_dir, "dam_break_cylinder", e)) for e in an.get("snapshots", [])]
    data = [(t, d) for t, d in data if d is not None]
    if not data:
        return None
    n = len(data)
    fig, axes = plt.subplots(n, 2, figsize=(9.0, 1.9 * n), squeeze=False,
                             gridspec_kw={"width_ratios": [1.6, 1.6]})
    L, W = an["tank_length_m"], an.get("tank_width_m", 1.0)
    for k, (t, d) in enumerate(data):
        side, top = axes[k][0], axes[k][1]
        order = np.argsort(d[:, 3])
        side.scatter(d[order, 1], d[order, 2], c=d[order, 4], s=0.8, cmap="viridis", vmin=0.0,
                     vmax=2.0 * math.sqrt(an["gravity_m_s2"] * an.get("column_height_m", 0.3)), lw=0)
        side.set_xlim(0, L)
        side.set_ylim(0, 0.6)
        side.set_aspect("equal")
        side.set_ylabel("t = %.2f s\ny [m]" % t, fontsize=8)
        order = np.argsort(d[:, 2])
        top.scatter(d[order, 1], d[order, 3], c=d[order, 2], s=0.8, cmap="viridis", vmin=0.0,
                    vmax=an.get("column_height_m", 0.3), lw=0)
        if an.get("cylinder"):
            cx, cz = an["cylinder_centre_m"]
            top.add_patch(plt.Circle((cx, cz), an["cylinder_radius_m"], color="0.3"))
            side.axvspan(cx - an["cylinder_radius_m"], cx + an["cylinder_radius_m"], color="0.85", zorder=-1)
        top.set_xlim(0, L)
        top.set_ylim(0, W)
        top.set_aspect("equal")
        for ax in (side, top):
            ax.tick_params(labelsize=7)
    axes[0][0].set_title("side view (colour: speed)", fontsize=9)
    axes[0][1].set_title("top view (colour: height)", fontsize=9)
    axes[-1][0].set_xlabel("x [m]")
    axes[-1][1].set_xlabel("x [m]")
    path = os.path.join(figures_dir, "fluid_dam_break_cylinder_panels.png")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return ("Dam break past a cylinder (3-D): free surface at several times", path,
            "3-D dam break past a rigid vertical cylinder (tank, column and obstacle position after Gomez-Gesteira & "
            "Dalrymple 2004; the square column replaced by a cylinder of diameter 0.12 m): fluid particles seen from "
            "the side and from above at the snapshot times, as in Bonet et al. (2004), Fig. 7. %d fluid particles, "
            "dx = %.4f m." % (s["n_fluid"], s["spacing_m"]))


def _profile_figure(outputs_dir, figures_dir, case, key_v, key_e, xlabel, title, metric_key, metric_name):
    s = _summary(outputs_dir, case)
    if s is None or key_v not in s.get("analysis", {}):
        return None
    an = s["analysis"]
    y = np.array(an["profile_y_m"])
    fig, ax = plt.subplots(figsize=(4.6, 4.0))
    ax.plot(an[key_v], y, "o", ms=3, mfc="none", label="SPH (layer means)")
    ax.plot(an[key_e], y, "--", color="k", label="analytic")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.text(0.03, 0.03, "%s = %.4f" % (metric_name, an[metric_key]), transform=ax.transAxes, fontsize=9,
            bbox=dict(fc="w", ec="0.7"))
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    path = os.path.join(figures_dir, "fluid_%s.png" % case)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path, an


def _taylor_green_figure(outputs_dir, figures_dir):
    s = _summary(outputs_dir, "taylor_green")
    h = _history(outputs_dir, "taylor_green")
    if s is None or h is None or "amplitude_m_s" not in h:
        return None
    an = s["analysis"]
    fig, ax = plt.subplots(figsize=(5.0, 3.8))
    ax.semilogy(h["time_s"], h["amplitude_m_s"], "-", label="SPH (mode amplitude)")
    ax.semilogy(h["time_s"], h["amplitude_exact_m_s"], "--", color="k", label=r"$U e^{-2\nu k^2 t}$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("amplitude [m/s]")
    ax.set_title("Taylor-Green vortex decay")
    ax.text(0.03, 0.05, "decay-rate error = %.4f" % an["decay_rate_error_rel"], transform=ax.transAxes,
            fontsize=9, bbox=dict(fc="w", ec="0.7"))
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    path = os.path.join(figures_dir, "fluid_taylor_green.png")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return ("Taylor-Green vortex: viscous decay", path,
            "Amplitude of the Taylor-Green mode against the analytic decay (Re = 1, dx = %.3f m): fitted rate %.4f "
            "1/s against 2 nu k^2 = %.4f 1/s." % (s["spacing_m"], an["decay_rate_1_s"], an["decay_rate_exact_1_s"]))


def make_fluid_figures(outputs_dir, figures_dir):
    """Draws the fluid figures whose outputs exist; returns [(title, png_path, caption), ...]."""
    os.makedirs(figures_dir, exist_ok=True)
    figures = []
    for make in (_panels_2d, _surge_front_figure, _panels_3d, _taylor_green_figure):
        fig = make(outputs_dir, figures_dir)
        if fig:
            figures.append(fig)
    r = _profile_figure(outputs_dir, figures_dir, "hydrostatic_column", "profile_p_Pa", "profile_p_exact_Pa",
                        "pressure [Pa]", "Hydrostatic column", "hydrostatic_error_max_rel", "max rel. error (depth >= H/4)")
    if r:
        figures.append(("Hydrostatic column: pressure against depth", r[0],
                        "Layer-mean pressure of the settled column against rho0 g (H - y); global error %.4f of "
                        "rho0 g H below 2h." % r[1]["hydrostatic_error_global_max_rel"]))
    r = _profile_figure(outputs_dir, figures_dir, "poiseuille", "profile_vx_m_s", "profile_vx_exact_m_s",
                        "v_x [m/s]", "Poiseuille flow", "profile_error_max_rel", "max |v - v_exact| / v0")
    if r:
        figures.append(("Poiseuille flow: velocity profile", r[0],
                        "Layer-mean v_x between the plates against the transient series of Morris et al. (1997), "
                        "Eq. (21), at the end time."))
    return figures


if __name__ == "__main__":
    import argparse

    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--outputs", default="outputs")
    p.add_argument("--out", default="reports/out")
    args = p.parse_args()
    for title, path, caption in make_fluid_figures(args.outputs, args.out):
        print("%s: %s" % (title, path))
