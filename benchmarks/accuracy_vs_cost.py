"""Accuracy against cost of the seed's beam validation: the same plate under particle beds
of decreasing particle radius. Prints and writes CSV + PNG (error vs wall time).

    .venv/bin/python benchmarks/accuracy_vs_cost.py [OUT_DIR]
"""
import re
import sys
from pathlib import Path

from case_runs import ROOT, run_timed, write_rows

BASE = (ROOT / "cases" / "beam_validation_quick" / "case.toml").read_text()
RADII = [0.007, 0.006, 0.005, 0.004]  # m
SEEDS = [15485863, 32452867, 49979693]  # independent beds: one bed is one random sample


def variant(r: float, seed: int) -> str:
    from adapters.interfaces import rayleigh_time

    dt = 0.15 * rayleigh_time(r, 2650.0, 1.0e7, 0.25)
    t = re.sub(r"\nradius = \S+", f"\nradius = {r}", BASE)
    t = re.sub(r"\ntimestep = \S+", f"\ntimestep = {dt:.3e}", t)
    t = t.replace("[particles]\n", f"[particles]\nseed = {seed}\n")
    return t.replace('name = "beam_validation_quick"', f'name = "beam_r{1e3 * r:g}mm_s{seed}"')


def main(out: Path):
    sys.path.insert(0, str(ROOT))
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for r in RADII:
      for seed in SEEDS:
        case = out / f"r{1e3 * r:g}mm_s{seed}"
        case.mkdir(exist_ok=True)
        (case / "case.toml").write_text(variant(r, seed))
        s, wall = run_timed(case)
        if s is None:
            continue
        for ct, e in s["element_types"].items():
            rows.append({"radius_m": r, "seed": seed, "element": ct, "particles": s["dem"]["particles_estimated"],
                         "error_max_deflection": e["error_max_deflection"], "wall_time_s": wall,
                         "dem_time_s": s["wall_time_s"]["dem"]})
            print(f"r = {1e3 * r:.0f} mm, {s['dem']['particles_estimated']:6d} particles, {ct:9s}: "
                  f"error {100 * e['error_max_deflection']:.3f} %, run {wall:.1f} s")
    write_rows(out / "accuracy_vs_cost.csv", rows)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import numpy as np

    fig, ax = plt.subplots(figsize=(6.5, 4), dpi=120)
    summary = []
    for ct, mk, col in (("triangle6", "o", "C0"), ("quad9", "s", "C1")):
        sel = [x for x in rows if x["element"] == ct]
        ax.plot([x["wall_time_s"] for x in sel], [100 * x["error_max_deflection"] for x in sel], mk,
                color=col, alpha=0.35, ms=4)
        pts = []
        for r in RADII:
            g = [x for x in sel if x["radius_m"] == r]
            if g:
                t = float(np.mean([x["wall_time_s"] for x in g]))
                rms = float(np.sqrt(np.mean([x["error_max_deflection"] ** 2 for x in g])))
                pts.append((t, 100 * rms, g[0]["particles"]))
                summary.append(f"{ct:9s} r = {1e3 * r:.0f} mm ({g[0]['particles']} particles): rms error "
                               f"{100 * rms:.3f} % over {len(g)} beds, max {100 * max(x['error_max_deflection'] for x in g):.3f} %, "
                               f"mean run {t:.1f} s")
        ax.plot([p[0] for p in pts], [p[1] for p in pts], mk + "-", color=col, label=f"{ct}: rms over {len(SEEDS)} beds")
        for t, e, n in pts:
            ax.annotate(f"{n}", (t, e), fontsize=7)
    print("\n".join(summary))
    ax.axhline(1.0, color="k", ls="--", lw=1, label="seed: < 1 %")
    ax.set_xlabel("wall time of the run [s] (2 cores)")
    ax.set_ylabel("max-deflection error [%]")
    ax.set_title("beam validation: accuracy vs cost (labels: particles; dots: single beds)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "accuracy_vs_cost.png")
    print(f"wrote {out / 'accuracy_vs_cost.csv'} and {out / 'accuracy_vs_cost.png'}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "benchmarks" / "results")
