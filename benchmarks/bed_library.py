"""Are re-mixed beds from the bed library as independent as poured ones, and what does the
library save? (coupler/run/bed_library.py, coupler/scenes/conveyor/beds.py)

On cases/three_idlers_quick (dem.ranks = 1, one LIGGGHTS run at a time), with a library in
a temporary folder:
  fresh     K beds poured with their own seeds (bed 0 writes the library's one entry: the parent);
  remixed   K beds of K other seeds, each the parent's bed re-mixed (dem.bed_library = 'remix');
  exact     bed 0 again: its own entry read back (dem.bed_library = 'exact').
Per output (the middle station's radial bearing loads Fr1a..Fr3b, the mid-span sag):
  sd        between-bed sample sd of each group; ratio remixed / fresh with its 95 % interval
            (F distribution, K - 1 and K - 1 degrees of freedom);
  means     the difference remixed - fresh in units of its standard error (Welch t);
  slope     how much of the parent's deviation from the fresh mean the re-mixed beds keep: the
            regression of (remixed mean - fresh mean) on (parent - fresh mean) over the outputs,
            each in units of its fresh sd (0: independent of the parent, 1: the parent's answer);
            its standard error from the re-mixed means' scatter.
Wall time: the run's own summary (wall_time_s.total, dem) of each bed, mean per group.

    .venv/bin/python benchmarks/bed_library.py [--beds K] [--keep]
        (K = 10: about 12 min on an idle core; rows in docs/bed_library.csv; run folders under
        /tmp/bed_library, deleted unless --keep, and with --keep the runs done there are reused)
"""
import argparse
import json
import math
import shutil
import sys
from pathlib import Path

import numpy as np
from scipy import stats

from case_runs import ROOT, run_variant, write_rows

sys.path.insert(0, str(ROOT))
from coupler.case.seeds import bed_seeds  # noqa: E402

WORK = Path("/tmp/bed_library")
CSV = ROOT / "docs" / "bed_library.csv"
CASE = ROOT / "cases" / "three_idlers_quick" / "case.toml"
SEED = 15485863  # bulk.seed's default: the case's own bed
LOADS = ("Fr1a", "Fr1b", "Fr2a", "Fr2b", "Fr3a", "Fr3b")


def case_text(seed: int, mode: str, cache: Path) -> str:
    text = CASE.read_text()
    text = text.replace("[bulk]\n", f"[bulk]\nseed = {seed}\n", 1)
    return text.replace("[dem]\n", f'[dem]\nbed_library = "{mode}"\nbed_cache = "{cache}"\n', 1)


def outputs(s: dict) -> dict:
    out = {k: s["bearing_loads_middle_station_N"][k] for k in LOADS}
    out["sag_mm"] = 1e3 * s["metrics"]["sag_mid_span_m"]
    return out


def run(group: str, k: int, seed: int, mode: str, cache: Path) -> dict:
    folder, text = WORK / f"{group}_{k}", case_text(seed, mode, cache)
    try:  # --keep: a run done with this very case is not run again
        s = json.loads((folder / "results" / "summary.json").read_text())
        if s.get("status") != "done" or (folder / "case.toml").read_text() != text:
            raise ValueError
        wall = json.loads((folder / "wall.json").read_text()) if (folder / "wall.json").is_file() else math.nan
    except (OSError, ValueError):
        s, wall = run_variant(folder, text)
        if s is None:
            raise SystemExit(f"{group} bed {k} failed")
        (folder / "wall.json").write_text(json.dumps(wall))
    lib = s.get("bed_library", {})
    row = {"group": group, "bed": k, "seed": seed, "bed_source": lib.get("bed"), "entry": lib.get("entry"),
           "wall_s": round(wall, 2), "run_total_s": s["wall_time_s"]["total"], "run_dem_s": s["wall_time_s"]["dem"],
           "dem_steps": sum(p.get("steps", 0) for p in s["dem"]["timing"]["phases"].values()),
           "iterations": len(s["history"]), "waited_s": round(sum(h["steady"]["waited_s"] for h in s["history"]), 3),
           "spilled": s["dem"].get("spilled_while_pouring"), **outputs(s)}
    print(f"{group:8s} {k:2d} seed {seed:10d} {row['bed_source']:8s} {row['run_total_s']:6.1f} s: "
          + ", ".join(f"{n} {row[n]:.2f}" for n in (*LOADS, "sag_mm")), flush=True)
    return row


def analyse(rows: list[dict]) -> list[dict]:
    fresh = [r for r in rows if r["group"] == "fresh"]
    remix = [r for r in rows if r["group"] == "remixed"]
    parent = fresh[0]
    K, M = len(fresh), len(remix)
    out, xs, ys, ws = [], [], [], []
    for n in (*LOADS, "sag_mm"):
        f, m = np.array([r[n] for r in fresh]), np.array([r[n] for r in remix])
        sf, sm = f.std(ddof=1), m.std(ddof=1)
        lo, hi = (math.sqrt(q) for q in (stats.f.ppf(0.025, M - 1, K - 1), stats.f.ppf(0.975, M - 1, K - 1)))
        t = (m.mean() - f.mean()) / math.sqrt(sf**2 / K + sm**2 / M)
        xs.append((parent[n] - f.mean()) / sf)
        ys.append((m.mean() - f.mean()) / sf)
        ws.append(sm / sf / math.sqrt(M))
        out.append({"output": n, "fresh_mean": f.mean(), "fresh_sd": sf, "remixed_mean": m.mean(), "remixed_sd": sm,
                    "sd_ratio": sm / sf, "sd_ratio_lo95": sm / sf / hi, "sd_ratio_hi95": sm / sf / lo,
                    "mean_t": t, "parent": parent[n]})
    x, y, w = np.array(xs), np.array(ys), np.array(ws)
    slope = float((x * y).sum() / (x * x).sum())
    slope_se = float(math.sqrt(((x * w) ** 2).sum()) / (x * x).sum())
    return out, slope, slope_se


def main(beds: int, keep: bool):
    if not keep:
        shutil.rmtree(WORK, ignore_errors=True)
    cache = WORK / "cache"
    seeds = bed_seeds(SEED, 2 * beds)
    rows = [run("fresh", 0, seeds[0], "remix", cache)]  # poured, and the library's only entry: the parent
    rows += [run("fresh", k, seeds[k], "off", cache) for k in range(1, beds)]
    rows += [run("remixed", k, seeds[beds + k], "remix", cache) for k in range(beds)]
    rows.append(run("exact", 0, seeds[0], "exact", cache))
    write_rows(CSV, rows)
    stats_rows, slope, slope_se = analyse(rows)
    print(f"\n{'output':8s} {'fresh mean':>10s} {'sd':>7s} {'remixed mean':>12s} {'sd':>7s} {'sd ratio (95 %)':>20s} "
          f"{'t means':>8s} {'parent':>8s}")
    for r in stats_rows:
        print(f"{r['output']:8s} {r['fresh_mean']:10.3f} {r['fresh_sd']:7.3f} {r['remixed_mean']:12.3f} "
              f"{r['remixed_sd']:7.3f} {r['sd_ratio']:6.2f} ({r['sd_ratio_lo95']:.2f}-{r['sd_ratio_hi95']:.2f}) "
              f"{r['mean_t']:8.2f} {r['parent']:8.3f}")
    pooled = float(np.exp(np.mean([math.log(r["sd_ratio"]) for r in stats_rows])))
    print(f"\nsd ratio remixed / fresh, geometric mean over the outputs: {pooled:.2f}")
    print(f"inheritance slope (0 = independent of the parent, 1 = the parent's answer): {slope:.2f} +- {slope_se:.2f}")
    for g in ("fresh", "remixed", "exact"):
        rs = [r for r in rows if r["group"] == g]
        walls = [r["wall_s"] for r in rs if not math.isnan(r["wall_s"])]
        print(f"wall time per bed, {g:8s}: run {np.mean([r['run_total_s'] for r in rs]):6.1f} s (DEM "
              f"{np.mean([r['run_dem_s'] for r in rs]):5.1f} s), process "
              f"{np.mean(walls) if walls else math.nan:6.1f} s; {np.mean([r['dem_steps'] for r in rs]):.0f} DEM steps, "
              f"{np.mean([r['iterations'] for r in rs]):.1f} "
              f"iterations, {np.mean([r['waited_s'] for r in rs]):.2f} s of DEM time in windows discarded as unsteady")
    ex, p = rows[-1], rows[0]
    same = all(ex[n] == p[n] for n in (*LOADS, "sag_mm"))
    print(f"exact reuse of bed 0: {'the same answer to the last digit' if same else 'a different answer'} "
          f"(Fr2a {p['Fr2a']:.6f} / {ex['Fr2a']:.6f} N)")
    if not keep:
        shutil.rmtree(WORK, ignore_errors=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--beds", type=int, default=10)
    ap.add_argument("--keep", action="store_true")
    a = ap.parse_args()
    main(a.beds, a.keep)
