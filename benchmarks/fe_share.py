"""The FE shell's share of a coupled conveyor run as the periodic cell grows (2 ... 10 spans).

The FE side is measured (mesh, assembly, factorisation, and the solves of one run: per
iteration one solve and two for the noise estimate, plus one per force sample of the last
window for the error bars); the DEM side is the measured rate of the coupled DEM phase
(particle-steps per second, benchmarks/dem_scaling.py: 6.8e6 on 2 ranks) times the
particles and steps of the case. Prints one row per cell length.

    .venv/bin/python benchmarks/fe_share.py [RATE_PARTICLE_STEPS_PER_S]     (about 2 min)
"""
import sys
import time

import numpy as np

from case_runs import ROOT

sys.path.insert(0, str(ROOT))
SPANS = (2, 4, 6, 10)
RATE = float(sys.argv[1]) if len(sys.argv) > 1 else 6.8e6  # particle-steps/s, 2 DEM ranks (dem_scaling.py)


def main():
    from coupler.case.case import load_case
    from coupler.scenes.conveyor.model import build_model
    from coupler.scenes.conveyor.dem import particle_count

    base = load_case(ROOT / "cases" / "three_idlers")
    print(f"{'spans':>5} {'dofs':>7} {'particles':>9} {'FE set-up s':>11} {'FE solves s':>11} {'DEM s (rate)':>12} {'FE share':>8}")
    for n in SPANS:
        case = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
        case["belt"]["spans"] = n
        t0 = time.perf_counter()
        bm, model = build_model(case)
        setup = time.perf_counter() - t0
        iters = case["coupling"]["max_iterations"]
        samples = int(round(case["dem"]["average_time"] / case["dem"]["sample_interval"]))
        f = np.zeros_like(bm.mesh.nodes)
        t0 = time.perf_counter()
        model.solve(f, self_weight=True)
        one = time.perf_counter() - t0
        solves = one * (3 * iters + samples)
        d = case["dem"]  # the simulated time of a run that converges in max_iterations, no waits
        sim = d["settle_time"] + d["accelerate_time"] + iters * d["average_time"] + (iters - 1) * d["relax_time"]
        dem = particle_count(case) * sim / d["timestep"] / RATE
        share = (setup + solves) / (setup + solves + dem)
        print(f"{n:5d} {model.n_dofs:7d} {particle_count(case):9d} {setup:11.1f} {solves:11.1f} {dem:12.0f} {100 * share:7.1f} %")


if __name__ == "__main__":
    main()
