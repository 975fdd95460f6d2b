"""Stability map "stiffness": how soft may the DEM-reduced particle modulus be?

A softer particle allows a longer time step (dt ~ t_R ~ 1/sqrt(E)), but its contacts
overlap more, the bed settles deeper and, past some point, the loads change. Swept: the
particle Young's modulus E of the reduced seed conveyor (cases/three_idlers_quick, one-way,
through the CLI) with the time step kept at the case's fraction of the Rayleigh time; per E
the bearing loads of the middle station with their standard errors and the sag, and from a
DEM-only bed of the same bulk on a flat plate (dem_bed.py) the wall overlaps / radius and the
bed's settlement. Two more beds (seeds) at the case's modulus show how far two runs differ
by their random packing alone: 3-10 x a window's standard error, so the criterion adds that
scatter: every load within Z_LIMIT combined errors (both windows' standard errors, both runs'
bed-to-bed scatter) of the stiffest run's. The overlap estimate calibrated here
(coupler/preflight/overlap.py) is what the tool checks before a run.
"""
from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from case_runs import ROOT, pyplot, run_variant, set_keys
from coupler.preflight import overlap
from stability import dem_bed

NAME = "stiffness"
TITLE = "Softened particle stiffness: bearing loads and overlaps against E"

MODULI = (3.0e6, 1.0e7, 3.0e7, 1.0e8, 3.0e8)  # Pa; the case uses 1e7, gravel ~1e10
CASE_E = 1.0e7
CASE = ROOT / "cases" / "three_idlers_quick"
LOADS = ("Fr1a", "Fr1b", "Fr2a", "Fr2b")
SEED = 15485863  # the case's bulk.seed
# More beds at the case's modulus: how much one run's loads differ from another's by the bed's
# random packing alone, which a window's standard error does not contain (conveyor/report.py).
SEEDS = (67867967, 86028121)  # primes; 32452843 is the adapter's size-distribution seed
# Combined errors a load may differ from the stiffest run's: the worst of four loads passes 2.0 by
# chance alone 17 % of the time; 2.5 is the 5 % level for the worst of four (Sidak: 1.27 % each).
Z_LIMIT = 2.5
BED_SETTLE = 0.6  # s: the poured bed comes to rest (kinetic energy decayed) on the plate
BED_CONTACTS = (0.05, 0.01)  # s window, s interval of the contact samples
# LIGGGHTS 3.8 refuses E < 5 MPa in SI units unless told 'soft_particles yes'
LIGGGHTS_FLOOR = 5.0e6
SOFT = "soft_particles yes"


def _timestep(dt0: float, e0: float, e: float, interval: float) -> float:
    """The case's dt/t_R at modulus e, rounded down to divide the sample interval."""
    dt = dt0 * math.sqrt(e0 / e)
    return interval / math.ceil(interval / dt - 1e-9)


def conveyor_run(work: Path, e: float, seed: int = SEED) -> dict:
    base = (CASE / "case.toml").read_text()
    dt = _timestep(2.0e-4, CASE_E, e, 0.01)  # the case's dem.timestep at its modulus, its sample interval
    text = set_keys(base, {"youngs_modulus": f"{e:.6g}", "timestep": f"{dt:.6g}", "mode": '"one-way"'})
    if seed != SEED:
        text = text.replace("\n[bulk]\n", f"\n[bulk]\nseed = {seed}\n", 1)
    if e < LIGGGHTS_FLOOR:
        text = text.replace("\n[dem]\n", f'\n[dem]\nextra_commands = ["{SOFT}"]\n', 1)
    text += "\n[output]\nvtk = false\nplots = false\n"
    folder = work / (f"conveyor_E{e:.0e}" + ("" if seed == SEED else f"_s{seed}"))
    summary, wall = _done(folder, text) or run_variant(folder, text)
    row = {"E_Pa": e, "seed": seed, "timestep_s": dt, "wall_s": round(wall, 1)}
    if summary is None:
        return {**row, "status": "failed"}
    loads, se = summary["bearing_loads_middle_station_N"], summary["bearing_loads_middle_station_se_N"] or {}
    for k in LOADS:
        row[f"{k}_N"] = loads[k]
        row[f"{k}_se_N"] = se.get(k)
    row["sag_mm"] = 1e3 * summary["metrics"]["sag_mid_span_m"]
    sag_se = summary["metrics"].get("sag_mid_span_se_m")
    row["sag_se_mm"] = None if sag_se is None else 1e3 * sag_se
    row["estimated_overlap_ratio"] = None  # filled in by measure() once calibrated
    row["status"] = summary["status"]
    return row


def _done(folder: Path, text: str):
    """(summary, wall time) of a finished run of exactly this case text, else None: a map
    extended by more runs does not repeat the ones it has."""
    try:
        if (folder / "case.toml").read_text() == text:
            summary = json.loads((folder / "results" / "summary.json").read_text())
            if summary.get("status") == "done":
                return summary, summary.get("wall_time_s", {}).get("total", float("nan"))
    except (OSError, ValueError):
        pass
    return None


def bed_run(work: Path, e: float) -> dict:
    """Overlaps and settlement of the DEM bed at modulus e (flat plate, frictionless sides)."""
    mat = dem_bed.softened(e)
    sc = dem_bed.scene(mat)
    if e < LIGGGHTS_FLOOR:
        sc = replace(sc, native_commands=[SOFT])
    dem, _ = dem_bed.open_bed(work / f"bed_E{e:.0e}", sc)
    try:
        dem.advance(BED_SETTLE, "settle")
        c = dem.average_contacts(*BED_CONTACTS)
        parts = dem.particles("bed")
    finally:
        dem.close()
    r = mat.radius
    z = parts.position[:, 2]
    n = len(z)
    # The bed as a uniform layer: height 2 z_cm (the plate is at z = 0), solid fraction from it.
    z_cm = float(z.mean())
    phi = n * 4.0 / 3.0 * math.pi * r**3 / (dem_bed.L * dem_bed.W * 2 * z_cm)
    p = dem_bed.bed_weight(n, mat) / (dem_bed.L * dem_bed.W)  # plate pressure, Pa
    ov = c.overlap[c.overlap > 0] / r
    return {"bed_particles": n, "bed_pressure_Pa": p, "bed_height_m": 2 * z_cm, "bed_solid_fraction": phi,
            "bed_contacts_per_sample": len(ov) / c.n_samples, "overlap_mean_ratio": float(ov.mean()),
            "overlap_max_ratio": float(ov.max()),
            # the constant of the estimate that reproduces this bed's mean overlap (coupler/preflight/overlap.py)
            "calibrated_c": overlap.constant_from(float(ov.mean()), p, e, mat.poisson_ratio)}


def measure(work: Path) -> list[dict]:
    work.mkdir(parents=True, exist_ok=True)
    rows = []
    for e in MODULI:
        row = {**conveyor_run(work, e), **bed_run(work, e)}
        print(json.dumps(row), flush=True)
        rows.append(row)
    for seed in SEEDS:
        row = {**conveyor_run(work, CASE_E, seed), **bed_run(work, CASE_E)}
        print(json.dumps(row), flush=True)
        rows.append(row)
    # the conveyor's estimate with the constant calibrated on these beds (coupler/preflight/overlap.py ships it)
    c = float(np.mean([r["calibrated_c"] for r in rows]))
    _, p, _ = overlap.bottom_pressure(_case())
    for row in rows:
        row["estimated_overlap_ratio"] = overlap.ratio(p, row["E_Pa"], dem_bed.SEED_BULK.poisson_ratio, c)
    _deviations(rows)
    return rows


def _case() -> dict:
    from coupler.case.case import load_case

    return load_case(CASE)


def _sweep(rows) -> list[dict]:
    return sorted((r for r in rows if r.get("status") == "done" and int(r["seed"]) == SEED), key=lambda r: r["E_Pa"])


def bed_scatter(rows) -> dict:
    """Each load's scatter from one bed to the next: the residual standard deviation of all
    runs about a straight line in log E (every run is another bed; a trend with E is taken out),
    and that line's slope per decade of E with its standard error."""
    done = [r for r in rows if r.get("status") == "done"]
    x = np.log10([r["E_Pa"] for r in done])
    a = np.vstack([x, np.ones_like(x)]).T
    out = {}
    for k in LOADS:
        y = np.array([r[f"{k}_N"] for r in done])
        coef = np.linalg.lstsq(a, y, rcond=None)[0]
        res = y - a @ coef
        s2 = res @ res / (len(y) - 2)
        out[k] = {"scatter_N": float(np.sqrt(s2)), "slope_N_per_decade": float(coef[0]),
                  "slope_se_N_per_decade": float(np.sqrt(s2 * np.linalg.inv(a.T @ a)[0, 0])),
                  "mean_N": float(y.mean())}
    return out


def _deviations(rows) -> None:
    """Each load of the sweep against the stiffest run's (worst of the four): in combined
    standard errors of the two windows (z_se), and with the bed-to-bed scatter of either run
    added (z): the loads of two beds differ by that scatter even at one modulus (the seeds)."""
    sweep = _sweep(rows)
    ref = sweep[-1]
    scatter = {k: v["scatter_N"] for k, v in bed_scatter(rows).items()}
    for r in rows:
        r["z_se_worst"] = r["z_worst"] = r["worst_load"] = None
        if r.get("status") != "done":
            continue
        se2 = {k: r[f"{k}_se_N"] ** 2 + ref[f"{k}_se_N"] ** 2 for k in LOADS}
        d = {k: abs(r[f"{k}_N"] - ref[f"{k}_N"]) for k in LOADS}
        z = {k: d[k] / math.sqrt(se2[k] + 2 * scatter[k] ** 2) for k in LOADS}
        worst = max(z, key=z.get)
        r["z_worst"], r["worst_load"] = round(z[worst], 2), worst
        r["z_se_worst"] = round(max(d[k] / math.sqrt(se2[k]) for k in LOADS), 1)


def limit(rows: list[dict]) -> dict:
    """The softest modulus whose loads (and those of every stiffer run) are within Z_LIMIT
    combined errors of the stiffest run's, and the estimated overlap ratio there."""
    _deviations(rows)
    sweep = _sweep(rows)[::-1]  # stiffest first
    edge = sweep[0]
    for r in sweep[1:]:
        if r["z_worst"] > Z_LIMIT:
            break
        edge = r
    softer = [r for r in sweep if r["E_Pa"] < edge["E_Pa"]]
    c = [r["calibrated_c"] for r in rows if r.get("calibrated_c")]
    same = [r for r in rows if r.get("status") == "done" and r["E_Pa"] == CASE_E]
    sc = bed_scatter(rows)
    seeds_z_se = max(abs(a[f"{k}_N"] - b[f"{k}_N"]) / math.hypot(a[f"{k}_se_N"], b[f"{k}_se_N"])
                     for k in LOADS for i, a in enumerate(same) for b in same[i + 1:]) if len(same) > 1 else None
    return {"softest_modulus_Pa": edge["E_Pa"], "estimated_overlap_ratio_at_limit": edge["estimated_overlap_ratio"],
            "bed_mean_overlap_ratio_at_limit": edge["overlap_mean_ratio"],
            "first_failing_modulus_Pa": softer[0]["E_Pa"] if softer else None,
            "first_failing_z": softer[0]["z_worst"] if softer else None,
            "criterion": f"every middle-station load within {Z_LIMIT:g} combined errors of the stiffest run's: both "
                         "windows' standard errors and both runs' bed-to-bed scatter (residual scatter of all runs "
                         "about a line in log E)",
            "reference_modulus_Pa": sweep[0]["E_Pa"],
            "bed_scatter_N": {k: round(v["scatter_N"], 3) for k, v in sc.items()},
            "slope_percent_per_decade": {k: f"{100 * v['slope_N_per_decade'] / v['mean_N']:+.2f} +- "
                                         f"{100 * v['slope_se_N_per_decade'] / v['mean_N']:.2f}" for k, v in sc.items()},
            "beds_at_case_modulus": len(same),
            "largest_z_se_between_beds_of_one_modulus": None if seeds_z_se is None else round(seeds_z_se, 1),
            "calibrated_c_mean": float(np.mean(c)) if c else None,
            "calibrated_c_spread": float(np.ptp(c)) if c else None}


def plot(png: Path, rows: list[dict]) -> None:
    plt = pyplot()
    _deviations(rows)
    ok = _sweep(rows)
    ref = ok[-1]
    scatter = {k: v["scatter_N"] for k, v in bed_scatter(rows).items()}
    seeds = [r for r in rows if r.get("status") == "done" and int(r["seed"]) != SEED]
    e = np.array([r["E_Pa"] for r in ok])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.5, 4.8), dpi=120)
    for n, k in enumerate(LOADS):
        f = 1.0 + 0.04 * (n - 1.5)  # side by side
        err = [2 * math.sqrt(r[f"{k}_se_N"] ** 2 + ref[f"{k}_se_N"] ** 2 + 2 * scatter[k] ** 2) / ref[f"{k}_N"]
               for r in ok[:-1]]
        line = a1.errorbar(e[:-1] * f, [100 * (r[f"{k}_N"] / ref[f"{k}_N"] - 1) for r in ok[:-1]],
                           yerr=100 * np.array(err), marker="o", capsize=3, label=k)
        a1.plot([CASE_E * f] * len(seeds), [100 * (r[f"{k}_N"] / ref[f"{k}_N"] - 1) for r in seeds], "x",
                color=line[0].get_color())
    a1.axhline(0.0, color="0.5", lw=1)
    a1.set_xscale("log")
    a1.set_xlim((0.7 * e[0], 1.4 * e[-1]))
    a1.set_xlabel("particle Young's modulus E (Pa)")
    a1.set_ylabel(f"load / load at {ref['E_Pa']:.0e} Pa - 1 (%)")
    a1.set_title("middle-station loads (one-way); bars 2 combined errors, x: other beds", fontsize=9)
    a1.legend(fontsize=8, ncol=4, loc="lower left")
    a2.plot(e[:-1], [r["z_worst"] for r in ok[:-1]], "ko-", label="worst of 4 loads (SE + bed scatter)")
    a2.plot(e[:-1], [r["z_se_worst"] for r in ok[:-1]], "k.:", lw=0.8, label="same, window SE only")
    a2.axhline(Z_LIMIT, color="r", ls="--", lw=1, label=f"limit {Z_LIMIT:g} (5 % level, worst of 4)")
    a2.set_xscale("log")
    a2.set_xlim(0.7 * e[0], 1.4 * e[-1])
    a2.set_ylim(0, None)
    a2.set_xlabel("particle Young's modulus E (Pa)")
    a2.set_ylabel("|load - stiffest| / combined error")
    b = a2.twinx()
    b.plot(e, [100 * r["overlap_mean_ratio"] for r in ok], "s--", color="tab:blue", label="bed: mean wall overlap")
    b.plot(e, [100 * r["overlap_max_ratio"] for r in ok], "^--", color="tab:cyan", label="bed: max wall overlap")
    b.plot(e, [100 * r["estimated_overlap_ratio"] for r in ok], "x:", color="tab:purple",
           label="conveyor: estimated overlap")
    b.set_yscale("log")
    b.set_ylabel("overlap / radius (%)")
    h1, l1 = a2.get_legend_handles_labels()
    h2, l2 = b.get_legend_handles_labels()
    a2.set_title("deviation from the stiffest run, and overlaps", fontsize=9)
    fig.tight_layout(rect=(0, 0.13, 1, 1))
    fig.legend(h1 + h2, l1 + l2, fontsize=7, loc="lower right", ncol=3)
    fig.savefig(png)
    plt.close(fig)
