"""The seed's numerical validation (its section 3): a plate on two line supports under a
settled particle bed, against the same FE model under the equivalent uniform pressure
and against the closed form.

Steps: mesh the plate (one FE mesh per element type) -> STL of the carrying surface ->
pour and settle a bed in LIGGGHTS (frictionless side walls, so the whole bed weight
rests on the plate) -> per element type: swap that type's STL in, relax, average the
facet forces -> nodal forces -> FE solve -> deformed STL back (two-way) until the
deflection is steady -> FE solve under p = total DEM force / plate area -> compare.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from adapters.liggghts_adapter import LiggghtsDEM
from adapters.liggghts_scripts import DemMaterial, DemScene, rayleigh_time
from meshes.facets import facets_from_mesh
from meshes.plate_geometry import plate_mesh
from meshes.stl import write_facet_map, write_stl

from .. import transfer
from .common import keep_in_period, nodal_forces, validate
from ..coupling import convergence, jumps, relaxation
from ..progress import Progress
from ..results import plot_lines, write_csv, write_summary
from ..timing import Timers

KAPPA = 5.0 / 6.0  # shear correction of a homogeneous plate


def closed_form(x, case) -> np.ndarray:
    """Timoshenko beam (exact for the plate when poisson_ratio = 0) under the mean pressure:
    w(x) = q x (L^3 - 2 L x^2 + x^3) / (24 E I) + q x (L - x) / (2 kappa G A), q per unit width."""
    p = case["plate"]
    L, h, E, nu = p["length"], p["thickness"], p["youngs_modulus"], p["poisson_ratio"]
    D = E * h**3 / (12.0 * (1.0 - nu**2))  # per unit width; = E I / W for nu = 0
    G = E / (2.0 * (1.0 + nu))
    return lambda q: q * x * (L**3 - 2 * L * x**2 + x**3) / (24 * D) + q * x * (L - x) / (2 * KAPPA * G * h)


def _dem_scene(case) -> DemScene:
    p, m, d = case["plate"], case["particles"], case["dem"]
    L, W, r = p["length"], p["width"], m["radius"]
    sag = max(0.05 * L, 10 * r)
    top = 2 * r + m["fill_height"] + 5 * r
    periodic = m["container"] == "periodic"
    pad = 0.0 if periodic else 3 * r
    box = np.array([[-pad, L + pad], [-pad, W + pad], [-sag, top]])
    fill = np.array([[0.0, L], [0.0, W], [p["thickness"] / 2 + 2 * r, p["thickness"] / 2 + 2 * r + m["fill_height"]]])
    mat = DemMaterial(r, m["density"], m["youngs_modulus"], m["poisson_ratio"], m["restitution"],
                      m["friction"], m["wall_friction"])
    planes = [] if periodic else [("xplane", 0.0), ("xplane", L), ("yplane", 0.0), ("yplane", W)]
    return DemScene(box, mat, d["timestep"], side_planes=planes, fill_region=fill,
                    periodic=(periodic, periodic, False),
                    fill_fraction=m["fill_fraction"], seed=m["seed"],
                    extra_commands=list(d.get("extra_commands", [])))


def run(case: dict, out: Path, summary: dict, quiet: bool = False) -> None:
    from adapters.dolfinx_shell import ShellMaterial, ShellModel

    p, m, d, tr, cp = case["plate"], case["particles"], case["dem"], case["transfer"], case["coupling"]
    L, W, h = p["length"], p["width"], p["thickness"]
    timers = Timers()
    scene = _dem_scene(case)
    (out / "dem").mkdir(exist_ok=True)
    n_types = len(p["cell_types"])
    work = d["settle_time"] + n_types * cp["max_iterations"] * (d["relax_time"] + d["average_time"])
    prog = Progress(work, quiet=quiet)
    t_r = rayleigh_time(m["radius"], m["density"], m["youngs_modulus"], m["poisson_ratio"])
    n_est = m["fill_fraction"] * L * W * m["fill_height"] / (4.0 / 3.0 * np.pi * m["radius"] ** 3)
    summary["dem"] = {"timestep_s": d["timestep"], "rayleigh_time_s": t_r,
                      "timestep_over_rayleigh": d["timestep"] / t_r, "particles_estimated": int(n_est)}
    prog.say(f"{case['case']['name']}: plate {L:g} x {W:g} x {h:g} m, about {int(n_est)} particles, "
             f"dt = {100 * d['timestep'] / t_r:.1f} % of the Rayleigh time")

    # Meshes and their STLs first: a mesh LIGGGHTS would alter stops the run before it starts.
    with timers.phase("io"):
        meshes, facets, stls = {}, {}, {}
        for ct in p["cell_types"]:
            meshes[ct] = plate_mesh(L, W, p["element_size"], ct)
            facets[ct] = facets_from_mesh(meshes[ct], split=tr["split"], offset=h / 2)
            validate(facets[ct], scene.box, path_hint=ct)
            stls[ct] = _write_belt(out, ct, 0, facets[ct])

    material = ShellMaterial.isotropic(p["youngs_modulus"], p["poisson_ratio"], h, mass_per_area=0.0)
    dem = LiggghtsDEM(out / "dem", scene, d["executable"], d["ranks"],
                      progress=lambda info: prog.update(info, _phase_work(info, d)))
    summary["element_types"] = {}
    lines = {}  # deflection lines per element type, for the plots
    try:
        first = p["cell_types"][0]
        with timers.phase("dem"):
            dem.start(stls[first].name, len(facets[first].parent))
            prog.context = ""
            dem.advance(d["settle_time"], "settle")
        prog.phase_done(d["settle_time"])
        for i, ct in enumerate(p["cell_types"]):
            mesh, fac = meshes[ct], facets[ct]
            with timers.phase("fe"):
                supports = _supports(mesh, L)
                model = ShellModel(mesh, material, supports)
            if i > 0:
                with timers.phase("dem"):
                    dem.swap(stls[ct].name, len(fac.parent), relax=d["relax_time"], label=f"{ct} swap")
            res = _couple(case, out, ct, mesh, fac, model, dem, timers, prog)
            res.update(_compare(case, out, ct, mesh, fac, model, res, timers, dem))
            summary["element_types"][ct] = {k: v for k, v in res.items() if not k.startswith("_")}
            lines[ct] = res["_line"]
            summary["wall_time_s"] = timers.report()
            write_summary(out, summary)
            prog.say(f"{ct}: max deflection {1e3 * res['w_max_dem_m']:.4f} mm (DEM loads) vs "
                     f"{1e3 * res['w_max_uniform_m']:.4f} mm (uniform pressure): error "
                     f"{100 * res['error_max_deflection']:.3f} %; closed form {1e3 * res['w_max_closed_form_m']:.4f} mm")
    finally:
        dem.close()
        # Reading the force dumps is I/O, not DEM time.
        timers.seconds["dem"] -= dem.parse_time
        timers.seconds["io"] += dem.parse_time
    et = summary["element_types"]
    summary["metrics"] = {f"error_max_deflection_{ct}": et[ct]["error_max_deflection"] for ct in et}
    summary["metrics"].update({f"error_vs_closed_form_{ct}": et[ct]["error_vs_closed_form"] for ct in et})
    summary["wall_time_s"] = timers.report()
    if case["output"]["plots"]:
        _plot(out, case, summary, lines)


def _phase_work(info, d):
    ph = info.get("phase", "")
    return d["settle_time"] if ph == "settle" else d["average_time"]


def _write_belt(out, ct, k, fac):
    path = out / "dem" / f"belt_{ct}_{k:03d}.stl"
    write_stl(path, fac)
    write_facet_map(path.with_suffix(".facets.csv"), fac)
    return path


def _supports(mesh, L):
    from adapters.dolfinx_shell import Support

    x = mesh.nodes[:, 0]
    tol = 1e-9 * L
    left = np.flatnonzero(np.abs(x) < tol)
    right = np.flatnonzero(np.abs(x - L) < tol)
    # Pinned line at x = 0, roller line at x = L: no membrane restraint, as in the closed form.
    return [Support(left, (0, 1, 2)), Support(right, (1, 2))]


def _couple(case, out, ct, mesh, fac, model, dem, timers, prog) -> dict:
    """Two-way iteration on one element type; returns loads, deflection and history."""
    d, tr, cp, h = case["dem"], case["transfer"], case["coupling"], case["plate"]["thickness"]
    r = case["particles"]["radius"]
    nf = len(fac.parent)
    relax = relaxation.make(cp["relaxation"], cp["relaxation_factor"])
    u = np.zeros_like(mesh.nodes)  # displacement the DEM wall currently has
    f_old = None
    history = []
    n_swaps = 0
    for it in range(1, cp["max_iterations"] + 1):
        prog.context = f"{ct} iteration {it}/{cp['max_iterations']} "
        with timers.phase("dem"):
            ff = dem.average_forces(d["average_time"], d["sample_interval"], nf, label="average")
        prog.phase_done(d["average_time"])
        with timers.phase("transfer"):
            fn = nodal_forces(dem, mesh, fac, ff, tr["method"], d, nf, timers)
        with timers.phase("fe"):
            sol = model.solve(fn)
        u_new, w_used = relax.update(u, sol.u) if it > 1 else (sol.u.copy(), 1.0)
        total = ff.mean.sum(axis=0)
        ch = convergence.change(u_new, u, total, f_old if f_old is not None else np.zeros(3))
        history.append({"iteration": it, "total_force_N": total, "total_force_std_N": ff.std_total,
                        "samples": ff.n_samples, "w_max_m": float(-u_new[:, 2].min()),
                        "relaxation_factor": w_used, "change_displacement": ch.displacement,
                        "change_load": ch.load if f_old is not None else None, "swaps": n_swaps})
        done = f_old is not None and ch.converged(cp["tolerance_displacement"], cp["tolerance_load"])
        f_old = total
        last = (sol, fn, ff)
        if done or it == cp["max_iterations"]:
            u = u_new
            break
        # Deformed carrying surface back to the DEM, in jumps small against the radius.
        for stage in jumps.stages(u, u_new, r, d["max_jump"]):
            n_swaps += 1
            with timers.phase("io"):
                f2 = keep_in_period(facets_from_mesh(mesh.displaced(stage), split=tr["split"], offset=h / 2),
                                     dem.scene)
                validate(f2, dem.scene.box, path_hint=f"{ct} iteration {it}")
                path = _write_belt(out, ct, n_swaps, f2)
            with timers.phase("dem"):
                dem.swap(path.name, nf, relax=d["relax_time"] / max(1, n_swaps), label=f"{ct} swap")
        prog.phase_done(d["relax_time"])
        u = u_new
    sol, fn, ff = last
    return {"iterations": len(history), "converged": bool(done), "history": history,
            "_sol": sol, "_fn": fn, "_ff": ff, "_u": u}


def _compare(case, out, ct, mesh, fac, model, res, timers, dem) -> dict:
    p, tr = case["plate"], case["transfer"]
    L, W = p["length"], p["width"]
    ff, u_dem = res["_ff"], res["_sol"].u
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
    fz_main = res["_fn"][:, 2].sum()
    methods = {tr["method"]: {"w_max_m": float(wl_dem.max()), "total_force_z_N": float(fz_main),
                              "error_max_deflection": out_res["error_max_deflection"]}}
    for mth in tr["compare"]:
        if mth in methods:
            continue
        with timers.phase("transfer"):
            fn_m = nodal_forces(dem, mesh, fac, ff, mth, case["dem"], len(fac.parent), timers)
        with timers.phase("fe"):
            w_m = -model.solve(fn_m).u[:, 2]
        wl_m = _width_average(mesh.nodes[:, 0], w_m)[1]
        ref = wl_uni.max() * fn_m[:, 2].sum() / fz_main
        methods[mth] = {"w_max_m": float(wl_m.max()), "total_force_z_N": float(fn_m[:, 2].sum()),
                        "error_max_deflection": float(abs(wl_m.max() - ref) / ref)}
        cols[f"w_{mth}"] = wl_m
    out_res["methods"] = methods
    with timers.phase("io"):
        write_csv(out / f"deflection_{ct}.csv", cols, {k: "m" for k in cols})
        if case["output"]["vtk"]:
            model.write(out / f"belt_{ct}.xdmf", res["_sol"])
    out_res["_line"] = cols
    return out_res


def _width_average(x, *fields):
    """Mean of each nodal field over the nodes of every x-column of the mesh."""
    key = np.round(x / (1e-9 + np.ptp(x)) * 1e7).astype(np.int64)
    uniq, inv = np.unique(key, return_inverse=True)
    count = np.bincount(inv)
    xs = np.bincount(inv, weights=x) / count
    return (xs, *[np.bincount(inv, weights=f) / count for f in fields])


def _plot(out, case, summary, lines):
    for ct, col in lines.items():
        et = summary["element_types"][ct]
        curves = {"FE, DEM particle load": 1e3 * col["w_dem"],
                  "FE, uniform pressure": 1e3 * col["w_uniform"],
                  "closed form (Timoshenko)": 1e3 * col["w_closed_form"]}
        plot_lines(out / f"deflection_{ct}.png", col["x"], curves, "x [m]", "deflection w [mm]",
                   f"{case['case']['name']}, {ct}: max-deflection error "
                   f"{100 * et['error_max_deflection']:.2f} %",
                   styles={"FE, DEM particle load": "o-", "FE, uniform pressure": "-",
                           "closed form (Timoshenko)": "k--"})
