"""External codes in the report (issue 16 item 2): every result set under
outputs/external/<code>/<case>/ with a source.toml (docs/outputs.md), scored by `sphfem score` into
<that folder>/score/, is added to its case's section beside our CSPH and FE results: one table of
the metrics (each external column headed "<code> (external)"), the table of where each set comes
from, and the Fig. 6 centreline and tip-history figures with the external codes drawn dotted with
triangles. A set without score/score.json is listed as "not scored".
Fluid cases (the dam break, whose metric is the surge front against Martin & Moyce) are drawn in the
Fluids section instead: reports/fluids.py overlays surge_front_sets() on its surge-front figure and
make_report.py adds add_to_fluids()'s tables below the fluid figures.
"""
import os
import tomllib

from report_data import load_csv, load_json, select

import figures  # noqa: E402  (sets the Agg backend)
import matplotlib.pyplot as plt  # noqa: E402

EXTERNAL = dict(ls=":", lw=1.8, marker="^", mfc="none", ms=5)


def external_sets(outputs, case):
    """[(code, folder, source dict, score dict or None)] for the case, sorted by code."""
    root = os.path.join(outputs, "external")
    out = []
    if not os.path.isdir(root):
        return out
    for code in sorted(os.listdir(root)):
        d = os.path.join(root, code, case)
        src = os.path.join(d, "source.toml")
        if not os.path.isfile(src):
            continue
        with open(src, "rb") as f:
            source = tomllib.load(f).get("source", {})
        out.append((source.get("code", code), d, source, load_json(os.path.join(d, "score", "score.json"))))
    return out


def _cl_rows(score_or_metrics, key):
    return {round(t["time_s"], 9): t.get(key) for t in (score_or_metrics or {}).get("centreline", {}).get("times", [])}


def _field(score_or_metrics, name, t):
    for f in (score_or_metrics or {}).get("fields", []):
        if f["field"] == name and abs(f["time_s"] - t) < 1e-9:
            return f.get("l2_rel")
    return None


def metric_rows(ours, sets, fmt):
    """Rows [metric, CSPH, ext...]: each against the FE reference."""
    times = sorted(_cl_rows(ours, "max_rel_length")) or sorted(
        {t for _, _, _, s in sets if s for t in _cl_rows(s, "max_rel_length")})
    rows = []
    pc = lambda v: fmt(100 * v, ".3f") if isinstance(v, (int, float)) else "–"  # noqa: E731
    for t in times:
        rows.append([f"centreline max distance at t = {t:g} s (% of L)", pc(_cl_rows(ours, "max_rel_length").get(t))] +
                    [pc(_cl_rows(s, "max_rel_length").get(t)) for _, _, _, s in sets])
        rows.append([f"centreline RMS distance at t = {t:g} s (% of L)", pc(_cl_rows(ours, "rms_rel_length").get(t))] +
                    [pc(_cl_rows(s, "rms_rel_length").get(t)) for _, _, _, s in sets])
        rows.append([f"resolution floor of the score at t = {t:g} s (% of L)", "0 (same nodes)"] +
                     [pc((_cl_rows(s, "interpolation_floor_m").get(t) or 0) / s["centreline"].get("length_m", 1))
                      if s and _cl_rows(s, "interpolation_floor_m").get(t) is not None and "length_m" in s.get("centreline", {})
                      else "–" for _, _, _, s in sets])
        rows.append([f"displacement L2 difference at t = {t:g} s (relative)", fmt(_field(ours, "displacement", t))] +
                    [fmt(_field(s, "displacement", t)) for _, _, _, s in sets])
    rows.append(["tip history max distance (% of max |u_FE|)", pc((ours or {}).get("tip_history", {}).get("max_rel"))] +
                [pc((s or {}).get("tip_history", {}).get("max_rel")) for _, _, _, s in sets])
    tb_ours = (ours or {}).get("taylor_bar", {}).get("sph", {})
    if tb_ours or any(s and s.get("taylor_bar") for _, _, _, s in sets):
        for key, lab in (("final_length_m", "final length (m)"), ("impact_radius_m", "impact radius (m)"),
                         ("max_equivalent_plastic_strain", "max equivalent plastic strain (-)")):
            rows.append([lab, fmt(tb_ours.get(key))] + [fmt((s or {}).get("taylor_bar", {}).get(key)) for _, _, _, s in sets])
    return rows


def _figures(page, run, sets, title):
    cl = run.table("centrelines")
    scored = [(c, d, s) for c, d, _, s in sets if s]
    if cl and "fem_x_m" in cl and scored:
        fig, ax = plt.subplots(figsize=(7.0, 6.8))
        for k, t in enumerate(sorted(set(cl["time_s"]))):
            col = figures.TIME_COLOURS[k % len(figures.TIME_COLOURS)]
            rows = select(cl, time_s=t)
            ax.plot(rows["sph_x_m"], rows["sph_y_m"], color=col, label=f"CSPH, t = {t:g} s", **figures.SPH)
            ax.plot(rows["fem_x_m"], rows["fem_y_m"], color=col, markevery=max(1, len(rows["fem_x_m"]) // 12),
                    label=f"FE, t = {t:g} s", **figures.FE)
            for j, (code, d, s) in enumerate(scored):
                ec = load_csv(os.path.join(d, "score", "centrelines.csv"))
                if not ec:
                    continue
                er = select(ec, time_s=t)
                if er["_rows"]:
                    ax.plot(er[f"{code}_x_m"], er[f"{code}_y_m"], color=col, alpha=0.85 - 0.25 * j,
                            label=f"{code} (external), t = {t:g} s", **EXTERNAL)
        ax.set_xlabel("x-pos (m)")
        ax.set_ylabel("y-pos (m)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{title}: centrelines, CSPH, FE and external codes")
        ax.legend(fontsize=7, ncol=2)
        png = figures._save(fig, os.path.join(page.fig_dir, f"{run.name}_external_centrelines.png"))
        page.figure(png, "Fig. 6 analogue with the external result sets (dotted, triangles; each scored by sphfem "
                         "score on its own particle cloud's cross-section layers).")
    tip = run.table("tip_history")
    if tip and "fem_tip_x_m" in tip and scored:
        fig, ax = plt.subplots(figsize=(7.0, 4.2))
        ax.plot(tip["time_s"], tip["sph_tip_x_m"], color="C0", label="CSPH", **figures.SPH)
        ax.plot(tip["time_s"], tip["fem_tip_x_m"], color="k", markevery=max(1, len(tip["time_s"]) // 15), label="FE",
                **figures.FE)
        for j, (code, d, s) in enumerate(scored):
            et = load_csv(os.path.join(d, "score", "tip_history.csv"))
            if et:
                ax.plot(et["time_s"], et[f"{code}_tip_x_m"], color=f"C{j + 1}", label=f"{code} (external)", **EXTERNAL)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("tip displacement x (m)")
        ax.set_title(f"{title}: tip history with external codes")
        ax.legend()
        png = figures._save(fig, os.path.join(page.fig_dir, f"{run.name}_external_tip.png"))
        page.figure(png, "Tip displacement against time, external result sets dotted (their centreline extrapolated "
                         "to the top face).")


def sources_table(sets, table, esc, fmt):
    """Where each external set comes from (its source.toml) and where its score is."""
    return table(["code (external)", "version", "settings", "particles", "frames", "score"],
                 [[f"{esc(c)} (external)", esc(src.get("version", "")), esc(src.get("settings", "")),
                   fmt((s or {}).get("particles")), fmt((s or {}).get("frames")),
                   esc(os.path.join(d, "score", "score.json")) if s else "<b>not scored</b>"]
                  for c, d, src, s in sets])


def add_to_case(page, run, outputs, title, table, esc, fmt):
    """The external rows, sources and figures of one case section (nothing when there are none)."""
    sets = external_sets(outputs, run.name)
    if not sets:
        return
    page.p(f"<b>External codes</b> ({len(sets)} result set(s) under {esc(os.path.join(outputs, 'external'))}/&lt;code&gt;/"
           f"{esc(run.name)}/, scored by <code>sphfem score</code> against the same FE reference; marked external):")
    page.raw(sources_table(sets, table, esc, fmt))
    page.raw(table(["metric (against FE)", "CSPH (ours)"] + [f"{c} (external)" for c, _, _, _ in sets],
                   metric_rows(run.metrics, sets, fmt)))
    _figures(page, run, sets, title)


FLUID_CASES = ("dam_break_2d",)


def surge_front_sets(outputs, case="dam_break_2d"):
    """[(code, T, Z/a corrected, score dict)] of the scored external sets of a dam-break case, for
    the surge-front figure (score/surge_front.csv of each set)."""
    out = []
    for code, d, _, s in external_sets(outputs, case):
        t = load_csv(os.path.join(d, "score", "surge_front.csv")) if s else None
        if t and "T" in t and "Z_over_a" in t:
            out.append((code, t["T"], t["Z_over_a"], s))
    return out


def add_to_fluids(page, outputs, table, esc, fmt):
    """The Fluids section's external tables: where each set comes from, and its surge-front RMS
    against Martin & Moyce beside ours (nothing when no fluid case has external sets)."""
    for case in FLUID_CASES:
        sets = external_sets(outputs, case)
        if not sets:
            continue
        page.p(f"<b>External codes, {esc(case)}</b> ({len(sets)} result set(s) under "
               f"{esc(os.path.join(outputs, 'external'))}/&lt;code&gt;/{esc(case)}/, scored by <code>sphfem score</code> "
               f"against the experiment the case ships; marked external, drawn dotted with triangles in the "
               f"surge-front figure):")
        page.raw(sources_table(sets, table, esc, fmt))
        sf = [(s or {}).get("surge_front", {}) for _, _, _, s in sets]
        ours = next((f.get("ours_rms_Z_over_a_raw") for f in sf if f.get("ours_rms_Z_over_a_raw") is not None), None)
        rows = [["RMS of Z/a − Martin & Moyce (Z/a < 4), front corrected by the half spacing", "–"] +
                [fmt(f.get("rms_Z_over_a")) for f in sf],
                ["RMS of Z/a − Martin & Moyce, raw front (largest particle x)", fmt(ours)] +
                [fmt(f.get("rms_Z_over_a_raw")) for f in sf],
                ["experimental points", fmt(sf[0].get("points")) if sf else "–"] + [fmt(f.get("points")) for f in sf],
                ["half-spacing offset of the front at t = 0 (m)", "0 (raw front)"] +
                [fmt(f.get("front_offset_m")) for f in sf]]
        page.raw(table(["surge-front metric", "CSPH (ours)"] + [f"{c} (external)" for c, _, _, _ in sets], rows))
