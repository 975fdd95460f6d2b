"""One conveyor run: the FE belt and its own weight alone, the DEM bed (poured, or read from the bed
library, or resumed from a checkpoint), the belt start, the load topped up to the case's, the
shared coupling loop (coupler/coupling/fixed_point.py), the error bars of the last window and the
report (report.py)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from adapters import registry
from adapters.interfaces import rayleigh_time

from ...case import belt_section
from ...case.data import derived
from ...coupling.fixed_point import FixedPointLoop
from ...errors import EngineError, StabilityError
from ...progress import Progress
from ...reports import results
from ...run import dem_timing
from ...run.timing import Timers
from ...statistics import uncertainty
from ..common import (SceneCheckpoints, ShellWallProblem, close_dem, history_reporter, loop_settings, make_dem,
                      record_loop)
from . import beds as conveyor_beds
from . import energy as conveyor_energy
from . import load as conveyor_load
from . import membrane as membrane_check
from .dem import dem_scene, particle_count
from .model import LINEAR_SAG_RATIO, NONLINEAR_SAG_RATIO, build_model
from .report import TABLE1_KEYS, idler_loads, mid_sag, report


def run(case: dict, out: Path, summary: dict, quiet: bool = False, resume: dict | None = None) -> None:
    """``resume``: a checkpoint (coupler/run/checkpoint.py) to continue from instead of pouring."""
    b, m, d, cp = case["belt"], case["bulk"], case["dem"], case["coupling"]
    a, r = b["pitch"], m["radius"]
    timers = Timers()
    n_part = particle_count(case)
    scene = dem_scene(case, n_part)
    # A moving bed: its kinetic energy must be steady too (a settled bed's only decays).
    settings = loop_settings(case, r, self_weight=True, surface_velocity=(b["speed"], 0.0, 0.0),
                             steady_signals=("load", "kinetic_energy"))
    prog = Progress(d["settle_time"] + d["accelerate_time"] + settings.work(), quiet=quiet)
    t_r = rayleigh_time(r, m["density"], m["youngs_modulus"], m["poisson_ratio"])
    summary["dem"] = {"timestep_s": d["timestep"], "rayleigh_time_s": t_r,
                      "timestep_over_rayleigh": d["timestep"] / t_r, "particles_requested": n_part,
                      "periodic_length_m": a * b["spans"]}
    prog.say(f"{case['case']['name']}: {b['spans']} spans of {a:g} m, B = {b['width']:g} m, "
             f"{n_part} particles of r = {1e3 * r:g} mm, dt = {100 * d['timestep'] / t_r:.1f} % of the Rayleigh time")

    with timers.phase("fe"):
        bm, model = build_model(case, Path(out) / "fe")
        mesh, sec = bm.mesh, model.section
        belt_only = model.solve(np.zeros_like(mesh.nodes), self_weight=True)
    summary["fe"] = {"dofs": model.n_dofs, "cells": mesh.n_cells, "timings_s": model.timings,
                     "shell_model": b["shell_model"],
                     "bending_length_m": sec.bending_length(b["tension"], b["width"]),
                     "belt_weight_N": float(-model.weight[2])}
    summary["belt_section"] = belt_section.describe(sec, b["tension"], b["width"])
    energy = conveyor_energy.MainResistance(case, bm, model)  # docs/energy.md

    def observe(sol):
        loads = idler_loads(sol.reactions, mesh.nodes, bm)
        return {"bearing_loads_middle_N": {k: loads[k] for k in TABLE1_KEYS}, "sag_mid_m": mid_sag(mesh, sol.u, a)}

    problem = ShellWallProblem(case, mesh, scene, timers, offset=derived(case).belt_thickness / 2, observe=observe,
                               guard=sag_guard(b, mesh, model))
    with timers.phase("io"):
        wall0 = problem.wall(None, "the undeformed belt")
    summary["fe"]["facets"] = len(wall0.vertices)

    on_iteration = history_reporter(summary, out, timers, prog)

    # The DEM process starts last, and is closed whatever happens from here on.
    dem = problem.dem = make_dem(case, scene, out, prog)
    warnings = summary.setdefault("warnings", [])
    ckpt = SceneCheckpoints(case, out, timers, resume)
    state = ckpt.state
    coupled_start = resume is None and cp["startup"] == "coupled" and cp["mode"] == "two-way"
    engine_version = registry.versions(d["engine"], derived(case).executable).get(d["engine"])
    # The bed library (docs/performance.md, 'A bed made once'): a bed made before is read, not poured
    beds = None if resume else conveyor_beds.BedSource(case, scene, wall0, coupled_start, engine_version)
    try:
        with timers.phase("dem"):
            if resume is None:
                facets = wall0
                start_bed(case, problem, scene, out, prog, timers, beds, wall0, settings, coupled_start, summary)
            else:  # the wall the checkpoint was written on
                facets = ckpt.resume_on(dem, problem, wall0, prog, settings.surface_velocity)
        dem = problem.dem  # another engine where the library's entry could not be read
        if resume is None:
            on_belt, inserted = dem.atoms, dem.inserted
            summary["dem"].update({"particles_inserted": inserted, "particles_on_belt_at_start": on_belt,
                                   "spilled_while_pouring": inserted - on_belt})
        else:
            on_belt = resume["scene"]["on_belt"]
            summary["dem"].update(resume["scene"]["dem_summary"])
            if "bed_library" in resume["scene"]:
                summary["bed_library"] = resume["scene"]["bed_library"]

        def checkpoint(st):
            with timers.phase("io"):
                saved = ckpt.store.save(st, dem, {"on_belt": on_belt, "bed_library": summary.get("bed_library"),
                                                  "dem_summary": {k: summary["dem"][k] for k in (
                                                      "particles_inserted", "particles_on_belt_at_start",
                                                      "spilled_while_pouring")}})
                # a belt-started bed is the one iteration 1 starts from: its checkpoint's restart, kept aside
                # until the run has ended well, becomes the entry
                if beds is not None and beds.stage == conveyor_beds.BELT_STARTED and st.iteration == 1:
                    beds.keep(saved, summary["dem"])

        loop = FixedPointLoop(problem, dem, model, settings, timers, prog, on_iteration=on_iteration,
                              lost_reference=on_belt, on_checkpoint=checkpoint)
        if resume is None and coupled_start:
            facets, state, summary["startup_coupling"] = loop.startup(facets, d["accelerate_time"])
            # The skirts dropped when the start-up began: what the bed lost over the edges while it
            # slumped is spill (as with the rigid start-up, counted before the loop), not particles
            # the wall's staged moves lost (those stay inside the measured swap margin).
        if resume is None:  # the load is the case's, not what the pour left (load.py)
            on_belt = loop.lost_reference = top_up(case, dem, scene, facets, n_part, summary, prog)  # the checkpoints' too
        res = loop.run(facets, resume=state)
        if beds is not None:  # the bed made a whole run: it may be reused
            with timers.phase("io"):
                summary["bed_library"] = beds.store(engine_version)
        with timers.phase("io"):
            parts = dem.particles("final")
    finally:
        close_dem(problem.dem, timers)
        dem_timing.record(problem.dem, summary, prog)  # LIGGGHTS' own breakdown per phase, also of a stopped run
    record_loop(summary, res, cp["mode"])
    # the FE belt's two ends are one idler of the periodic DEM cell: how far apart they were
    # where the walls closed the seam (coupler/scenes/common.py keep_in_period, close_seam)
    summary["dem"]["wall_seam_closed_m"] = problem.seam_closed_m
    unc = error_bars(case, problem, model, mesh, res, energy, observe, summary, timers, prog)
    for w in res.warnings:
        warnings.append(w)
        prog.say("WARNING: " + w)
    for n in res.notes:
        summary.setdefault("notes", []).append(n)
        prog.say("NOTE: " + n)
    membrane = membrane_check.assess(model.membrane_forces(res.solution), b, model.section)
    if membrane["verdict"] != "tension":
        warnings.append(membrane_check.describe(membrane, b["tension"], b["shell_model"]))
        prog.say("WARNING: " + warnings[-1])
    with timers.phase("io"):
        results.write(out, report(case, summary, bm, model, res, belt_only, parts, unc))
    summary["metrics"]["membrane_forces"] = membrane  # smallest principal forces and where (N/m)
    summary["wall_time_s"] = timers.report()


def sag_guard(b, mesh, model):
    """The loop's guard on every FE answer: the sag inside the shell model's range, the membrane
    forces not compressed past what the shell model computes (membrane.py)."""
    a = b["pitch"]
    linear = b["shell_model"] == "linear"

    def guard(sol):
        sag = mid_sag(mesh, sol.u, a)
        if linear and sag / a > LINEAR_SAG_RATIO:
            raise StabilityError(
                f"the belt sags {100 * sag / a:.1f} % of the pitch, beyond the linear shell's measured range of "
                f"{100 * LINEAR_SAG_RATIO:.1f} % (1 % error against the catenary, coupler/baselines/shell_validity.py): raise "
                f"belt.tension (now {b['tension']:g} N), shorten belt.pitch, or set belt.shell_model = 'nonlinear'; "
                "the answer would be wrong by more")
        if not linear and sag / a > NONLINEAR_SAG_RATIO:
            raise StabilityError(
                f"the belt sags {100 * sag / a:.1f} % of the pitch, beyond the nonlinear shell's tested range of "
                f"{100 * NONLINEAR_SAG_RATIO:.0f} % (tests/test_shell_nonlinear.py): raise belt.tension (now "
                f"{b['tension']:g} N) or shorten belt.pitch")
        membrane_check.check(model.membrane_forces(sol), b, model.section)  # stops at strong compression (linear) or wrinkling

    return guard


def start_bed(case, problem, scene, out, prog, timers, beds, wall0, settings, coupled_start, summary) -> None:
    """The bed on the undeformed belt, in ``problem.dem``: read from the bed library where it holds this
    bed (an entry the engine cannot read is poured after all, in an engine started again), else poured
    and settled; then the belt started (not for a belt-started entry), summary['bed_library']."""
    d = case["dem"]
    dem = problem.dem
    if beds.source is not None:
        belt_started = beds.stage == conveyor_beds.BELT_STARTED
        try:
            dem.resume(beds.checkpoint(), wall0, surface_velocity=settings.surface_velocity
                       if belt_started else None)
        except EngineError as exc:  # an entry whole on disk that the engine cannot read: pour
            beds.unreadable(exc)
            prog.say("NOTE: " + beds.lib.notes[-1])
            close_dem(dem, timers)
            dem = problem.dem = make_dem(case, scene, out, prog)
    if beds.source is None:
        dem.start(wall0)
        prog.begin("settle", d["settle_time"])
        dem.advance(d["settle_time"], "settle")
    else:
        prog.say(f"the {beds.stage} bed from the bed library: {beds.source.restart}")
        if beds.parent is not None:
            beds.remix(dem, prog)
            summary["warnings"].append(conveyor_beds.REMIX_WARNING)
            prog.say("WARNING: " + summary["warnings"][-1])
    if beds.stage == conveyor_beds.SETTLED and beds.keeps:  # no restart written for nothing
        beds.keep(dem.checkpoint("bed_library"), {"particles_inserted": dem.inserted})
    if beds.source is None or beds.stage == conveyor_beds.SETTLED:
        prog.begin("belt start", 0.0 if coupled_start else d["accelerate_time"])
        dem.set_wall(wall0, surface_velocity=settings.surface_velocity,
                     relax=0.0 if coupled_start else d["accelerate_time"], label="belt start",
                     drop_temporary_walls=True)
        prog.end()
    summary["bed_library"] = beds.record()


def top_up(case, dem, scene, facets, n_part, summary, prog) -> int:
    """The pour topped up to the case's load once the belt runs (load.py), summary['load_carried'] and
    the pour's counts; returns the particles on the belt, the loop's reference for lost particles."""
    on_belt, summary["load_carried"] = conveyor_load.top_up(dem, scene, facets, n_part, case["bulk"]["radius"],
                                                            prog.say)
    summary["dem"].update({"particles_inserted": dem.inserted, "particles_on_belt_at_start": on_belt,
                           "spilled_while_pouring": dem.inserted - on_belt})
    w = conveyor_load.describe(summary["load_carried"], case["bulk"]["cross_section"])
    if w:
        summary["warnings"].append(w)
        prog.say("WARNING: " + w)
    return on_belt


def error_bars(case, problem, model, mesh, res, energy, observe, summary, timers, prog) -> dict:
    """Every force sample of the last window through the same chain as the mean: the standard errors
    of the outputs (and summary['main_resistance']), with what the window misses of the bed's passing."""
    b, d = case["belt"], case["dem"]
    a = b["pitch"]
    warnings = summary["warnings"]
    centre = np.flatnonzero(np.abs(mesh.nodes[:, 1]) < 1e-9)

    def outputs(sol):
        return {**observe(sol)["bearing_loads_middle_N"], "sag_mid_m": mid_sag(mesh, sol.u, a),
                "roll_load_total_N": float(sol.reactions[:, 2].sum()), "w_centre_line": sol.u[centre, 2],
                **energy.sample_outputs(sol)}

    with timers.phase("fe"):
        series = uncertainty.per_sample(problem, model, res.facet_forces, res.facets, True, outputs)
        summary["main_resistance"] = energy.summary(res, series, warnings)
    unc = uncertainty.standard_errors(series)
    unc["centre_nodes"] = centre
    if b["speed"] > 0:
        # The periodic bed passes the stations with period L/v: a window shorter than that sees
        # part of the pattern only, and its standard error cannot contain the variation between
        # windows that comes from it (the iterations' bearing loads show that variation).
        ratio = d["average_time"] * b["speed"] / (a * b["spans"])
        unc["window_over_transit_time"] = ratio
        if ratio < 0.999:
            w = (f"dem.average_time = {d['average_time']:g} s covers {100 * ratio:.0f} % of the time the bed "
                 f"takes to pass once through the periodic cell ({a * b['spans'] / b['speed']:g} s): the standard "
                 "errors are those of this window's mean; slower load variations are not in them")
            warnings.append(w)
            prog.say("NOTE: " + w)
    return unc
