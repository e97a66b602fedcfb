"""Performance figure of the validation report (issue 7 item 2; matplotlib Agg; reads only JSON).

    make_performance_figures(outputs_dir, figures_dir) -> [(title, png_path, caption), ...]

Reads outputs_dir/bench/bench.json, written by `sphfem bench` (apps/cmd_bench.cpp, schema in
docs/outputs.md; scripts/validate.sh runs it): ns per particle-/element-/fluid-particle-step at each
resolution and thread count (the fastest of the repeats), peak memory per particle / node from the
two sizes, parallel efficiency. The issue-7 targets are drawn dashed. A missing file gives no figure.

Reads outputs_dir/bench/time_to_solution.json, written by `sphfem bench --time-to-solution`
(compare/time_to_solution.h; issue 13 item 4): one figure per case, one panel per headline metric,
error against wall time to time.end for each solver (its front over the study's levels), each point
labelled with its spacing and step count, the reference run (which has no error of its own) drawn as
a vertical line at its wall time.
"""
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

plt.rcParams.update({"font.size": 11, "axes.grid": True, "grid.alpha": 0.3, "savefig.dpi": 130,
                     "legend.fontsize": 9, "figure.constrained_layout.use": True})

# Issue 7, item 2 (2 threads, double precision): TL solid 150 ns per particle-step (neo-Hookean, 50-60
# neighbours), FE 1 us per element-step, fluid 400 ns per particle-step including the search; memory
# 4 kB per TL particle, 1 kB per fluid particle.
TIME_TARGET_NS = {"sph": 150.0, "fem": 1000.0, "fluid": 400.0}
MEMORY_TARGET_B = {"sph": 4000.0, "fluid": 1000.0}
LABEL = {"sph": "TL-SPH solid", "fem": "FE reference", "fluid": "SPH fluid"}
COLOURS = {1: "#9ecae1", 2: "#1b6ca8"}


def _load(outputs_dir, name="bench.json"):
    """outputs_dir/bench/<name> (sphfem bench's JSON), or None when missing or unreadable."""
    try:
        with open(os.path.join(outputs_dir, "bench", name)) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def make_performance_figures(outputs_dir, figures_dir):
    return _bench_figures(outputs_dir, figures_dir) + _time_to_solution_figures(outputs_dir, figures_dir)


def _bench_figures(outputs_dir, figures_dir):
    bench = _load(outputs_dir)
    if not bench or not bench.get("runs"):
        return []
    runs = bench["runs"]
    solvers = [s for s in ("sph", "fem", "fluid") if any(r["solver"] == s for r in runs)]
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.4), gridspec_kw={"width_ratios": [3, 1.4]})
    ax = axes[0]
    ticks, labels, x = [], [], 0.0
    for s in solvers:
        mine = [r for r in runs if r["solver"] == s]
        spacings = sorted({r["spacing_m"] for r in mine}, reverse=True)
        first = x
        for h in spacings:
            for t, dx in ((1, -0.2), (2, 0.2)):
                r = next((r for r in mine if r["spacing_m"] == h and r["threads"] == t), None)
                if r:
                    ax.bar(x + dx, r["ns_per_unit_step"], width=0.38, color=COLOURS[t],
                           label=f"{t} thread{'s' if t > 1 else ''}" if x == 0.0 else None)
            r = next(r for r in mine if r["spacing_m"] == h)
            ticks.append(x)
            unit = {"particle-step": "particles", "element-step": "elements"}.get(r["unit"], "fluid")
            labels.append(f"{LABEL[s]}\nh = {h:g} m\n{r['n_units']} {unit}")
            x += 1.0
        if s in TIME_TARGET_NS:
            ax.hlines(TIME_TARGET_NS[s], first - 0.45, x - 0.55, colors="k", linestyles="dashed",
                      label="issue-7 target (2 threads)" if s == solvers[0] else None)
        x += 0.5
    ax.set_xticks(ticks, labels, fontsize=7)
    ax.set_ylabel("ns per unit-step (fastest run)")
    ax.set_yscale("log")
    ax.legend(loc="upper left")
    ax.set_title("Step cost", fontsize=10)
    ax = axes[1]
    mem = [d for d in bench.get("derived", []) if d.get("threads") == 2 and any(k.startswith("bytes_per") for k in d)]
    names, values, targets = [], [], []
    for d in mem:
        key = "bytes_per_fluid_particle" if d["solver"] == "fluid" else next(k for k in d if k.startswith("bytes_per"))
        per = key.replace("bytes_per_", "").replace("_", " ")
        names.append(f"{LABEL[d['solver']]}\nper {per}")
        values.append(d[key])
        targets.append(MEMORY_TARGET_B.get(d["solver"]))
        if d["solver"] == "fluid" and "bytes_per_particle" in d:
            names.append(f"{LABEL['fluid']}\nper particle")
            values.append(d["bytes_per_particle"])
            targets.append(None)
    ax.bar(range(len(values)), values, color="#2e8b57", width=0.6)
    for i, tgt in enumerate(targets):
        if tgt:
            ax.hlines(tgt, i - 0.35, i + 0.35, colors="k", linestyles="dashed")
    ax.set_xticks(range(len(names)), names, fontsize=7)
    ax.set_ylabel("peak RSS per unit, two sizes (B)")
    ax.set_title("Memory (2 threads)", fontsize=10)
    fig.suptitle(f"sphfem bench: {bench.get('machine', '')}", fontsize=9)
    os.makedirs(figures_dir, exist_ok=True)
    png = os.path.join(figures_dir, "performance_bench.png")
    fig.savefig(png)
    plt.close(fig)

    eff = [d for d in bench.get("derived", []) if "parallel_efficiency_2" in d]
    numbers = "; ".join(f"{LABEL[r['solver']]} h = {r['spacing_m']:g} m, {r['threads']} thr: "
                        f"{r['ns_per_unit_step']:.0f} ns/{r['unit']}" for r in runs)
    effs = "; ".join(f"{LABEL[d['solver']]} h = {d['spacing_m']:g} m: {100 * d['parallel_efficiency_2']:.0f} %"
                     for d in eff)
    mems = "; ".join(f"{n.replace(chr(10), ' ')}: {v:.0f} B" for n, v in zip(names, values))
    caption = (f"Fastest of {bench.get('repeat', 1)} runs of {bench.get('steps')} steps per configuration, each in "
               f"its own process (OMP_WAIT_POLICY={bench.get('omp_wait_policy') or 'default'}); solid case "
               f"{bench.get('case')}, fluid case {bench.get('fluid_case')}. {numbers}. Parallel efficiency "
               f"t1/(2 t2): {effs}. Memory: {mems}. Dashed: the issue-7 targets (the TL target is for 50-60 "
               "neighbours; run sphfem bench --set sph.smoothing_ratio=1.2 for that). The fluid's memory per fluid "
               "particle includes the wall particles of its tank (full particles of the solver). Timings on a shared or "
               "virtualised machine vary by up to 2-3x between runs.")
    return [("Run time and memory (sphfem bench)", png, caption)]


TTS_STYLE = {"sph": dict(color="#1b6ca8", marker="o", ls="-"), "fem": dict(color="#c0392b", marker="s", ls="--")}


def _run_label(r):
    return f"{LABEL[r['solver']]} h = {r['spacing_m']:g} m"


def _time_to_solution_figures(outputs_dir, figures_dir):
    tts = _load(outputs_dir, "time_to_solution.json")
    if not tts or not tts.get("cases"):
        return []
    items = []
    for case in tts["cases"]:
        runs = case.get("runs", [])
        metrics = case.get("metrics", [])
        if not runs or not metrics:
            continue
        fig, axes = plt.subplots(1, len(metrics), figsize=(4.6 * len(metrics), 4.2), squeeze=False)
        ref = next((r for r in runs if r.get("is_reference")), None)
        for ax, m in zip(axes[0], metrics):
            key = m["key"]
            for s in ("sph", "fem"):
                pts = sorted((r for r in runs if r["solver"] == s and key in r.get("errors", {})
                              and r["errors"][key] > 0 and r["wall_s"] > 0), key=lambda r: r["wall_s"])
                if not pts:
                    continue
                ax.loglog([r["wall_s"] for r in pts], [r["errors"][key] for r in pts], label=LABEL[s],
                          **TTS_STYLE[s])
                for r in pts:
                    ax.annotate(f"h = {r['spacing_m']:g} m\n{r['n_steps']} steps", (r["wall_s"], r["errors"][key]),
                                textcoords="offset points", xytext=(5, 4), fontsize=7)
            for r in runs:
                if r.get("is_reference") and r["wall_s"] > 0:
                    ax.axvline(r["wall_s"], color=TTS_STYLE[r["solver"]]["color"], ls=":", lw=1.2)
                    ax.annotate(f"reference: {_run_label(r)}\n{r['n_steps']} steps", (r["wall_s"], 0.02),
                                xycoords=("data", "axes fraction"), textcoords="offset points", xytext=(-4, 0),
                                ha="right", fontsize=7)
            ax.margins(x=0.25, y=0.2)
            ax.set_xscale("log")
            ax.set_xlabel("wall time to time.end (s)")
            ax.set_ylabel(m.get("label", key))
            ax.set_title(key, fontsize=9)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=8, loc="upper right")
        fig.suptitle(f"Time to solution: {case['case']} ({tts.get('machine', '')}, "
                     f"{tts.get('threads') or 'default'} threads)", fontsize=9)
        os.makedirs(figures_dir, exist_ok=True)
        png = os.path.join(figures_dir, f"time_to_solution_{case['case']}.png")
        fig.savefig(png)
        plt.close(fig)
        numbers = "; ".join(
            f"{_run_label(r)}: {r['wall_s']:.3g} s, {r['n_steps']} steps, dt {r['dt_min_s']:.3g}-{r['dt_max_s']:.3g} s"
            + ("" if r.get("is_reference") else ", errors " + ", ".join(
                f"{k} {v:.3g}" for k, v in r.get("errors", {}).items()))
            + (" (reused)" if r.get("reused") else "")
            for r in runs)
        note = case["reference"].get("note", "")
        if case["reference"].get("kind") == "finest_fem" and ref is not None:
            who = f"the reference is {_run_label(ref)} ({note})"
        else:
            who = f"each solver's finest run is its reference ({note})"
        caption = (f"Wall time of whole runs to time.end against the error of each headline metric, both solvers, "
                   f"levels of the study in {case.get('study_dir', '')}; {who}. Beside each point: spacing and "
                   f"steps. Runs: {numbers}. Wall times are as measured: a machine shared with other jobs inflates "
                   f"them, and reused runs keep the time of the run that made them.")
        items.append((f"Time to solution: {case['case']} (sphfem bench --time-to-solution)", png, caption))
    return items


def _load_mpi(outputs_dir, name):
    try:
        with open(os.path.join(outputs_dir, "mpi", name)) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def add_mpi_tables(page, outputs_dir, table, esc, fmt):
    """The MPI identity and scaling tables (issue 14 items 4, 5) from outputs_dir/mpi/{identity,
    scaling}.json, written by scripts/mpi_study.py (scripts/validate.sh runs it). Tables, not figures:
    the numbers are the result (a relative difference of 0 means bitwise)."""
    ident = _load_mpi(outputs_dir, "identity.json")
    scal = _load_mpi(outputs_dir, "scaling.json")
    if ident is None and scal is None:
        page.not_run(f"MPI identity and scaling (no {os.path.join(outputs_dir, 'mpi')}/identity.json: "
                     "scripts/mpi_study.py)")
        return
    for doc, what in ((ident, "identity"), (scal, "scaling")):
        if doc is not None and "skipped" in doc:
            page.not_run(f"MPI {what}: {doc['skipped']}")
    if ident and ident.get("rows"):
        page.p("<b>MPI: the same answers on 1 to 4 ranks</b> (issue 14 item 4; each rank computes its owned rows "
               "and cells, so no sum changes order). Largest relative difference against the 1-rank run of any "
               "history.csv column (over the column's largest magnitude) and of any summary.json result; "
               "0 means bitwise identical. What differs is listed: only the rank-summed energy figures may, within "
               "the summation-order bound 2 (n + n<sub>steps</sub>) u D that tests/mpi asserts.")
        rows = [[r["case"], r["solver"], r["ranks"], fmt(r.get("nodes")), fmt(r.get("steps")),
                 fmt(r["history_max_rel"], ".2g"), fmt(r["summary_max_rel"], ".2g"),
                 "bitwise" if r["bitwise"] else ", ".join(r["differing"])] for r in ident["rows"]]
        page.raw(table(["case", "solver", "ranks", "nodes", "steps", "history max rel", "summary max rel",
                        "what differs"], rows))
    if scal and scal.get("rows"):
        page.p(f"<b>Strong scaling on this machine</b> (issue 14 item 5): time stepping alone (summary step_s, "
               f"the fastest of {esc(scal.get('repeats'))} interleaved repetitions), {esc(scal.get('steps'))} steps "
               "without frames; speed-up against 1 rank x 1 thread in brackets. The model for 8 to 1024 ranks "
               "built on these numbers is docs/scaling.md.")
        configs = ["1 rank x 1 thread", "2 ranks x 1 thread", "1 rank x 2 threads"]
        rows = []
        for r in scal["rows"]:
            cells = [LABEL.get(r["solver"], r["solver"]), r["case"], f"{r['size']} {r['size_unit']}"]
            for c in configs:
                t, s = r["step_s"].get(c), r["speedup"].get(c)
                cells.append("–" if t is None else f"{t:.3f} ({s:.2f})")
            cells += [fmt(r.get("ns_per_item_step_1x1"), ".0f"), fmt(r.get("halo_bytes_per_rank_step"), ".0f")]
            rows.append(cells)
        page.raw(table(["solver", "case", "size"] + [f"{c} [s]" for c in configs] +
                       ["ns per item-step (1 x 1)", "halo / ghost bytes per rank-step (2 ranks)"], rows))
