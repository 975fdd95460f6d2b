"""The seed's conveyor scene (its section 3.1): a troughed belt over three-roll idler
stations carrying a steady stream of bulk material, two-way coupled to steady state.

Why a periodic cell: the transport direction x is periodic over `spans` pitches, the
stations sit at x = 0, a, ..., spans*a (the first and last are one station), and the belt
wall carries the belt speed as `surface_vel`. Every particle then rides the belt through
idler after idler, the load reaches its steady state without an inflow transient, and
no particle is spent on a feeder or a discharge. The FE belt is the symmetric cell of an
endless chain of equal spans: at the end stations its slope is fixed by mirror symmetry.

Steps: mesh the belt -> STL of the carrying surface (mid-surface + thickness/2) -> pour
the load cross-section's particles, settle them on the resting belt -> start the belt ->
iterate {average facet forces -> nodal forces -> shell solve with self-weight ->
relaxed displacement -> staged STL swaps} until deflection and loads are steady ->
bearing loads, equilibrium, sag, profiles.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from adapters.liggghts_adapter import LiggghtsDEM
from adapters.liggghts_scripts import DemMaterial, DemScene, rayleigh_time
from meshes.belt_geometry import belt_mesh, bending_length
from meshes.facets import facets_from_mesh

from .. import analytic
from ..bearing_loads import bearing_loads
from ..coupling import convergence, jumps, relaxation
from ..errors import StabilityError
from ..progress import Progress
from ..results import plot_lines, write_csv, write_summary
from ..timing import Timers
from .common import keep_in_period, nodal_forces, validate
from .belt_output import write_belt_vtk, write_particles_vtk, plot_history

G = 9.81
TABLE1_KEYS = ("Fr1a", "Fr1b", "Fa1", "Fr2a", "Fr2b", "Fr3a", "Fr3b", "Fa3")


def _particle_count(case) -> int:
    b, m = case["belt"], case["bulk"]
    vol = m["cross_section"] * b["pitch"] * b["spans"] * m["bulk_density"] / m["density"]
    return int(round(vol / (4.0 / 3.0 * math.pi * m["radius"] ** 3)))


def _scene(case, n_particles) -> DemScene:
    b, m, d = case["belt"], case["bulk"], case["dem"]
    L, B, r, t = b["pitch"] * b["spans"], b["width"], m["radius"], b["thickness"]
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
    return DemScene(box, mat, d["timestep"], fill_region=fill, fill_count=n_particles, seed=m["seed"],
                    skirts=[("yplane", -y_skirt), ("yplane", y_skirt)],
                    periodic=(True, False, False), lost="ignore", extra_commands=list(d["extra_commands"]))


def _model(case, bm):
    from adapters.dolfinx_shell import ShellMaterial, ShellModel, Support

    b = case["belt"]
    mat = ShellMaterial(E_L=b["E_L"], E_T=b["E_T"], G_LT=b["G_LT"], G_13=b["G_13"], G_23=b["G_23"],
                        nu_LT=b["nu_LT"], thickness=b["thickness"], mass_per_area=b["mass_per_area"])
    from meshes.belt_geometry import radial_direction

    sup = []
    for roll in bm.rolls:
        # End stations are mirror planes of the endless chain: no rotation about y or z.
        rot = (1, 2) if roll.station in (0, bm.n_spans) else ()
        if b["roll_support"] == "radial":
            # A roll on bearings pushes the belt along its radius only; along its axis
            # only friction could hold the belt, which this linear model leaves out.
            sup.append(Support(roll.nodes, direction=radial_direction(roll), rotations=rot))
        else:
            # 'fixed': the roll also holds the belt along its axis (y, z both restrained).
            sup.append(Support(roll.nodes, (1, 2), rotations=rot))
    # One axial restraint: the tension is a dead traction (take-up), not a displacement.
    sup.append(Support(bm.roll(bm.n_spans // 2, 2).nodes[:1], (0,)))
    return ShellModel(bm.mesh, mat, sup, tension=b["tension"], axis=(1, 0, 0), width=b["width"])


def run(case: dict, out: Path, summary: dict, quiet: bool = False) -> None:
    b, m, d, tr, cp = case["belt"], case["bulk"], case["dem"], case["transfer"], case["coupling"]
    L, a, t, r = b["pitch"] * b["spans"], b["pitch"], b["thickness"], m["radius"]
    timers = Timers()
    n_part = _particle_count(case)
    scene = _scene(case, n_part)
    iters = 1 if cp["mode"] == "one-way" else cp["max_iterations"]
    prog = Progress(d["settle_time"] + d["accelerate_time"] + iters * (d["relax_time"] + d["average_time"]),
                    quiet=quiet)
    t_r = rayleigh_time(r, m["density"], m["youngs_modulus"], m["poisson_ratio"])
    summary["dem"] = {"timestep_s": d["timestep"], "rayleigh_time_s": t_r,
                      "timestep_over_rayleigh": d["timestep"] / t_r, "particles_requested": n_part,
                      "periodic_length_m": L}
    prog.say(f"{case['case']['name']}: {b['spans']} spans of {a:g} m, B = {b['width']:g} m, "
             f"{n_part} particles of r = {1e3 * r:g} mm, dt = {100 * d['timestep'] / t_r:.1f} % of the Rayleigh time")

    (out / "dem").mkdir(exist_ok=True)
    with timers.phase("io"):
        bm = belt_mesh(b["width"], a, b["spans"], b["troughing_angle_deg"], b["centre_roll"], gap=b["roll_gap"],
                       h=b["element_size"], layer=b["idler_layer"], cell_type=b["cell_type"])
        mesh = bm.mesh
        fac0 = keep_in_period(facets_from_mesh(mesh, split=tr["split"], offset=t / 2), scene)
        validate(fac0, scene.box, "the undeformed belt")
        stl0 = _write(out, 0, fac0)
    nf = len(fac0.parent)
    with timers.phase("fe"):
        model = _model(case, bm)
        belt_only = model.solve(np.zeros_like(mesh.nodes), self_weight=True)
    summary["fe"] = {"dofs": model.n_dofs, "cells": mesh.n_cells, "facets": nf, "timings_s": model.timings,
                     "bending_length_m": bending_length(b["E_L"], t, b["tension"], b["width"], b["nu_LT"], b["E_T"]),
                     "belt_weight_N": float(-model.weight[2])}
    vel = (b["speed"], 0.0, 0.0)
    dem = LiggghtsDEM(out / "dem", scene, d["executable"], d["ranks"],
                      progress=lambda info: prog.update(info, _work(info, d)))
    history = []
    try:
        with timers.phase("dem"):
            dem.start(stl0.name, nf)
            dem.advance(d["settle_time"], "settle")
        prog.phase_done(d["settle_time"])
        with timers.phase("dem"):
            dem.swap(stl0.name, nf, surface_vel=vel, relax=d["accelerate_time"], label="belt start",
                     drop_skirts=True)
        prog.phase_done(d["accelerate_time"])
        on_belt = dem.atoms
        inserted = dem.inserted
        summary["dem"].update({"particles_inserted": inserted, "particles_on_belt_at_start": on_belt,
                               "spilled_while_pouring": inserted - on_belt})
        if inserted < 0.99 * n_part:
            prog.say(f"WARNING: LIGGGHTS inserted only {inserted} of {n_part} particles: the load is "
                     f"{100 * inserted / n_part:.0f} % of bulk.cross_section")
        relax = relaxation.make(cp["relaxation"], cp["relaxation_factor"])
        u = np.zeros_like(mesh.nodes)  # displacement the DEM wall has now
        f_old, done, n_swaps, fac = None, False, 0, fac0
        for it in range(1, iters + 1):
            prog.context = f"iteration {it}/{iters} "
            with timers.phase("dem"):
                ff = dem.average_forces(d["average_time"], d["sample_interval"], nf)
            prog.phase_done(d["average_time"])
            with timers.phase("transfer"):
                fn = nodal_forces(dem, mesh, fac, ff, tr["method"], d, nf, timers)
            with timers.phase("fe"):
                sol = model.solve(fn, self_weight=True)
            u_new, w_used = relax.update(u, sol.u) if it > 1 else (sol.u.copy(), 1.0)
            total = ff.mean.sum(axis=0)
            ch = convergence.change(u_new, u, total, f_old if f_old is not None else np.zeros(3))
            with timers.phase("io"):
                lost = _lost(dem, fac, inserted, on_belt, r)
            mid_loads = next(x for x in bearing_loads(sol.reactions, mesh.nodes, bm.rolls)
                             if x["station"] == bm.n_spans // 2)
            history.append({"iteration": it, "total_force_N": total, "total_force_std_N": ff.std_total,
                            "bearing_loads_middle_N": {k: mid_loads[k] for k in TABLE1_KEYS},
                            "samples": ff.n_samples, "sag_mid_m": _mid_sag(mesh, sol.u, a),
                            "w_max_m": float(-sol.u[:, 2].min()), "relaxation_factor": w_used,
                            "change_displacement": ch.displacement if it > 1 else None,
                            "change_load": ch.load if f_old is not None else None, "swaps": n_swaps, **lost,
                            "sim_time_s": dem.step * d["timestep"]})
            summary["history"] = history
            summary["wall_time_s"] = timers.report()
            write_summary(out, summary)
            prog.say(f"iteration {it}: load {-total[2]:.1f} N, mid-span sag {1e3 * history[-1]['sag_mid_m']:.2f} mm, "
                     f"change u {_pct(history[-1]['change_displacement'])}, load {_pct(history[-1]['change_load'])}, "
                     f"lost {lost['lost_fraction'] * 100:.3f} %")
            if lost["lost_fraction"] > d["lost_fraction_limit"]:
                raise StabilityError(
                    f"{lost['behind_belt'] + lost['left_domain']} of {on_belt} particles are behind the belt or "
                    f"left the domain ({100 * lost['lost_fraction']:.2f} % > dem.lost_fraction_limit = "
                    f"{100 * d['lost_fraction_limit']:g} % in {case['_path']}): reduce dem.max_jump or the time "
                    f"step, or lengthen dem.relax_time. Results so far are in {out}.")
            done = it > 1 and ch.converged(cp["tolerance_displacement"], cp["tolerance_load"])
            f_old = total
            if done or it == iters:
                break
            for stage in jumps.stages(u, u_new, r, d["max_jump"]):
                n_swaps += 1
                with timers.phase("io"):
                    fac = keep_in_period(facets_from_mesh(mesh.displaced(stage), split=tr["split"], offset=t / 2),
                                          scene)
                    validate(fac, scene.box, f"iteration {it}, swap {n_swaps}")
                    path = _write(out, n_swaps, fac)
                with timers.phase("dem"):
                    dem.swap(path.name, nf, surface_vel=vel, relax=d["relax_time"] / 4, label="swap")
            with timers.phase("dem"):
                dem.advance(d["relax_time"], "relax")
            prog.phase_done(d["relax_time"])
            u = u_new
        with timers.phase("io"):
            parts = dem.particles("final")
    finally:
        dem.close()
        timers.seconds["dem"] -= dem.parse_time
        timers.seconds["io"] += dem.parse_time
    summary["converged"] = bool(done) if cp["mode"] == "two-way" else None  # one-way: nothing to converge
    summary["iterations"] = len(history)
    summary["mode"] = cp["mode"]
    with timers.phase("io"):
        _results(case, out, summary, bm, model, sol, belt_only, ff, fac, parts, history, timers)
    summary["wall_time_s"] = timers.report()


def _pct(v):
    return "-" if v is None else f"{100 * v:.2f} %"


def _work(info, d):
    ph = info.get("phase", "")
    return {"settle": d["settle_time"], "belt start": d["accelerate_time"], "relax": d["relax_time"],
            "swap": d["relax_time"] / 4}.get(ph, d["average_time"])


def _write(out, k, fac):
    from meshes.stl import write_facet_map, write_stl

    path = out / "dem" / f"belt_{k:03d}.stl"
    write_stl(path, fac)
    write_facet_map(path.with_suffix(".facets.csv"), fac)
    return path


def _lost(dem, fac, inserted, on_belt, r) -> dict:
    """Particles behind the belt (centre more than r/2 below the carrying surface) and
    particles that left the box (LIGGGHTS deletes them: counted from the atom total)."""
    from scipy.spatial import cKDTree

    p = dem.particles("check")
    left = max(0, on_belt - len(p))
    behind = 0
    if len(p):
        c = fac.centroids()
        n = fac.normals()
        tree = cKDTree(c[:, :2])
        dist, idx = tree.query(p[:, 1:3])
        signed = np.einsum("ij,ij->i", p[:, 1:4] - c[idx], n[idx])
        edge = np.abs(p[:, 2]) <= np.abs(fac.vertices[:, :, 1]).max()
        behind = int(np.count_nonzero(edge & (signed < -0.5 * r)))
    return {"particles": int(len(p)), "behind_belt": behind, "left_domain": int(left),
            "lost_fraction": (behind + left) / max(on_belt, 1)}


def _mid_sag(mesh, u, a) -> float:
    """Sag at the first mid-span on the centre line, relative to the stations (m)."""
    x = mesh.nodes
    cl = np.abs(x[:, 1]) < 1e-9
    mid = cl & (np.abs(x[:, 0] - a / 2) < 1e-9)
    st = cl & (np.abs(x[:, 0]) < 1e-9)
    if not mid.any() or not st.any():
        return float("nan")
    return float(u[st, 2].mean() - u[mid, 2].mean())


def _results(case, out, summary, bm, model, sol, belt_only, ff, fac, parts, history, timers):
    b, m = case["belt"], case["bulk"]
    a, B, L = b["pitch"], b["width"], b["pitch"] * b["spans"]
    mesh = bm.mesh
    mp = m["density"] * 4.0 / 3.0 * math.pi * m["radius"] ** 3
    n_on = history[-1]["particles"]
    mG = n_on * mp / L  # kg/m of material actually on the belt
    mB = b["mass_per_area"] * _developed_width(mesh)
    q = (mG + mB) * G
    # Bearing loads (Table 1 names) per station from the support reactions.
    st = bearing_loads(sol.reactions, mesh.nodes, bm.rolls)
    stations = []
    for s in st:
        i = s["station"]
        share = 0.5 if i in (0, bm.n_spans) else 1.0
        # Reactions are the forces of the rolls on the belt: their upward sum is the roll load.
        vert = float(sum(sol.reactions[r.nodes, 2].sum() for r in bm.rolls if r.station == i))
        expect = share * q * a
        stations.append({**s, "vertical_N": vert, "expected_vertical_N": expect,
                         "equilibrium_error": (vert - expect) / expect})
    mid = next(s for s in stations if s["station"] == bm.n_spans // 2)
    # Stations 0 and `spans` are the two halves of one idler of the periodic belt.
    ends = [s for s in stations if s["station"] in (0, bm.n_spans)]
    seam_v = sum(s["vertical_N"] for s in ends)
    seam = {"station": "0+%d" % bm.n_spans, "vertical_N": seam_v, "expected_vertical_N": q * a,
            "equilibrium_error": (seam_v - q * a) / (q * a)}
    table = analytic.baseline_table({"B": B, "l_M": b["centre_roll"], "lam_deg": b["troughing_angle_deg"],
                                     "gap": b["roll_gap"], "a": a, "rho": m["bulk_density"], "v": b["speed"],
                                     "m_B": mB, "tensions": (b["tension"],)})
    sim = {k: mid[k] for k in TABLE1_KEYS}
    kh = table["krause_hettler"]["bearing"]
    t1 = analytic.SEED_TABLE1
    sym = {"Fr_a": _rel(mid["Fr1a"], mid["Fr3a"]), "Fr_b": _rel(mid["Fr1b"], mid["Fr3b"]),
           # Axial loads can be ~0 (radial roll support): compare their sum with the wing's radial load.
           "Fa": abs(mid["Fa1"] + mid["Fa3"]) / max(mid["Fr1a"] + mid["Fr1b"], 1e-300)}
    sag = history[-1]["sag_mid_m"]
    sag_string = q * a**2 / (8 * b["tension"])
    summary["bearing_loads_middle_station_N"] = sim
    summary["bearing_loads_all_stations"] = stations
    summary["baselines"] = {"krause_hettler_reconstruction_N": kh, "seed_table1_N": t1,
                            "din22101": table["din22101"], "vdi2341": table["vdi2341"]}
    summary["metrics"] = {
        "equilibrium_error_per_station": {str(s["station"]): s["equilibrium_error"] for s in stations},
        "equilibrium_error_per_idler": {"middle": mid["equilibrium_error"], "seam": seam["equilibrium_error"]},
        "wing_symmetry": sym,
        "centre_roll_vs_table1_krause_hettler": {k: (mid[k] - t1["krause_hettler"][k]) / t1["krause_hettler"][k]
                                                 for k in ("Fr2a", "Fr2b")},
        "centre_roll_vs_table1_fem_dem": {k: (mid[k] - t1["fem_dem"][k]) / t1["fem_dem"][k] for k in ("Fr2a", "Fr2b")},
        "sag_mid_span_m": sag, "sag_string_qa2_8T_m": sag_string, "sag_over_string": sag / sag_string,
        "sag_belt_only_m": _mid_sag(mesh, belt_only.u, a),
        "material_line_load_kg_per_m": mG, "belt_line_load_kg_per_m": mB,
        "load_cross_section_on_belt_m2": mG / m["bulk_density"],
        "final_change_displacement": history[-1]["change_displacement"],
        # Iteration 1 is the one-way answer (rigid belt): what two-way coupling changed.
        "one_way_sag_mid_span_m": history[0]["sag_mid_m"],
        "one_way_bearing_loads_middle_N": history[0]["bearing_loads_middle_N"],
        "two_way_vs_one_way_Fr2a": (mid["Fr2a"] - history[0]["bearing_loads_middle_N"]["Fr2a"])
        / history[0]["bearing_loads_middle_N"]["Fr2a"],
        "final_change_load": history[-1]["change_load"],
    }
    text = analytic.format_baseline_table(table, sim)
    (out / "bearing_loads.txt").write_text(text + "\n")
    rows = {k: [sim[k], kh[k], t1["krause_hettler"][k], t1["fem_dem"][k]] for k in TABLE1_KEYS}
    (out / "bearing_loads.csv").write_text(
        "source," + ",".join(f"{k} [N]" for k in TABLE1_KEYS) + "\n" + "\n".join(
            name + "," + ",".join(f"{rows[k][i]:.2f}" for k in TABLE1_KEYS)
            for i, name in enumerate(["simulation", "krause_hettler_reconstruction", "table1_krause_hettler",
                                      "table1_fem_dem"])) + "\n")
    # Longitudinal profile on the centre line and transverse sections at the mid-spans.
    x = mesh.nodes
    cl = np.flatnonzero(np.abs(x[:, 1]) < 1e-9)
    cl = cl[np.argsort(x[cl, 0])]
    xs = x[cl, 0]
    string = q / (2 * b["tension"]) * np.mod(xs, a) * (a - np.mod(xs, a))
    write_csv(out / "deflection_longitudinal.csv", {"x": xs, "w": sol.u[cl, 2], "w_belt_only": belt_only.u[cl, 2],
                                                    "w_string": -string}, {"x": "m", "w": "m", "w_belt_only": "m",
                                                                          "w_string": "m"})
    if case["output"]["plots"]:
        plot_lines(out / "deflection_longitudinal.png", xs,
                   {"coupled FE-DEM (centre line)": 1e3 * sol.u[cl, 2],
                    "belt self-weight only": 1e3 * belt_only.u[cl, 2],
                    "string q x (a - x) / (2T)": -1e3 * string},
                   "x along the belt [m]", "vertical displacement [mm]",
                   f"{case['case']['name']}: sag {1e3 * sag:.1f} mm vs qa²/(8T) = {1e3 * sag_string:.1f} mm",
                   styles={"string q x (a - x) / (2T)": "k--"})
    for k in range(b["spans"]):
        xm = (k + 0.5) * a
        sec = np.flatnonzero(np.abs(x[:, 0] - xm) < 1e-9)
        sec = sec[np.argsort(x[sec, 1])]
        write_csv(out / f"section_midspan_{k + 1}.csv",
                  {"y": x[sec, 1], "z": x[sec, 2], "u_y": sol.u[sec, 1], "u_z": sol.u[sec, 2]},
                  {"y": "m", "z": "m", "u_y": "m", "u_z": "m"})
        if case["output"]["plots"] and k == 0:
            plot_lines(out / "section_midspan.png", x[sec, 1],
                       {"undeformed": 1e3 * x[sec, 2], "deformed (x 1)": 1e3 * (x[sec, 2] + sol.u[sec, 2])},
                       "y across the belt [m]", "z [mm]", f"transverse section at mid-span x = {xm:g} m")
    if case["output"]["plots"]:
        plot_history(out / "convergence.png", history)
    if case["output"]["vtk"]:
        model.write(out / "belt.xdmf", sol)
        write_belt_vtk(out / "belt_traction.vtu", fac, ff.mean)
        write_particles_vtk(out / "particles.vtu", parts)


def _developed_width(mesh) -> float:
    """Belt width along its surface: mesh area / length along x."""
    from meshes.facets import facets_from_mesh as f

    fac = f(mesh)
    return float(fac.areas().sum() / np.ptp(mesh.nodes[:, 0]))


def _rel(p, q) -> float:
    return abs(p - q) / max(abs(p), abs(q), 1e-300)
