"""One pipe conveyor run: the FE structure, the empty belt (FE only), the bulk poured into the
tube and settled, the belt started, the shared coupling loop, the report.

The structure: the formed tube (geometry.pipe_mesh) on its rolls — unilateral supports along
each roll's normal (the belt may lift off) with Coulomb friction along the roll's axis — the
overlap's two layers tied (pipe.overlap_model: 'sliding', normal contact only, or 'welded'), the
forming prestress (a flat belt bent to the tube: initial curvature 1 / radius round the
circumference), the tension as membrane prestress and the self-weight. Along the pipe the belt
is held at the middle station (the symmetric cell's mirror plane, as the conveyor's), the two
end stations are the cell's other mirror planes (no rotation about y or z).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from adapters.interfaces import Support, Tie, cylinder_forming_curvature

from ...case import belt_section
from ...case.data import derived
from ...reports import results
from .. import poured_bed
from ..common import ShellWallProblem, make_structure
from . import dem as pipe_dem
from . import report as pipe_report
from .mesh import mesh_of, next_row, roll_nodes, twist_hold

OUTER_LAYER = 2  # geometry.PipeMesh.layer_of_cell: 0 single layer and step, 1 inner overlap, 2 outer overlap


def supports(case, pm) -> list:
    """Rolls push, never pull: a unilateral support per roll along its normal, its initial gap per
    node; along its axis Coulomb friction (pipe.roll_friction > 0: a belt at rest) or nothing (0:
    the running belt, whose rolls can take an axial force only through a lateral creep, that is
    while the pipe turns; the turn is then held at one node, twist_hold). The belt held along the
    pipe next to the middle station, the end stations' mirror planes."""
    mu = case["pipe"]["roll_friction"]
    sup = [Support(n, direction=r.normal, unilateral=True, gap=g, **({"friction": mu, "slide": r.axis} if mu else {}))
           for r, (n, g) in zip(pm.rolls, roll_nodes(pm))]
    # Every node of a station line lies on one of its six rolls (each reaches 30 degrees either way of its
    # contact point once it is longer than the outer radius), and a unilateral node carries no other
    # translation constraint: the belt is held along the pipe (u_x = 0; the tension stays a dead traction,
    # the take-up's) on the node row next to the middle station, off the overlap's pairs (one node of a
    # tied pair carries no support) -- the conveyor holds its middle station line.
    pairs = pm.overlap_pairs.ravel()
    X = pm.mesh.nodes
    axial = np.setdiff1d(np.flatnonzero(X[:, 0] == next_row(pm)), pairs)
    if mu:
        sup.append(Support(axial, (0,)))
    else:  # the bottom node holds the turn too: at the bottom the circumferential direction is y
        hold = twist_hold(pm)
        sup += [Support(np.setdiff1d(axial, [hold]), (0,)), Support([hold], (0, 1))]
    # The end stations are mirror planes of the endless chain: no rotation about y or z (rotations may
    # join a unilateral support). Both layers of a sliding overlap (a sliding tie's node may hold its rotations:
    # left free, the inner layer would bend along x at the mirror plane); a welded inner layer follows its partner.
    inner = pm.overlap_pairs[:, 0] if case["pipe"]["overlap_model"] == "welded" else []
    for i in (0, pm.n_spans):
        sup.append(Support(np.setdiff1d(pm.station_nodes(i), inner), (), rotations=(1, 2)))
    return sup


def forming_curvature(pm) -> np.ndarray:
    """The forming prestress: each cell's curvature of the flat belt bent onto its own radius (the
    outer overlap layer lies one thickness further out than the rest)."""
    axis_point, axis_dir = (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)
    k0 = cylinder_forming_curvature(pm.mesh, axis_point, axis_dir, pm.radius)
    outer = pm.layer_of_cell == OUTER_LAYER
    if outer.any():
        k0[outer] = cylinder_forming_curvature(pm.mesh, axis_point, axis_dir, pm.radius + pm.thickness)[outer]
    return k0


def forming_strain(section, k0) -> np.ndarray:
    """The membrane strain of the formed mesh relative to the flat belt, per cell (``initial_strain``, the
    frame of ``k0``): a belt formed without membrane force, e0 = -A^-1 B k0 (nothing pulls it round the pipe:
    its edges are free), so the forming prestress is N = A e0 + B k0 = 0, M = B e0 + D k0 = (D - B A^-1 B) k0.
    Zero for a symmetric section. With e0 = 0 (the curvature alone) a layered belt would be bent about its
    mid-surface, the membrane force B k0 its prestress (21.9 kN/m round the EP800/4 pipe), released by the
    solve: the belt's circumference shrinks 1.1 % and a welded pipe lifts off its upper rolls
    (docs/pipe-conveyor.md)."""
    return -np.linalg.solve(section.A, section.B @ np.asarray(k0, float).T).T


def ties(case, pm) -> list:
    if len(pm.overlap_pairs) == 0:
        return []
    return [Tie(pm.overlap_pairs, pm.pair_normal, model=case["pipe"]["overlap_model"], unilateral=True)]


def build_model(case, workdir=None):
    """(PipeMesh, Structure) of the periodic tube: the FE side alone (the empty belt, calibration);
    ``workdir``: the FE engine process's folder (None: a temporary one)."""
    b = case["belt"]
    pm = mesh_of(case)
    sec, k0 = derived(case).belt_section, forming_curvature(pm)
    model = make_structure(case, pm.mesh, sec, supports(case, pm), workdir=workdir,
                           tension=b["tension"], axis=(1, 0, 0), width=b["width"], ties=ties(case, pm),
                           initial_curvature=k0, initial_strain=forming_strain(sec, k0))
    return pm, model


DEM_STARTED = ("particles_inserted", "particles_at_start", "fill_ratio_inserted")  # summary['dem'] a resume keeps


def run(case, out: Path, summary: dict, quiet: bool = False, resume: dict | None = None) -> None:
    """``resume``: a checkpoint (coupler/run/checkpoint.py) to continue from instead of pouring."""
    b, p, m, d = case["belt"], case["pipe"], case["bulk"], case["dem"]
    r = m["radius"]
    n_part = pipe_dem.particle_count(case)
    scene = pipe_dem.dem_scene(case, n_part)
    timers, settings, prog, summary["dem"], t_r = poured_bed.start(case, scene, n_part, pipe_dem.period(case), quiet)
    prog.say(f"{case['case']['name']}: pipe D = {1e3 * p['diameter']:g} mm, {p['spans']} spans of {p['pitch']:g} m, "
             f"{n_part} particles of r = {1e3 * r:g} mm ({100 * m['fill_ratio']:g} % filled), "
             f"dt = {100 * d['timestep'] / t_r:.1f} % of the Rayleigh time")

    with timers.phase("fe"):
        pm, model = build_model(case, Path(out) / "fe")
        mesh = pm.mesh
        empty = model.solve(np.zeros_like(mesh.nodes), self_weight=True)
    summary["fe"] = {"dofs": model.n_dofs, "cells": mesh.n_cells, "timings_s": model.timings,
                     "belt_weight_N": float(-model.weight[2]), "overlap_pairs": int(len(pm.overlap_pairs)),
                     "overlap_m": pm.overlap, "rolls": len(pm.rolls)}
    summary["belt_section"] = belt_section.describe(model.section, b["tension"], b["width"])
    summary["empty"] = pipe_report.outputs(pm, empty)
    prog.say("empty belt: " + pipe_report.roll_line(summary["empty"]))

    def observe(sol):
        o = pipe_report.outputs(pm, sol)
        return {"sag_mid_m": o["sag_mid_m"], "roll_load_vertical_N": o["vertical_N"]["cell"]}

    problem = ShellWallProblem(case, mesh, scene, timers, offset=derived(case).belt_thickness / 2, observe=observe,
                               hint="the pipe: ")
    with timers.phase("io"):
        wall0 = problem.wall(None, "the undeformed tube")
    summary["fe"]["facets"] = len(wall0.vertices)

    def shortfall(inserted):
        return (f"the DEM inserted only {inserted} of {n_part} particles in {d['fill_passes']} pours: the pipe is "
                f"{100 * pipe_dem.fill_ratio_of(case, inserted):.0f} % filled, not {100 * m['fill_ratio']:g} % (more "
                "dem.fill_passes, or a bulk.bulk_density these particles can pack to)")

    res, parts, unc = poured_bed.couple(
        case, out, summary, problem, scene, model, timers, settings, prog, wall0, n_part,
        inserted=lambda n: {"fill_ratio_inserted": pipe_dem.fill_ratio_of(case, n)}, shortfall=shortfall,
        started=DEM_STARTED, flat=lambda sol: pipe_report.flat(pipe_report.outputs(pm, sol)), resume=resume)
    with timers.phase("io"):
        results.write(out, pipe_report.report(case, summary, pm, model, res, empty, parts, unc))
    summary["wall_time_s"] = timers.report()
