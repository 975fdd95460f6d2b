"""One pouch conveyor run: the FE structure, the belt under the closed form's load (FE alone), the
bulk poured into the pouch and settled, the belt started, the shared coupling loop, the report.

The structure: the reference cross-section (geometry.reference: the hanging belt at the design fill)
formed from the flat belt (the forming prestress: its curvature, without membrane force as the
pipe's, run.forming_strain there), so that the belt's bending stiffness pushes it back towards flat as
a real belt's does; the geometrically nonlinear shell (the pouch's belt hangs: its load is carried by
the large rotation of the membrane, docs/pouch-conveyor.md); each station holds both edges over
pouch.roller_length across and up (pinned, or clamped: the turn about the belt's axis held too),
nothing along the belt (the running belt's rollers turn); along the belt the middle station's line
is held (the symmetric cell's mirror plane, as the pipe's and the conveyor's), the end stations are
the cell's other mirror planes (no rotation about y or z).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from adapters.interfaces import G, Support

from ...baselines.hanging_belt import bulk_traction
from ...case import belt_section
from ...case.data import derived
from ...errors import StabilityError
from ...reports import results
from .. import poured_bed
from ..common import ShellWallProblem, make_structure
from ..pipe.run import forming_strain
from . import dem as pouch_dem
from . import report as pouch_report
from .geometry import SIDES, mesh_of, reference_curvature


def supports(case, pm) -> list:
    rot = (0,) if case["pouch"]["edge_support"] == "clamped" else ()
    sup = [Support(pm.edge_nodes(i, side), (1, 2), rotations=rot) for i in range(pm.n_spans + 1) for side in SIDES]
    sup.append(Support(pm.station_nodes(pm.n_spans // 2), (0,)))
    for i in (0, pm.n_spans):
        sup.append(Support(pm.station_nodes(i), (), rotations=(1, 2)))
    return sup


def structure(case):
    """(mesh, Structure): the FE side alone (Scene.structure)."""
    pm, model = build_model(case)
    return pm.mesh, model


def build_model(case, workdir=None):
    """(PouchMesh, Structure): the FE side alone; ``workdir``: the FE engine process's folder."""
    b = case["belt"]
    pm = mesh_of(case)
    sec, k0 = derived(case).belt_section, reference_curvature(pm)
    model = make_structure(case, pm.mesh, sec, supports(case, pm), model="nonlinear", workdir=workdir,
                           tension=b["tension"], axis=(1, 0, 0), width=b["width"], initial_curvature=k0,
                           initial_strain=forming_strain(sec, k0))
    return pm, model


def slipping_out(case, o: dict, what: str) -> None:
    """The pouch's edge limit: a roller of a pair whose force would pull (the edge force outside the pair's cone
    of +-pouch.roller_angle_deg about the reference edge force) lets the edge slip out of its rollers: refused."""
    pulling = {k: v for k, v in o["roller_N"].items() if v < 0.0}
    if pulling:
        k, v = min(pulling.items(), key=lambda kv: kv[1])
        p = case["pouch"]
        raise StabilityError(
            f"{what}: the edge would slip out of its rollers: roller {k} would pull with {-v:.1f} N (the edge force "
            f"leaves its pair's cone of +-{p['roller_angle_deg']:g} deg about the reference edge force; "
            f"{len(pulling)} roller(s) pulling); widen pouch.roller_angle_deg, or change the load (bulk.cross_section) "
            f"or the edges' spacing (pouch.spacing, now {p['spacing']:g} m) so that the pouch hangs as it was formed")


def closed_form_load(case, pm, model) -> np.ndarray:
    """Nodal forces (N, 3) of the closed form's bulk pressure on the reference shape (its fill level and
    pressure ratio), consistent over the cells' areas."""
    ref = pm.reference
    y, z, H, V = ref.shape(pm.s)
    T = np.hypot(H, V)
    out_of_bulk = np.stack([np.zeros_like(T), V / T, -H / T], 1)  # the belt's normal away from the bulk
    area = model.area_load([0.0, 0.0, 1.0])[:, 2]
    gamma = case["bulk"]["bulk_density"] * G
    return area[:, None] * bulk_traction(ref.level - pm.mesh.nodes[:, 2], out_of_bulk, gamma, case["pouch"]["pressure_ratio"])


DEM_STARTED = ("particles_inserted", "particles_at_start", "cross_section_inserted_m2")  # summary['dem'] a resume keeps


def run(case, out: Path, summary: dict, quiet: bool = False, resume: dict | None = None) -> None:
    """``resume``: a checkpoint (coupler/run/checkpoint.py) to continue from instead of pouring."""
    b, p, m, d = case["belt"], case["pouch"], case["bulk"], case["dem"]
    r = m["radius"]
    n_part = pouch_dem.particle_count(case)
    scene = pouch_dem.dem_scene(case, n_part)
    timers, settings, prog, summary["dem"], t_r = poured_bed.start(case, scene, n_part, pouch_dem.period(case), quiet)
    prog.say(f"{case['case']['name']}: pouch of a {b['width']:g} m belt hung {p['spacing']:g} m apart, {p['spans']} spans "
             f"of {p['pitch']:g} m, {n_part} particles of r = {1e3 * r:g} mm ({m['cross_section']:g} m2 of bulk), "
             f"dt = {100 * d['timestep'] / t_r:.1f} % of the Rayleigh time")

    with timers.phase("fe"):
        pm, model = build_model(case, Path(out) / "fe")
        # the FE alone under the closed form's pressure: the baseline beside the coupled answer, and the
        # nonlinear belt's start (tensioned across, its geometric stiffness on) for the loop's solves
        at_rest = model.solve(closed_form_load(case, pm, model), self_weight=True)
    summary["fe"] = {"dofs": model.n_dofs, "cells": pm.mesh.n_cells, "timings_s": model.timings,
                     "belt_weight_N": float(-model.weight[2]), "shell_model": "nonlinear"}
    summary["belt_section"] = belt_section.describe(model.section, b["tension"], b["width"])
    summary["closed_form"] = pouch_report.closed_form(case, pm)
    summary["at_rest"] = pouch_report.outputs(case, pm, at_rest)
    prog.say("FE alone under the closed form's pressure: " + pouch_report.edge_line(summary["at_rest"]))

    def observe(sol):
        o = pouch_report.outputs(case, pm, sol)
        return {"sag_mid_m": o["sag_mid_m"], "edge_load_vertical_N": o["vertical_N"]["cell"]}

    def guard(sol):
        slipping_out(case, pouch_report.outputs(case, pm, sol), "the coupled belt")

    slipping_out(case, summary["at_rest"], "the FE belt under the closed form's pressure")  # before any pour
    problem = ShellWallProblem(case, pm.mesh, scene, timers, offset=derived(case).belt_thickness / 2, observe=observe,
                               hint="the pouch: ", guard=guard)
    with timers.phase("io"):
        wall0 = problem.wall(None, "the reference pouch")
    summary["fe"]["facets"] = len(wall0.vertices)

    def shortfall(inserted):
        return (f"the DEM inserted only {inserted} of {n_part} particles in {d['fill_passes']} pours: the pouch carries "
                f"{pouch_dem.cross_section_of(case, inserted):.4g} m2 of bulk, not {m['cross_section']:g} m2 (more "
                "dem.fill_passes, or a longer dem.settle_time)")

    res, parts, unc = poured_bed.couple(
        case, out, summary, problem, scene, model, timers, settings, prog, wall0, n_part,
        inserted=lambda n: {"cross_section_inserted_m2": pouch_dem.cross_section_of(case, n)}, shortfall=shortfall,
        started=DEM_STARTED, flat=lambda sol: pouch_report.flat(pouch_report.outputs(case, pm, sol)), resume=resume)
    with timers.phase("io"):
        results.write(out, pouch_report.report(case, summary, pm, model, res, parts, unc))
    summary["wall_time_s"] = timers.report()
