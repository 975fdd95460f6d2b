"""The seed's conveyor scene (its section 3.1): a troughed belt over three-roll idler
stations carrying a steady stream of bulk material, two-way coupled to steady state.

Why a periodic cell: the transport direction x is periodic over `spans` pitches, the
stations sit at x = 0, a, ..., spans*a (the first and last are one station), and the belt
wall carries the belt speed as its surface velocity. Every particle then rides the belt
through idler after idler, the load reaches its steady state without an inflow
transient, and no particle is spent on a feeder or a discharge. The FE belt is the
symmetric cell of an endless chain of equal spans: at the end stations its slope is
fixed by mirror symmetry.

Steps: mesh the belt -> carrying surface (mid-surface + thickness/2) as the DEM wall ->
pour the load cross-section's particles between skirts, settle them on the resting belt
-> start the belt -> the shared coupling loop (coupler/coupling/fixed_point.py) ->
report (conveyor_report.py): bearing loads, equilibrium, sag, profiles.
"""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from adapters import registry
from adapters.interfaces import G, DemMaterial, DemScene, Plane, Support, Tie, rayleigh_time
from meshes.belt_geometry import belt_mesh, radial_direction

from ...baselines import analytic, shell_validity
from ...case import belt_section
from ...preflight import budget
from . import membrane as membrane_check
from ...run import bed_library, dem_timing
from ...statistics import uncertainty
from ...coupling.fixed_point import FixedPointLoop
from ...errors import CaseError, EngineError, StabilityError
from ...progress import Progress
from ...reports import results
from ...case.data import derived
from ...case.schema import AUTO, Key, Section
from ...case.sections import (COUPLING, DEM, MAX_CENTRE_ROLL, MAX_ELEMENT, MAX_LAYER, MAX_MODULUS,
    MAX_ROLL_GAP, MAX_SIM_TIME, MAX_TENSION, MIN_BELT_WIDTH, MIN_LAYER, OUTPUT, SEED_DOC, TRANSFER,
    check_layer, check_seed, check_windows)
from ...run.timing import Timers
from .. import Picture, RouteCell, Scene
from . import beds as conveyor_beds, energy as conveyor_energy, fidelity as conveyor_fidelity, load as conveyor_load
from . import page as conveyor_page, route as conveyor_route
from ..belt_output import ROLL_DIAMETER_DRAWN, roll_cylinders
from ..common import (SceneCheckpoints, ShellWallProblem, close_dem, history_reporter, loop_settings, make_dem,
                     make_structure, record_loop)
from .report import TABLE1_KEYS, bearing_files, idler_loads, mid_sag, report, study_outputs


# Sag ratio up to which the linearised shell is within 1 % of the catenary (tension at the
# idlers, coupler/baselines/shell_validity.py): past it the run stops rather than report a wrong sag.
LINEAR_SAG_RATIO = shell_validity.sag_ratio_limit(0.01, "idler")
NONLINEAR_SAG_RATIO = shell_validity.NONLINEAR_SAG_RATIO
SHELL_MODELS = ("linear", "nonlinear", "nonlinear_take_up")


def particle_count(case) -> int:
    b, m = case["belt"], case["bulk"]
    vol = m["cross_section"] * b["pitch"] * b["spans"] * m["bulk_density"] / m["density"]
    return int(round(vol / (4.0 / 3.0 * math.pi * m["radius"] ** 3)))  # sizes checked by the budget first


def dem_scene(case, n_particles) -> DemScene:
    b, m, d = case["belt"], case["bulk"], case["dem"]
    L, B, r, t = b["pitch"] * b["spans"], b["width"], m["radius"], derived(case).belt_thickness
    lam = math.radians(b["troughing_angle_deg"])
    edge_z = (B / 2) * math.sin(lam) + t
    # Random insertion jams near a solid fraction of 0.3: pour from a region filled to 0.22.
    fill_h = n_particles * 4.0 / 3.0 * math.pi * r**3 / (0.22 * m["fill_width"] * L)
    z0 = t + 2 * r
    box = np.array([[0.0, L], [-(B / 2 + 0.15), B / 2 + 0.15],
                    [-0.1 - 0.05 * b["pitch"], max(z0 + fill_h, edge_z) + 5 * r]])
    fill = np.array([[0.0, L], [-m["fill_width"] / 2, m["fill_width"] / 2], [z0, z0 + fill_h]])
    mat = DemMaterial(r, m["density"], m["youngs_modulus"], m["poisson_ratio"], m["restitution"],
                      m["friction"], 0.0, belt_friction=m["belt_friction"],
                      rolling_friction=m["rolling_friction"])
    # Skirt boards along the DIN usable width hold the poured bed until the belt starts,
    # as at a loading point; without them the falling stream spills over the belt edges.
    c = b["centre_roll"] / 2 + b["roll_gap"] / 2
    s_skirt = (0.9 * B - 0.05) / 2
    y_skirt = c + (s_skirt - c) * math.cos(lam) if s_skirt > c else s_skirt
    # Particles may leave an open belt: the coupler counts them (lost-particle guard).
    return DemScene(box, mat, d["timestep"], fill_region=fill, fill_count=n_particles, seed=m["seed"],
                    temporary_walls=[Plane(1, -y_skirt), Plane(1, y_skirt)],
                    periodic=(True, False, False), lost_particles="count",
                    native_commands=list(d["extra_commands"]))


def section(case):
    """The belt's section (membrane, bending, shear stiffness) from [belt_section], resolved once per case."""
    return derived(case).belt_section


def periodic_ties(bm) -> list:
    """One span: the FE belt is periodic over its pitch, the nodes of its end x = a one point with
    those of x = 0 (equal translations and rotations); [] for two spans or more, whose end stations
    are mirror planes. A mirror plane at a single span's ends would also force the slope at the one
    idler to zero, which a moving bed's fore-aft load does not: measured on 6 beds each of the quick
    case, Fr2b -1.4 % (t = -4.2) and the indentation -2.1 % against two spans with mirror ends."""
    if bm.n_spans != 1:
        return []
    x = bm.mesh.nodes
    L = bm.pitch * bm.n_spans
    tol = 1e-9 * L
    ends = [np.flatnonzero(np.abs(x[:, 0] - x0) < tol) for x0 in (0.0, L)]
    key = [np.round(x[e, 1:] / tol).astype(np.int64) for e in ends]
    at0 = {tuple(k): n for k, n in zip(key[0], ends[0])}
    pairs = [(at0[tuple(k)], n) for k, n in zip(key[1], ends[1])]
    if len(pairs) != len(ends[0]) or len(ends[0]) != len(ends[1]):
        raise ValueError("the belt mesh's two ends do not match node for node (periodic cell)")
    return [Tie(np.array(pairs), (1.0, 0.0, 0.0), model="periodic")]


def supports(case, bm) -> list:
    b = case["belt"]
    sup = []
    periodic = bm.n_spans == 1
    for roll in bm.rolls:
        if periodic and roll.station == bm.n_spans:
            continue  # one span: x = a is x = 0 (periodic_ties), its idler is station 0's rolls
        # End stations are mirror planes of the endless chain: no rotation about y or z.
        rot = (1, 2) if roll.station in (0, bm.n_spans) and not periodic else ()
        if b["roll_support"] == "radial":
            # A roll on bearings pushes the belt along its radius only; the belt is free
            # along the roll's axis (the frictionless limit).
            sup.append(Support(roll.nodes, direction=radial_direction(roll), rotations=rot))
        elif b["roll_support"] == "friction":
            # Along its axis the roll holds the belt by friction: stick below mu x the radial
            # force, slide at it (Coulomb, solved inside each FE solve).
            sup.append(Support(roll.nodes, direction=radial_direction(roll), rotations=rot,
                               friction=b["roll_friction"], slide=roll.axis))
        else:
            # 'fixed': the roll also holds the belt along its axis (y, z both restrained).
            sup.append(Support(roll.nodes, (1, 2), rotations=rot))
    # The axial restraint: the middle station is a mirror plane of the symmetric cell (u_x = 0 on
    # its line); the tension stays a dead traction (take-up). One node there (the centre roll's
    # first, off the centre line) let the start-up's drag turn the belt about z: +-12 mm across
    # at the cell's ends on a fabric belt, which the walls then took (corpus case c09).
    sup.append(Support(bm.station_nodes(bm.n_spans // 2), (0,)))
    return sup


def build_model(case, workdir=None):
    """(BeltMesh, Structure) of the periodic belt: the FE side alone (calibration); ``workdir``: the FE
    engine process's folder (the run folder's fe/; None: a temporary one)."""
    b = case["belt"]
    bm = belt_mesh(b["width"], b["pitch"], b["spans"], b["troughing_angle_deg"], b["centre_roll"], gap=b["roll_gap"],
                   h=b["element_size"], layer=b["idler_layer"], cell_type=b["cell_type"])
    kind = b["shell_model"] if b["shell_model"] in SHELL_MODELS else "linear"  # auto's prediction: the linear one
    sup, extra = supports(case, bm), {}
    if kind != "linear":
        extra = {"take_up": kind == "nonlinear_take_up"}
        if extra["take_up"] and bm.n_spans > 1:  # the rolls hold the belt along x at every station
            sup += [Support(bm.station_nodes(k), (0,)) for k in (0, bm.n_spans)]
    model = make_structure(case, bm.mesh, section(case), sup, "linear" if kind == "linear" else "nonlinear",
                           workdir, tension=b["tension"], axis=(1, 0, 0), width=b["width"], ties=periodic_ties(bm),
                           **extra)
    return bm, model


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

    problem = ShellWallProblem(case, mesh, scene, timers, offset=derived(case).belt_thickness / 2, observe=observe, guard=guard)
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
                        warnings.append(conveyor_beds.REMIX_WARNING)
                        prog.say("WARNING: " + warnings[-1])
                if beds.stage == conveyor_beds.SETTLED and beds.keeps:  # no restart written for nothing
                    beds.keep(dem.checkpoint("bed_library"), {"particles_inserted": dem.inserted})
                if beds.source is None or beds.stage == conveyor_beds.SETTLED:
                    prog.begin("belt start", 0.0 if coupled_start else d["accelerate_time"])
                    dem.set_wall(wall0, surface_velocity=settings.surface_velocity,
                                 relax=0.0 if coupled_start else d["accelerate_time"], label="belt start",
                                 drop_temporary_walls=True)
                    prog.end()
                summary["bed_library"] = beds.record()
            else:  # the wall the checkpoint was written on
                facets = ckpt.resume_on(dem, problem, wall0, prog, settings.surface_velocity)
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
        if resume is None:  # the load is the case's, not what the pour left (conveyor_load.py)
            on_belt, summary["load_carried"] = conveyor_load.top_up(dem, scene, facets, n_part, r, prog.say)
            loop.lost_reference = on_belt
            summary["dem"].update({"particles_inserted": dem.inserted, "particles_on_belt_at_start": on_belt,
                                   "spilled_while_pouring": dem.inserted - on_belt})
            w = conveyor_load.describe(summary["load_carried"], m["cross_section"])
            if w:
                warnings.append(w)
                prog.say("WARNING: " + w)
        res = loop.run(facets, resume=state)
        if beds is not None:  # the bed made a whole run: it may be reused
            with timers.phase("io"):
                summary["bed_library"] = beds.store(engine_version)
        with timers.phase("io"):
            parts = dem.particles("final")
    finally:
        close_dem(dem, timers)
        dem_timing.record(dem, summary, prog)  # LIGGGHTS' own breakdown per phase, also of a stopped run
    record_loop(summary, res, cp["mode"])
    # the FE belt's two ends are one idler of the periodic DEM cell: how far apart they were
    # where the walls closed the seam (coupler/scenes/common.py keep_in_period, close_seam)
    summary["dem"]["wall_seam_closed_m"] = problem.seam_closed_m
    # Error bars: every force sample of the last window through the same chain as the mean.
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


BELT = Section("Belt and idlers: a periodic cell of `spans` spans between three-roll idler stations.", {
    "width": Key(float, "belt width B", unit="m", min=MIN_BELT_WIDTH, max=3.0),
    "pitch": Key(float, "idler pitch a", unit="m", gt=0.0, max=10.0),
    # An endless chain of equal spans is periodic over one: with one span the idler the report
    # reads is the cell's seam, whose two halves are the FE belt's ends (conveyor_report.idler_rolls).
    "spans": Key(int, "spans in the periodic cell (stations at x = 0, a, ..., spans*a; the report reads the "
                 "middle station x = (spans // 2) a, or with 1 span the seam idler, stations 0 and 1 joined)",
                 default=2, min=1, max=24),
    "troughing_angle_deg": Key(float, "troughing angle lambda", unit="degree", min=0.0, max=60.0),
    "centre_roll": Key(float, "centre roll length l_M (wing rolls the same length)", unit="m", gt=0.0,
                       max=MAX_CENTRE_ROLL),
    "roll_gap": Key(float, "gap between centre and wing roll", unit="m", default=0.01, min=0.0, max=MAX_ROLL_GAP),
    "thickness": Key(float, "belt thickness (the DEM wall sits at +thickness/2); for a steel_cord or fabric "
                     "[belt_section] it follows from the construction and may be left out", unit="m",
                     default=None, gt=0.0, max=0.1),
    "mass_per_area": Key(float, "belt mass per area (self-weight)", unit="kg/m^2", gt=0.0, max=200.0),
    "tension": Key(float, "belt pre-tension T (take-up force)", unit="N", gt=0.0, max=MAX_TENSION),
    "speed": Key(float, "belt speed (surface velocity of the DEM wall)", unit="m/s", min=0.0, max=10.0),
    "element_size": Key(float, "FE element size in the middle of the spans", unit="m", gt=0.0, max=MAX_ELEMENT,
                        auto=True),
    "idler_layer": Key(float, "length of the refined layer at each idler (4 elements; at least half "
                       "belt.element_size)", unit="m", min=MIN_LAYER, max=MAX_LAYER, auto=True),
    "cell_type": Key(str, "FE element type", default="quad9", choices=("triangle6", "quad9")),
    # docs/shell-theory.md, 'Beyond the linear shell': which one, and what the two nonlinear ones bound
    "shell_model": Key(str, "the FE belt: 'linear' (linearised about the pre-tensioned shape, measured range: a sag "
                       "of 3.3 % of the pitch), 'nonlinear' (Green-Lagrange membrane, large rotations; the end "
                       "stations free along the belt: each strip's sagging arc fed by the take-up on its own, the "
                       "softer bound) or 'nonlinear_take_up' (every station held along the belt, one take-up strain "
                       "for the whole belt: a strip that sags more stretches against the others, the stiffer "
                       "bound)", default="linear",
                       choices=SHELL_MODELS, auto=True),
    "roll_support": Key(str, "belt on a roll: 'radial' (roll pushes along its radius only, belt free "
                        "along the roll axis), 'friction' (held along the axis by Coulomb friction, "
                        "belt.roll_friction) or 'fixed' (held along the axis, bonded)", default="radial",
                        choices=("radial", "friction", "fixed")),
    # Rubber on steel: DIN 22101's pulley values span 0.1 (wet, dirty) to 0.35-0.4 (dry);
    # docs/analytic-baselines.md, section 'Axial loads'.
    "roll_friction": Key(float, "belt-roll friction coefficient mu along the roll axis (roll_support = "
                         "'friction')", default=0.35, min=0.0, max=2.0),
    # DIN 15207-1 idler roll diameters run 89 ... 219 mm; the seed gives none: 108 mm, the middle
    # of DIN's series 89/108/133 for B = 800 mm (docs/energy.md). Only the energy baselines use it.
    "roll_diameter": Key(float, "idler roll diameter D (indentation rolling resistance only; the FE "
                         "belt rests on the rolls' lines)", unit="m", default=0.108, min=0.089, max=0.219),
}, moved={k: f"belt_section.{k} (with belt_section.form = 'homogeneous')"
          for k in ("E_L", "E_T", "G_LT", "G_13", "G_23", "nu_LT")})

BULK = Section("The bulk material: monodisperse spheres filling the load cross-section.", {
    "radius": Key(float, "particle radius", unit="m", gt=0.0, max=0.2, auto=True),
    "density": Key(float, "particle (solid) density", unit="kg/m^3", gt=0.0, max=30000.0),
    "bulk_density": Key(float, "bulk density the load cross-section is filled to", unit="kg/m^3", gt=0.0,
                        max=30000.0),
    # DIN 22101's cross-section of the widest belt (B = 3 m) is about 1.6 m^2 (0.7 m^2 at B = 2 m)
    "cross_section": Key(float, "load cross-section A (sets the particle count)", unit="m^2", gt=0.0, max=2.0),
    "youngs_modulus": Key(float, "particle Young's modulus (DEM-reduced)", unit="Pa", gt=0.0, max=MAX_MODULUS),
    "poisson_ratio": Key(float, "particle Poisson's ratio", min=0.0, max=0.49),
    "restitution": Key(float, "coefficient of restitution", gt=0.0, max=1.0),
    "friction": Key(float, "particle-particle sliding friction", min=0.0, max=2.0),
    "belt_friction": Key(float, "particle-belt sliding friction", min=0.0, max=2.0),
    "rolling_friction": Key(float, "rolling friction (model cdt); 0 = none", default=0.0, min=0.0, max=1.0),
    "fill_width": Key(float, "width of the region the particles are poured from", unit="m", gt=0.0, max=3.0),
    "seed": Key(int, SEED_DOC, default=15485863, min=10001),
})

# The keys case.fidelity = 'auto' chooses (conveyor_fidelity.py) when the case leaves them out.
AUTO_DEM = ("timestep", "settle_time", "average_time", "sample_interval", "target_error", "max_average_time", "beds",
            "max_beds",
            "max_jump", "relax_time")
CONVEYOR_DEM = Section(DEM.doc, {
    **{k: replace(v, auto=True) if k in AUTO_DEM else v for k, v in DEM.keys.items()},
    "accelerate_time": Key(float, "time with the belt moving before the first window", unit="s", gt=0.0,
                           max=MAX_SIM_TIME, auto=True),
    # coupler/run/bed_library.py, coupler/scenes/conveyor_beds.py; measured in docs/performance.md
    "bed_library": Key(str, "reuse beds made before (the bed library): 'exact' reads the bed this seed made before "
                       "(poured, settled and belt-started; with coupling.startup = 'coupled' poured and settled) "
                       "instead of pouring it again, and writes it after a pour; 'remix' also starts a seed "
                       "without a bed of its own from another seed's bed, re-mixed (shifted along the belt, "
                       "kicked, relaxed) instead of a new pour: experimental, measured NOT equivalent to a pour "
                       "(biased loads, docs/performance.md), for benchmarks/bed_library.py; 'off' always pours",
                       default="exact", choices=("off", "exact", "remix")),
    "bed_cache": Key(str, "folder of the bed library, absolute (`coupler beds` lists and clears it); none = the "
                     "environment variable COUPLER_BED_CACHE, else $XDG_CACHE_HOME/coupler/beds (~/.cache/coupler/beds); "
                     "'off' (here or in COUPLER_BED_CACHE) disables the library", default=None),
    "bed_cache_limit": Key(float, "size limit of the whole bed library, over all its entries: after a bed is kept the "
                           "least recently used ones are removed; none = the environment variable "
                           f"{bed_library.LIMIT_ENV}, else {bed_library.DEFAULT_LIMIT:g} B",
                           unit="B", default=None, gt=0.0, max=bed_library.MAX_LIMIT),
})
CONVEYOR_COUPLING = Section(COUPLING.doc, {k: replace(v, auto=k in ("mode", "startup", "max_iterations", "relaxation",
                                                                     "relaxation_factor"))
                                           for k, v in COUPLING.keys.items()})


def estimate(case) -> budget.Estimate:
    b, d = case["belt"], case["dem"]
    sim, windows = budget.coupled_time(case, d["settle_time"] + d["accelerate_time"])
    m = case["bulk"]
    n = m["cross_section"] * b["pitch"] * b["spans"] * m["bulk_density"] / m["density"] / (4.0 / 3.0 * math.pi
                                                                                        * m["radius"] ** 3)
    return budget.estimate(case, n, b["pitch"] * b["spans"] * b["width"], b["element_size"], sim, windows)


def bed_pressure(case) -> tuple[str, float, str]:
    """The overlap pre-flight's pressure at the deepest point of the load: a triangular profile
    of area A over the usable width (coupler/preflight/overlap.py)."""
    b, m = case["belt"], case["bulk"]
    h = 2.0 * m["cross_section"] / analytic.usable_width(b["width"])
    return "bulk", m["bulk_density"] * G * h, f"bed depth 2 A / b = {h:.3g} m"


def picture(case, summary, out) -> Picture:
    """The rendered scene: the belt over its idler rolls (coupler/reports/render.py)."""
    b, thickness = case["belt"], summary["belt_section"]["thickness_m"]
    rolls = roll_cylinders(b["width"], b["pitch"], b["spans"], b["troughing_angle_deg"], b["centre_roll"], b["roll_gap"],
                           thickness)
    return Picture(Path(out) / "belt.xdmf", "belt", thickness, b["pitch"], rolls, "rolls",
                   f", roll diameter drawn {1e3 * ROLL_DIAMETER_DRAWN:.0f} mm (not modelled)")


def check_inputs(path, c):
    """The rules on keys fidelity 'auto' never chooses: they run before its rules do, so a wrong
    geometry gets its message instead of failing inside the predicted-shape solve."""
    check_seed(path, "bulk.seed", c["bulk"]["seed"])
    b, m = c["belt"], c["bulk"]
    belt_section.check(path, c["belt_section"], b)  # a construction's thickness: derived(case).belt_thickness
    # The wing rolls must meet the belt. The centre roll is named if it is too long even with a typical
    # gap (the default), the gap if it is the wider one's fault.
    gap = min(b["roll_gap"], BELT.keys["roll_gap"].default)
    if b["centre_roll"] + 2 * gap >= b["width"]:
        raise CaseError(path, "belt.centre_roll", b["centre_roll"], f"less than the belt width {b['width']:g} m "
                        f"minus the two roll gaps ({b['width'] - 2 * b['roll_gap']:g} m)")
    if b["centre_roll"] + 2 * b["roll_gap"] >= b["width"]:
        raise CaseError(path, "belt.roll_gap", b["roll_gap"], f"less than (belt.width - belt.centre_roll) / 2 = "
                        f"{(b['width'] - b['centre_roll']) / 2:g} m, so that the wing rolls meet the belt")
    if b["element_size"] is not AUTO and b["idler_layer"] is not AUTO:
        check_layer(path, "belt.idler_layer", b["idler_layer"], "belt.element_size", b["element_size"])
    if m["bulk_density"] >= m["density"]:
        raise CaseError(path, "bulk.bulk_density", m["bulk_density"],
                        f"less than the particle density {m['density']:g} kg/m^3")
    if m["fill_width"] > b["width"]:
        raise CaseError(path, "bulk.fill_width", m["fill_width"], f"at most the belt width {b['width']:g} m")
    cache = c["dem"]["bed_cache"]
    if cache is not None and cache.strip().lower() != "off" and not Path(cache).expanduser().is_absolute():
        # a bed's case file lives elsewhere (coupler/run/beds.py): a relative folder would move with it
        raise CaseError(path, "dem.bed_cache", cache, "an absolute folder, or 'off'")
    bed_library.resolve_limit(c["dem"]["bed_cache_limit"])  # a bad COUPLER_BED_CACHE_LIMIT is said by check, not after LIGGGHTS starts
    _check_capacity(path, c)


def check(path, c):
    """Rules that tie this scene's keys together (the schema checks keys one at a time)."""
    check_inputs(path, c)
    check_windows(path, c["dem"])
    b, m = c["belt"], c["bulk"]
    if b["element_size"] > min(b["pitch"], b["width"]) / 4:
        raise CaseError(path, "belt.element_size", b["element_size"],
                        f"at most a quarter of pitch and width ({min(b['pitch'], b['width']) / 4:g} m)",
                        f"value {b['element_size']!r} m too coarse for the belt")
    if 2 * b["idler_layer"] >= b["pitch"]:
        raise CaseError(path, "belt.idler_layer", b["idler_layer"], f"less than half the pitch ({b['pitch'] / 2:g} m)")
    if 2 * m["radius"] > b["centre_roll"] / 2:
        raise CaseError(path, "bulk.radius", m["radius"], f"at most a quarter of the centre roll "
                        f"({b['centre_roll'] / 4:g} m) so that particles fill the trough", "particles larger than that")


def _check_capacity(path, c):
    """The trough must be able to hold the load."""
    b, m = c["belt"], c["bulk"]
    try:
        # DIN 22101 cross-section with a generous 30 deg surcharge: more does not stay on the belt
        cap = analytic.din_cross_section(b["width"], b["centre_roll"], b["troughing_angle_deg"], 30.0).A
    except ValueError:
        return  # a centre roll wider than the usable width: the belt rules above speak for it
    if m["cross_section"] > cap:
        raise CaseError(path, "bulk.cross_section", m["cross_section"], f"at most {cap:.4g} m^2, what this "
                        f"trough holds (DIN 22101 with a 30 deg surcharge)", "more load than the belt can carry")


PLUGIN = Scene(kind="conveyor", doc="a troughed belt over three-roll idler stations, periodic cell",
               sections={"belt": BELT, "belt_section": belt_section.SECTION, "bulk": BULK, "dem": CONVEYOR_DEM,
                         "transfer": TRANSFER,
                         "coupling": CONVEYOR_COUPLING, "output": OUTPUT},
               run=run, resumable=True,
               structure=lambda case: (lambda bm, model: (bm.mesh, model))(*build_model(case)),
               check=check, particles=lambda case: case["bulk"],
               budget=estimate, precheck=check_inputs,
               choose=lambda path, case, ch: conveyor_fidelity.choose(path, case, ch, build_model),
               bed_pressure=bed_pressure, transfer_keys=("bulk", "radius", "belt"), seed_key=("bulk", "seed"),
               picture=picture, bed_files=bearing_files, study_outputs=study_outputs,
               report_tables=conveyor_page.report_tables, charts=conveyor_page.charts, figures=conveyor_page.FIGURES,
               sag_history_key="sag_mid_m", bed_outputs=conveyor_page.BED_OUTPUTS, load_key="bulk.cross_section",
               route_cell=RouteCell(conveyor_route.CARRY_NAMES, conveyor_route.carrying, conveyor_route.load_per_metre,
                                    conveyor_route.mismatches,
                                    lambda case, pitch, tensions, workdir=None: conveyor_route.return_strand(
                                        case, pitch, tensions, build_model, workdir)),
               spill_advice="Reduce bulk.cross_section, pour it narrower (bulk.fill_width) or widen the belt (belt.width).",
               # the bearing loads' radial components, the sag, the flexure resistance (the axial loads are zero
               # by construction)
               target_outputs=r"^(bearing_loads_middle_station_N\.Fr\w+|metrics\.sag_mid_span_m|"
                              r"flexure_resistance\.resistance_N)$")
