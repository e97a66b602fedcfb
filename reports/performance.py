"""Performance figure of the validation report (issue 7 item 2; matplotlib Agg; reads only JSON).

    make_performance_figures(outputs_dir, figures_dir) -> [(title, png_path, caption), ...]

Reads outputs_dir/bench/bench.json, written by `sphfem bench` (apps/cmd_bench.cpp, schema in
docs/outputs.md; scripts/validate.sh runs it): ns per particle-/element-/fluid-particle-step at each
resolution and thread count (the fastest of the repeats), peak memory per particle / node from the
two sizes, parallel efficiency. The issue-7 targets are drawn dashed. A missing file gives no figure.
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


def _load(outputs_dir):
    try:
        with open(os.path.join(outputs_dir, "bench", "bench.json")) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def make_performance_figures(outputs_dir, figures_dir):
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
