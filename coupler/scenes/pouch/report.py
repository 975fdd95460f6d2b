"""The pouch conveyor's outputs and report: every edge roller's force (each edge's force resolved
onto its roller pair's two normals, with the loaded window's standard errors), vertical equilibrium
per pitch, left/right symmetry, the pouch's depth at the station and at mid-span, the sag between
stations, the opening between the edges at mid-span, the belt's membrane forces across and along;
summary.json metrics, edge_rollers.csv, pouch.txt, plots and the ParaView files; the picture."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from adapters.interfaces import G

from ...reports.outputs import HistoryPlot, Table, Text
from .. import Picture
from ..poured_bed import shell_files
from . import dem as pouch_dem
from .geometry import SIDES, mesh_of

SYMMETRY_SIGMAS = 2.0  # a left/right difference within 2 standard errors is symmetric within the noise
ROLLERS = (1, 2)  # an edge's pair: roller 1 turned +angle from the edge force's direction (towards +z), 2 the other


def roller_normals(pm, side: str, angle_deg: float) -> np.ndarray:
    """(2, 2): the (y, z) unit normals of an edge's two rollers (pushing on the belt), +-angle about the
    reference edge force's direction (the belt's tangent at the edge, out of the pouch)."""
    e = pm.edge_tangent(side)
    out = []
    for sgn in (1.0, -1.0):
        a = math.radians(sgn * angle_deg)
        out.append([e[0] * math.cos(a) - e[1] * math.sin(a), e[0] * math.sin(a) + e[1] * math.cos(a)])
    return np.array(out)


def _physical(pm, station: int) -> int:
    return 0 if station == pm.n_spans else station


def _line(pm, s: float) -> np.ndarray:
    """Nodes of the line at developed coordinate s (the nearest node column), sorted by x."""
    col = np.unique(pm.s)[np.argmin(np.abs(np.unique(pm.s) - s))]
    idx = np.flatnonzero(pm.s == col)
    return idx[np.argsort(pm.mesh.nodes[idx, 0])]


def section_at(pm, u, x: float) -> np.ndarray:
    """(n, 3): the deformed mid-surface's cross-section nearest x, its nodes in order across (s)."""
    X = pm.mesh.nodes
    rows = np.unique(X[:, 0])
    idx = np.flatnonzero(X[:, 0] == rows[np.argmin(np.abs(rows - x))])
    idx = idx[np.argsort(pm.s[idx])]
    return X[idx] + u[idx]


def outputs(case, pm, sol) -> dict:
    """Everything the report reads of one solution (SI units; forces on the belt, per station)."""
    R, X = sol.reactions, pm.mesh.nodes
    angle = case["pouch"]["roller_angle_deg"]
    rollers, edge = {}, {}
    vertical = {f"station_{s}": 0.0 for s in range(pm.n_spans)}
    for i in range(pm.n_spans + 1):
        st = _physical(pm, i)
        for side in SIDES:
            f = R[pm.edge_nodes(i, side)].sum(axis=0)[1:]  # (y, z) of the rollers on the belt
            k = np.linalg.solve(roller_normals(pm, side, angle).T, f)
            for j, v in zip(ROLLERS, k):
                key = f"s{st}_{side}_r{j}"
                rollers[key] = rollers.get(key, 0.0) + float(v)
            e = edge.setdefault(f"s{st}_{side}", [0.0, 0.0])
            e[0], e[1] = e[0] + float(f[0]), e[1] + float(f[1])
            vertical[f"station_{st}"] += float(f[1])
    vertical["cell"] = float(sum(vertical.values()))
    bottom = _line(pm, pm.width / 2)
    at = lambda line, x: line[np.argmin(np.abs(X[line, 0] - x))]  # noqa: E731
    z = lambda n: float(X[n, 2] + sol.u[n, 2])  # noqa: E731
    b0, bm = at(bottom, 0.0), at(bottom, pm.pitch / 2)
    left, right = _line(pm, 0.0), _line(pm, pm.width)
    gap = float((X[at(right, pm.pitch / 2), 1] + sol.u[at(right, pm.pitch / 2), 1])
                - (X[at(left, pm.pitch / 2), 1] + sol.u[at(left, pm.pitch / 2), 1]))
    width = {w: float(np.ptp(section_at(pm, sol.u, x)[:, 1])) for w, x in (("station", 0.0), ("mid", pm.pitch / 2))}
    return {"roller_N": rollers, "edge_force_yz_N": edge, "vertical_N": vertical,
            "width_station_m": width["station"], "width_mid_m": width["mid"],
            "sag_mid_m": z(b0) - z(bm), "depth_station_m": -z(b0), "depth_mid_m": -z(bm),
            "edge_spacing_mid_m": gap,
            "edge_drop_mid_m": -0.5 * (sol.u[at(left, pm.pitch / 2), 2] + sol.u[at(right, pm.pitch / 2), 2])}


def flat(o: dict) -> dict:
    """The scalar outputs (one per-sample series each)."""
    out = {f"roller_{k}_N": v for k, v in o["roller_N"].items()}
    out.update({f"vertical_{k}_N": v for k, v in o["vertical_N"].items()})
    out.update({k: o[k] for k in ("sag_mid_m", "depth_station_m", "depth_mid_m", "width_station_m", "width_mid_m",
                                  "edge_spacing_mid_m", "edge_drop_mid_m")})
    return out


def closed_form(case, pm) -> dict:
    """The hanging belt's closed form at the design fill, per station (its forces per metre x the pitch)."""
    ref, a = pm.reference, pm.pitch
    return {"fill_level_m": ref.level, "depth_m": ref.depth, "surface_width_m": ref.surface_width,
            "edge_horizontal_per_station_N": [a * v for v in ref.edge_horizontal],
            "edge_vertical_per_station_N": [a * v for v in ref.edge_vertical],
            "tension_edge_N_per_m": list(ref.tension_edge), "tension_bottom_N_per_m": ref.tension_bottom,
            "wall_friction_needed": ref.wall_friction, "pressure_ratio": case["pouch"]["pressure_ratio"],
            "note": "an inextensible membrane (no bending stiffness, no sag between stations) under the bulk's "
                    "pressure at rest: the reference shape, and a baseline for the edge forces"}


def edge_line(o: dict) -> str:
    v = o["vertical_N"]
    e = o["edge_force_yz_N"]
    left = e.get("s0_left", [0.0, 0.0])
    return (f"edge force at station 0 (left) {left[0]:+.1f} N across, {left[1]:.1f} N up; vertical load per station "
            f"{v['station_0']:.1f} N; pouch depth {1e3 * o['depth_mid_m']:.1f} mm at mid-span, sag "
            f"{1e3 * o['sag_mid_m']:.2f} mm")


def report(case, summary, pm, model, res, parts, unc) -> list:
    """The metrics into summary; returns the result files (coupler/reports/outputs.py objects)."""
    se = (unc or {}).get("se", {})
    m = case["bulk"]
    sol = res.solution
    loaded = outputs(case, pm, sol)
    n = res.history[-1]["particles"]
    bulk_w = n * m["density"] * pouch_dem.particle_volume(m) * G
    belt_w = float(-model.weight[2])
    wall_w = float(-res.facet_forces.mean[:, 2].sum())
    per = pm.n_spans
    edges_v = loaded["vertical_N"]["cell"]
    sym = {}
    for s in range(pm.n_spans):
        el, er = loaded["edge_force_yz_N"][f"s{s}_left"], loaded["edge_force_yz_N"][f"s{s}_right"]
        diff = el[1] - er[1]
        e_l, e_r = se.get(f"roller_s{s}_left_r1_N"), se.get(f"roller_s{s}_right_r1_N")
        e = None if e_l is None or e_r is None else math.hypot(e_l, e_r)
        sym[f"s{s}_vertical_left-right"] = {"difference_N": diff, "difference_se_N": e,
                                            "symmetric_within_noise": bool(e is not None and abs(diff) <= SYMMETRY_SIGMAS * e)}
    negative = [k for k, v in loaded["roller_N"].items() if v < 0.0]
    mf = model.membrane_forces(sol)
    summary["loaded"] = loaded
    summary["metrics"] = {
        "roller_N": loaded["roller_N"], "roller_se_N": {k: se.get(f"roller_{k}_N") for k in loaded["roller_N"]},
        "roller_at_rest_N": summary["at_rest"]["roller_N"],
        "rollers_pulling": negative,  # a pair's roller whose force came out tensile: the edge would leave it
        "edge_force_yz_N": loaded["edge_force_yz_N"],
        "vertical_edge_load_per_pitch_N": edges_v / per, "belt_weight_per_pitch_N": belt_w / per,
        "bulk_weight_per_pitch_N": bulk_w / per, "wall_load_per_pitch_N": wall_w / per,
        "vertical_balance_error": (edges_v - belt_w - bulk_w) / (belt_w + bulk_w),
        "vertical_balance_error_se": (se.get("vertical_cell_N") / (belt_w + bulk_w))
        if se.get("vertical_cell_N") is not None else None,
        "fe_balance_error": (edges_v - belt_w - float(-res.nodal_forces[:, 2].sum())) / (belt_w + wall_w),
        "symmetry": sym,
        "sag_mid_m": loaded["sag_mid_m"], "sag_mid_se_m": se.get("sag_mid_m"),
        "depth_station_m": loaded["depth_station_m"], "depth_station_se_m": se.get("depth_station_m"),
        "depth_mid_m": loaded["depth_mid_m"], "depth_mid_se_m": se.get("depth_mid_m"),
        "width_station_m": loaded["width_station_m"], "width_mid_m": loaded["width_mid_m"],
        "width_mid_se_m": se.get("width_mid_m"),
        "edge_spacing_mid_m": loaded["edge_spacing_mid_m"], "edge_spacing_mid_se_m": se.get("edge_spacing_mid_m"),
        "edge_drop_mid_m": loaded["edge_drop_mid_m"],
        "cross_section_carried_m2": pouch_dem.cross_section_of(case, n), "cross_section_asked_m2": m["cross_section"],
        "bulk_mass_per_metre_kg": n * m["density"] * pouch_dem.particle_volume(m) / pouch_dem.period(case),
        "membrane_forces": membrane(pm, mf),
    }
    files = [roller_table("edge_rollers.csv", summary["metrics"]), Text("pouch.txt", text(case, summary)),
             shape_table("cross_section.csv", pm, sol.u)]
    if case["output"]["plots"]:
        files.append(HistoryPlot("convergence.png", res.history, "sag_mid_m", "mid-span sag [mm]"))
    return files + shell_files(case, pm.mesh, model, res, parts)


def membrane(pm, mf) -> dict:
    """The belt's membrane forces: across (the pouch carries its load by hanging: the design quantity), its
    peak and where (near a station: the belt carries its load along to the rollers, which hold each edge over
    pouch.roller_length only) and its largest at mid-span; along the belt, its range."""
    N, c = mf.N, mf.centroid
    i = int(np.argmax(N[:, 1]))
    xs = np.unique(np.round(c[:, 0], 9))
    mid = np.abs(c[:, 0] - xs[np.argmin(np.abs(xs - pm.pitch / 2))]) < 1e-9
    return {"n22_max_N_per_m": float(N[i, 1]), "n22_max_at_m": [float(v) for v in c[i]],
            "n22_mid_span_max_N_per_m": float(N[mid, 1].max()), "n22_min_N_per_m": float(N[:, 1].min()),
            "n11_min_N_per_m": float(N[:, 0].min()), "n11_max_N_per_m": float(N[:, 0].max()),
            "n_min_N_per_m": float(mf.n_min.min()), "prestress_N_per_m": mf.prestress}


def roller_table(file, metrics) -> Table:
    """edge_rollers.csv from the metrics: station, side (-1 left, +1 right: the sign of y), roller, the FE under the
    closed form's pressure, loaded, SE."""
    loaded, rest, se = metrics["roller_N"], metrics["roller_at_rest_N"], metrics["roller_se_N"]
    keys = sorted(loaded, key=lambda k: (int(k.split("_")[0][1:]), k))
    return Table(file, {"station": [int(k.split("_")[0][1:]) for k in keys], "side": [-1 if k.split("_")[1] == "left" else 1 for k in keys],
                        "roller": [int(k.split("_r")[-1]) for k in keys], "closed_form_load": [rest[k] for k in keys],
                        "loaded": [loaded[k] for k in keys],
                        "loaded_se": [np.nan if se.get(k) is None else se[k] for k in keys]},
                 {"closed_form_load": "N", "loaded": "N", "loaded_se": "N"})


def shape_table(file, pm, u) -> Table:
    """cross_section.csv: the pouch's shape across (s) at the station x = 0 and at mid-span x = pitch / 2, the
    deformed mid-surface's y and z, beside the reference (the closed form's)."""
    st, mid = section_at(pm, u, 0.0), section_at(pm, u, pm.pitch / 2)
    ss = np.unique(pm.s)
    y, z, _, _ = pm.reference.shape(ss)
    return Table(file, {"s": ss, "y_station": st[:, 1], "z_station": st[:, 2], "y_mid": mid[:, 1], "z_mid": mid[:, 2],
                        "y_reference": y, "z_reference": z},
                 {k: "m" for k in ("s", "y_station", "z_station", "y_mid", "z_mid", "y_reference", "z_reference")})


def bed_files(case, summary) -> list:
    """edge_rollers.csv and pouch.txt again from the combined summary of independent beds."""
    return [roller_table("edge_rollers.csv", summary["metrics"]), Text("pouch.txt", text(case, summary))]


def text(case, summary) -> str:
    mt, cf = summary["metrics"], summary["closed_form"]
    g = lambda v: "" if v is None else f" +- {v:.2f}"  # noqa: E731
    lines = [f"{case['case']['name']}: pouch of a {case['belt']['width']:g} m belt, edges {case['pouch']['spacing']:g} m "
             f"apart, {case['pouch']['edge_support']}; bulk {mt['cross_section_carried_m2']:.4g} m2 carried (asked "
             f"{mt['cross_section_asked_m2']:g} m2)", "",
             "edge roller forces [N]: FE under the closed form's pressure | coupled +- 1 standard error"]
    for k, v in mt["roller_N"].items():
        lines.append(f"  {k}: {mt['roller_at_rest_N'][k]:9.2f} | {v:9.2f}{g(mt['roller_se_N'].get(k))}")
    if mt["rollers_pulling"]:
        lines.append("rollers pulling (the edge would leave them: a wider roller angle, or a clamped edge): "
                     + ", ".join(mt["rollers_pulling"]))
    lines += ["", f"vertical equilibrium per pitch: edges {mt['vertical_edge_load_per_pitch_N']:.2f} N against belt "
              f"{mt['belt_weight_per_pitch_N']:.2f} N + bulk {mt['bulk_weight_per_pitch_N']:.2f} N: error "
              f"{100 * mt['vertical_balance_error']:+.3f} % (the FE's edges against its loads "
              f"{100 * mt['fe_balance_error']:+.3f} %)",
              f"closed form (no bending, no sag between stations) per station: edge force "
              f"{cf['edge_horizontal_per_station_N'][0]:.1f} N out, {cf['edge_vertical_per_station_N'][0]:.1f} N up; "
              f"depth {1e3 * cf['depth_m']:.1f} mm; tension across {cf['tension_edge_N_per_m'][0]:.1f} N/m at the edge",
              f"pouch depth: station {1e3 * mt['depth_station_m']:.2f} mm, mid-span {1e3 * mt['depth_mid_m']:.2f} mm"
              f"{g(None if mt['depth_mid_se_m'] is None else 1e3 * mt['depth_mid_se_m'])}; width station "
              f"{1e3 * mt['width_station_m']:.1f} mm, mid-span {1e3 * mt['width_mid_m']:.1f} mm; sag between stations "
              f"{1e3 * mt['sag_mid_m']:.3f} mm; edges at mid-span {1e3 * mt['edge_spacing_mid_m']:.1f} mm apart, "
              f"{1e3 * mt['edge_drop_mid_m']:.2f} mm below the stations'",
              f"membrane force across (the design quantity): up to {mt['membrane_forces']['n22_max_N_per_m']:.1f} N/m at "
              f"x = {mt['membrane_forces']['n22_max_at_m'][0]:.3f} m (next to a station's rollers), "
              f"{mt['membrane_forces']['n22_mid_span_max_N_per_m']:.1f} N/m at most at mid-span; along the belt "
              f"{mt['membrane_forces']['n11_min_N_per_m']:.0f} .. {mt['membrane_forces']['n11_max_N_per_m']:.0f} N/m"]
    for k, v in mt["symmetry"].items():
        e = v["difference_se_N"]
        lines.append(f"left/right {k}: {v['difference_N']:+.2f} N" + ("" if e is None else
                     f" +- {e:.2f} ({'within' if v['symmetric_within_noise'] else 'outside'} {SYMMETRY_SIGMAS:g} standard errors)"))
    return "\n".join(lines)


def picture(case, summary, out) -> Picture:
    """The rendered scene: the pouch between its edge rollers (short cylinders at each station's edges)."""
    pm = mesh_of(case)
    L, R = case["pouch"]["roller_length"], 0.25 * case["pouch"]["spacing"] / 4
    rollers = []
    for i in range(pm.n_spans + 1):
        for side in SIDES:
            e = pm.mesh.nodes[pm.edge_nodes(i, side)].mean(axis=0)
            for nrm in roller_normals(pm, side, case["pouch"]["roller_angle_deg"]):
                c = e - (R + summary["belt_section"]["thickness_m"] / 2) * np.array([0.0, *nrm])
                rollers.append((c - [L / 2, 0, 0], c + [L / 2, 0, 0], R))
    return Picture(Path(out) / "belt.xdmf", "belt", summary["belt_section"]["thickness_m"], case["pouch"]["pitch"],
                   rollers, "edge rollers")


def study_outputs(s: dict) -> list:
    """A pouch run's headline numbers for a study: the depth and sag at mid-span, the vertical edge load
    per pitch and every edge roller's force with its SE."""
    from .. import StudyOutput

    m = s.get("metrics") or {}
    rf, rse = m.get("roller_N") or {}, m.get("roller_se_N") or {}
    out = [StudyOutput("depth_mid", "m", m.get("depth_mid_m"), m.get("depth_mid_se_m"), True, "pouch depth at mid-span [mm]",
                       1e3, 1, headline=True),
           StudyOutput("sag_mid", "m", m.get("sag_mid_m"), m.get("sag_mid_se_m"), True, "sag between stations [mm]", 1e3, 2),
           StudyOutput("vertical_edge_load_per_pitch", "N", m.get("vertical_edge_load_per_pitch_N"),
                       chart="vertical edge load per pitch [N]", decimals=1, headline=True)]
    for k in sorted(rf):
        out.append(StudyOutput(f"roller_{k}", "N", rf[k], rse.get(k), True, "edge roller force [N]", 1.0, 1))
    return out
