"""The seed's static belt test rig (its section 3.1): a section of belt bolted to two end
frames shaped as three-roll idler sets, one frame fixed and the other sliding on the base
frame so that threaded bars pre-tension the belt; loaded with gravel in a CEMA
cross-section (edge clearance, surcharge angle), Perspex screens at the ends.

Model: the belt between the frames (x = 0 fixed frame, x = length sliding frame), its end
sections held in the frames' trough shape (bolted: translations and rotations; the
sliding frame free along x). The pre-tension is a dead load at the sliding frame: in the
linear pre-stressed shell it is the membrane force N0 = T / B; the frame reactions are
that force plus the reactions of the load. No belt speed. The polydisperse bed is poured
between the screens (DEM side walls at x = 0 and x = length) in the amount of the CEMA
cross-section and settles; the empty belt is the FE model alone, the loaded one is coupled
two-way by the shared loop. Report: coupler/scenes/rig_report.py.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from adapters.interfaces import DemMaterial, DemScene, Plane, Support, rayleigh_time
from meshes.belt_geometry import belt_mesh

from ...case import belt_section
from ...preflight import budget
from ...run import dem_timing
from ...baselines import trough_beam
from ...coupling.fixed_point import FixedPointLoop
from ...errors import CaseError
from ...progress import Progress
from ...reports import results
from ...case.data import derived
from ...case.schema import Key, Section
from ...case.sections import (COUPLING, DEM, MAX_CENTRE_ROLL, MAX_ELEMENT, MAX_LAYER, MAX_MODULUS,
    MAX_ROLL_GAP, MAX_TENSION, MIN_BELT_WIDTH, MIN_LAYER, OUTPUT, SEED_DOC, TRANSFER, check_layer,
    check_seed, check_windows)
from ...run.timing import Timers
from .. import Picture, Scene
from ..belt_output import roll_cylinders
from ..common import (SceneCheckpoints, ShellWallProblem, close_dem, history_reporter, loop_settings, make_dem,
                     make_structure, record_loop)
from .report import centre_sag, report, study_outputs


def centre_flat(b) -> float:
    """Width of the flat centre of the trough (centre roll plus the gaps to the wings) of [belt]."""
    return b["centre_roll"] + b["roll_gap"]


def load_cross_section(case) -> dict:
    b, g = case["belt"], case["bulk"]
    return trough_beam.cema_cross_section(b["width"], centre_flat(b), b["troughing_angle_deg"],
                                          g["edge_clearance"], g["surcharge_angle_deg"])


def material(case) -> DemMaterial:
    g = case["bulk"]
    radii = [d / 2 for d in g["diameters"]]
    fr = list(g["mass_fractions"])
    return DemMaterial(min(radii), g["density"], g["youngs_modulus"], g["poisson_ratio"], g["restitution"],
                       g["friction"], g["screen_friction"], belt_friction=g["belt_friction"],
                       rolling_friction=g["rolling_friction"], size_distribution=tuple(zip(radii, fr)))


def particle_estimate(case) -> float:
    g = case["bulk"]
    mass = load_cross_section(case)["A_m2"] * case["rig"]["length"] * g["bulk_density"]
    return mass / g["density"] / material(case).mean_particle_volume()


def particle_count(case) -> int:
    return int(round(particle_estimate(case)))  # sizes checked by the budget first


def dem_scene(case, n_particles) -> DemScene:
    r, b, g, d = case["rig"], case["belt"], case["bulk"], case["dem"]
    L, B, t = r["length"], b["width"], derived(case).belt_thickness
    mat = material(case)
    r_max = max(x for x, _ in mat.sizes())
    lam = math.radians(b["troughing_angle_deg"])
    edge_z = (B / 2 - centre_flat(b) / 2) * math.sin(lam) + t
    # Random insertion jams near a solid fraction of 0.3: pour from a region filled to 0.2,
    # over the loaded width, the screens r_max away.
    vol = n_particles * mat.mean_particle_volume()
    chord = load_cross_section(case)["chord_m"]
    z0 = t + 2 * r_max
    fill_h = vol / (0.2 * chord * (L - 2 * r_max))
    box = np.array([[-0.01, L + 0.01], [-(B / 2 + 0.15), B / 2 + 0.15],
                    [-0.1 - 0.05 * L, max(z0 + fill_h, edge_z) + 5 * r_max]])
    fill = np.array([[r_max, L - r_max], [-chord / 2, chord / 2], [z0, z0 + fill_h]])
    return DemScene(box, mat, d["timestep"], fill_region=fill, fill_count=n_particles, seed=g["seed"],
                    side_walls=[Plane(0, 0.0), Plane(0, L)], periodic=(False, False, False),
                    lost_particles="count", native_commands=list(d["extra_commands"]))


def section(case):
    """The belt's section from [belt_section], resolved once per case."""
    return derived(case).belt_section


def frame_nodes(mesh, x) -> np.ndarray:
    return np.flatnonzero(np.abs(mesh.nodes[:, 0] - x) < 1e-9)


def supports(case, mesh) -> list:
    """Bolted to both frames: the end sections keep the trough shape and do not rotate; the
    fixed frame holds x too, the sliding one lets the belt move along x (its dead load is
    the pre-tension)."""
    L = case["rig"]["length"]
    return [Support(frame_nodes(mesh, 0.0), (0, 1, 2), rotations=(0, 1, 2)),
            Support(frame_nodes(mesh, L), (1, 2), rotations=(0, 1, 2))]


def build_model(case, workdir=None):
    """(BeltMesh, Structure) of the rig: the FE side alone (the empty belt, calibration); ``workdir``: the
    FE engine process's folder (None: a temporary one)."""
    r, b = case["rig"], case["belt"]
    bm = belt_mesh(b["width"], r["length"], 1, b["troughing_angle_deg"], b["centre_roll"], gap=b["roll_gap"],
                   h=b["element_size"], layer=b["idler_layer"], cell_type=b["cell_type"])
    model = make_structure(case, bm.mesh, section(case), supports(case, bm.mesh), workdir=workdir,
                           tension=b["tension"], axis=(1, 0, 0), width=b["width"])
    return bm, model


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
        else:
            summary["dem"].update(ckpt.scene["dem_summary"])
        loop = FixedPointLoop(problem, dem, model, settings, timers, prog, on_iteration=on_iteration,
                              lost_reference=summary["dem"]["particles_at_start"],
                              on_checkpoint=ckpt.saver(dem, lambda: {"dem_summary": {
                                  k: summary["dem"][k] for k in ("particles_inserted", "particles_at_start")}}))
        res = loop.run(facets, resume=ckpt.state)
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


# The keys the rig shares with the conveyor carry the conveyor's names (belt.*): they moved out of [rig].
MOVED_TO_BELT = {"tension": "belt.tension", "troughing_angle_deg": "belt.troughing_angle_deg",
                 "centre_roll": "belt.centre_roll", "roll_gap": "belt.roll_gap", "element_size": "belt.element_size",
                 "frame_layer": "belt.idler_layer", "cell_type": "belt.cell_type"}

RIG = Section("The test rig: the belt between a fixed and a sliding end frame, both shaped as three-roll "
              "idler sets (the seed's section 3.1; the paper gives no length).", {
                  "length": Key(float, "distance between the end frames", unit="m", gt=0.0, max=10.0),
                  "profile_stations": Key(list, "x of the reported cross-section profiles (named I, II, ...)",
                                          item=float, default=[], min=0.0, max=10.0),  # inside rig.length
              }, moved=MOVED_TO_BELT)

BELT = Section("The belt and the frames' idler sets: width, thickness, self-weight, pre-tension, trough and "
               "mesh; its stiffness is [belt_section].", {
    "width": Key(float, "belt width B", unit="m", min=MIN_BELT_WIDTH, max=3.0),
    "thickness": Key(float, "belt thickness (the DEM wall sits at +thickness/2); a steel_cord or fabric "
                     "[belt_section] gives it", unit="m", default=None, gt=0.0, max=0.1),
    "mass_per_area": Key(float, "belt mass per area (self-weight)", unit="kg/m^2", gt=0.0, max=200.0),
    "tension": Key(float, "pre-tension T applied at the sliding frame", unit="N", gt=0.0, max=MAX_TENSION),
    "troughing_angle_deg": Key(float, "troughing angle of the frames", unit="degree", min=0.0, max=60.0),
    "centre_roll": Key(float, "centre roll length of the frames (wing rolls the same)", unit="m", gt=0.0,
                       max=MAX_CENTRE_ROLL),
    "roll_gap": Key(float, "gap between centre and wing roll", unit="m", default=0.01, min=0.0, max=MAX_ROLL_GAP),
    "element_size": Key(float, "FE element size away from the frames", unit="m", gt=0.0, max=MAX_ELEMENT),
    "idler_layer": Key(float, "length of the refined layer at each end frame, an idler set (4 elements; at "
                       "least half belt.element_size)", unit="m", min=MIN_LAYER, max=MAX_LAYER),
    "cell_type": Key(str, "FE element type", default="quad9", choices=("triangle6", "quad9")),
})

BULK = Section("The bulk: a polydisperse gravel bed in the amount of a CEMA load cross-section.", {
    # 0.4 m: the conveyor scene's largest particle (bulk.radius <= 0.2 m)
    "diameters": Key(list, "particle diameters of the size classes", item=float, unit="m", gt=0.0, max=0.4),
    "mass_fractions": Key(list, "mass fraction of each size class (sum 1)", item=float, min=0.0, max=1.0),
    "density": Key(float, "particle (solid) density", unit="kg/m^3", gt=0.0, max=30000.0),
    "bulk_density": Key(float, "bulk density of the load cross-section", unit="kg/m^3", gt=0.0, max=30000.0),
    "edge_clearance": Key(float, "CEMA edge clearance, along the belt from each edge", unit="m", min=0.0,
                          max=1.5),  # half the widest belt
    "surcharge_angle_deg": Key(float, "CEMA surcharge angle", unit="degree", min=0.0, max=45.0),
    "youngs_modulus": Key(float, "particle Young's modulus (DEM-reduced)", unit="Pa", gt=0.0, max=MAX_MODULUS),
    "poisson_ratio": Key(float, "particle Poisson's ratio", min=0.0, max=0.49),
    "restitution": Key(float, "coefficient of restitution", gt=0.0, max=1.0),
    "friction": Key(float, "particle-particle sliding friction", min=0.0, max=2.0),
    "belt_friction": Key(float, "particle-belt sliding friction", min=0.0, max=2.0),
    "screen_friction": Key(float, "particle-screen (Perspex) friction", min=0.0, max=2.0),
    "rolling_friction": Key(float, "rolling friction (model cdt); 0 = none", default=0.0, min=0.0, max=1.0),
    "seed": Key(int, SEED_DOC, default=15485863, min=10001),
})


def estimate(case) -> budget.Estimate:
    sim, windows = budget.coupled_time(case, case["dem"]["settle_time"])
    b = case["belt"]
    return budget.estimate(case, particle_estimate(case), case["rig"]["length"] * b["width"], b["element_size"], sim,
                           windows)


def picture(case, summary, out) -> Picture:
    """The rendered scene: the belt over its two end frames, each drawn as the rolls of an
    idler set (coupler/reports/render.py)."""
    r, b, thickness = case["rig"], case["belt"], summary["belt_section"]["thickness_m"]
    frames = roll_cylinders(b["width"], r["length"], 1, b["troughing_angle_deg"], b["centre_roll"],
                            b.get("roll_gap", 0.01), thickness)
    return Picture(Path(out) / "belt.xdmf", "belt", thickness, r["length"], frames, "frames")


def check(path, c):
    r, b, g = c["rig"], c["belt"], c["bulk"]
    check_seed(path, "bulk.seed", g["seed"])
    check_windows(path, c["dem"])
    belt_section.check(path, c["belt_section"], b)  # a construction's thickness: derived(case).belt_thickness
    if b["element_size"] > min(r["length"], b["width"]) / 4:
        raise CaseError(path, "belt.element_size", b["element_size"],
                        f"at most a quarter of length and width ({min(r['length'], b['width']) / 4:g} m)")
    if 2 * b["idler_layer"] >= r["length"]:
        raise CaseError(path, "belt.idler_layer", b["idler_layer"], f"less than half the length ({r['length'] / 2:g} m)")
    check_layer(path, "belt.idler_layer", b["idler_layer"], "belt.element_size", b["element_size"])
    # named as the conveyor's (coupler/scenes/conveyor.py check_inputs): the roll unless the wider gap is at fault
    if b["centre_roll"] + min(b["roll_gap"], BELT.keys["roll_gap"].default) >= b["width"]:
        raise CaseError(path, "belt.centre_roll", b["centre_roll"], f"less than the belt width {b['width']:g} m "
                        f"minus the roll gap ({b['width'] - b['roll_gap']:g} m)")
    if centre_flat(b) >= b["width"]:
        raise CaseError(path, "belt.roll_gap", b["roll_gap"], f"less than belt.width - belt.centre_roll = "
                        f"{b['width'] - b['centre_roll']:g} m")
    for x in r["profile_stations"]:
        if not 0.0 < x < r["length"]:
            raise CaseError(path, "rig.profile_stations", x, f"between 0 and the rig length {r['length']:g} m")
    n, f = len(g["diameters"]), g["mass_fractions"]
    if n == 0 or n > 8 or len(f) != n:
        raise CaseError(path, "bulk.mass_fractions", f, f"one fraction per diameter ({n} given, at most 8 classes)")
    if any(d <= 0 or not math.isfinite(d) for d in g["diameters"]):
        raise CaseError(path, "bulk.diameters", g["diameters"], "positive, finite diameters")
    if any(x < 0 or not math.isfinite(x) for x in f) or abs(sum(f) - 1.0) > 1e-6:
        raise CaseError(path, "bulk.mass_fractions", f, "non-negative fractions that sum to 1")
    if g["bulk_density"] >= g["density"]:
        raise CaseError(path, "bulk.bulk_density", g["bulk_density"], f"less than the particle density {g['density']:g}")
    try:
        cs = load_cross_section(c)
    except ValueError:
        raise CaseError(path, "bulk.edge_clearance", g["edge_clearance"],
                        f"less than half the wing length beside the centre "
                        f"({(b['width'] - centre_flat(b)) / 2:g} m)", "a clearance that leaves no load") from None
    if max(g["diameters"]) > cs["depth_m"] + cs["chord_m"] / 4:
        raise CaseError(path, "bulk.diameters", max(g["diameters"]), "particles that fit the loaded trough "
                        f"(depth {cs['depth_m']:.3f} m)")


PLUGIN = Scene(kind="test_rig", doc="the seed's static test rig: a belt between two end frames, pre-tensioned, "
                                    "loaded with gravel",
               sections={"rig": RIG, "belt": BELT, "belt_section": belt_section.SECTION, "bulk": BULK, "dem": DEM,
                         "transfer": TRANSFER, "coupling": COUPLING, "output": OUTPUT},
               run=run, check=check, particles=lambda case: {"radius": material(case).radius, **case["bulk"]},
               budget=estimate, structure=lambda case: (lambda bm, model: (bm.mesh, model))(*build_model(case)),
               transfer_keys=("bulk", "diameters", "belt"), picture=picture, moved_sections={"gravel": "bulk"},
               resumable=True, study_outputs=study_outputs, sag_history_key="sag_max_m",
               figures=(("deflection_longitudinal.png", "Centre-line deflection against the string value"),))
