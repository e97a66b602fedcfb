#!/usr/bin/env python3
"""Regenerates the validation report, reports/out/index.html, from the JSON/CSV outputs.

    python3 reports/make_report.py --outputs outputs --out reports/out

Reads outputs/<case>/ (summary.json, metrics.json, <solver>/history.csv, compare/*.csv) and
outputs/convergence/<case>/ (convergence.json and its CSV tables), never a VTU file. A section
whose results do not exist says "not run". The fluids engineer's reports/fluids.py, when present,
adds its figures through make_fluid_figures(outputs_dir, figures_dir); reports/stability.py likewise
through make_stability_figures.
"""
import argparse
import datetime
import html
import importlib
import os
import platform
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import figures  # noqa: E402
from report_data import Run, finite, git_commit, load_csv, load_json  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

CASE_TITLES = {"oscillating_cylinder": "Oscillating cylinder (Sec. 6.2)", "taylor_bar": "Taylor impact bar (Sec. 6.1)"}


class Html(str):
    """Text that is HTML already: escaped by esc(), or markup this module wrote (status_cell).
    table() and figure() escape every other cell and caption (issue 15 item 7), so a case name,
    machine or metric holding <, & or > cannot break the page."""


def esc(x):
    return x if isinstance(x, Html) else Html(html.escape(str(x)))


def fmt(v, spec=".4g"):
    if v is None:
        return Html("–")
    if isinstance(v, (int, float)):
        return esc(format(v, spec) if finite(v) else "nan")
    return esc(v)


def table(header, rows, cls=""):
    out = [f'<table class="{esc(cls)}"><tr>' + "".join(f"<th>{esc(h)}</th>" for h in header) + "</tr>"]
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{esc(c)}</td>" for c in r) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def status_cell(st):
    colour = {"pass": "#1e7b34", "fail": "#b00020"}.get(st, "#666")
    return Html(f'<b style="color:{colour}">{esc(st)}</b>')


def provenance(run, solver):
    """Machine, compiler, commit and resolution of one solver's run."""
    s = run.summary.get(solver, {})
    p = load_json(os.path.join(run.dir, solver, "provenance.json")) or {}
    return {"solver": solver, "spacing_m": s.get("spacing_m"), "n_nodes": s.get("n_nodes"),
            "machine": s.get("machine", "unknown"), "wall_s": s.get("wall_s"), "threads": s.get("threads"),
            "status": s.get("status"),
            "commit": s.get("build", {}).get("commit") or p.get("commit", "not recorded (run outside validate.sh)"),
            "dir": run.dir}


class Page:
    def __init__(self, out_dir):
        self.out = out_dir
        self.fig_dir = os.path.join(out_dir, "figures")
        os.makedirs(self.fig_dir, exist_ok=True)
        self.parts = []
        self.index = []

    def section(self, anchor, title):
        self.index.append((anchor, title))
        self.parts.append(f'<h2 id="{esc(anchor)}">{esc(title)}</h2>')

    def p(self, text):
        self.parts.append(f"<p>{text}</p>")

    def not_run(self, what):
        self.parts.append(f'<p class="notrun"><b>not run</b>: {esc(what)}</p>')

    def figure(self, png, caption):
        rel = os.path.relpath(png, self.out)
        self.parts.append(f'<figure><img src="{esc(rel)}" alt="{esc(caption)}"><figcaption>{esc(caption)}'
                          f"</figcaption></figure>")

    def raw(self, s):
        self.parts.append(s)

    def write(self, header):
        nav = " · ".join(f'<a href="#{esc(a)}">{esc(t)}</a>' for a, t in self.index)
        doc = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>sphfem validation report</title>
<style>
body {{ font-family: sans-serif; max-width: 1150px; margin: 1em auto; padding: 0 1em; color: #222; }}
table {{ border-collapse: collapse; margin: 0.6em 0 1.2em 0; font-size: 0.9em; }}
th, td {{ border: 1px solid #bbb; padding: 3px 7px; text-align: left; vertical-align: top; }}
th {{ background: #eef; }}
figure {{ margin: 1em 0; }} img {{ max-width: 100%; border: 1px solid #ddd; }}
figcaption {{ font-size: 0.9em; color: #444; }}
.notrun {{ background: #fff4e5; border-left: 4px solid #f0a030; padding: 0.4em 0.8em; }}
.small {{ font-size: 0.85em; color: #555; }}
</style></head><body>
<h1>sphfem validation report</h1>
{header}
<p class="small">{nav}</p>
{''.join(self.parts)}
</body></html>
"""
        path = os.path.join(self.out, "index.html")
        with open(path + ".tmp", "w") as f:
            f.write(doc)
        os.replace(path + ".tmp", path)
        return path


def checks_rows(checks, source_run, resolution):
    rows = []
    for c in checks:
        bound = (f"≤ {fmt(c['max'])}" if c.get("max") is not None else "") + \
                (f" ≥ {fmt(c['min'])}" if c.get("min") is not None else "")
        rows.append([esc(c["metric"]), fmt(c.get("value")), bound, status_cell(c["status"]), esc(c.get("source", "")),
                     esc(source_run), esc(resolution)])
    return rows


# Published finite-element results for the Taylor bar (cases/taylor_bar/README.md, "Published
# finite-element results for this bar", where each source, its element, mesh, wall model and radius
# measure are given). (source, final length mm, radius mm, max eps_p, note); None: not given.
TAYLOR_LITERATURE = [
    ("DYNA3D (Hallquist & Benson 1987), reference of the Ansys Technology Showcase ch. 17, as quoted in "
     "yujieteo/femahoy validation/cases/taylor-bar-impact", 21.66, 7.02, 3.24, "one mesh"),
    ("CalculiX C3D8R, 14 580 elements (femahoy)", 21.360, 6.942, None,
     "finest of 3 meshes; bilateral wall (face held on it); radius of the rim node on the wall"),
    ("CalculiX C3D8R, Richardson of 3 meshes (femahoy)", 21.58, 7.27, None, "orders 0.65 (length), 1.26 (radius)"),
]


def taylor_literature(page):
    page.p("Published finite-element results for this bar (sources, elements, meshes and how each measured the "
           "radius: cases/taylor_bar/README.md). Most are single meshes, not converged values. Compare the lip "
           "radius (impact_radius) and the contact radius above with them: the published radius is the rim of "
           "the impact face, on a wall that in the CalculiX study does not let the face lift off.")
    page.raw(table(["source", "final length (mm)", "radius (mm)", "max eps_p", "note"],
                   [[esc(src), fmt(L), fmt(R), fmt(e), esc(note)] for src, L, R, e, note in TAYLOR_LITERATURE]))


def case_section(page, run, all_checks):
    title = CASE_TITLES.get(run.name, run.name)
    page.section(run.name, title)
    prov = [provenance(run, s) for s in run.solvers]
    page.raw(table(["solver", "spacing (m)", "nodes", "status", "wall time (s)", "threads", "machine / compiler",
                    "commit"],
                   [[esc(p["solver"]), fmt(p["spacing_m"]), fmt(p["n_nodes"]), esc(p["status"]), fmt(p["wall_s"], ".3g"),
                     fmt(p["threads"]), esc(p["machine"]), esc(p["commit"])] for p in prov]))
    if "fem" not in run.solvers:
        page.not_run(f"FE reference for {run.name} (no fem entry in {run.dir}/summary.json): figures show CSPH only")
    m = run.metrics
    if m is None:
        page.not_run(f"sphfem compare {run.dir} (no metrics.json)")
    cl = run.table("centrelines")
    slug = run.name
    if cl and "sph_x_m" in cl and m and m.get("axis") == "y" and m.get("length_m", 0) > 0 and run.name != "taylor_bar":
        png = figures.centrelines(cl, m, os.path.join(page.fig_dir, f"{slug}_fig6_centrelines.png"), title)
        cap = ("Fig. 6 analogue: centreline (volume-weighted centroid of each reference cross-section layer) at three "
               "times; CSPH solid, FE dash-dot with open squares.")
        page.figure(png, cap)
        if m.get("reference"):
            rows = [[fmt(t["time_s"]), fmt(t.get("max_distance_m")), fmt(100 * t["max_rel_length"], ".3f"),
                     fmt(t.get("rms_distance_m")), fmt(100 * t["rms_rel_length"], ".3f"), fmt(t.get("s_at_max_m"))]
                    for t in m["centreline"]["times"] if "max_rel_length" in t]
            page.raw(table(["t (s)", "max distance (m)", "max (% of L)", "RMS distance (m)", "RMS (% of L)",
                            "s at max (m)"], rows))
    tip = run.table("tip_history")
    if tip and "sph_tip_x_m" in tip:
        png = figures.tip_history(tip, m, os.path.join(page.fig_dir, f"{slug}_tip_history.png"), title)
        page.figure(png, "Tip displacement (axis node of the top face) against time.")
    mp = run.table("midplane")
    if mp:
        if "sph_equivalent_plastic_strain" in mp:
            png = figures.midplane(mp, "equivalent_plastic_strain", os.path.join(page.fig_dir, f"{slug}_fig4_eps.png"),
                                   f"{title}: equivalent plastic strain on the mid-plane section", "", "ε̄ᵖ (-)")
            page.figure(png, "Fig. 4 analogue: equivalent plastic strain on the mid-plane (z = 0) section, CSPH beside "
                             "FE at the same times, one colour scale.")
        elif "sph_von_mises_stress" in mp:
            png = figures.midplane(mp, "von_mises_stress", os.path.join(page.fig_dir, f"{slug}_midplane_vm.png"),
                                   f"{title}: von Mises stress on the mid-plane section", "Pa", "σ_vM")
            page.figure(png, "Von Mises stress on the mid-plane (z = 0) section, CSPH beside FE at the same times, one "
                             "colour scale (the Fig. 4 machinery applied to this case).")
    if m and m.get("fields"):
        rows = [[fmt(f["time_s"]), esc(f["field"]), fmt(f.get("l2_rel")), fmt(f.get("linf_rel")),
                 fmt(f.get("linf_node_id")), esc(", ".join(fmt(x, ".3g") for x in f["linf_reference_position_m"]))]
                for f in m["fields"] if f["field"] in ("displacement", "von_mises_stress", "equivalent_plastic_strain",
                                                       "velocity")]
        page.p("Nodal field differences, CSPH against FE (L2 volume-weighted and Linf, relative to the FE norm):")
        page.raw(table(["t (s)", "field", "L2 rel", "Linf rel", "Linf node", "at X (m)"], rows))
    if m and m.get("taylor_bar"):
        tb = m["taylor_bar"]
        rows = []
        for key, lab in (("final_length_m", "final length (m)"), ("impact_radius_m", "impact radius, lip (m)"),
                         ("contact_radius_m", "contact radius, on the wall (m)"), ("lift_m", "lift of the face (m)"),
                         ("max_equivalent_plastic_strain", "max equivalent plastic strain (-)")):
            rows.append([lab] + [fmt(tb.get(s, {}).get(key)) for s in ("sph", "fem")])
        page.raw(table(["Taylor-bar metric", "CSPH", "FE"], rows))
        if run.name == "taylor_bar":
            taylor_literature(page)
    hist = {s: run.history(s) for s in run.solvers}
    hist = {s: h for s, h in hist.items() if h}
    if hist:
        png = figures.conservation(hist, run.summary, os.path.join(page.fig_dir, f"{slug}_conservation.png"),
                                   f"{title}: conservation")
        page.figure(png, "Energy components, relative total-energy error, linear and angular momentum against time.")
    try:  # reports/external.py: external codes' scored result sets (issue 16)
        import external
        external.add_to_case(page, run, os.path.dirname(os.path.normpath(run.dir)), title, table, esc, fmt)
    except Exception as e:  # noqa: BLE001 -- report the failure, keep the rest of the page
        page.not_run(f"reports/external.py failed: {type(e).__name__}: {e}")
    if m and m.get("checks"):
        res = ", ".join(f"{p['solver']} h = {fmt(p['spacing_m'])} m, {fmt(p['n_nodes'])} nodes" for p in prov)
        all_checks.extend(checks_rows(m["checks"], run.dir, res))


def convergence_section(page, conv_dir, all_checks):
    conv = load_json(os.path.join(conv_dir, "convergence.json"))
    name = os.path.basename(os.path.normpath(conv_dir))
    title = CASE_TITLES.get(name, name)
    page.section(f"conv_{name}", f"Convergence: {title}")
    if conv is None:
        page.not_run(f"sphfem converge for {name} (no {conv_dir}/convergence.json)")
        return
    errs = load_csv(os.path.join(conv_dir, "convergence_errors.csv"))
    prov = load_json(os.path.join(conv_dir, "provenance.json")) or {}
    runs = conv.get("runs", [])
    page.raw(table(["solver", "level", "spacing (m)", "nodes", "dt (s)", "wall time (s)", "machine / compiler", "commit"],
                   [[esc(r["solver"]), fmt(r["level"]), fmt(r["spacing_m"]), fmt(r["n_nodes"]), fmt(r["dt_s"], ".3g"),
                     fmt(r["wall_s"], ".3g"), esc(r.get("machine", "")), esc(r.get("commit", "not recorded"))]
                    for r in runs]))
    page.p(f"Reference: {esc(conv['reference'].get('note', ''))}. Orders: {esc(conv.get('order_fit', ''))}. "
           f"Commit: {esc(prov.get('commit', 'not recorded'))}.")
    if "fem" not in conv.get("solvers", []):
        page.not_run("FE levels of this study (SPH self-convergence only)")
    if errs and errs["_rows"]:
        keys = [("centreline.max_rel", "max centreline distance / L (-)"),
                ("tip_history.max_rel", "max tip-history distance / max |u_ref| (-)"),
                ("field.displacement.l2_rel", "displacement L2 error, relative (-)"),
                ("taylor.final_length_rel_diff", "final length error, relative (-)"),
                ("taylor.impact_radius_rel_diff", "impact radius error, relative (-)")]
        keys = [k for k in keys if k[0] in errs["metric"]]
        if keys:
            png = figures.convergence(conv, errs, keys, os.path.join(page.fig_dir, f"conv_{name}.png"), title)
            page.figure(png, "Errors against spacing (log-log) with least-squares slopes over the finest three levels.")
            # The case's headline metric: the Taylor bar's final length, else the centreline.
            rt = next((k for k in keys if k[0].startswith("taylor.")), keys[0])
            png = figures.runtime_vs_error(conv, errs, rt[0], rt[1],
                                           os.path.join(page.fig_dir, f"conv_{name}_runtime.png"), title)
            page.figure(png, "Run time against error, both solvers, same machine (see the table above). The errors "
                             "are against the reference run, so the solver that provides the reference (FE) has no "
                             "point at its finest level and its coarser errors omit the reference's own error. Wall "
                             "times are as measured: a machine shared with other jobs inflates them.")
    shown = ("centreline.max_rel", "centreline.rms_rel", "tip_history.max_rel", "field.displacement.l2_rel",
             "field.displacement.linf_rel", "field.von_mises_stress.l2_rel", "field.equivalent_plastic_strain.l2_rel",
             "taylor.final_length_rel_diff", "taylor.impact_radius_rel_diff", "taylor.max_plastic_strain_rel_diff")
    rows = []
    for s, metrics in conv.get("orders", {}).items():
        for k in shown:
            if k in metrics:
                v = metrics[k]
                rows.append([esc(s), esc(k), fmt(v.get("order"), ".3f"), fmt(v.get("levels_used"))])
    if rows:
        page.p("Observed orders (all metrics: convergence_orders.csv):")
        page.raw(table(["solver", "error metric", "observed order", "levels"], rows))
    if errs and "sph_vs_fem" in errs.get("solver", []):
        rows = []
        for r in runs:
            if r["solver"] != "sph":
                continue
            vals = {}
            for i in range(errs["_rows"]):
                if errs["solver"][i] == "sph_vs_fem" and int(errs["level"][i]) == r["level"]:
                    vals[errs["metric"][i]] = errs["error"][i]
            rows.append([fmt(r["level"]), fmt(r["spacing_m"]), fmt(r["n_nodes"])] +
                        [fmt(100 * vals[k], ".3f") if k in vals else "–" for k in
                         ("centreline.max_rel", "centreline.rms_rel", "tip_history.max_rel")])
        page.p("CSPH against FE on the same nodes, level by level (%):")
        page.raw(table(["level", "spacing (m)", "nodes", "centreline max (% L)", "centreline RMS (% L)",
                        "tip history max (% max |u|)"], rows))
    rows = []
    for s, metrics in conv.get("richardson", {}).items():
        for k, v in sorted(metrics.items()):
            rows.append([esc(s), esc(k), fmt(v.get("finest")), fmt(v.get("extrapolated")), fmt(v.get("order"), ".3f"),
                         fmt(v.get("finest_error_estimate")), esc(v.get("note", ""))])
    if rows:
        page.p("Richardson extrapolation of scalar results (finest three levels, ratio 2):")
        page.raw(table(["solver", "quantity", "finest level", "extrapolated", "order", "|finest − extrapolated|", "note"],
                       rows))
    if conv.get("checks"):
        fin = [r for r in runs if r["level"] == conv["levels"] - 1]
        res = ", ".join(f"{r['solver']} finest h = {fmt(r['spacing_m'])} m, {fmt(r['n_nodes'])} nodes" for r in fin)
        all_checks.extend(checks_rows(conv["checks"], conv_dir, res))


# Figure modules other engineers own: reports/<module>.py with <function>(outputs_dir, figures_dir)
# returning [(title, png_path, caption), ...]. Each is optional; a missing or failing module gives
# a "not run" note instead of taking the page down.
EXTRA_SECTIONS = [("fluids", "make_fluid_figures", "Fluids"), ("stability", "make_stability_figures", "Stability"),
                  ("performance", "make_performance_figures", "Performance")]


def extra_section(page, outputs, module, function, title):
    page.section(module, title)
    try:
        mod = importlib.import_module(module)
    except ImportError:
        page.not_run(f"reports/{module}.py is not present")
        return
    try:
        items = getattr(mod, function)(outputs, page.fig_dir)
    except Exception as e:  # noqa: BLE001 -- report the failure, keep the rest of the page
        page.not_run(f"reports/{module}.py failed: {type(e).__name__}: {e}")
        return
    if not items:
        page.not_run(f"no {title.lower()} results")
    for fig_title, png, caption in items:
        page.p(f"<b>{esc(fig_title)}</b>")
        page.figure(png, esc(caption))
    if module == "performance":  # the MPI identity and scaling tables (issue 14)
        try:
            mod.add_mpi_tables(page, outputs, table, esc, fmt)
        except Exception as e:  # noqa: BLE001 -- report the failure, keep the rest of the page
            page.not_run(f"reports/performance.py MPI tables failed: {type(e).__name__}: {e}")
    if module == "fluids":  # external codes' fluid result sets (issue 16): reports/external.py
        try:
            import external
            external.add_to_fluids(page, outputs, table, esc, fmt)
        except Exception as e:  # noqa: BLE001 -- report the failure, keep the rest of the page
            page.not_run(f"reports/external.py failed: {type(e).__name__}: {e}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--outputs", default="outputs", help="directory of the run outputs")
    ap.add_argument("--out", default="reports/out", help="directory of the report")
    a = ap.parse_args(argv)
    page = Page(a.out)
    all_checks = []
    cases = ["oscillating_cylinder", "taylor_bar"]
    # Any other solid run directory under outputs/ (a summary.json and an SPH or FE history with a
    # strain-energy column); fluid runs belong to reports/fluids.py.
    if os.path.isdir(a.outputs):
        for d in sorted(os.listdir(a.outputs)):
            run = Run(os.path.join(a.outputs, d))
            if d in cases or d == "convergence" or not run.solvers:
                continue
            h = run.history(run.solvers[0])
            if h and "strain_J" in h:
                cases.append(d)
    for name in cases:
        run = Run(os.path.join(a.outputs, name))
        if not run.exists():
            page.section(name, CASE_TITLES.get(name, name))
            page.not_run(f"{name} (no {run.dir}/summary.json)")
            if name == "taylor_bar":
                page.figure(figures.not_run_png(os.path.join(page.fig_dir, "taylor_bar_not_run.png"),
                                                "Fig. 4 analogue: Taylor bar not run"),
                            "Fig. 4 analogue (equivalent plastic strain, CSPH beside FE): not run.")
            continue
        case_section(page, run, all_checks)
    conv_root = os.path.join(a.outputs, "convergence")
    conv_dirs = sorted(os.path.join(conv_root, d) for d in os.listdir(conv_root)) if os.path.isdir(conv_root) else []
    if not conv_dirs:
        page.section("convergence", "Convergence")
        page.not_run(f"sphfem converge (no {conv_root}/)")
    for d in conv_dirs:
        convergence_section(page, d, all_checks)
    try:  # reports/mms.py: the manufactured-solution order table (issue 12)
        import mms
        mms.mms_section(page, a.outputs, table, esc)
    except Exception as e:  # noqa: BLE001 -- report the failure, keep the rest of the page
        page.section("mms", "Manufactured solutions (code verification)")
        page.not_run(f"reports/mms.py failed: {type(e).__name__}: {e}")
    for module, function, title in EXTRA_SECTIONS:
        extra_section(page, a.outputs, module, function, title)
    page.section("checks", "Tolerance checks")
    if all_checks:
        n_fail = sum(1 for r in all_checks if ">fail<" in r[3])
        page.p(f"{len(all_checks)} checks, <b>{n_fail} failed</b>. Bounds come from cases/&lt;name&gt;/tolerances.toml; "
               "each says where its number comes from. 'not run' means the metric needs a result that does not exist.")
        page.raw(table(["metric", "value", "bound", "status", "source of the bound", "from", "resolution"], all_checks))
    else:
        page.not_run("no tolerance checks (no metrics.json / convergence.json with checks)")
    now = datetime.datetime.now().strftime("%Y-%m-%d %H:%M:%S")
    header = (f'<p class="small">Generated {esc(now)} by reports/make_report.py on {esc(platform.node())} '
              f"(Python {esc(platform.python_version())}); source commit {esc(git_commit(REPO))}; outputs from "
              f"{esc(os.path.abspath(a.outputs))}. Machine, compiler and resolution are given with each result.</p>")
    path = page.write(header)
    print(f"report: wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
