"""What the FE engine's own process costs against the FE in the coupler's process, in one run.

1. FE alone, the quick conveyor's belt (26 190 dofs): the start-up (in process: imports, mesh,
   forms, factorisation; external: the process start and the same inside it) and the per-solve time
   of a coupling step (load.npz out, the solve, solution.npz back) against the in-process solve,
   alternating the two ``REPEAT`` times; the exchange's own share (file writes and reads, the round
   trip) from the client's clock.
2. The quick case (cases/three_idlers_quick) as a user runs it, fe.process = 'in_process' against
   'external', alternating, ``RUNS`` runs each: wall time and the summary's FE phase; the numbers
   compared key by key (the same DEM, so the same bits).
3. The quick case one-way (coupling.mode = 'one-way': the DEM never sees the FE's answer) with the
   FE engine on 1 and on 2 ranks: the largest relative difference over every number of summary.json,
   the direct solver's round-off.

    .venv/bin/python benchmarks/fe_process_cost.py [RUNS]      (about 1 min per run; RUNS = 2: 4 min)
"""
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from case_runs import ROOT, run_variant

sys.path.insert(0, str(ROOT))
REPEAT = 3
RUNS = int(sys.argv[1]) if len(sys.argv) > 1 else 2
CASE = ROOT / "cases" / "three_idlers_quick"
SOLVES = 20


def fe_alone():
    from coupler.case.case import load_case
    from coupler.scenes.conveyor.model import build_model

    case = load_case(CASE)
    print(f"FE alone, {CASE.name}: start-up and one coupling step's solve ({SOLVES} solves), {REPEAT} rounds")
    print(f"{'round':>5} {'process':>11} {'start-up s':>10} {'solve ms':>9} {'exchange ms':>11}")
    rows = {"in_process": [], "external": []}
    for r in range(REPEAT):
        for mode in ("in_process", "external"):
            t0 = time.perf_counter()
            bm, model = build_model(case.replace(fe={"process": mode}))
            start = time.perf_counter() - t0
            F = np.random.default_rng(r).normal(size=bm.mesh.nodes.shape)
            model.solve(F, True)  # the first solve's one-off costs are in neither column
            ex0 = getattr(model, "exchange_s", 0.0)
            t0 = time.perf_counter()
            for _ in range(SOLVES):
                model.solve(F, True)
            per = (time.perf_counter() - t0) / SOLVES
            ex = (getattr(model, "exchange_s", 0.0) - ex0) / SOLVES
            getattr(model, "close", lambda: None)()
            rows[mode].append((start, per))
            print(f"{r:>5} {mode:>11} {start:>10.2f} {1e3 * per:>9.1f} {1e3 * ex:>11.2f}")
    med = {m: np.median(np.array(v), axis=0) for m, v in rows.items()}
    print(f"median: start-up {med['external'][0]:.2f} s external vs {med['in_process'][0]:.2f} s in process "
          f"(the first in-process build of a process pays DOLFINx's import, later ones do not); solve "
          f"{1e3 * med['external'][1]:.1f} vs {1e3 * med['in_process'][1]:.1f} ms "
          f"(+{1e3 * (med['external'][1] - med['in_process'][1]):.1f} ms per step)")


def _differences(a, b, path=""):
    # fe_engine: the external run's own record of its FE process (calls, exchange), not a result
    skip = {"wall_time_s", "timings_s", "timing", "started", "finished", "report", "_out", "engines", "fe_engine"}
    out = []
    if isinstance(a, dict):
        for k in a:
            if k not in skip:
                out += _differences(a[k], b.get(k) if isinstance(b, dict) else None, f"{path}{k}.")
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            out += _differences(x, y, f"{path}{i}.")
    elif a != b:
        out.append(path.rstrip("."))
    return out


def whole_runs():
    text = (CASE / "case.toml").read_text()
    tmp = Path(tempfile.mkdtemp(prefix="fe-process-cost-"))
    print(f"\n{CASE.name} as a user runs it, {RUNS} runs each, alternating")
    print(f"{'run':>3} {'process':>11} {'wall s':>7} {'FE phase s':>10} {'DEM phase s':>11}")
    walls = {"in_process": [], "external": []}
    last = {}
    try:
        for r in range(RUNS):
            for mode in ("in_process", "external"):
                s, wall = run_variant(tmp / f"{mode}-{r}", text + f'\n[fe]\nprocess = "{mode}"\n')
                if s is None:
                    print(f"{r:>3} {mode:>11} failed")
                    continue
                walls[mode].append(wall)
                last[mode] = s
                w = s["wall_time_s"]
                print(f"{r:>3} {mode:>11} {wall:>7.1f} {w['fe']:>10.2f} {w['dem']:>11.1f}")
                shutil.rmtree(tmp / f"{mode}-{r}" / "results", ignore_errors=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if walls["in_process"] and walls["external"]:
        a, b = np.mean(walls["external"]), np.mean(walls["in_process"])
        print(f"wall time external / in process: {a:.1f} / {b:.1f} s = {a / b:.3f} (goal <= 1.05; the DEM phase's "
              "own run-to-run spread is in the column beside)")
    if len(last) == 2:
        diff = _differences(last["external"], last["in_process"])
        print("numbers: " + ("identical, key by key (timings aside)" if not diff else "differ in " + ", ".join(diff[:20])))


def _numbers(a, b, path="", scale=None):
    """(path, difference) of every pair of numbers in two summaries (timings aside), each difference
    over the largest magnitude among its siblings (a bearing load's over the station's largest load:
    an axial load of round-off size compares with the loads it sits beside, not with itself)."""
    skip = {"wall_time_s", "timings_s", "timing", "started", "finished", "report", "_out", "engines", "fe_engine"}
    out = []
    if isinstance(a, dict) and isinstance(b, dict):
        nums = [abs(v) for v in a.values() if isinstance(v, float)]
        for k in a:
            if k not in skip and k in b:
                out += _numbers(a[k], b[k], f"{path}{k}.", max(nums) if nums else None)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        nums = [abs(v) for v in a if isinstance(v, float)]
        for i, (x, y) in enumerate(zip(a, b)):
            out += _numbers(x, y, f"{path}{i}.", max(nums) if nums else None)
    elif isinstance(a, float) and isinstance(b, float) and a != b:
        out.append((path.rstrip("."), abs(a - b) / max(scale or 0.0, abs(a), abs(b))))
    return out


def one_way_ranks():
    text = (CASE / "case.toml").read_text().replace('mode = "two-way"', 'mode = "one-way"')
    tmp = Path(tempfile.mkdtemp(prefix="fe-ranks-one-way-"))
    print(f"\n{CASE.name} one-way, the FE engine on 1 and 2 ranks (mpirun)")
    try:
        one, w1 = run_variant(tmp / "one", text)
        two, w2 = run_variant(tmp / "two", text + '\n[fe]\nranks = 2\nlauncher = "mpirun"\n')
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if one is None or two is None:
        print("a run failed")
        return
    diffs = sorted(_numbers(one, two), key=lambda d: -d[1])
    print(f"wall {w1:.1f} s (1 rank) / {w2:.1f} s (2 ranks); numbers differing: {len(diffs)}; largest relative "
          "differences: " + (", ".join(f"{p} {d:.1e}" for p, d in diffs[:5]) or "none"))


if __name__ == "__main__":
    fe_alone()
    whole_runs()
    one_way_ranks()
