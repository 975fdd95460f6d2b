"""One rig run: the empty belt (FE alone), the gravel poured between the screens and settled (or
resumed from a checkpoint), the shared coupling loop (coupler/coupling/fixed_point.py) and the report
(report.py)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from adapters.interfaces import rayleigh_time

from ...case import belt_section
from ...case.data import derived
from ...progress import Progress
from ...reports import results
from ...run import dem_timing
from ...run.timing import Timers
from ..common import (SceneCheckpoints, ShellWallProblem, close_dem, history_reporter, loop_settings, make_dem,
                      record_loop, run_loop_on_bed)
from .dem import dem_scene, load_cross_section, particle_count
from .model import build_model
from .report import centre_sag, report


def run(case: dict, out: Path, summary: dict, quiet: bool = False, resume: dict | None = None) -> None:
    """``resume``: a checkpoint (coupler/run/checkpoint.py) to continue from instead of pouring."""
    r, b, d, cp = case["rig"], case["belt"], case["dem"], case["coupling"]
    L = r["length"]
    timers = Timers()
    n_part = particle_count(case)
    scene = dem_scene(case, n_part)
    mat = scene.material
    # A resting bed's kinetic energy only decays (to noise): its relative drift says nothing;
    # the load is the signal that must be steady.
    settings = loop_settings(case, mat.radius, self_weight=True, steady_signals=("load",))
    prog = Progress(d["settle_time"] + settings.work(), quiet=quiet)
    t_r = rayleigh_time(mat.radius, mat.density, mat.youngs_modulus, mat.poisson_ratio)
    cs = load_cross_section(case)
    summary["dem"] = {"timestep_s": d["timestep"], "rayleigh_time_s": t_r, "timestep_over_rayleigh": d["timestep"] / t_r,
                      "particles_requested": n_part, "load_cross_section": cs}
    prog.say(f"{case['case']['name']}: rig of {L:g} m, B = {b['width']:g} m, T = {b['tension'] / 1e3:g} kN, "
             f"{n_part} particles (CEMA section {cs['A_m2']:.4f} m²), dt = {100 * d['timestep'] / t_r:.1f} % of the "
             "Rayleigh time (smallest particle)")
    with timers.phase("fe"):
        bm, model = build_model(case, Path(out) / "fe")
        mesh = bm.mesh
        empty = model.solve(np.zeros_like(mesh.nodes), self_weight=True)
    sec = model.section
    summary["fe"] = {"dofs": model.n_dofs, "cells": mesh.n_cells, "timings_s": model.timings,
                     "belt_weight_N": float(-model.weight[2])}
    summary["belt_section"] = belt_section.describe(sec, b["tension"], b["width"])
    summary["empty"] = {"sag_max_m": centre_sag(mesh, empty.u, L)}
    prog.say(f"empty belt: sag {1e3 * summary['empty']['sag_max_m']:.2f} mm")

    def observe(sol):  # the sag at mid-length, the rig's largest (between two frames)
        return {"sag_max_m": centre_sag(mesh, sol.u, L)}

    problem = ShellWallProblem(case, mesh, scene, timers, offset=derived(case).belt_thickness / 2, observe=observe)
    with timers.phase("io"):
        wall0 = problem.wall(None, "the undeformed belt")

    on_iteration = history_reporter(summary, out, timers, prog, "max sag", sag_key="sag_max_m")

    warnings = summary.setdefault("warnings", [])
    ckpt = SceneCheckpoints(case, out, timers, resume)
    if resume is None:
        dem, facets = make_dem(case, scene, out, prog), wall0
        problem.dem = dem
    else:
        dem, facets = ckpt.resumed_dem(case, problem, scene, out, prog, wall0)
    try:
        if resume is None:
            with timers.phase("dem"):
                dem.start(wall0)
                prog.begin("pour and settle", d["settle_time"])
                dem.advance(d["settle_time"], "settle")
                prog.end()
            inserted = dem.inserted
            summary["dem"].update({"particles_inserted": inserted, "particles_at_start": dem.atoms})
            if inserted < 0.99 * n_part:
                warnings.append(f"the DEM inserted only {inserted} of {n_part} particles: the load is "
                                f"{100 * inserted / n_part:.0f} % of the CEMA cross-section")
                prog.say("WARNING: " + warnings[-1])
        res = run_loop_on_bed(problem, dem, model, settings, timers, prog, on_iteration, ckpt, summary,
                              ("particles_inserted", "particles_at_start"), facets)
        with timers.phase("io"):
            parts = dem.particles("final")
    finally:
        close_dem(dem, timers)
        dem_timing.record(dem, summary, prog)  # LIGGGHTS' own breakdown per phase, also of a stopped run
    record_loop(summary, res, cp["mode"])
    for w in res.warnings:
        warnings.append(w)
        prog.say("WARNING: " + w)
    with timers.phase("io"):
        results.write(out, report(case, summary, bm, model, res, empty, parts, n_part, problem))
    summary["wall_time_s"] = timers.report()

