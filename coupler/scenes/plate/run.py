"""The seed's numerical validation (its section 3): a plate on two line supports under a
settled particle bed, against the same FE model under the equivalent uniform pressure
and against the closed form.

Steps: mesh the plate (one FE mesh per element type) -> its carrying surface as the
DEM wall -> pour and settle a bed (periodic in x and y: a statistically uniform area
load) -> per element type: that type's wall in, relax, then the shared coupling loop
(average facet forces -> nodal forces -> FE solve -> deformed wall back, until steady)
-> FE solve under p = total DEM force / plate area -> compare.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from adapters.interfaces import G, KAPPA_SHEAR, DemMaterial, DemScene, Plane, ShellMaterial, Support, rayleigh_time
from meshes.plate_geometry import plate_mesh

from ...preflight import budget
from ...run import dem_timing
from ... import transfer
from ...coupling.fixed_point import FixedPointLoop
from ...errors import CaseError
from ...progress import Progress, percent
from ...reports import results
from ...reports.outputs import LinePlot, ParticleField, ShellField, StructureField, Table
from ...case.schema import Key, Section
from ...case.sections import COUPLING, DEM, MAX_MODULUS, OUTPUT, SEED_DOC, TRANSFER, check_seed, check_windows
from ...run.timing import Timers
from .. import Picture, ReportTable, Scene, StudyOutput
from ..common import (SceneCheckpoints, ShellWallProblem, close_dem, history_reporter, loop_settings, make_dem,
                     make_structure, nodal_forces, record_loop)



def closed_form(x, case) -> np.ndarray:
    """Timoshenko beam (exact for the plate when poisson_ratio = 0) under the mean pressure:
    w(x) = q x (L^3 - 2 L x^2 + x^3) / (24 E I) + q x (L - x) / (2 kappa G A), q per unit width."""
    p = case["plate"]
    L, h, E, nu = p["length"], p["thickness"], p["youngs_modulus"], p["poisson_ratio"]
    D = E * h**3 / (12.0 * (1.0 - nu**2))  # per unit width; = E I / W for nu = 0
    G = E / (2.0 * (1.0 + nu))
    return lambda q: q * x * (L**3 - 2 * L * x**2 + x**3) / (24 * D) + q * x * (L - x) / (2 * KAPPA_SHEAR * G * h)


def _dem_scene(case) -> DemScene:
    p, m, d = case["plate"], case["bulk"], case["dem"]
    L, W, r = p["length"], p["width"], m["radius"]
    sag = max(0.05 * L, 10 * r)
    top = 2 * r + m["fill_height"] + 5 * r
    periodic = m["container"] == "periodic"
    pad = 0.0 if periodic else 3 * r
    box = np.array([[-pad, L + pad], [-pad, W + pad], [-sag, top]])
    fill = np.array([[0.0, L], [0.0, W], [p["thickness"] / 2 + 2 * r, p["thickness"] / 2 + 2 * r + m["fill_height"]]])
    mat = DemMaterial(r, m["density"], m["youngs_modulus"], m["poisson_ratio"], m["restitution"],
                      m["friction"], m["wall_friction"])
    walls = [] if periodic else [Plane(0, 0.0), Plane(0, L), Plane(1, 0.0), Plane(1, W)]
    return DemScene(box, mat, d["timestep"], side_walls=walls, fill_region=fill,
                    periodic=(periodic, periodic, False),
                    fill_fraction=m["fill_fraction"], seed=m["seed"],
                    native_commands=list(d["extra_commands"]))


def run(case: dict, out: Path, summary: dict, quiet: bool = False, resume: dict | None = None) -> None:
    """``resume``: a checkpoint (coupler/run/checkpoint.py) to continue from: the element type it
    was written in, its iteration, the types done before it and the settled bed."""
    p, m, d, tr = case["plate"], case["bulk"], case["dem"], case["transfer"]
    L, W, h = p["length"], p["width"], p["thickness"]
    timers = Timers()
    scene = _dem_scene(case)
    n_types = len(p["cell_types"])
    settings = loop_settings(case, m["radius"])
    prog = Progress(d["settle_time"] + n_types * settings.work() + (n_types - 1) * d["relax_time"], quiet=quiet)
    t_r = rayleigh_time(m["radius"], m["density"], m["youngs_modulus"], m["poisson_ratio"])
    n_est = m["fill_fraction"] * L * W * m["fill_height"] / (4.0 / 3.0 * np.pi * m["radius"] ** 3)
    summary["dem"] = {"timestep_s": d["timestep"], "rayleigh_time_s": t_r,
                      "timestep_over_rayleigh": d["timestep"] / t_r, "particles_estimated": int(n_est)}
    prog.say(f"{case['case']['name']}: plate {L:g} x {W:g} x {h:g} m, about {int(n_est)} particles, "
             f"dt = {100 * d['timestep'] / t_r:.1f} % of the Rayleigh time")

    material = ShellMaterial.isotropic(p["youngs_modulus"], p["poisson_ratio"], h, mass_per_area=0.0)
    # Meshes and their walls first: a mesh the DEM would alter stops the run before it starts.
    with timers.phase("io"):
        meshes, problems, walls = {}, {}, {}
        for ct in p["cell_types"]:
            meshes[ct] = plate_mesh(L, W, p["element_size"], ct)
            problems[ct] = ShellWallProblem(case, meshes[ct], scene, timers, offset=h / 2, hint=f"{ct} ")
            walls[ct] = problems[ct].wall(None, "the undeformed plate")
    ckpt = SceneCheckpoints(case, out, timers, resume)
    start = ckpt.scene.get("type_index", 0)  # the element type the checkpoint was written in
    summary["element_types"] = dict(ckpt.scene.get("done_types", {}))
    summary.setdefault("warnings", [])  # the pre-flight may have warned already
    lines = dict(ckpt.scene.get("lines", {}))  # deflection lines per element type, for the plots
    first = p["cell_types"][start]
    if resume is None:
        dem, facets = make_dem(case, scene, out, prog), walls[first]  # closed whatever happens from here on
    else:
        dem, facets = ckpt.resumed_dem(case, problems[first], scene, out, prog, walls[first])
    for pr in problems.values():
        pr.dem = dem
    try:
        if resume is None:
            with timers.phase("dem"):
                dem.start(walls[first])
                prog.begin("settle", d["settle_time"])
                dem.advance(d["settle_time"], "settle")
                prog.end()
            reference = dem.particles("settled")
        else:
            reference = ckpt.scene["reference"]
        for i, ct in enumerate(p["cell_types"]):
            if i < start:
                continue  # done before the checkpoint: its entry and line came with it
            mesh = meshes[ct]
            with timers.phase("fe"):
                model = make_structure(case, mesh, material, _supports(mesh, L), workdir=Path(out) / "fe" / ct)
            if i > start:  # the next type's wall (a resumed type goes on on its checkpointed wall)
                prog.begin(f"{ct} wall", d["relax_time"])
                with timers.phase("dem"):
                    dem.set_wall(walls[ct], relax=d["relax_time"], label=f"{ct} swap")
                prog.end()
                facets = walls[ct]

            def store(history, ct=ct):
                summary["element_types"][ct] = {"history": history}

            def line(h_, ct=ct):
                return (f"{ct} iteration {h_['iteration']}: w_max {1e3 * h_['w_max_m']:.4f} mm, residual u "
                        f"{percent(h_['residual_displacement'])}, load {percent(h_['residual_load'])}")

            def scene_state(i=i):
                done = p["cell_types"][:i]
                return {"type_index": i, "done_types": {k: summary["element_types"][k] for k in done},
                        "lines": {k: lines[k] for k in done}, "reference": reference}

            settings.label = f"{ct} "
            loop = FixedPointLoop(problems[ct], dem, model, settings, timers, prog, lost_reference=len(reference),
                                  on_iteration=history_reporter(summary, out, timers, prog, store=store, line=line),
                                  on_checkpoint=ckpt.saver(dem, scene_state))
            res = loop.run(facets, resume=ckpt.state if i == start else None)
            info = {}
            record_loop(info, res)
            summary["warnings"] += [f"{ct}: {w}" for w in res.warnings]
            info.update(_compare(case, out, ct, mesh, res.facets, model, res, timers, dem))
            summary["element_types"][ct] = {k: v for k, v in info.items() if not k.startswith("_")}
            lines[ct] = info["_line"]
            summary["wall_time_s"] = timers.report()
            results.write_summary(out, summary)
            prog.say(f"{ct}: max deflection {1e3 * info['w_max_dem_m']:.4f} mm (DEM loads) vs "
                     f"{1e3 * info['w_max_uniform_m']:.4f} mm (uniform pressure): error "
                     f"{100 * info['error_max_deflection']:.3f} %; closed form {1e3 * info['w_max_closed_form_m']:.4f} mm")
    finally:
        close_dem(dem, timers)
        dem_timing.record(dem, summary, prog)  # LIGGGHTS' own breakdown per phase, also of a stopped run
    et = summary["element_types"]
    summary["metrics"] = {f"error_max_deflection_{ct}": et[ct]["error_max_deflection"] for ct in et}
    summary["metrics"].update({f"error_vs_closed_form_{ct}": et[ct]["error_vs_closed_form"] for ct in et})
    summary["wall_time_s"] = timers.report()
    files = _plots(case, summary, lines) if case["output"]["plots"] else []
    if case["output"]["vtk"]:  # the settled bed, for ParaView and the rendered scene (coupler/reports/render.py)
        files.append(ParticleField("particles.vtu", reference))
    results.write(out, files)


def _supports(mesh, L):
    x = mesh.nodes[:, 0]
    tol = 1e-9 * L
    left = np.flatnonzero(np.abs(x) < tol)
    right = np.flatnonzero(np.abs(x - L) < tol)
    # Pinned line at x = 0, roller line at x = L: no membrane restraint, as in the closed form.
    return [Support(left, (0, 1, 2)), Support(right, (1, 2))]


def _compare(case, out, ct, mesh, fac, model, res, timers, dem) -> dict:
    p, tr = case["plate"], case["transfer"]
    L, W = p["length"], p["width"]
    ff, u_dem = res.facet_forces, res.solution.u
    total = ff.mean.sum(axis=0)
    pressure = total[2] / (L * W)  # N/m^2, negative = downward
    # Uniform pressure on the same FE model: facet forces = p * facet area (flat facets).
    area = 0.5 * np.linalg.norm(np.cross(fac.vertices[:, 1] - fac.vertices[:, 0],
                                         fac.vertices[:, 2] - fac.vertices[:, 0]), axis=1)
    f_uni = np.zeros((len(area), 3))
    f_uni[:, 2] = pressure * area
    with timers.phase("transfer"):
        fn_uni = transfer.nodal_forces(mesh, fac, f_uni, method="consistent")
    with timers.phase("fe"):
        u_uni = model.solve(fn_uni).u
    w_dem, w_uni = -u_dem[:, 2], -u_uni[:, 2]
    # With poisson_ratio = 0 the plate is a beam: its deflection line is the width average
    # at each x. Its maximum is the metric; the pointwise plate maximum is reported too, but
    # it is biased upward by the max over the width of the bed's random load pattern.
    xg, wl_dem, wl_uni = _width_average(mesh.nodes[:, 0], w_dem, w_uni)
    cf = closed_form(xg, case)(-pressure)
    w_cf_max = float(closed_form(np.array([L / 2]), case)(-pressure)[0])
    out_res = {"total_force_N": total, "mean_pressure_Pa": -pressure, "samples": ff.n_samples,
               "w_max_dem_m": float(wl_dem.max()), "w_max_uniform_m": float(wl_uni.max()),
               "w_max_closed_form_m": w_cf_max,
               "error_max_deflection": abs(wl_dem.max() - wl_uni.max()) / wl_uni.max(),
               "error_vs_closed_form": abs(wl_dem.max() - w_cf_max) / w_cf_max,
               "fe_uniform_vs_closed_form": abs(wl_uni.max() - w_cf_max) / w_cf_max,
               "plate_pointwise_w_max_dem_m": float(w_dem.max()),
               "plate_pointwise_w_max_uniform_m": float(w_uni.max()),
               "plate_pointwise_error": abs(w_dem.max() - w_uni.max()) / w_uni.max(),
               "n_nodes": len(mesh.nodes), "n_cells": mesh.n_cells, "n_facets": len(fac.parent),
               "fe_dofs": getattr(model, "n_dofs", None), "method": tr["method"]}
    cols = {"x": xg, "w_dem": wl_dem, "w_uniform": wl_uni, "w_closed_form": cf}
    # Each method is judged against the uniform pressure of its own total force: the FE
    # model is linear, and 'contact' samples another window whose total differs slightly.
    fz_main = res.nodal_forces[:, 2].sum()
    methods = {tr["method"]: {"w_max_m": float(wl_dem.max()), "total_force_z_N": float(fz_main),
                              "error_max_deflection": out_res["error_max_deflection"]}}
    for mth in tr["compare"]:
        if mth in methods:
            continue
        with timers.phase("transfer"):
            fn_m = nodal_forces(dem, mesh, fac, ff, mth, case["dem"], timers)
        with timers.phase("fe"):
            w_m = -model.solve(fn_m).u[:, 2]
        wl_m = _width_average(mesh.nodes[:, 0], w_m)[1]
        ref = wl_uni.max() * fn_m[:, 2].sum() / fz_main
        methods[mth] = {"w_max_m": float(wl_m.max()), "total_force_z_N": float(fn_m[:, 2].sum()),
                        "error_max_deflection": float(abs(wl_m.max() - ref) / ref)}
        cols[f"w_{mth}"] = wl_m
    out_res["methods"] = methods
    with timers.phase("io"):
        files = [Table(f"deflection_{ct}.csv", cols, {k: "m" for k in cols})]
        if case["output"]["vtk"]:
            files += [StructureField(f"belt_{ct}.xdmf", model, res.solution),
                      ShellField(f"belt_{ct}.vtu", mesh, res.solution.u)]
        results.write(out, files)
    out_res["_line"] = cols
    return out_res


def _width_average(x, *fields):
    """Mean of each nodal field over the nodes of every x-column of the mesh."""
    key = np.round(x / (1e-9 + np.ptp(x)) * 1e7).astype(np.int64)
    uniq, inv = np.unique(key, return_inverse=True)
    count = np.bincount(inv)
    xs = np.bincount(inv, weights=x) / count
    return (xs, *[np.bincount(inv, weights=f) / count for f in fields])


def _plots(case, summary, lines) -> list:
    files = []
    for ct, col in lines.items():
        et = summary["element_types"][ct]
        curves = {"FE, DEM particle load": 1e3 * col["w_dem"],
                  "FE, uniform pressure": 1e3 * col["w_uniform"],
                  "closed form (Timoshenko)": 1e3 * col["w_closed_form"]}
        files.append(LinePlot(f"deflection_{ct}.png", col["x"], curves, "x [m]", "deflection w [mm]",
                              f"{case['case']['name']}, {ct}: max-deflection error "
                              f"{100 * et['error_max_deflection']:.2f} %",
                              styles={"FE, DEM particle load": "o-", "FE, uniform pressure": "-",
                                      "closed form (Timoshenko)": "k--"}))
    return files


PLATE = Section("Flat plate on two line supports at x = 0 and x = length (the seed's section 3).", {
    "length": Key(float, "span between the line supports", unit="m", gt=0.0, max=100.0),
    "width": Key(float, "plate width (free edges)", unit="m", gt=0.0, max=100.0),
    "thickness": Key(float, "plate thickness", unit="m", gt=0.0, max=1.0),  # a plate test's, not a slab's
    "youngs_modulus": Key(float, "Young's modulus of the plate", unit="Pa", gt=0.0, max=MAX_MODULUS),
    "poisson_ratio": Key(float, "Poisson's ratio (0 makes the closed form exact beam theory)",
                         min=0.0, max=0.49),
    "element_size": Key(float, "target FE element edge length", unit="m", gt=0.0, max=100.0),  # the plate's side
    "cell_types": Key(list, "FE element types to run", item=str,
                      default=["triangle6", "quad9"], choices=("triangle6", "quad9")),
})

BULK = Section("The bulk material (monodisperse spheres).", {
    "radius": Key(float, "particle radius", unit="m", gt=0.0, max=1.0),
    "density": Key(float, "particle (solid) density", unit="kg/m^3", gt=0.0, max=30000.0),
    "youngs_modulus": Key(float, "particle Young's modulus (DEM-reduced)", unit="Pa", gt=0.0, max=MAX_MODULUS),
    "poisson_ratio": Key(float, "particle Poisson's ratio", min=0.0, max=0.49),
    "restitution": Key(float, "coefficient of restitution", gt=0.0, max=1.0),
    "friction": Key(float, "particle-particle and particle-belt sliding friction", min=0.0, max=2.0),
    "container": Key(str, "how the bed is held: 'periodic' in x and y (no walls: a statistically uniform "
                     "bed, as an area load needs) or 'walls' (four frictional side walls)", default="periodic",
                     choices=("periodic", "walls")),
    "wall_friction": Key(float, "friction against the containing side walls", default=0.0,
                         min=0.0, max=2.0),
    "fill_height": Key(float, "height of the region the particles are poured from", unit="m", gt=0.0,
                       max=10.0),  # a bed of metres: a silo, not a plate test
    "fill_fraction": Key(float, "solid volume fraction of that region at insertion",
                         gt=0.0, max=0.5),
    "seed": Key(int, SEED_DOC, default=15485863, min=10001),
})


def estimate(case) -> budget.Estimate:
    p, m = case["plate"], case["bulk"]
    contact = 1 + int(case["transfer"]["method"] == "contact") + int("contact" in case["transfer"]["compare"])
    sim, windows = budget.coupled_time(case, case["dem"]["settle_time"], max(1, len(p["cell_types"])), contact)
    n = m["fill_fraction"] * p["length"] * p["width"] * m["fill_height"] / (4.0 / 3.0 * np.pi * m["radius"] ** 3)
    return budget.estimate(case, n, p["length"] * p["width"], p["element_size"], sim, windows)


def bed_pressure(case) -> tuple[str, float, str]:
    """The overlap pre-flight's pressure: the poured mass per plate area, whatever the bed
    settles to (coupler/preflight/overlap.py)."""
    m = case["bulk"]
    return "bulk", m["density"] * m["fill_fraction"] * m["fill_height"] * G, "poured mass per area"


def picture(case, summary, out) -> Picture:
    """The rendered scene: the first element type's deflected plate on its two line supports,
    drawn as thin cylinders under it (coupler/reports/render.py)."""
    p, out = case["plate"], Path(out)
    cells = p.get("cell_types", ["triangle6", "quad9"])
    xdmf = next((out / f"belt_{ct}.xdmf" for ct in cells if (out / f"belt_{ct}.xdmf").exists()), None)
    if xdmf is None:
        raise FileNotFoundError(f"no belt_<cell type>.xdmf in {out}")
    R = 0.02 * p["length"]
    z = -(p["thickness"] / 2 + R)
    lines = [((x, -0.05 * p["width"], z), (x, 1.05 * p["width"], z), R) for x in (0.0, p["length"])]
    return Picture(xdmf, f"plate ({xdmf.stem.split('_', 1)[1]})", p["thickness"], p["length"], lines, along_y=True,
                   side_view="view along the plate's width (y)")


def check(path, c):
    """Rules that tie this scene's keys together (the schema checks keys one at a time)."""
    check_seed(path, "bulk.seed", c["bulk"]["seed"])
    check_windows(path, c["dem"])
    p = c["plate"]
    if p["element_size"] > min(p["length"], p["width"]):
        raise CaseError(path, "plate.element_size", p["element_size"],
                        f"at most the smaller plate side, {min(p['length'], p['width']):g} m",
                        f"value {p['element_size']!r} m larger than the plate")
    if p["thickness"] > 0.2 * min(p["length"], p["width"]):
        raise CaseError(path, "plate.thickness", p["thickness"],
                        "a plate: at most 1/5 of the smaller side", "a value too thick for a plate")
    if not p["cell_types"]:
        raise CaseError(path, "plate.cell_types", [], "a non-empty list of 'triangle6', 'quad9'")
    r = c["bulk"]["radius"]
    if 2 * r > min(p["length"], p["width"]) / 4:
        raise CaseError(path, "bulk.radius", r,
                        f"at most 1/8 of the smaller plate side ({min(p['length'], p['width']) / 8:g} m)",
                        f"value {r!r} m too large for the plate")


def study_outputs(s: dict) -> list:
    """A plate run's headline numbers for a study (coupler/study/): per element type the largest
    deflection's error against the FE under the uniform pressure and against the closed form."""
    et = s.get("element_types") or {}
    out = []
    for ct, e in et.items():
        out += [StudyOutput(f"error_max_deflection_{ct}", "-", e.get("error_max_deflection"),
                            chart="error against the FE under uniform pressure [-]", decimals=4, headline=True),
                StudyOutput(f"error_vs_closed_form_{ct}", "-", e.get("error_vs_closed_form"),
                            chart="error against the closed form [-]", decimals=4),
                StudyOutput(f"w_max_dem_{ct}", "m", e.get("w_max_dem_m"), chart="largest deflection [mm]", scale=1e3,
                            decimals=4)]
    return out


def report_tables(s: dict) -> list:
    """report.html's table: per element type, the deflections and errors."""
    from ...reports.report_html import _pct

    rows = []
    for ct, e in (s.get("element_types") or {}).items():
        if "w_max_dem_m" not in e:
            continue
        rows.append([ct, f"{1e3 * e['w_max_dem_m']:.4f}", f"{1e3 * e['w_max_uniform_m']:.4f}",
                     f"{1e3 * e['w_max_closed_form_m']:.4f}", _pct(e.get("error_max_deflection")),
                     _pct(e.get("error_vs_closed_form")), str(e.get("iterations")), str(e.get("ended_by"))])
    return [ReportTable("Plate validation: maximum deflection [mm]", "plate",
                        ("elements", "FE, DEM load", "FE, uniform pressure", "closed form", "error vs uniform",
                         "error vs closed form", "iterations", "ended by"), rows, "lsrrrrrl")] if rows else []


def history_of(s: dict):
    """The history report.html shows: one loop per element type, the first type's."""
    if s.get("history") is None and s.get("element_types"):
        return next(iter(s["element_types"].values())).get("history")
    return s.get("history")


PLUGIN = Scene(kind="plate_validation", doc="a plate on two line supports under a settled particle bed",
               sections={"plate": PLATE, "bulk": BULK, "dem": DEM, "transfer": TRANSFER,
                         "coupling": COUPLING, "output": OUTPUT},
               run=run, check=check, budget=estimate, bed_pressure=bed_pressure,
               transfer_keys=("bulk", "radius", "plate"), picture=picture, moved_sections={"particles": "bulk"},
               resumable=True, study_outputs=study_outputs, report_tables=report_tables, history_of=history_of,
               figures=tuple((f"deflection_{ct}.png", f"Deflection line, {ct} elements") for ct in ("triangle6", "quad9")))
