"""The plate validation's outputs: per element type the deflection line under the DEM's loads against
the same FE model under the uniform pressure of the same total force and against the closed form
(each transfer method compared), its plots and files, the picture of the scene, its study outputs and
report.html's table."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ... import transfer
from ...reports import results
from ...reports.outputs import LinePlot, ShellField, StructureField, Table
from .. import Picture, ReportTable, StudyOutput
from ..common import nodal_forces
from .model import closed_form


def compare(case, out, ct, mesh, fac, model, res, timers, dem) -> dict:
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


def plots(case, summary, lines) -> list:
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
