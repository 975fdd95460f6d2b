"""The test rig's report: sag against the closed forms (coupler/baselines/trough_beam.py), frame
reactions against the pre-tension and the weights, cross-section profiles at the named
stations laid over the undeformed trough (the seed's cross sections I and II), the
centre-line profile, the loads the calibration re-uses (nodal_forces.csv), and the picture of the
scene (the belt over its two end frames)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from adapters.interfaces import G

from ...baselines import trough_beam
from ...statistics import uncertainty
from ...reports.outputs import LinePlot, ParticleField, ShellField, StructureField, Table, Text, WallField
from .. import Picture
from ..belt_output import roll_cylinders
from ..common import load_tables

ROMAN = ("I", "II", "III", "IV", "V", "VI", "VII", "VIII")


def centre_sag(mesh, u, L) -> float:
    """Largest downward displacement on the centre line (the frames hold the ends at 0)."""
    cl = np.abs(mesh.nodes[:, 1]) < 1e-9
    return float(-u[cl, 2].min()) if cl.any() else float("nan")


def frame_reactions(mesh, sol, L, tension) -> dict:
    """Forces of the frames on the belt [N]: the load's reactions plus the pre-tension (the
    sliding frame's threaded bars pull with +T along x, the fixed frame holds -T)."""
    out = {}
    for name, x, pre in (("fixed", 0.0, -tension), ("sliding", L, tension)):
        idx = np.abs(mesh.nodes[:, 0] - x) < 1e-9
        R = sol.reactions[idx].sum(axis=0)
        out[name] = {"Fx_N": float(R[0] + pre), "Fy_N": float(R[1]), "Fz_N": float(R[2])}
    return out


def centre_strip_pressure(mesh, model, nodal_forces) -> float:
    """Vertical load per area [Pa] on the centre line, the belt's own weight included,
    averaged along x over the nodes away from the frames."""
    area = model.area_load((0.0, 0.0, 1.0))[:, 2]  # nodal areas [m^2]
    x, L = mesh.nodes[:, 0], np.ptp(mesh.nodes[:, 0])
    cl = (np.abs(mesh.nodes[:, 1]) < 1e-9) & (x > 0.1 * L) & (x < 0.9 * L)
    p = 0.0 if nodal_forces is None else float((-nodal_forces[cl, 2] / area[cl]).mean())  # None: belt only
    return p + model.section.mass_per_area * G


def closed_forms(case, ts, q, p_centre) -> dict:
    """String (mean load), centre-strip string (the centre line's own load, every strip
    hanging alone: the shell's G_LT -> 0 limit for an uneven load) and the channel beam of
    the trough section ``ts`` (trough_beam.section)."""
    L, b = case["rig"]["length"], case["belt"]
    T = b["tension"]
    return {"string_m": trough_beam.string_sag(q, L, T),
            "strip_string_m": trough_beam.string_sag(p_centre * b["width"], L, T),
            "centre_pressure_Pa": p_centre,
            "channel_beam_m": trough_beam.timoshenko_sag(q, L, T, ts.EI, ts.K, "clamped"),
            "line_load_N_per_m": q, "channel_EI_N_m2": ts.EI, "channel_K_N": ts.K,
            "channel_K_inplane_N": ts.K_inplane, "channel_K_transverse_N": ts.K_transverse}


def report(case, summary, bm, model, res, empty, parts, n_part, problem) -> list:
    """The rig's metrics into summary; returns its result files (coupler/reports/outputs.py), in
    the order they are written."""
    L, b = case["rig"]["length"], case["belt"]
    T = b["tension"]
    mesh, sol = bm.mesh, res.solution
    W_belt = float(-model.weight[2])
    on_belt = float(-res.facet_forces.mean.sum(axis=0)[2])  # the bulk's downward load on the belt [N]
    m_bulk = float((4.0 / 3.0 * np.pi * parts.radius**3).sum() * case["bulk"]["density"])
    sag, sag_empty = centre_sag(mesh, sol.u, L), centre_sag(mesh, empty.u, L)
    reac = frame_reactions(mesh, sol, L, T)
    vertical = reac["fixed"]["Fz_N"] + reac["sliding"]["Fz_N"]
    carried = W_belt + on_belt  # what the frames must hold up [N]
    horizontal = reac["fixed"]["Fx_N"] + reac["sliding"]["Fx_N"]

    def outputs(s):
        return {"sag_m": centre_sag(mesh, s.u, L)}

    series = uncertainty.per_sample(problem, model, res.facet_forces, res.facets, True, outputs)
    se = uncertainty.standard_errors(series)["se"] if series else {}
    ts = trough_beam.section(model.section, b["width"], b["centre_roll"] + b["roll_gap"], b["troughing_angle_deg"])
    loaded_cf = closed_forms(case, ts, carried / L, centre_strip_pressure(mesh, model, res.nodal_forces))
    empty_cf = closed_forms(case, ts, W_belt / L, centre_strip_pressure(mesh, model, None))
    upper = max(loaded_cf["string_m"], loaded_cf["strip_string_m"])
    summary["closed_forms"] = {"loaded": loaded_cf, "empty": empty_cf,
                               "meaning": "string q L^2/(8T) with the mean line load q, the centre-strip string "
                                          "(the centre line's own load per area over N0 = T/B: every strip hanging "
                                          "alone, the upper limit for an uneven load), and the shear-flexible channel "
                                          "beam (the section keeps its shape: the lower limit); coupler/baselines/trough_beam.py"}
    summary["frame_reactions_N"] = reac
    summary["metrics"] = {
        "sag_max_m": sag, "sag_max_se_m": se.get("sag_m"), "sag_empty_m": sag_empty,
        "sag_over_string": sag / loaded_cf["string_m"],
        "sag_between_closed_forms": bool(loaded_cf["channel_beam_m"] <= sag <= upper),
        "bulk_mass_kg": m_bulk, "bulk_load_on_belt_N": on_belt,
        "screen_share_of_bulk_weight": float(1.0 - on_belt / (m_bulk * G)) if m_bulk > 0 else float("nan"),
        "frame_vertical_N": vertical, "belt_weight_N": W_belt,
        "vertical_balance_error": (vertical - carried) / carried,
        "horizontal_balance_N": horizontal,
        "tension_balance_error": (reac["sliding"]["Fx_N"] - T) / T,
        "particles_requested": n_part, "particles_final": int(len(parts)),
    }
    text = [f"test rig {case['case']['name']}: L = {L:g} m, B = {b['width']:g} m, T = {T / 1e3:g} kN",
            f"max sag loaded {1e3 * sag:.2f}" + (f" ± {1e3 * se['sag_m']:.3f}" if "sag_m" in se else "")
            + f" mm; string {1e3 * loaded_cf['string_m']:.2f} mm (centre strip {1e3 * loaded_cf['strip_string_m']:.2f} mm), "
            f"channel beam {1e3 * loaded_cf['channel_beam_m']:.2f} mm",
            f"max sag empty {1e3 * sag_empty:.2f} mm; string {1e3 * empty_cf['string_m']:.2f} mm, channel beam "
            f"{1e3 * empty_cf['channel_beam_m']:.2f} mm",
            f"frames: vertical {vertical:.1f} N = belt {W_belt:.1f} N + bulk on the belt {on_belt:.1f} N "
            f"({100 * summary['metrics']['vertical_balance_error']:+.3f} %); bulk {m_bulk:.1f} kg, "
            f"{100 * summary['metrics']['screen_share_of_bulk_weight']:.1f} % of its weight on the screens",
            f"frames along x: fixed {reac['fixed']['Fx_N']:.1f} N, sliding {reac['sliding']['Fx_N']:.1f} N "
            f"(pre-tension {T:.1f} N)"]
    files = [Text("rig.txt", "\n".join(text)), *_profiles(case, mesh, sol, empty)]
    files += load_tables(mesh, res)
    if case["output"]["vtk"]:
        files += [StructureField("belt.xdmf", model, sol), ShellField("belt.vtu", mesh, sol.u),
                  WallField("belt_traction.vtu", res.facets, res.facet_forces.mean),
                  ParticleField("particles.vtu", parts)]
    return files


def station_nodes(mesh, x) -> tuple[np.ndarray, float]:
    """Nodes of the mesh line nearest to x, sorted across the belt, and that line's x."""
    xs = np.unique(np.round(mesh.nodes[:, 0], 12))
    x0 = float(xs[np.argmin(np.abs(xs - x))])
    idx = np.flatnonzero(np.abs(mesh.nodes[:, 0] - x0) < 1e-9)
    return idx[np.argsort(mesh.nodes[idx, 1])], x0


def _profiles(case, mesh, sol, empty) -> list:
    files = []
    r = case["rig"]
    L = r["length"]
    X = mesh.nodes
    for k, x in enumerate(r["profile_stations"] or [L / 2]):
        idx, x0 = station_nodes(mesh, x)
        name = ROMAN[k] if k < len(ROMAN) else str(k + 1)
        files.append(Table(f"profile_{name}.csv", {"y": X[idx, 1], "z": X[idx, 2], "u_y": sol.u[idx, 1],
                                                  "u_z": sol.u[idx, 2], "u_z_empty": empty.u[idx, 2]},
                           {"y": "m", "z": "m", "u_y": "m", "u_z": "m", "u_z_empty": "m"}))
        if case["output"]["plots"]:
            files.append(LinePlot(f"profile_{name}.png", X[idx, 1] + sol.u[idx, 1],
                                  {"undeformed trough": 1e3 * X[idx, 2], "loaded": 1e3 * (X[idx, 2] + sol.u[idx, 2]),
                                   "empty": 1e3 * (X[idx, 2] + empty.u[idx, 2])},
                                  "y across the belt [m]", "z [mm]",
                                  f"cross section {name} at x = {x0:.3f} m (true scale)",
                                  styles={"undeformed trough": "k--"}))
    cl = np.flatnonzero(np.abs(X[:, 1]) < 1e-9)
    cl = cl[np.argsort(X[cl, 0])]
    files.append(Table("deflection_longitudinal.csv", {"x": X[cl, 0], "w": sol.u[cl, 2], "w_empty": empty.u[cl, 2]},
                       {"x": "m", "w": "m", "w_empty": "m"}))
    if case["output"]["plots"]:
        files.append(LinePlot("deflection_longitudinal.png", X[cl, 0],
                              {"loaded": 1e3 * sol.u[cl, 2], "empty": 1e3 * empty.u[cl, 2]},
                              "x along the rig [m]", "vertical displacement [mm]", "centre line of the belt"))
    return files


def study_outputs(s: dict) -> list:
    """A rig run's headline numbers for a study (coupler/study/): the largest sag with its SE beside
    the closed forms that bracket it, the frames' vertical force and the bulk's load on the belt, and
    the balances of the weights and of the tension."""
    from .. import StudyOutput

    m, cf = s.get("metrics") or {}, (s.get("closed_forms") or {}).get("loaded") or {}
    sag = "largest sag [mm]"
    return [StudyOutput("sag_max", "m", m.get("sag_max_m"), m.get("sag_max_se_m"), True, sag, 1e3, 2, headline=True),
            StudyOutput("sag_string", "m", cf.get("string_m"), chart=sag, scale=1e3, dashed=True),
            StudyOutput("sag_channel_beam", "m", cf.get("channel_beam_m"), chart=sag, scale=1e3, dashed=True),
            StudyOutput("frame_vertical", "N", m.get("frame_vertical_N"), chart="vertical forces [N]", decimals=1,
                        headline=True),
            StudyOutput("bulk_load_on_belt", "N", m.get("bulk_load_on_belt_N"), chart="vertical forces [N]",
                        decimals=1),
            StudyOutput("vertical_balance_error", "-", m.get("vertical_balance_error"), chart="balance errors [-]",
                        decimals=4),
            StudyOutput("tension_balance_error", "-", m.get("tension_balance_error"), chart="balance errors [-]",
                        decimals=4)]


def picture(case, summary, out) -> Picture:
    """The rendered scene: the belt over its two end frames, each drawn as the rolls of an
    idler set (coupler/reports/render.py)."""
    r, b, thickness = case["rig"], case["belt"], summary["belt_section"]["thickness_m"]
    frames = roll_cylinders(b["width"], r["length"], 1, b["troughing_angle_deg"], b["centre_roll"],
                            b.get("roll_gap", 0.01), thickness)
    return Picture(Path(out) / "belt.xdmf", "belt", thickness, r["length"], frames, "frames")
