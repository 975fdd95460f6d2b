"""Load-transfer error against particle diameter / element size (the seed's section 3: the error
"can be reduced further" with particles as large as the elements).

The beam validation case (cases/beam_validation_quick) run through the CLI with plate.element_size
swept at one particle size, each FE element type and every transfer method in one run
(transfer.method + transfer.compare), over independent beds. The error is the scene's own: the
width-averaged maximum deflection under the DEM loads against the same FE model under the
equivalent uniform pressure. A coarser bed (larger particles on the finest mesh, and the same bed
on a mid mesh as its control) reaches beyond d/h = 3 without a mesh too large for the machine.
"""
from __future__ import annotations

import math
from pathlib import Path

from accuracy_vs_cost import SEEDS, variant
from case_runs import pyplot, run_variant, set_keys

NAME = "particle_element"
TITLE = "load-transfer error against particle diameter / element size"
THRESHOLD = 0.01  # the beam validation's accuracy: the seed's bound, also the accuracy-vs-cost chart's
REFUSE_FACTOR = 3.0  # a measured worst error above 3 x the threshold is a refusal, not a warning
METHODS = ("paper", "consistent", "contact")
CELLS = ("triangle6", "quad9")
DENSITY = 2650.0  # kg/m^3, the case's particles

# (radius m, element size m, seeds): sizes divide the 0.4 x 0.2 m plate exactly, so the key is
# the element size the mesh gets.
R_MAIN, R_COARSE = 0.0075, 0.0125
GRID = ([(R_MAIN, 0.2, SEEDS[:2])] + [(R_MAIN, h, SEEDS) for h in (0.1, 0.05, 0.02, 0.01, 0.005)]
        + [(R_COARSE, h, SEEDS[:2]) for h in (0.025, 0.005)])


def measure(work: Path) -> list[dict]:
    rows = []
    for r, h, seeds in GRID:
        for seed in seeds:
            text = set_keys(variant(r, seed), {"element_size": h})
            s, wall = run_variant(work / f"r{1e3 * r:g}mm_h{1e3 * h:g}mm_s{seed}", text)
            if s is None:
                continue
            for ct, e in s["element_types"].items():
                last = e["history"][-1]
                weight = last["particles"] * 4.0 / 3.0 * math.pi * r**3 * DENSITY * 9.81
                for m, v in e["methods"].items():
                    rows.append({"d_over_h": 2 * r / h, "radius_m": r, "element_size_m": h, "seed": seed,
                                 "element": ct, "method": m, "particles": last["particles"],
                                 "error_max_deflection": v["error_max_deflection"],
                                 "fe_uniform_vs_closed_form": e["fe_uniform_vs_closed_form"],
                                 "noise_load": last["noise_load"],
                                 "force_over_weight": -v["total_force_z_N"] / weight, "wall_time_s": wall})
                print(f"d/h = {2 * r / h:5.2f} (r {1e3 * r:g} mm, h {1e3 * h:g} mm, seed {seed}) {ct:9s}: "
                      + ", ".join(f"{m} {100 * v['error_max_deflection']:.3f} %" for m, v in e["methods"].items())
                      + f"; run {wall:.0f} s", flush=True)
    return rows


def _worst(rows, method, cell=None) -> dict:
    """d/h -> the largest error over the beds (and cell types unless `cell`) of `method`."""
    out = {}
    for x in rows:
        if x["method"] == method and (cell is None or x["element"] == cell):
            out[x["d_over_h"]] = max(out.get(x["d_over_h"], 0.0), x["error_max_deflection"])
    return dict(sorted(out.items()))


def good_range(worst: dict, threshold: float = THRESHOLD):
    """The widest run of consecutive measured d/h whose worst error stays below `threshold`:
    (lo, hi), or None. Beyond the measured points nothing is known, so the range ends there."""
    best, run = None, []
    for dh, e in list(worst.items()) + [(math.inf, math.inf)]:
        if e < threshold:
            run.append(dh)
            continue
        if run and (best is None or math.log(run[-1] / run[0]) > math.log(best[1] / best[0])):
            best = (run[0], run[-1])
        run = []
    return best


def limit(rows) -> dict:
    """Per method: the good d/h range (worst bed and element type below THRESHOLD) and the measured
    d/h beyond it where the worst error exceeds REFUSE_FACTOR x THRESHOLD (None: none measured).
    Only the main bed's rows set it: the coarse bed is the control that tells a bed too coarse for
    the bound from a d/h outside the range (its worst error is reported beside)."""
    main = [x for x in rows if x["radius_m"] == R_MAIN]
    coarse = [x for x in rows if x["radius_m"] == R_COARSE]
    edge = {"threshold_error": THRESHOLD, "refuse_error": REFUSE_FACTOR * THRESHOLD, "radius_m": R_MAIN,
            "measured_d_over_h": [min(x["d_over_h"] for x in main), max(x["d_over_h"] for x in main)]}
    for m in METHODS:
        worst = _worst(main, m)
        rng = good_range(worst)
        edge[f"{m}_good_d_over_h"] = list(rng) if rng else None
        bad = [dh for dh, e in worst.items() if e > REFUSE_FACTOR * THRESHOLD]
        lo, hi = rng if rng else (math.inf, -math.inf)
        edge[f"{m}_refuse_below"] = max([dh for dh in bad if dh < lo], default=None)
        edge[f"{m}_refuse_above"] = min([dh for dh in bad if dh > hi], default=None)
        edge[f"{m}_worst_error"] = max(worst.values())
        if coarse:
            edge[f"{m}_coarse_bed_worst_error"] = max(_worst(coarse, m).values())
    return edge


def plot(png: Path, rows) -> None:
    """Worst bed per d/h (lines) and every bed (dots), per element type x method, for the main bed;
    the coarse bed's points as crosses; log d/h axis."""
    plt = pyplot()
    main = [x for x in rows if x["radius_m"] == R_MAIN]
    fig, ax = plt.subplots(figsize=(7.6, 5.6), dpi=120)
    styles = {"paper": "-", "consistent": "--", "contact": ":"}
    for ct, col, mk in (("triangle6", "C0", "o"), ("quad9", "C1", "s")):
        for m in METHODS:
            w = _worst(main, m, ct)
            if not w:
                continue
            ax.plot(list(w), [100 * e for e in w.values()], styles[m], marker=mk, color=col, ms=4,
                    label=f"{ct}, {m}: worst bed")
            pts = [x for x in main if x["element"] == ct and x["method"] == m]
            ax.plot([x["d_over_h"] for x in pts], [100 * x["error_max_deflection"] for x in pts], mk, color=col,
                    ms=2.5, alpha=0.35, ls="none")
    ax.axhline(100 * THRESHOLD, color="k", ls="--", lw=1, label=f"beam validation's bound: {100 * THRESHOLD:g} %")
    ax.axvline(1.0, color="0.6", lw=0.8)  # the seed's recommendation, d = h
    coarse = [x for x in rows if x["radius_m"] == R_COARSE]
    if coarse:
        ax.plot([x["d_over_h"] for x in coarse], [100 * x["error_max_deflection"] for x in coarse], "x", color="0.35",
                ms=4, ls="none", label=f"coarse bed r = {1e3 * R_COARSE:g} mm (control), every method")
    ax.set_xscale("log")
    ax.set_xticks(sorted({x["d_over_h"] for x in rows}), [f"{v:g}" for v in sorted({x["d_over_h"] for x in rows})])
    ax.minorticks_off()
    ax.set_ylim(0, max(1.5, 1.1 * max(100 * x["error_max_deflection"] for x in rows)))
    ax.set_xlabel(f"particle diameter / element size  (r = {1e3 * R_MAIN:g} mm unless marked)")
    ax.set_ylabel("max-deflection error vs uniform pressure [%]")
    ax.set_title("beam validation: load-transfer error against d/h", fontsize=11)
    ax.grid(True, which="both", alpha=0.3)
    # below the axes: the lines fill the whole height
    ax.legend(fontsize=7, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.13))
    fig.tight_layout()
    fig.savefig(png)
    plt.close(fig)
