"""Standard errors of the answers a structure gives under a DEM window's load.

Every force sample of the window is put through the same linear chain as the mean
(facet forces -> nodal forces -> structure solve -> the scene's outputs), so each output
gets its own time series; its standard error accounts for the series' autocorrelation
(coupler/statistics/statistics.py). The chain is linear, so the mean of the per-sample outputs is the
output of the mean load.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from . import statistics

BLOCK = 64  # samples solved at once (their solutions are held until their outputs are read)


def per_sample(problem, structure, forces, facets, self_weight: bool,
               outputs: Callable[[object], dict]) -> dict[str, np.ndarray]:
    """{name: (n_samples, ...) array} of the scene's outputs, one row per force sample."""
    if getattr(forces, "samples", None) is None:
        return {}
    rows: dict[str, list] = {}
    many = getattr(structure, "solve_many", None)
    samples = forces.samples
    for lo in range(0, len(samples), BLOCK):
        loads = [problem.linear_nodal_forces(f, facets) for f in samples[lo:lo + BLOCK]]
        # a structure that solves several loads at once (one multi-right-hand-side solve of its
        # factor) gets them a block at a time: a block's solutions, not the window's, are held
        sols = many(loads, self_weight=self_weight) if many else (
            structure.solve(f, self_weight=self_weight) for f in loads)
        for sol in sols:
            for k, v in outputs(sol).items():
                rows.setdefault(k, []).append(np.asarray(v, float))
    return {k: np.array(v) for k, v in rows.items()}


def standard_errors(series: dict[str, np.ndarray]) -> dict:
    """{name: standard error} (a float, or an array for array outputs) and the largest
    autocorrelation time seen (samples)."""
    out, tau = {}, 1.0
    for k, x in series.items():
        if x.ndim == 1:
            e = statistics.standard_error(x)
            out[k], tau = e.se, max(tau, e.tau)
        else:
            out[k] = statistics.standard_errors(x).reshape(x.shape[1:])
    return {"se": out, "max_autocorrelation_time_samples": tau,
            "samples": int(next(iter(series.values())).shape[0]) if series else 0}
