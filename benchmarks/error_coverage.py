"""Do the error bars cover the scatter between beds? The coverage benchmark of independent beds.

Two scenes, each run once as a case with dem.beds = B (fidelity auto, the number of beds
pinned so auto does not grow it): `seed` is cases/auto_seed; `wide` is the same text with a
wider, steeper, longer-pitched, tighter, faster fabric belt (B = 1.0 m, 35 deg, pitch 1.2 m,
20 kN, 3 m/s, centre roll 0.38 m, EP800/4 at 17 kg/m2), the seed's bulk. Every bed differs
from the others only in its insertion seed. From the B single-bed answers per scene and
output (the middle station's radial bearing loads and the mid-span sag):

  N = 1   s_B, the sample sd between the beds, against the window error each bed reports
          (mean over beds) and their ratio: a one-bed run's error bar is its window's only.
  N = 2, 4  N-bed runs formed from the B beds and combined with bed_statistics.combine,
          exactly as a run of N beds reports them:
          'disjoint'  beds 0..N-1, N..2N-1, ... (floor(B/N) independent runs);
          'all'       every combination of N of the B beds (not independent: they share beds).
          scatter     the sd of an N-bed run's mean: disjoint, the sd over the groups' means;
                      all, s_B / sqrt(N) (the estimate from all B beds; the combinations' own sd
                      about the B-bed mean is s_B / sqrt(N) * sqrt((B - N) / B), finite population)
          ratio       scatter / (mean over the groups of the SE they report): ~1 when the
                      reported error bars are honest; for normal beds without the window floor
                      its expectation is 1 / c4(N) (1.25 at N = 2, 1.09 at N = 4), as the mean of
                      a sample sd falls short of the sd.
          cover68     the share of groups whose 68 % interval (mean +- t68 SE) holds the mean of
                      all B beds. That mean is itself uncertain and shares the group's beds, so
                      for normal beds (no floor) the expected share is P(|T_{N-1}| < t68 /
                      sqrt(1 - N/B)), printed beside it (72 % at N = 2, 78 % at N = 4, B = 10).
s_B from B = 10 beds is itself known to about 1 / sqrt(2 (B - 1)) = 24 % (1 sigma).

Writes docs/error_coverage.csv (every bed's value and window error, kind 'bed'; the
statistics, other kinds), docs/img/error_coverage.png and docs/bed_scatter.csv (the seed
scene's relative sd between beds, read by typical_scatter in coupler/scenes/conveyor/report.py).

    .venv/bin/python benchmarks/error_coverage.py [--beds B] [--keep] [--replot]
        (B = 10: about 15 min on 2 cores; run folders under /tmp/error_coverage, deleted once the
        rows are written unless --keep; --replot recomputes the tables and chart from the CSV)
"""
import argparse
import csv
import itertools
import json
import math
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from case_runs import ROOT, pyplot, write_rows

sys.path.insert(0, str(ROOT))
from coupler.statistics import bed_statistics  # noqa: E402

WORK = Path("/tmp/error_coverage")
CSV = ROOT / "docs" / "error_coverage.csv"
PNG = ROOT / "docs" / "img" / "error_coverage.png"
SCATTER = ROOT / "docs" / "bed_scatter.csv"
SOURCE = "benchmarks/error_coverage.py"
# output: (summary path of the value, of its window error, unit, factor to that unit)
OUTPUTS = {**{k: (f"bearing_loads_middle_station_N.{k}", f"bearing_loads_middle_station_se_N.{k}", "N", 1.0)
              for k in ("Fr1a", "Fr1b", "Fr2a", "Fr2b", "Fr3a", "Fr3b")},
           "sag_mid_span": ("metrics.sag_mid_span_m", "metrics.sag_mid_span_se_m", "mm", 1e3)}
GROUP_SIZES = (2, 4)
# The second geometry: the seed's text with these keys changed (its bulk unchanged)
WIDE = {"width": "1.0", "pitch": "1.2", "troughing_angle_deg": "35.0", "centre_roll": "0.38",
        "mass_per_area": "17.0", "tension": "20.0e3", "speed": "3.0", "preset": '"EP800/4"'}


def scene_texts(beds: int) -> dict:
    seed = (ROOT / "cases" / "auto_seed" / "case.toml").read_text()
    pin = f"\n[dem]\nbeds = {beds}                  # pinned: fidelity auto would start at 2 and grow\n"
    wide = seed.replace('name = "auto_seed"', 'name = "wide_fabric"')
    for key, value in WIDE.items():
        wide, n = re.subn(rf"^{key} = .*$", f"{key} = {value}  # changed from the seed", wide, count=1, flags=re.M)
        assert n == 1, key
    return {"seed": seed + pin, "wide": wide + pin}


def get(tree, path):
    for p in path.split("."):
        tree = tree.get(p) if isinstance(tree, dict) else None
    return tree


# --------------------------------------------------------------------------- runs
def run_scene(name: str, text: str, beds: int) -> list[dict]:
    """Run the scene's case once (its beds in parallel) and return one row per bed and output."""
    folder = WORK / name
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "case.toml").write_text(text)
    check = subprocess.run([sys.executable, "-m", "coupler", "check", str(folder)], cwd=ROOT,
                           capture_output=True, text=True)
    if check.returncode:
        raise SystemExit(f"{name}: coupler check failed:\n{check.stdout}{check.stderr}")
    top = folder / "results" / "summary.json"
    t0 = time.perf_counter()
    prior = json.loads(top.read_text()) if top.is_file() else {}
    if prior.get("status") == "done" and (prior.get("beds") or {}).get("combined") == beds:
        wall = (prior.get("wall_time_s") or {}).get("total")
        print(f"{name}: reusing the finished run in {folder / 'results'}", flush=True)
    else:
        res = subprocess.run([sys.executable, "-m", "coupler", str(folder), "--quiet", "--fresh"], cwd=ROOT,
                             capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if res.returncode:
            print(res.stderr[-3000:])
        print(f"{name}: {beds} beds in {wall:.0f} s wall", flush=True)
    summary = json.loads(top.read_text())
    info = summary.get("beds") or {}
    rows = []
    for k in range(beds):
        p = folder / "results" / "beds" / f"bed_{k}" / "summary.json"
        s = json.loads(p.read_text()) if p.is_file() else {}
        for out, (vpath, epath, unit, f) in OUTPUTS.items():
            v, e = get(s, vpath), get(s, epath)
            rows.append({"scene": name, "kind": "bed", "n": 1, "groups": "", "bed": k,
                         "seed": info.get("seeds", [None] * beds)[k], "status": s.get("status", "not run"),
                         "output": out, "unit": unit,
                         "value": None if v is None else v * f, "window_se": None if e is None else e * f,
                         "bed_wall_s": (s.get("wall_time_s") or {}).get("total"), "run_wall_s": wall})
    check_run_combination(name, summary, rows)
    return rows


def check_run_combination(name: str, summary: dict, rows: list[dict]) -> None:
    """The run's own combination of its B beds against bed_statistics.combine of the rows."""
    outs = (summary.get("beds") or {}).get("outputs", {})
    worst = 0.0
    for out, (vpath, _, _, f) in OUTPUTS.items():
        o = outs.get(vpath)
        x, e = _values(rows, name, out)
        if o is None or len(x) < 2:
            print(f"{name}: {out}: no combined entry in the run's summary", flush=True)
            continue
        c = bed_statistics.combine(x, e)
        for a, b in ((c.mean, o["mean"] * f), (c.se, o["se"] * f), (c.interval_68[0], o["interval_68"][0] * f)):
            worst = max(worst, abs(a - b) / max(abs(b), 1e-300))
    print(f"{name}: the run's summary and combine() of its beds agree to {worst:.1e} (relative)", flush=True)


def _values(rows, scene, out):
    r = [r for r in rows if r["kind"] == "bed" and r["scene"] == scene and r["output"] == out and r["status"] == "done"
         and r["value"] not in (None, "")]
    r.sort(key=lambda r: int(r["bed"]))
    return [float(r["value"]) for r in r], [float(r["window_se"]) for r in r]


# --------------------------------------------------------------------------- statistics
def expected_cover(n: int, b: int) -> float:
    """P(|T_{n-1}| < t68 / sqrt(1 - n/b)): the 68 % interval of n of b normal beds (no floor)
    holding the mean of all b."""
    from scipy import stats

    t = bed_statistics.t_quantile(bed_statistics.P68, n - 1) / math.sqrt(1 - n / b)
    return float(2 * stats.t.cdf(t, n - 1) - 1)


def c4(n: int) -> float:
    return math.sqrt(2 / (n - 1)) * math.exp(math.lgamma(n / 2) - math.lgamma((n - 1) / 2))


def statistics(rows: list[dict]) -> list[dict]:
    stats_rows = []
    for scene in dict.fromkeys(r["scene"] for r in rows if r["kind"] == "bed"):
        for out in OUTPUTS:
            x, e = _values(rows, scene, out)
            b = len(x)
            if b < 2 * max(GROUP_SIZES):
                print(f"{scene}: {out}: only {b} beds done: skipped")
                continue
            xa, ea = np.array(x), np.array(e)
            mean_all, s_b = float(xa.mean()), float(xa.std(ddof=1))
            unit = next(r["unit"] for r in rows if r["output"] == out)
            base = {"scene": scene, "output": out, "unit": unit, "beds": b, "mean_all": mean_all, "sd_beds": s_b,
                    "relative_sd": s_b / abs(mean_all)}
            stats_rows.append({**base, "kind": "single", "n": 1, "groups": b, "scatter": s_b,
                               "reported_se": float(ea.mean()), "ratio": s_b / float(ea.mean()),
                               "expected_ratio": 1.0, "cover68": _cover_single(xa, ea, mean_all),
                               "expected_cover68": "", "floor_share": ""})
            for n in GROUP_SIZES:
                disjoint = [list(range(i, i + n)) for i in range(0, b - n + 1, n)]
                for kind, groups in (("disjoint", disjoint), ("all", list(itertools.combinations(range(b), n)))):
                    cs = [bed_statistics.combine(xa[list(g)], ea[list(g)]) for g in groups]
                    means = np.array([c.mean for c in cs])
                    se = np.array([c.se for c in cs])
                    scatter = float(means.std(ddof=1)) if kind == "disjoint" else s_b / math.sqrt(n)
                    inside = [c.interval_68[0] <= mean_all <= c.interval_68[1] for c in cs]
                    stats_rows.append({**base, "kind": kind, "n": n, "groups": len(groups), "scatter": scatter,
                                       "reported_se": float(se.mean()), "ratio": scatter / float(se.mean()),
                                       "expected_ratio": 1 / c4(n), "cover68": float(np.mean(inside)),
                                       "expected_cover68": expected_cover(n, b),
                                       "floor_share": float(np.mean([c.floor_applied for c in cs]))})
    return stats_rows


def _cover_single(x, e, mean_all) -> float:
    """Share of single beds whose +-1 window error holds the all-bed mean."""
    return float(np.mean(np.abs(x - mean_all) <= e))


# --------------------------------------------------------------------------- output
def fmt(v, unit, rel=False):
    if rel:
        return f"{100 * v:.2f} %"
    return f"{v:.3f} {unit}" if unit == "mm" or abs(v) < 10 else f"{v:.2f} {unit}"


def print_tables(stats_rows: list[dict], rows: list[dict]) -> None:
    for scene in dict.fromkeys(r["scene"] for r in stats_rows):
        sr = [r for r in stats_rows if r["scene"] == scene]
        walls = {r["run_wall_s"] for r in rows if r["scene"] == scene and r["kind"] == "bed" and r["run_wall_s"] not in (None, "")}
        bw = [float(r["bed_wall_s"]) for r in rows if r["scene"] == scene and r["kind"] == "bed" and r["output"] == "Fr1a"
              and r["bed_wall_s"] not in (None, "")]
        b = sr[0]["beds"]
        print(f"\n== scene '{scene}': {b} beds done; run wall {', '.join(f'{float(w):.0f} s' for w in walls)}; "
              f"bed wall {min(bw):.0f}-{max(bw):.0f} s (mean {np.mean(bw):.0f} s)")
        print("N = 1 (each bed alone): s_B = sd between the single-bed answers; window SE = mean over beds of the "
              "error each reports; cover = share of beds within +-1 window SE of the all-bed mean")
        print(f"{'output':14s}{'mean':>13s}{'s_B':>11s}{'rel':>9s}{'window SE':>12s}{'ratio':>8s}{'cover':>7s}")
        for r in (r for r in sr if r["kind"] == "single"):
            u = r["unit"]
            print(f"{r['output']:14s}{fmt(r['mean_all'], u):>13s}{fmt(r['sd_beds'], u):>11s}"
                  f"{fmt(r['relative_sd'], u, True):>9s}{fmt(r['reported_se'], u):>12s}{r['ratio']:8.2f}"
                  f"{100 * r['cover68']:6.0f}%")
        for n in GROUP_SIZES:
            print(f"N = {n}: scatter = sd of an N-bed mean (disjoint: sd over the {b // n} groups' means; all: "
                  f"s_B/sqrt({n})); SE = mean of the combined SE the N-bed runs report; ratio = scatter / SE "
                  f"(expected ~{1 / c4(n):.2f} for normal beds, no floor); floor = share of runs whose SE is the "
                  f"window floor; cover = share whose 68 % interval holds the all-bed mean (expected, normal beds "
                  f"without floor: {100 * expected_cover(n, b):.0f} %)")
            print(f"{'output':14s}{'scatter disj':>13s}{'SE disj':>11s}{'ratio':>7s}{'cover':>7s}"
                  f"{'|':>3s}{'scatter all':>12s}{'SE all':>11s}{'ratio':>7s}{'floor':>7s}{'cover':>7s}")
            for out in OUTPUTS:
                d = next((r for r in sr if r["kind"] == "disjoint" and r["n"] == n and r["output"] == out), None)
                a = next((r for r in sr if r["kind"] == "all" and r["n"] == n and r["output"] == out), None)
                if d is None or a is None:
                    continue
                u = d["unit"]
                print(f"{out:14s}{fmt(d['scatter'], u):>13s}{fmt(d['reported_se'], u):>11s}{d['ratio']:7.2f}"
                      f"{100 * d['cover68']:6.0f}%{'|':>3s}{fmt(a['scatter'], u):>12s}{fmt(a['reported_se'], u):>11s}"
                      f"{a['ratio']:7.2f}{100 * a['floor_share']:6.0f}%{100 * a['cover68']:6.0f}%")
    print("\n== Acceptance: ratio of the scatter between beds to the combined SE N-bed runs report, "
          "0.6-1.6 for every bearing load and the sag")
    for kind in ("all", "disjoint"):
        for n in GROUP_SIZES:
            sel = [r for r in stats_rows if r["kind"] == kind and r["n"] == n]
            if not sel:
                continue
            bad = [f"{r['scene']}:{r['output']} {r['ratio']:.2f}" for r in sel if not 0.6 <= r["ratio"] <= 1.6]
            lo, hi = min(r["ratio"] for r in sel), max(r["ratio"] for r in sel)
            cov = np.mean([r["cover68"] for r in sel])
            rms = math.sqrt(np.mean([r["ratio"] ** 2 for r in sel]))
            print(f"N = {n} {kind:8s}: ratio {lo:.2f}-{hi:.2f} over {len(sel)} outputs x scenes (rms {rms:.2f}); "
                  f"{'all within' if not bad else 'outside: ' + ', '.join(bad)}; mean cover68 {100 * cov:.0f} % of "
                  f"{sum(r['groups'] for r in sel)} runs (expected {100 * np.mean([r['expected_cover68'] for r in sel]):.0f} %)")


def plot(stats_rows: list[dict]) -> None:
    plt = pyplot()
    scenes = list(dict.fromkeys(r["scene"] for r in stats_rows))
    outs = list(OUTPUTS)
    fig, axes = plt.subplots(1, 1 + len(GROUP_SIZES), figsize=(5 * (1 + len(GROUP_SIZES)), 4.6))
    markers = {"seed": "o", "wide": "s"}
    colours = dict(zip(outs, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    panels = [("single", 1, "one bed: window SE it reports", "sd between single-bed answers")]
    panels += [("all", n, f"{n}-bed runs: mean combined SE reported", f"sd of a {n}-bed mean (s_B/sqrt({n}))")
               for n in GROUP_SIZES]
    for ax, (kind, n, xl, yl) in zip(axes, panels):
        top = 0.0
        for r in (r for r in stats_rows if r["kind"] == kind and r["n"] == n):
            x, y = r["reported_se"] / abs(r["mean_all"]) * 100, r["scatter"] / abs(r["mean_all"]) * 100
            ax.plot(x, y, markers.get(r["scene"], "^"), color=colours[r["output"]], ms=7,
                    mfc="none" if r["scene"] != scenes[0] else colours[r["output"]])
            if kind != "single":
                d = next(q for q in stats_rows if q["kind"] == "disjoint" and q["n"] == n and q["scene"] == r["scene"]
                         and q["output"] == r["output"])
                ax.plot(d["reported_se"] / abs(d["mean_all"]) * 100, d["scatter"] / abs(d["mean_all"]) * 100, "x",
                        color=colours[r["output"]], ms=5)
                top = max(top, d["scatter"] / abs(d["mean_all"]) * 100)
            top = max(top, x, y)
        top *= 1.1
        for k, ls in ((1.0, "-"), (0.6, ":"), (1.6, ":")):
            ax.plot([0, top], [0, k * top], "k" + ls, lw=0.8)
        ax.set_xlim(0, top), ax.set_ylim(0, top)
        ax.set_xlabel(xl + " (% of mean)"), ax.set_ylabel(yl + " (% of mean)")
        ax.set_title("N = 1" if kind == "single" else f"N = {n}")
    handles = [plt.Line2D([], [], ls="", marker="o", color=colours[o], label=o) for o in outs]
    handles += [plt.Line2D([], [], ls="", marker=markers.get(s, "^"), color="k", mfc="k" if i == 0 else "none",
                           label=f"scene {s}") for i, s in enumerate(scenes)]
    handles += [plt.Line2D([], [], ls="", marker="x", color="k", label="disjoint groups' sd")]
    axes[0].legend(handles=handles, fontsize=7, loc="lower right")
    fig.suptitle("Error bars against the scatter between beds (lines: ratio 1, 0.6, 1.6)", fontsize=10)
    fig.tight_layout()
    PNG.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(PNG, dpi=120)
    print(f"wrote {PNG}")


COLUMNS = ("scene", "kind", "n", "groups", "output", "unit", "bed", "seed", "status", "value", "window_se",
           "bed_wall_s", "run_wall_s", "beds", "mean_all", "sd_beds", "relative_sd", "scatter", "reported_se",
           "ratio", "expected_ratio", "cover68", "expected_cover68", "floor_share")


def write(rows, stats_rows):
    with open(CSV, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS, restval="")
        w.writeheader()
        w.writerows(rows)
        w.writerows(stats_rows)
    print(f"wrote {CSV.relative_to(ROOT)}")


def write_scatter(stats_rows):
    """docs/bed_scatter.csv: the seed scene's relative sd between single beds (one-bed runs quote it)."""
    seed = [r for r in stats_rows if r["scene"] == "seed" and r["kind"] == "single"]
    if seed:
        write_rows(SCATTER, [{"output": r["output"], "relative_sd": f"{r['relative_sd']:.4f}", "beds": r["beds"],
                              "scene": "auto_seed", "source": f"{r['beds']} beds of cases/auto_seed differing only in "
                              f"their insertion seed ({SOURCE})"} for r in seed])
        print(f"wrote {SCATTER.relative_to(ROOT)}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--beds", type=int, default=10, help="beds per scene (>= 8 for the acceptance test)")
    ap.add_argument("--replot", action="store_true", help="tables and chart from docs/error_coverage.csv")
    ap.add_argument("--keep", action="store_true", help="keep the run folders under /tmp/error_coverage")
    args = ap.parse_args()
    if args.replot:
        with open(CSV, newline="") as fh:
            rows = [r for r in csv.DictReader(fh) if r["kind"] == "bed"]
    else:
        if args.beds < 2 * max(GROUP_SIZES):
            raise SystemExit(f"--beds must be at least {2 * max(GROUP_SIZES)} (two disjoint groups of the largest N)")
        rows = []
        for name, text in scene_texts(args.beds).items():
            rows += run_scene(name, text, args.beds)
    stats_rows = statistics(rows)
    print_tables(stats_rows, rows)
    if not args.replot:
        write(rows, stats_rows)
        if not args.keep:
            shutil.rmtree(WORK, ignore_errors=True)
    write_scatter(stats_rows)
    plot(stats_rows)


if __name__ == "__main__":
    main()
