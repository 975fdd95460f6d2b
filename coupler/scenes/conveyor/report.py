"""The conveyor scene's report: bearing loads per station (Table 1 names), equilibrium
per idler, sag against the string value, analytic baselines, profiles and sections as
CSV and PNG, and the belt, its DEM wall and the particles as ParaView files — as result objects
(coupler/reports/outputs.py) that coupler/reports/results.py writes; and the picture of the
scene (the belt over its idler rolls)."""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from adapters.interfaces import G

from ...baselines import analytic, flexure
from ...baselines.bearing_loads import bearing_loads
from ...reports.outputs import (HistoryPlot, LinePlot, ParticleField, Rows, ShellField, StructureField, Table, Text,
                               WallField)
from .. import Picture
from ..belt_output import ROLL_DIAMETER_DRAWN, roll_cylinders
from ..common import load_tables
from .resistance import bearing_text

TABLE1_KEYS = ("Fr1a", "Fr1b", "Fa1", "Fr2a", "Fr2b", "Fr3a", "Fr3b", "Fa3")


def idler_rolls(bm) -> list:
    """The rolls of the idler the report reads: the middle station's x = (spans // 2) a; with one
    span station 0's, the periodic FE belt's one idler (model.periodic_ties: x = a is x = 0)."""
    return [r for r in bm.rolls if r.station == bm.n_spans // 2]


def idler_loads(reactions, nodes, bm) -> dict:
    """Table 1's bearing loads of the idler the report reads (idler_rolls)."""
    return bearing_loads(reactions, nodes, idler_rolls(bm))[0]


def mid_sag(mesh, u, a) -> float:
    """Sag at the first mid-span on the centre line, relative to the stations (m)."""
    x = mesh.nodes
    cl = np.abs(x[:, 1]) < 1e-9
    mid = cl & (np.abs(x[:, 0] - a / 2) < 1e-9)
    st = cl & (np.abs(x[:, 0]) < 1e-9)
    if not mid.any() or not st.any():
        return float("nan")
    return float(u[st, 2].mean() - u[mid, 2].mean())


def report(case, summary, bm, model, res, belt_only, parts, unc=None) -> list:
    """Bearing loads, equilibrium, sag, baselines and profiles of a finished run, into
    summary (metrics); returns its result files (tables, plots, ParaView) as
    coupler/reports/outputs.py objects, in the order they are written; ``unc`` holds the
    standard errors of the last window (coupler/statistics/uncertainty.py)."""
    se = (unc or {}).get("se", {})
    b, m = case["belt"], case["bulk"]
    sol, ff, fac, history = res.solution, res.facet_forces, res.facets, res.history
    a, B, L = b["pitch"], b["width"], b["pitch"] * b["spans"]
    mesh = bm.mesh
    mp = m["density"] * 4.0 / 3.0 * math.pi * m["radius"] ** 3
    n_on = history[-1]["particles"]
    mG = n_on * mp / L  # kg/m of material actually on the belt
    mB = b["mass_per_area"] * _developed_width(mesh)
    q = (mG + mB) * G
    # Bearing loads (Table 1 names) per station from the support reactions.
    # One span: the FE belt is periodic (model.periodic_ties), station 0 is its one idler.
    one = bm.n_spans == 1
    st = bearing_loads(sol.reactions, mesh.nodes, [r for r in bm.rolls if not (one and r.station == 1)])
    stations = []
    for s in st:
        i = s["station"]
        share = 1.0 if one else 0.5 if i in (0, bm.n_spans) else 1.0
        # Reactions are the forces of the rolls on the belt: their upward sum is the roll load.
        vert = float(sum(sol.reactions[r.nodes, 2].sum() for r in bm.rolls if r.station == i))
        expect = share * q * a
        stations.append({**s, "vertical_N": vert, "expected_vertical_N": expect,
                         "equilibrium_error": (vert - expect) / expect})
    # Stations 0 and `spans` are the two halves of one idler of the periodic belt.
    ends = [s for s in stations if s["station"] in (0, bm.n_spans)]
    seam_v = sum(s["vertical_N"] for s in ends)
    seam = {"station": "0+%d" % bm.n_spans, "vertical_N": seam_v, "expected_vertical_N": q * a,
            "equilibrium_error": (seam_v - q * a) / (q * a)}
    mid = next(s for s in stations if s["station"] == bm.n_spans // 2)  # one span: station 0, the seam
    table = analytic.baseline_table(baseline_params(case, mB))
    sim = {k: mid[k] for k in TABLE1_KEYS}
    kh = table["krause_hettler"]["bearing"]
    t1 = analytic.SEED_TABLE1
    seed_diffs = seed_scene_differences(case)
    sym = {"Fr_a": _rel(mid["Fr1a"], mid["Fr3a"]), "Fr_b": _rel(mid["Fr1b"], mid["Fr3b"]),
           # Axial loads can be ~0 (radial roll support): compare their sum with the wing's radial load.
           "Fa": abs(mid["Fa1"] + mid["Fa3"]) / max(mid["Fr1a"] + mid["Fr1b"], 1e-300)}
    sag = history[-1]["sag_mid_m"]
    sag_string = analytic.string_sag(q, a, b["tension"])
    summary["bearing_loads_middle_station_N"] = sim
    sim_se = {k: se[k] for k in TABLE1_KEYS if k in se} or None
    summary["bearing_loads_middle_station_se_N"] = sim_se
    summary["standard_errors"] = {"bearing_loads_middle_N": sim_se, "sag_mid_span_m": se.get("sag_mid_m"),
                                  "roll_load_total_N": se.get("roll_load_total_N"),
                                  "samples": (unc or {}).get("samples"),
                                  "max_autocorrelation_time_samples": (unc or {}).get("max_autocorrelation_time_samples"),
                                  "window_over_transit_time": (unc or {}).get("window_over_transit_time"),
                                  "meaning": ONE_BED_MEANING}
    summary["error_bars"] = ONE_BED
    summary["bed_scatter"] = one_bed_scatter(sim, history[-1]["sag_mid_m"])
    summary["bearing_loads_all_stations"] = stations
    summary["baselines"] = {"krause_hettler_reconstruction_N": kh, "seed_table1_N": t1,
                            "seed_table1_applies": not seed_diffs, "seed_table1_note": seed_table1_note(seed_diffs),
                            "din22101": table["din22101"], "vdi2341": table["vdi2341"]}

    def vs_t1(ref):  # Table 1 compares with the seed's own scene only: elsewhere the difference means nothing
        return None if seed_diffs else {k: (mid[k] - ref[k]) / ref[k] for k in ("Fr2a", "Fr2b")}

    summary["metrics"] = {
        "equilibrium_error_per_station": {str(s["station"]): s["equilibrium_error"] for s in stations},
        "equilibrium_error_per_idler": {"middle": mid["equilibrium_error"], "seam": seam["equilibrium_error"]},
        "wing_symmetry": sym,
        "centre_roll_vs_table1_krause_hettler": vs_t1(t1["krause_hettler"]),
        "centre_roll_vs_table1_fem_dem": vs_t1(t1["fem_dem"]),
        "sag_mid_span_m": sag, "sag_mid_span_se_m": se.get("sag_mid_m"), "sag_string_qa2_8T_m": sag_string, "sag_over_string": sag / sag_string,
        "sag_belt_only_m": mid_sag(mesh, belt_only.u, a),
        # every roll's vertical load together, with its error bar (standard_errors.roll_load_total_N)
        "roll_load_total_N": float(sol.reactions[:, 2].sum()), "roll_load_total_se_N": se.get("roll_load_total_N"),
        "material_line_load_kg_per_m": mG, "belt_line_load_kg_per_m": mB,
        "load_cross_section_on_belt_m2": mG / m["bulk_density"],
        "final_residual_displacement": history[-1]["residual_displacement"],
        # Iteration 1 is the one-way answer (rigid belt): what two-way coupling changed. A
        # coupled start-up has no rigid window, hence no one-way answer.
        **({"one_way_sag_mid_span_m": None, "one_way_bearing_loads_middle_N": None, "two_way_vs_one_way_Fr2a": None}
           if "startup_coupling" in summary else {
            "one_way_sag_mid_span_m": history[0]["sag_mid_m"],
            "one_way_bearing_loads_middle_N": history[0]["bearing_loads_middle_N"],
            "two_way_vs_one_way_Fr2a": (mid["Fr2a"] - history[0]["bearing_loads_middle_N"]["Fr2a"])
            / history[0]["bearing_loads_middle_N"]["Fr2a"]}),
        "final_residual_load": history[-1]["residual_load"],
    }
    summary["bearing_convention"] = BEARING_CONVENTION
    summary["roll_support"] = {"kind": b["roll_support"],
                               "friction": b["roll_friction"] if b["roll_support"] == "friction" else None,
                               "stick_slip_middle_station": stick_slip(sol, bm, bm.n_spans // 2)}
    fx = flexure.report(ff, fac, a, b["spans"], n_on * mp, mB)
    summary["flexure_resistance"] = fx
    sag_se = se.get("sag_mid_m")
    files = bearing_files(case, summary, table)
    # The bulk's load on the belt (last window), per node and per element: for FE-only studies of the
    # same load, in this tool (benchmarks/section_sensitivity.py) or another
    files += load_tables(mesh, res)
    # Longitudinal profile on the centre line and transverse sections at the mid-spans.
    x = mesh.nodes
    cl = np.flatnonzero(np.abs(x[:, 1]) < 1e-9)
    cl = cl[np.argsort(x[cl, 0])]
    xs = x[cl, 0]
    string = q / (2 * b["tension"]) * np.mod(xs, a) * (a - np.mod(xs, a))
    w_se = np.full(len(cl), np.nan)
    if "w_centre_line" in se:  # per-node standard error, mapped from the centre-line node set
        where = {int(n): i for i, n in enumerate(unc["centre_nodes"])}
        w_se = np.array([se["w_centre_line"][where[int(n)]] for n in cl])
    files.append(Table("deflection_longitudinal.csv", {"x": xs, "w": sol.u[cl, 2], "w_se": w_se,
                                                       "w_belt_only": belt_only.u[cl, 2], "w_string": -string},
                       {"x": "m", "w": "m", "w_se": "m", "w_belt_only": "m", "w_string": "m"}))
    if case["output"]["plots"]:
        files.append(profile_plot("deflection_longitudinal.png", case["case"]["name"], xs, sol.u[cl, 2], w_se,
                                  belt_only.u[cl, 2], -string, sag, sag_se, sag_string))
    for k in range(b["spans"]):
        xm = (k + 0.5) * a
        sec = np.flatnonzero(np.abs(x[:, 0] - xm) < 1e-9)
        sec = sec[np.argsort(x[sec, 1])]
        files.append(Table(f"section_midspan_{k + 1}.csv",
                           {"y": x[sec, 1], "z": x[sec, 2], "u_y": sol.u[sec, 1], "u_z": sol.u[sec, 2]},
                           {"y": "m", "z": "m", "u_y": "m", "u_z": "m"}))
        if case["output"]["plots"] and k == 0:
            files.append(LinePlot("section_midspan.png", x[sec, 1],
                                  {"undeformed": 1e3 * x[sec, 2], "deformed (x 1)": 1e3 * (x[sec, 2] + sol.u[sec, 2])},
                                  "y across the belt [m]", "z [mm]", f"transverse section at mid-span x = {xm:g} m"))
    if case["output"]["plots"]:
        files.append(HistoryPlot("convergence.png", history, "sag_mid_m", "mid-span sag [mm]"))
    if case["output"]["vtk"]:
        files += [StructureField("belt.xdmf", model, sol), ShellField("belt.vtu", mesh, sol.u),
                  WallField("belt_traction.vtu", fac, ff.mean), ParticleField("particles.vtu", parts)]
    return files


# ------------------------------------------------------------------ bearing_loads.txt / .csv
ONE_BED = "this bed's window only"
ONE_BED_MEANING = (f"{ONE_BED}: 1 sigma of the last window's mean, from its force samples' time series with "
                   "their autocorrelation; it does not contain the scatter between particle beds (bed_scatter gives "
                   "the measured typical one; dem.beds >= 2 measures it)")
# The seed's scene (Dratt et al. 2012, Table 1; cases/three_idlers): what Table 1 may be compared
# with. Tolerance 1 % (0.5 deg): inside the loads' bed-to-bed scatter (0.7-2.3 % over six beds), and
# the loads scale about linearly with width, pitch, load and tension's sag.
SEED_SCENE = (("belt.width", 0.8, "m"), ("belt.pitch", 1.0, "m"), ("belt.troughing_angle_deg", 30.0, "deg"),
              ("belt.centre_roll", 0.315, "m"), ("belt.tension", 10.0e3, "N"), ("belt.speed", 2.0, "m/s"),
              ("bulk.cross_section", 0.07, "m^2"), ("bulk.bulk_density", 1400.0, "kg/m^3"))
SEED_RTOL, SEED_ANGLE_TOL = 0.01, 0.5


def seed_scene_differences(case) -> list[str]:
    """'key = value (the seed's: v unit)' for each key in which the case is not the seed's scene."""
    out = []
    for key, ref, unit in SEED_SCENE:
        sec, k = key.split(".")
        v = case[sec][k]
        if abs(v - ref) > (SEED_ANGLE_TOL if unit == "deg" else SEED_RTOL * abs(ref)):
            out.append(f"{key} = {v:g} (the seed's: {ref:g} {unit})")
    return out


def seed_table1_note(diffs) -> str | None:
    return None if not diffs else ("the seed's Table 1 (Dratt et al. 2012) is left out: it is the seed's scene, not "
                                   "this one (" + ", ".join(diffs) + ")")


def baseline_params(case, m_B) -> dict:
    """The analytic baselines' parameters of this scene (belt line mass m_B in kg/m)."""
    b, m = case["belt"], case["bulk"]
    return {"B": b["width"], "l_M": b["centre_roll"], "lam_deg": b["troughing_angle_deg"], "gap": b["roll_gap"],
            "a": b["pitch"], "rho": m["bulk_density"], "v": b["speed"], "m_B": m_B, "tensions": (b["tension"],)}


SCATTER_CSV = Path(__file__).resolve().parents[3] / "docs" / "bed_scatter.csv"
SCATTER_COLUMNS = ("output", "relative_sd", "beds", "scene", "source")
# The measured relative standard deviation between beds that differ only in their insertion
# seed (six beds of cases/three_idlers_quick, all done, measured before dem.beds existed). The
# coverage benchmark (benchmarks/error_coverage.py, ten beds of the seed scene) replaces it: SCATTER_CSV
# with SCATTER_COLUMNS, read by typical_scatter.
MEASURED_SCATTER = {"Fr1a": 0.007, "Fr1b": 0.011, "Fr2a": 0.010, "Fr2b": 0.007, "Fr3a": 0.023, "Fr3b": 0.011,
                    "sag_mid_span": 0.018}
MEASURED_SOURCE = ("six beds of cases/three_idlers_quick differing only in bulk.seed", 6, "three_idlers_quick")


def typical_scatter(path: Path = SCATTER_CSV) -> dict:
    """{output: {relative_sd, beds, scene, source}}: the measured typical bed-to-bed scatter a one-bed
    run quotes beside its error bars, from ``path`` when it exists and reads, else the six-bed
    measurement (the entry says which, and why)."""
    why = None
    if Path(path).is_file():
        try:
            with open(path, newline="", encoding="utf-8") as fh:
                rows = list(csv.DictReader(fh))
            out = {r["output"]: {"relative_sd": float(r["relative_sd"]), "beds": int(r["beds"]), "scene": r["scene"],
                                 "source": r["source"]} for r in rows}
            if out:
                return out
            why = f"{path} has no rows"
        except (OSError, KeyError, ValueError, TypeError) as exc:
            why = f"{path} unreadable ({type(exc).__name__}: {exc})"
    src, beds, scene = MEASURED_SOURCE
    return {k: {"relative_sd": v, "beds": beds, "scene": scene, "source": src + (f"; {why}" if why else "")}
            for k, v in MEASURED_SCATTER.items()}


def one_bed_scatter(loads: dict, sag: float) -> dict:
    """The note a one-bed run carries: the measured typical scatter between beds of its outputs."""
    t = typical_scatter()
    values = {**loads, "sag_mid_span": sag}
    return {"beds": 1, "meaning": f"every standard error of this run is {ONE_BED}; the scatter between particle "
            "beds that differ only in their insertion seed was measured elsewhere (source) as this relative "
            "standard deviation, typical_sd is it times this run's value (N, m); set dem.beds >= 2 for error bars "
            "that contain it", "relative_sd": {k: v["relative_sd"] for k, v in t.items()},
            "typical_sd": {k: v["relative_sd"] * abs(values[k]) for k, v in t.items() if values.get(k) is not None},
            "source": sorted({v["source"] for v in t.values()})}


def _scatter_line(note: dict) -> str:
    rel = note["relative_sd"]
    return (f"{ONE_BED}: every ± above is this bed's window's standard error; the scatter between beds measured on "
            f"{'; '.join(note['source'])} (relative sd) is " + ", ".join(
                f"{'sag' if k == 'sag_mid_span' else k} {100 * v:.1f} %" for k, v in rel.items())
            + ", and is not in it: set dem.beds = 2 or more for error bars that contain it")


# The outputs in the beds' block of bearing_loads.txt: (summary path, label, unit, factor, decimals)
DISPLAY = (*((f"bearing_loads_middle_station_N.{k}", k, "N", 1.0, 2) for k in TABLE1_KEYS),
           ("metrics.sag_mid_span_m", "mid-span sag", "mm", 1e3, 3),
           ("metrics.roll_load_total_N", "all rolls, vertical", "N", 1.0, 1),
           ("flexure_resistance.resistance_N", "flexure resistance", "N", 1.0, 3),
           ("flexure_resistance.per_metre_N_per_m", "flexure resistance", "N/m", 1.0, 3),
           ("main_resistance.sum_N_per_m", "main resistance, carrying strand", "N/m", 1.0, 2),
           ("main_resistance.f_equivalent", "equivalent DIN 22101 f", "-", 1.0, 4))


def bearing_files(case, summary, table=None) -> list:
    """bearing_loads.txt and bearing_loads.csv (as Text and Rows) from the summary (one bed, or the
    beds' combination in summary['beds']); ``table``: the analytic baselines, computed again when
    not given."""
    from ...reports.bed_report import statistics_csv_rows, statistics_lines

    b = case["belt"]
    m, fx, base = summary["metrics"], summary["flexure_resistance"], summary["baselines"]
    table = table or analytic.baseline_table(baseline_params(case, m["belt_line_load_kg_per_m"]))
    sim, sim_se = summary["bearing_loads_middle_station_N"], summary.get("bearing_loads_middle_station_se_N")
    n = (summary.get("beds") or {}).get("combined", 1)
    applies = base.get("seed_table1_applies", True)
    label, err, note = ("simulation", f"± standard error, {ONE_BED}",
                        f"± standard error: {ONE_BED} (1 sigma of its last window's mean from the force samples' "
                        "time series, autocorrelation accounted for, coupler/statistics/statistics.py)")
    if n >= 2:
        label, err, note = (f"mean of {n} beds", f"± SE of the mean, {n} beds",
                            f"± SE of the mean: {n} independent beds combined (between-bed scatter and window "
                            "noise; coupler/statistics/bed_statistics.py); every ± below is that, intervals at the end")
    text = analytic.format_baseline_table(table, sim, sim_se, seed_columns=applies, simulated_label=label,
                                          se_label=err, se_note=note)
    if not applies:
        text += "\n" + base["seed_table1_note"]
    pm = lambda v, s, f=1.0, d=2: f"{f * v:.{d}f}" + (f" ± {f * s:.{d}f}" if s is not None else "")  # noqa: E731
    L = b["pitch"] * b["spans"]
    text += (f"\nmid-span sag: {pm(m['sag_mid_span_m'], m.get('sag_mid_span_se_m'), 1e3)} mm (string q a²/(8T) = "
             f"{1e3 * m['sag_string_qa2_8T_m']:.2f} mm)")
    text += "\n" + _support_text(summary["roll_support"], b) + "\nbearings: " + BEARING_CONVENTION
    text += (f"\nbulk-flexure resistance: {pm(fx['resistance_N'], fx['resistance_se_N'])} N over {L:g} m = "
             f"{pm(fx['per_metre_N_per_m'], fx['per_metre_se_N_per_m'])} N/m, {fx['per_tonne_N_per_t']:.1f} N per "
             f"tonne on the belt; f_flex = {pm(fx['f_equivalent'], fx['f_equivalent_se'], d=5)} "
             f"({100 * fx['share_of_din_main_resistance']:.1f} % of DIN 22101's f = {flexure.F_DIN:g}; idlers' "
             "rotating mass left out)")
    text += bearing_text(summary.get("main_resistance"), n)
    if n >= 2:
        text += "\n\n" + "\n".join(statistics_lines(summary["beds"], DISPLAY))
    elif summary.get("bed_scatter"):
        text += "\n" + _scatter_line(summary["bed_scatter"])
    files = [Text("bearing_loads.txt", text)]
    t1 = base["seed_table1_N"]
    nan = {k: float("nan") for k in TABLE1_KEYS}
    rows = [("simulation", sim), ("simulation_standard_error", sim_se or nan),
            ("krause_hettler_reconstruction", base["krause_hettler_reconstruction_N"])]
    if applies:
        rows += [("table1_krause_hettler", t1["krause_hettler"]), ("table1_fem_dem", t1["fem_dem"])]
    if n >= 2:
        rows += statistics_csv_rows(summary["beds"], "bearing_loads_middle_station_N", TABLE1_KEYS)
    elif summary.get("bed_scatter"):
        rows.append(("typical_bed_to_bed_relative_sd", {**nan, **summary["bed_scatter"]["relative_sd"]}))
    files.append(Rows("bearing_loads.csv", ["source", *(f"{k} [N]" for k in TABLE1_KEYS)],
                      [[name, *(_csv_number(src.get(k)) for k in TABLE1_KEYS)] for name, src in rows], line_end="\n"))
    return files


def _csv_number(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "nan"
    if isinstance(v, int):
        return str(v)
    return f"{v:.2f}" if abs(v) >= 1 or abs(v) < 1e-9 else f"{v:.4g}"  # a small error or relative sd keeps its digits


BEARING_CONVENTION = ("the seed's convention: each wing roll's outer bearing (a) floats (radial load only), its "
                      "inner bearing (b) is fixed and takes the axial load Fa; the centre roll's bearings are "
                      "both fixed (Fa2, ~0 for a symmetric load, reported whole)")


def stick_slip(sol, bm, station) -> dict | None:
    """Per roll of a station: nodes sticking and sliding along the roll axis ('friction')."""
    fr = getattr(sol, "friction", None)
    if fr is None:
        return None
    where = {int(n): i for i, n in enumerate(fr.nodes)}
    out = {}
    for r in bm.rolls:
        if r.station != station:
            continue
        st = np.array([fr.state[where[int(n)]] for n in r.nodes if int(n) in where], dtype=int)
        out[f"roll{r.roll}"] = {"nodes": int(len(st)), "stick": int(np.sum(st == 0)), "slip": int(np.sum(st != 0))}
    out["active_set_iterations"], out["converged"] = int(fr.iterations), bool(fr.converged)
    return out


def _support_text(rs, b) -> str:
    if rs["kind"] == "radial":
        return "roll support: radial (no friction along the roll axis: Fa = 0 by construction)"
    if rs["kind"] == "fixed":
        return "roll support: fixed (belt bonded to the rolls along their axes: an upper bound of Fa)"
    ss = rs["stick_slip_middle_station"] or {}
    pattern = ", ".join(f"{k} {v['stick']} stick / {v['slip']} slip" for k, v in ss.items() if k.startswith("roll"))
    return f"roll support: Coulomb friction mu = {b['roll_friction']:g} along the roll axes (middle station: {pattern})"


def _developed_width(mesh) -> float:
    """Belt width along its surface: mesh area / length along x."""
    from meshes.facets import facets_from_mesh as f

    fac = f(mesh)
    return float(fac.areas().sum() / np.ptp(mesh.nodes[:, 0]))


def _rel(p, q) -> float:
    return abs(p - q) / max(abs(p), abs(q), 1e-300)


def profile_plot(file, name, xs, w, w_se, w_belt, w_string, sag, sag_se, sag_string) -> LinePlot:
    """Centre-line deflection with its +-2 standard-error band, the belt alone and the string."""
    coupled = "coupled FE-DEM, centre line (band: ± 2 SE)"
    return LinePlot(file, xs, {coupled: 1e3 * w, "belt self-weight only": 1e3 * w_belt,
                               "string q x (a - x) / (2T)": 1e3 * w_string},
                    "x along the belt [m]", "vertical displacement [mm]",
                    f"{name}: sag {1e3 * sag:.2f}" + (f" ± {1e3 * sag_se:.2f}" if sag_se is not None else "")
                    + f" mm, string qa²/(8T) {1e3 * sag_string:.1f} mm",
                    styles={"string q x (a - x) / (2T)": "k--"}, bands={coupled: 2e3 * np.nan_to_num(w_se)})


# the middle idler's bearing loads on the study's charts: the centre roll, the wings' inner and outer bearings
_LOAD_CHART = {"Fr2a": "centre roll bearing load [N]", "Fr2b": "centre roll bearing load [N]",
               "Fr1b": "wing roll, inner bearing [N]", "Fr3b": "wing roll, inner bearing [N]",
               "Fr1a": "wing roll, outer bearing [N]", "Fr3a": "wing roll, outer bearing [N]"}


def study_outputs(s: dict) -> list:
    """A conveyor run's headline numbers for a study (coupler/study/): the sag beside the string's,
    Table 1's bearing loads of the middle idler and the belt's flexure resistance, each with its SE."""
    from .. import StudyOutput

    m = s.get("metrics") or {}
    loads, se = s.get("bearing_loads_middle_station_N") or {}, s.get("bearing_loads_middle_station_se_N") or {}
    fx = s.get("flexure_resistance") or {}
    out = [StudyOutput("sag_mid_span", "m", m.get("sag_mid_span_m"), m.get("sag_mid_span_se_m"), True,
                       "mid-span sag [mm]", 1e3, 2, headline=True),
           StudyOutput("sag_string_qa2_8T", "m", m.get("sag_string_qa2_8T_m"), chart="mid-span sag [mm]", scale=1e3,
                       dashed=True)]
    out += [StudyOutput(k, "N", loads.get(k), se.get(k), True, _LOAD_CHART.get(k), 1.0,
                        1 if k in _LOAD_CHART else None, headline=k == "Fr2a") for k in TABLE1_KEYS]
    out.append(StudyOutput("flexure_resistance", "N/m", fx.get("per_metre_N_per_m"), fx.get("per_metre_se_N_per_m"),
                           True, "flexure resistance [N/m]", 1.0, 2))
    return out


def picture(case, summary, out) -> Picture:
    """The rendered scene: the belt over its idler rolls (coupler/reports/render.py)."""
    b, thickness = case["belt"], summary["belt_section"]["thickness_m"]
    rolls = roll_cylinders(b["width"], b["pitch"], b["spans"], b["troughing_angle_deg"], b["centre_roll"], b["roll_gap"],
                           thickness)
    return Picture(Path(out) / "belt.xdmf", "belt", thickness, b["pitch"], rolls, "rolls",
                   f", roll diameter drawn {1e3 * ROLL_DIAMETER_DRAWN:.0f} mm (not modelled)")
