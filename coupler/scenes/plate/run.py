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

from adapters.interfaces import ShellMaterial, rayleigh_time
from meshes.plate_geometry import plate_mesh

from ...coupling.fixed_point import FixedPointLoop
from ...progress import Progress, percent
from ...reports import results
from ...reports.outputs import ParticleField
from ...run import dem_timing
from ...run.timing import Timers
from ..common import (SceneCheckpoints, ShellWallProblem, close_dem, history_reporter, loop_settings, make_dem,
                      make_structure, record_loop)
from .dem import dem_scene
from .model import supports
from .report import compare, plots


def run(case: dict, out: Path, summary: dict, quiet: bool = False, resume: dict | None = None) -> None:
    """``resume``: a checkpoint (coupler/run/checkpoint.py) to continue from: the element type it
    was written in, its iteration, the types done before it and the settled bed."""
    p, m, d, tr = case["plate"], case["bulk"], case["dem"], case["transfer"]
    L, W, h = p["length"], p["width"], p["thickness"]
    timers = Timers()
    scene = dem_scene(case)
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
                model = make_structure(case, mesh, material, supports(mesh, L), workdir=Path(out) / "fe" / ct)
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
            info.update(compare(case, out, ct, mesh, res.facets, model, res, timers, dem))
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
    files = plots(case, summary, lines) if case["output"]["plots"] else []
    if case["output"]["vtk"]:  # the settled bed, for ParaView and the rendered scene (coupler/reports/render.py)
        files.append(ParticleField("particles.vtu", reference))
    results.write(out, files)

