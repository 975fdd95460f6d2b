"""Any reasonable conveyor runs: a corpus of physics-only conveyor scenes, each
`check`ed and run with case.fidelity = 'auto' as a new user would, at a particle count the
corpus caps (bulk.radius pinned larger than auto's where the cap binds), one bed each
(dem.beds = 1: the scenes are on trial, not their statistics).

Three designed cases (d00-d02) follow the 32: wide, deep troughs (1.4-2.0 m, 40-45 deg) loaded to
90-95 % of their DIN cross-section at CEMA's 2 % string sag. The corpus spans what a designer meets: belt width 0.5-2.0 m (DIN 22107's centre roll for
each width), troughing 20-45 deg, pitch 0.8-2.0 m, tension 5-80 kN (raised in three cases of four to a designer's 1.5 % sag), speed 0-6 m/s, steel-cord
and fabric belts given as presets, as constructions and as measured sections, three bulks
(gravel, coal, iron ore) and fills from 20 % to 100 % of the DIN 22101 cross-section (20 deg
surcharge). The cases come from a fixed seed: the same corpus every time.

Every case must end as `done` (converged, converged within noise, or one-way) or as a clean
refusal at a documented limit (exit 2, one paragraph; docs/stability.md): never an engine
abort, a traceback, or a run that stopped at coupling.max_iterations.

    .venv/bin/python benchmarks/scene_corpus.py [--jobs 2] [--only NAME,...] [--replot]
        about 25 min on 2 cores; writes docs/scene_corpus.csv and prints the table
        (--replot prints it from the CSV)
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("COUPLER_BED_CACHE", "off")  # costs of pours: no bed library (benchmarks/case_runs.py)
CSV = ROOT / "docs" / "scene_corpus.csv"
N_CASES = 32
MAX_PARTICLES = 3000  # the corpus's cap: the physics, not the statistics, is on trial here
SEED = 20261218

# DIN 22107: centre roll length for a three-roll set per belt width (m)
CENTRE_ROLL = {0.5: 0.2, 0.65: 0.25, 0.8: 0.315, 1.0: 0.38, 1.2: 0.465, 1.4: 0.53, 1.6: 0.6, 1.8: 0.67, 2.0: 0.75}

# name: (particle density, bulk density kg/m^3, friction, rolling friction, restitution)
BULKS = {
    "gravel": (2650.0, 1500.0, 0.6, 0.2, 0.4),
    "coal": (1400.0, 850.0, 0.5, 0.15, 0.3),
    "ore": (4800.0, 2600.0, 0.55, 0.2, 0.35),
}

# belt sections: (kind, [belt_section] lines, mass per area kg/m^2)
BELTS = [
    ("ST2500 preset", ['preset = "ST2500"'], 33.0),
    ("EP800/4 preset", ['preset = "EP800/4"'], 17.0),
    ("ST1000 construction", ['form = "steel_cord"', "cord_diameter = 4.0e-3", "cord_pitch = 12.0e-3",
                             "cord_modulus = 78.0e9", "cord_bending_factor = 0.2", "top_cover = 5.0e-3",
                             "bottom_cover = 4.0e-3", "rubber_modulus = 7.0e6", "rubber_poisson = 0.49"], 20.0),
    ("ST5400 construction", ['form = "steel_cord"', "cord_diameter = 10.9e-3", "cord_pitch = 17.0e-3",
                             "cord_modulus = 78.0e9", "cord_bending_factor = 0.2", "top_cover = 10.0e-3",
                             "bottom_cover = 8.0e-3", "rubber_modulus = 7.0e6", "rubber_poisson = 0.49"], 52.0),
    ("EP400/3 construction", ['form = "fabric"', "plies = 3", "ply_thickness = 0.9e-3", "ply_modulus_L = 1.0e9",
                              "ply_modulus_T = 0.35e9", "top_cover = 4.0e-3", "bottom_cover = 2.0e-3",
                              "rubber_modulus = 7.0e6", "rubber_poisson = 0.49"], 11.0),
    ("EP1000/5 construction", ['form = "fabric"', "plies = 5", "ply_thickness = 1.1e-3", "ply_modulus_L = 1.45e9",
                               "ply_modulus_T = 0.45e9", "top_cover = 6.0e-3", "bottom_cover = 3.0e-3",
                               "rubber_modulus = 7.0e6", "rubber_poisson = 0.49"], 20.0),
    # a measured section (a fabric belt's test values; thickness then given in [belt])
    ("measured fabric", ['form = "measured"', "membrane_L = 5.0e6", "membrane_T = 1.5e6", "membrane_shear = 0.4e6",
                         "nu_LT = 0.3", "bending_L = 4.0", "bending_T = 2.5", "bending_twist = 1.5",
                         "shear_13 = 2.0e5", "shear_23 = 2.0e5"], 15.0),
    ("measured steel cord", ['form = "measured"', "membrane_L = 2.0e8", "membrane_T = 2.0e6",
                             "membrane_shear = 1.0e6", "nu_LT = 0.3", "bending_L = 120.0", "bending_T = 40.0",
                             "bending_twist = 30.0", "shear_13 = 5.0e5", "shear_23 = 5.0e5"], 30.0),
]
MEASURED_THICKNESS = {"measured fabric": 0.012, "measured steel cord": 0.02}


def din_area(B, lM, lam):
    from coupler.baselines.analytic import din_cross_section

    return din_cross_section(B, lM, lam, 20.0).A


def corpus(n: int = N_CASES, seed: int = SEED) -> list[dict]:
    """The corpus's cases: dicts with name, case.toml text and the parameters (deterministic)."""
    rng = np.random.default_rng(seed)
    # a Latin hypercube over the continuous ranges: every range is covered evenly
    u = (rng.permuted(np.tile(np.arange(n), (6, 1)), axis=1).T + rng.random((n, 6))) / n
    widths = sorted(CENTRE_ROLL)
    out = []
    for k in range(n):
        B = widths[min(int(u[k, 0] * len(widths)), len(widths) - 1)]
        lM = CENTRE_ROLL[B]
        lam = 20.0 + 25.0 * u[k, 1]
        a = 0.8 + 1.2 * u[k, 2]
        T = math.exp(math.log(5e3) + (math.log(80e3) - math.log(5e3)) * u[k, 3])
        v = 0.0 if k % 11 == 5 else 6.0 * u[k, 4]  # some standing belts
        fill = 0.2 + 0.8 * u[k, 5]
        belt_name, belt_lines, mass = BELTS[k % len(BELTS)]
        bulk = list(BULKS)[k % len(BULKS)] if k % 2 == 0 else list(BULKS)[(k // 2) % len(BULKS)]
        rho, rho_b, mu, mur, e = BULKS[bulk]
        A = fill * din_area(B, lM, lam)
        if k % 4:
            # a designer's tension: at least what keeps the string sag q a^2 / (8T) at 1.5 % of the
            # pitch (DIN 22101 asks for 0.5-2 %); every fourth case keeps the drawn tension and
            # tests the refusal at the linear shell's limit instead
            q = 9.81 * (mass * B + A * rho_b)
            T = max(T, min(q * a / (8 * 0.015), 80e3))
        L = 2 * a
        r_auto = 0.05 * lM
        r_cap = (A * L * rho_b / rho / (MAX_PARTICLES * 4.0 / 3.0 * math.pi)) ** (1.0 / 3.0)
        r = min(max(r_auto, r_cap), lM / 8.0)
        name = f"c{k:02d}"
        thick = MEASURED_THICKNESS.get(belt_name)
        text = "\n".join([
            "[case]", f'name = "{name}"', 'kind = "conveyor"',
            f'description = "scene corpus: B {B} m, {lam:.1f} deg, pitch {a:.2f} m, {T / 1e3:.1f} kN, {v:.2f} m/s, '
            f'{belt_name}, {bulk}, fill {100 * fill:.0f} % of DIN"',
            "", "[belt]", f"width = {B}", f"pitch = {a:.3f}", f"troughing_angle_deg = {lam:.2f}",
            f"centre_roll = {lM}", f"mass_per_area = {mass}", f"tension = {T:.1f}", f"speed = {v:.3f}",
            *([f"thickness = {thick}"] if thick else []),
            "", "[belt_section]", *belt_lines,
            "", "[bulk]", f"radius = {r:.4f}", f"density = {rho}", f"bulk_density = {rho_b}", f"cross_section = {A:.5f}",
            "youngs_modulus = 1.0e7", "poisson_ratio = 0.25", f"restitution = {e}", f"friction = {mu}",
            f"belt_friction = {mu}", f"rolling_friction = {mur}", f"fill_width = {0.5 * B:.3f}",
            # one bed: the corpus tries the scenes, not their statistics (auto would run 2-8)
            "", "[dem]", "beds = 1", ""])
        out.append({"name": name, "text": text, "B_m": B, "angle_deg": round(lam, 1), "pitch_m": round(a, 3),
                    "tension_kN": round(T / 1e3, 1), "speed_m_s": round(v, 2), "belt": belt_name, "bulk": bulk,
                    "fill_of_din": round(fill, 2), "radius_m": round(r, 4), "radius_pinned": r > r_auto + 1e-12})
    return out + designed()


# Wide, deep troughs loaded near their DIN 22101 cross-section at a designer's tension (CEMA's 2 %
# string sag), where a belt's centre strip sags up to twice the string: (B, angle, pitch, belt, bulk, fill)
DESIGNED = [(1.6, 45.0, 1.2, 0, "ore", 0.9), (2.0, 45.0, 1.4, 5, "coal", 0.95), (1.4, 40.0, 1.5, 2, "gravel", 0.95)]


def designed() -> list[dict]:
    out = []
    for k, (B, lam, a, ib, bulk, fill) in enumerate(DESIGNED):
        lM = CENTRE_ROLL[B]
        belt_name, belt_lines, mass = BELTS[ib]
        rho, rho_b, mu, mur, e = BULKS[bulk]
        A = fill * din_area(B, lM, lam)
        T = 9.81 * (mass * B + A * rho_b) * a / (8 * 0.02)
        r = min(max(0.05 * lM, (A * 2 * a * rho_b / rho / (MAX_PARTICLES * 4.0 / 3.0 * math.pi)) ** (1.0 / 3.0)), lM / 8.0)
        name = f"d{k:02d}"
        text = "\n".join([
            "[case]", f'name = "{name}"', 'kind = "conveyor"',
            f'description = "designed: B {B} m, {lam:.0f} deg, pitch {a:.2f} m, {T / 1e3:.1f} kN (2 % string sag), '
            f'{belt_name}, {bulk}, fill {100 * fill:.0f} % of DIN"',
            "", "[belt]", f"width = {B}", f"pitch = {a:.3f}", f"troughing_angle_deg = {lam:.2f}",
            f"centre_roll = {lM}", f"mass_per_area = {mass}", f"tension = {T:.1f}", "speed = 3.0",
            "", "[belt_section]", *belt_lines,
            "", "[bulk]", f"radius = {r:.4f}", f"density = {rho}", f"bulk_density = {rho_b}", f"cross_section = {A:.5f}",
            "youngs_modulus = 1.2e7", "poisson_ratio = 0.25", f"restitution = {e}", f"friction = {mu}",
            f"belt_friction = {mu}", f"rolling_friction = {mur}", f"fill_width = {0.55 * B:.3f}",
            "", "[dem]", "beds = 1", ""])
        out.append({"name": name, "text": text, "B_m": B, "angle_deg": lam, "pitch_m": a, "tension_kN": round(T / 1e3, 1),
                    "speed_m_s": 3.0, "belt": belt_name, "bulk": bulk, "fill_of_din": fill, "radius_m": round(r, 4),
                    "radius_pinned": r > 0.05 * lM + 1e-12})
    return out


def classify(check, run, summary) -> tuple[str, str]:
    """(outcome, detail): done / refused (clean, exit 2, no traceback) / FAIL ...."""
    def clean_refusal(p):
        return p.returncode == 2 and "Traceback" not in p.stderr and p.stderr.strip()

    if check.returncode != 0:
        if clean_refusal(check):
            return "refused by check", check.stderr.strip().splitlines()[-1][:300]
        return "FAIL: check crashed", check.stderr[-300:]
    if run is None:
        return "FAIL: not run", ""
    if run.returncode == 0 and summary and summary.get("status") == "done":
        ended = summary.get("ended_by")
        if ended == "max_iterations":
            return "FAIL: max_iterations", ""
        return "done", ended
    if clean_refusal(run) and summary and summary.get("status") == "failed" and "LIGGGHTS" not in run.stderr[:200]:
        return "refused at run time", run.stderr.strip().splitlines()[-1][:300]
    return "FAIL: abort or crash", run.stderr[-400:]


def run_one(c: dict, work: Path) -> dict:
    folder = work / c["name"]
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "case.toml").write_text(c["text"])
    cmd = [sys.executable, "-m", "coupler"]
    t0 = time.perf_counter()
    check = subprocess.run(cmd + ["check", str(folder)], cwd=ROOT, capture_output=True, text=True)
    run, summary = None, None
    if check.returncode == 0:
        run = subprocess.run(cmd + [str(folder), "--quiet"], cwd=ROOT, capture_output=True, text=True)
        try:
            summary = json.loads((folder / "results" / "summary.json").read_text())
        except (OSError, ValueError):
            summary = None
    wall = time.perf_counter() - t0
    outcome, detail = classify(check, run, summary)
    row = {k: v for k, v in c.items() if k != "text"}
    row.update({"outcome": outcome, "detail": detail.replace("\n", " "), "wall_s": round(wall, 1),
                "iterations": None, "particles": None, "sag_mm": None, "sag_over_string": None,
                "centre_roll_share": None, "mode": None})
    if summary and summary.get("status") == "done":
        met, fr = summary.get("metrics", {}), summary.get("bearing_loads_middle_station_N") or {}
        total = sum(v for k, v in fr.items() if k.startswith("Fr") and isinstance(v, (int, float)))
        row.update({"iterations": summary.get("iterations"), "mode": summary.get("mode"),
                    "particles": summary.get("dem", {}).get("particles_on_belt_at_start"),
                    "sag_mm": round(1e3 * met.get("sag_mid_span_m", float("nan")), 2),
                    "sag_over_string": round(met.get("sag_over_string", float("nan")), 3),
                    "centre_roll_share": round((fr.get("Fr2a", 0) + fr.get("Fr2b", 0)) / total, 3) if total else None})
    if row["outcome"].startswith("FAIL") and (folder / "results" / "summary.json").is_file():
        # what to diagnose a failure with (the summary's history, the log), not the 20-60 MB of fields
        keep = Path(tempfile.gettempdir()) / "scene_corpus_failed" / c["name"]
        keep.mkdir(parents=True, exist_ok=True)
        for f in ("summary.json", "run.log", "case_used.toml"):
            if (folder / "results" / f).is_file():
                shutil.copy(folder / "results" / f, keep / f)
        row["detail"] = (row["detail"] + f" (summary kept in {keep})").strip()
    shutil.rmtree(folder, ignore_errors=True)  # 20-60 MB a run
    print(f"{row['name']}: {row['outcome']} ({row['wall_s']:.0f} s) {row['detail'][:160]}", flush=True)
    return row


def table(rows) -> str:
    head = ("case", "outcome", "wall s", "iter", "particles", "sag mm", "sag/string", "centre share", "scene")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        scene = (f"B {r['B_m']} m, {r['angle_deg']} deg, a {r['pitch_m']} m, {r['tension_kN']} kN, {r['speed_m_s']} m/s, "
                 f"{r['belt']}, {r['bulk']}, fill {float(r['fill_of_din']):.0%}")
        lines.append("| " + " | ".join(str(x if x not in (None, "") else "-") for x in (
            r["name"], r["outcome"], r["wall_s"], r["iterations"], r["particles"], r["sag_mm"], r["sag_over_string"],
            r["centre_roll_share"], scene)) + " |")
    n = len(rows)
    done = sum(r["outcome"] == "done" for r in rows)
    ref = sum(r["outcome"].startswith("refused") for r in rows)
    fail = n - done - ref
    total = sum(float(r["wall_s"]) for r in rows)
    lines.append(f"\n{n} cases: {done} done, {ref} refused at a named limit, {fail} failed; {total / 60:.1f} min of "
                 "run time in all (summed over the parallel jobs)")
    return "\n".join(lines)


def write_page(rows, minutes, jobs):
    """docs/scene_corpus.md: what the corpus is, how each case ended, and the refusals' limits."""
    refused = [r for r in rows if r["outcome"].startswith("refused")]
    text = [
        "# The scene corpus: physics-only conveyors, run as a new user would",
        "",
        "`benchmarks/scene_corpus.py` (the docstring says how the 32 cases are drawn and the 3 designed ones chosen) checks and runs each",
        "case with `case.fidelity = \"auto\"`, one bed and at most 3000 particles, and classifies how it ends:",
        "`done` (converged, converged within noise, or one-way), `refused by check` / `refused at run time`",
        "(exit 2, one paragraph, at a limit of `docs/stability.md`), or `FAIL` (an engine abort, a traceback,",
        "a stop at `coupling.max_iterations`). The fastest three `done` cases, a fabric belt among them, run",
        "in `make test` (`tests/test_scene_corpus.py`).",
        "",
        f"Last run: {minutes:.0f} min on this 2-core machine with {jobs} cases at a time.",
        "",
        table(rows),
        "",
        "The refusals and the limits they name:",
        "",
        *[f"- {r['name']}: {r['detail'][:240]}" for r in refused],
        "",
    ]
    (ROOT / "docs" / "scene_corpus.md").write_text("\n".join(text), encoding="utf-8")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--only", default="", help="comma-separated case names")
    p.add_argument("--replot", action="store_true", help="print the table from docs/scene_corpus.csv")
    a = p.parse_args(argv)
    if a.replot:
        with open(CSV) as fh:
            print(table(list(csv.DictReader(fh))))
        return 0
    cases = corpus()
    if a.only:
        keep = set(a.only.split(","))
        cases = [c for c in cases if c["name"] in keep]
    work = Path(tempfile.mkdtemp(prefix="scene_corpus_"))
    t0 = time.perf_counter()
    try:
        with ThreadPoolExecutor(a.jobs) as ex:
            rows = list(ex.map(lambda c: run_one(c, work), cases))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"\nwall time of the corpus: {(time.perf_counter() - t0) / 60:.1f} min with {a.jobs} jobs\n")
    if not a.only:
        with open(CSV, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        write_page(rows, (time.perf_counter() - t0) / 60, a.jobs)
    print(table(rows))
    return 0 if all(r["outcome"] == "done" or r["outcome"].startswith("refused") for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
