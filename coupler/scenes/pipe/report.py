"""The pipe conveyor's outputs and report: the contact force of every roll of every station
(empty and loaded, with the loaded window's standard errors), vertical equilibrium per pitch,
left/right symmetry, rolls that carry nothing, the sag, the cross-section's ovality and the
overlap's opening at mid-span; summary.json metrics, roll_forces.csv, pipe.txt, plots and the
ParaView files; the picture (rolls as cylinders)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from adapters.interfaces import G

from ...reports.outputs import HistoryPlot, LinePlot, Table, Text
from .. import Picture
from ..poured_bed import shell_files
from . import dem as pipe_dem
from .mesh import mesh_of, roll_nodes, twist_hold

# A roll whose contact force is below this share of the station's mean carries nothing: the
# contact solve sets a lifted roll's force to zero exactly, round-off stays far below.
UNLOADED_SHARE = 1e-6
SYMMETRY_SIGMAS = 2.0  # a left/right difference within 2 standard errors is symmetric within the noise


def stations(pm) -> list[int]:
    """The cell's physical stations: 0 is the seam (the FE stations 0 and n_spans, two halves of one)."""
    return list(range(pm.n_spans))


def _physical(pm, station: int) -> int:
    return 0 if station == pm.n_spans else station


def mirror_pairs(pm) -> list[tuple[int, int]]:
    """Roll indices (k, j) of one station mirrored about the vertical plane y = 0 (angle theta to
    pi - theta); none when the hexagon is turned off that symmetry."""
    ang = {r.index: r.angle for r in pm.rolls if r.station == 0}
    out = []
    for k, a in ang.items():
        for j, b in ang.items():
            if j > k and abs(np.angle(np.exp(1j * (math.pi - a - b)))) < 1e-9:
                out.append((k, j))
    return out


def bottom_line(pm) -> np.ndarray:
    """Nodes of the generatrix lowest at x = 0 (the belt's bottom line), sorted by x."""
    X = pm.mesh.nodes
    row0 = np.flatnonzero(np.abs(X[:, 0]) < 1e-12)
    psi0 = pm.node_psi[row0[np.argmin(X[row0, 2])]]
    idx = np.flatnonzero(np.abs(pm.node_psi - psi0) < 1e-12)
    return idx[np.argsort(X[idx, 0])]


def mid_row(pm) -> np.ndarray:
    """Nodes of the row nearest the first mid-span, outer overlap layer left out (it lies on the inner one)."""
    X = pm.mesh.nodes
    xs = np.unique(X[:, 0])
    x0 = xs[np.argmin(np.abs(xs - pm.pitch / 2))]
    idx = np.flatnonzero(X[:, 0] == x0)
    return np.setdiff1d(idx, pm.overlap_pairs[:, 1]) if len(pm.overlap_pairs) else idx


def outputs(pm, sol) -> dict:
    """Everything the report reads of one solution (SI units)."""
    R = sol.reactions
    rolls = []
    for r, (nodes, _) in zip(pm.rolls, roll_nodes(pm)):
        f = R[nodes].sum(axis=0)  # the force of the roll on the belt
        rolls.append({"station": _physical(pm, r.station), "fe_station": r.station, "index": r.index,
                      "angle_deg": math.degrees(r.angle), "contact_N": float(f @ r.normal),
                      "friction_N": float(f @ r.axis), "force_N": [float(v) for v in f],
                      "nodes_in_contact": int(np.sum(np.abs(R[nodes] @ r.normal) > 0.0))})
    contact = {}
    for x in rolls:
        key = f"s{x['station']}_r{x['index']}"
        contact[key] = contact.get(key, 0.0) + x["contact_N"]
    vertical = {f"station_{s}": float(sum(x["force_N"][2] for x in rolls if x["station"] == s)) for s in stations(pm)}
    vertical["cell"] = float(sum(vertical.values()))
    bl = bottom_line(pm)
    X = pm.mesh.nodes
    at = lambda x: bl[np.argmin(np.abs(X[bl, 0] - x))]  # noqa: E731
    sag = float(sol.u[at(0.0), 2] - sol.u[at(pm.pitch / 2), 2])
    mid = mid_row(pm)
    P = X[mid] + sol.u[mid]
    d_h, d_v = float(np.ptp(P[:, 1])), float(np.ptp(P[:, 2]))
    hold = twist_hold(pm)  # with frictionless rolls: the moment that would turn the pipe about its axis
    out = {"contact_N": contact, "vertical_N": vertical, "sag_mid_m": sag,
           "diameter_horizontal_mid_m": d_h, "diameter_vertical_mid_m": d_v,
           "ovality_mid": (d_h - d_v) / (2 * pm.radius), "rolls": rolls,
           "twist_hold_moment_Nm": float(np.cross(X[hold], R[hold])[0])}
    if len(pm.overlap_pairs):
        a, b = pm.overlap_pairs[:, 0], pm.overlap_pairs[:, 1]
        opening = np.einsum("ij,ij->i", sol.u[b] - sol.u[a], pm.pair_normal)
        out["overlap_opening_max_m"] = float(opening.max())
        out["overlap_opening_mid_max_m"] = float(opening[np.isin(a, mid)].max()) if np.isin(a, mid).any() else 0.0
    for k, j in mirror_pairs(pm):
        for s in stations(pm):
            out.setdefault("mirror_difference_N", {})[f"s{s}_r{k}-r{j}"] = contact[f"s{s}_r{k}"] - contact[f"s{s}_r{j}"]
    return out


def flat(o: dict) -> dict:
    """The scalar outputs (one per-sample series each): contact forces, vertical loads, sag, ovality."""
    out = {f"contact_{k}_N": v for k, v in o["contact_N"].items()}
    out.update({f"vertical_{k}_N": v for k, v in o["vertical_N"].items()})
    out.update({f"mirror_{k}_N": v for k, v in o.get("mirror_difference_N", {}).items()})
    out.update({k: o[k] for k in ("sag_mid_m", "ovality_mid", "overlap_opening_mid_max_m", "twist_hold_moment_Nm")
                if k in o})
    return out


def unloaded(o: dict) -> list[str]:
    """The rolls that carry nothing (risk of the pipe turning), named 'station s, roll k'."""
    c = o["contact_N"]
    scale = max(1.0, float(np.mean(np.abs(list(c.values())))))
    return [f"station {k.split('_')[0][1:]}, roll {k.split('_r')[1]}" for k, v in c.items() if v <= UNLOADED_SHARE * scale]


def roll_line(o: dict) -> str:
    s0 = {k: v for k, v in o["contact_N"].items() if k.startswith("s0_")}
    forces = ", ".join(f"{v:.0f}" for _, v in sorted(s0.items(), key=lambda kv: int(kv[0].split("_r")[1])))
    none = unloaded(o)
    return (f"roll contact forces at the seam station {forces} N, sag {1e3 * o['sag_mid_m']:.2f} mm, ovality "
            f"{100 * o['ovality_mid']:.2f} %" + (f"; carrying nothing: {'; '.join(none)}" if none else ""))


def report(case, summary, pm, model, res, empty, parts, unc) -> list:
    """The metrics into summary; returns the result files (coupler/reports/outputs.py objects) in the
    order they are written."""
    se = (unc or {}).get("se", {})
    m = case["bulk"]
    sol = res.solution
    loaded = outputs(pm, sol)
    n = res.history[-1]["particles"]
    bulk_w = n * m["density"] * pipe_dem.particle_volume(m) * G
    belt_w = float(-model.weight[2])
    wall_w = float(-res.facet_forces.mean[:, 2].sum())
    per = pm.n_spans
    rolls_v = loaded["vertical_N"]["cell"]
    balance = (rolls_v - belt_w - bulk_w) / (belt_w + bulk_w)
    sym = {}
    for k, v in loaded.get("mirror_difference_N", {}).items():
        e = se.get(f"mirror_{k}_N")
        sym[k] = {"difference_N": v, "difference_se_N": e,
                  "symmetric_within_noise": bool(e is not None and abs(v) <= SYMMETRY_SIGMAS * e)}
    summary["loaded"] = loaded
    summary["metrics"] = {
        "roll_contact_N": loaded["contact_N"], "roll_contact_se_N": {k: se.get(f"contact_{k}_N") for k in loaded["contact_N"]},
        "roll_contact_empty_N": summary["empty"]["contact_N"],
        "vertical_roll_load_per_pitch_N": rolls_v / per, "belt_weight_per_pitch_N": belt_w / per,
        "bulk_weight_per_pitch_N": bulk_w / per, "wall_load_per_pitch_N": wall_w / per,
        "vertical_balance_error": balance,
        # one window's mean of the wall force is a statistic: the balance's standard error from the samples
        "vertical_balance_error_se": (se.get("vertical_cell_N") / (belt_w + bulk_w)) if se.get("vertical_cell_N") is not None
        else None,
        # the FE's own balance: roll forces against the loads it was given (belt weight + the wall's nodal forces)
        "fe_balance_error": (rolls_v - belt_w - float(-res.nodal_forces[:, 2].sum())) / (belt_w + wall_w),
        "vertical_per_station_N": {k: v for k, v in loaded["vertical_N"].items() if k != "cell"},
        "vertical_per_station_expected_N": (belt_w + bulk_w) / per,
        "symmetry": sym, "rolls_carrying_nothing_loaded": unloaded(loaded),
        "rolls_carrying_nothing_empty": unloaded(summary["empty"]),
        "sag_mid_m": loaded["sag_mid_m"], "sag_mid_se_m": se.get("sag_mid_m"), "sag_empty_m": summary["empty"]["sag_mid_m"],
        "ovality_mid": loaded["ovality_mid"], "ovality_mid_se": se.get("ovality_mid"),
        # frictionless rolls (the running belt): the moment about the pipe's axis that would turn it, held at one node
        "twist_hold_moment_Nm": loaded["twist_hold_moment_Nm"], "twist_hold_moment_se_Nm": se.get("twist_hold_moment_Nm"),
        "twist_hold_moment_empty_Nm": summary["empty"]["twist_hold_moment_Nm"],
        "ovality_empty": summary["empty"]["ovality_mid"],
        "overlap_opening_mid_max_m": loaded.get("overlap_opening_mid_max_m"),
        "fill_ratio_in_pipe": pipe_dem.fill_ratio_of(case, n), "fill_ratio_asked": m["fill_ratio"],
        "bulk_mass_per_metre_kg": n * m["density"] * pipe_dem.particle_volume(m) / pipe_dem.period(case),
    }
    mf = model.membrane_forces(sol)
    summary["metrics"]["membrane_forces"] = {"n11_min_N_per_m": float(mf.N[:, 0].min()),
                                             "n_min_N_per_m": float(mf.n_min.min()), "prestress_N_per_m": mf.prestress}
    angle = {f"s{r['station']}_r{r['index']}": r["angle_deg"] for r in loaded["rolls"]}
    files = [roll_table("roll_forces.csv", summary["metrics"], angle),
             Text("pipe.txt", text(case, summary))]
    if case["output"]["plots"]:
        files += [roll_plot("roll_forces.png", pm, summary["empty"], loaded, summary["metrics"]["roll_contact_se_N"]),
                  HistoryPlot("convergence.png", res.history, "sag_mid_m", "mid-span sag [mm]")]
    return files + shell_files(case, pm.mesh, model, res, parts)


def roll_table(file, metrics, angle) -> Table:
    """roll_forces.csv from the metrics (one run's, or the mean of independent beds'); ``angle``: 's<station>_r<roll>'
    -> the roll's contact angle [degree]."""
    loaded, empty, se = metrics["roll_contact_N"], metrics["roll_contact_empty_N"], metrics["roll_contact_se_N"]
    keys = sorted(loaded, key=lambda k: (int(k.split("_")[0][1:]), int(k.split("_r")[1])))
    return Table(file, {"station": [int(k.split("_")[0][1:]) for k in keys], "roll": [int(k.split("_r")[1]) for k in keys],
                        "angle": [angle[k] for k in keys], "empty": [empty[k] for k in keys],
                        "loaded": [loaded[k] for k in keys],
                        "loaded_se": [np.nan if se.get(k) is None else se[k] for k in keys]},
                 {"angle": "degree", "empty": "N", "loaded": "N", "loaded_se": "N"})


def bed_files(case, summary) -> list:
    """roll_forces.csv and pipe.txt again from the combined summary of independent beds (the mean over the beds,
    the standard errors with their scatter: coupler/reports/bed_report.py)."""
    pm = mesh_of(case, coarse=True)
    angle = {f"s{_physical(pm, r.station)}_r{r.index}": math.degrees(r.angle) for r in pm.rolls}
    return [roll_table("roll_forces.csv", summary["metrics"], angle), Text("pipe.txt", text(case, summary))]


def roll_plot(file, pm, empty, loaded, se) -> LinePlot:
    idx = sorted({r.index for r in pm.rolls})
    ang = [next(math.degrees(r.angle) for r in pm.rolls if r.index == k) for k in idx]
    curves, bands = {}, {}
    for s in stations(pm):
        keys = [f"s{s}_r{k}" for k in idx]
        curves[f"station {s} empty"] = np.array([empty["contact_N"][k] for k in keys])
        curves[f"station {s} loaded"] = np.array([loaded["contact_N"][k] for k in keys])
        bands[f"station {s} loaded"] = 2 * np.array([se.get(k) or 0.0 for k in keys])
    return LinePlot(file, np.array(ang), curves, "roll contact angle [degree] (-90 = bottom)", "contact force [N]",
                    "roll contact forces (band: 2 standard errors)",
                    styles={k: "o--" if "empty" in k else "o-" for k in curves}, bands=bands)


def text(case, summary) -> str:
    mt = summary["metrics"]
    lines = [f"{case['case']['name']}: pipe D = {1e3 * case['pipe']['diameter']:g} mm, overlap model "
             f"'{case['pipe']['overlap_model']}', fill {100 * mt['fill_ratio_in_pipe']:.1f} % "
             f"(asked {100 * mt['fill_ratio_asked']:g} %)", "",
             "roll contact forces [N]: empty | loaded +- 1 standard error"]
    se = mt["roll_contact_se_N"]
    for k, v in mt["roll_contact_N"].items():
        e = se.get(k)
        lines.append(f"  {k}: {mt['roll_contact_empty_N'][k]:9.2f} | {v:9.2f}" + ("" if e is None else f" +- {e:.2f}"))
    lines += ["", f"vertical equilibrium per pitch: rolls {mt['vertical_roll_load_per_pitch_N']:.2f} N against belt "
              f"{mt['belt_weight_per_pitch_N']:.2f} N + bulk {mt['bulk_weight_per_pitch_N']:.2f} N: error "
              f"{100 * mt['vertical_balance_error']:+.3f} % (the DEM wall carried {mt['wall_load_per_pitch_N']:.2f} N; "
              f"the FE's rolls against its loads {100 * mt['fe_balance_error']:+.3f} %)"]
    for k, v in mt["symmetry"].items():
        e = v["difference_se_N"]
        lines.append(f"left/right {k}: {v['difference_N']:+.2f} N" + ("" if e is None else
                     f" +- {e:.2f} ({'within' if abs(v['difference_N']) <= SYMMETRY_SIGMAS * e else 'outside'} "
                     f"{SYMMETRY_SIGMAS:g} standard errors)"))
    for what in ("empty", "loaded"):
        none = mt[f"rolls_carrying_nothing_{what}"]
        lines.append(f"rolls carrying nothing ({what}): " + ("; ".join(none) if none else "none"))
    lines += [f"sag at mid-span (bottom line): empty {1e3 * mt['sag_empty_m']:.3f} mm, loaded {1e3 * mt['sag_mid_m']:.3f} mm",
              f"ovality at mid-span (horizontal - vertical diameter) / D: empty {100 * mt['ovality_empty']:.3f} %, "
              f"loaded {100 * mt['ovality_mid']:.3f} %"]
    if not case["pipe"]["roll_friction"]:
        e = mt.get("twist_hold_moment_se_Nm")
        lines.append(f"moment about the pipe's axis, held at one node (frictionless rolls: what would turn the pipe): "
                     f"empty {mt['twist_hold_moment_empty_Nm']:+.3f} N m, loaded {mt['twist_hold_moment_Nm']:+.3f} N m"
                     + ("" if e is None else f" +- {e:.3f}"))
    beds = summary.get("beds") or {}
    if beds.get("outputs"):
        lines += ["", f"independent beds: {beds['combined']} combined (seeds "
                  + ", ".join(str(beds["seeds"][i]) for i in beds["done"]) + "); value = mean over the beds, s = their "
                  "standard deviation, window = the beds' own window error, SE = max(s, window) / sqrt(N)"]
        g = lambda v: "-" if v is None else f"{v:.3g}"  # noqa: E731
        for path, o in beds["outputs"].items():
            lines.append(f"  {path}: {o['mean']:.6g}  s {g(o['between_bed_sd'])}  window {g(o['within_window_se'])}  "
                         f"SE {g(o['se'])}")
    return "\n".join(lines)


def picture(case, summary, out) -> Picture:
    """The rendered scene: the tube over its rolls, drawn as cylinders between their bearings."""
    pm = mesh_of(case, coarse=True)
    R = case["pipe"]["roll_diameter"] / 2
    rolls = [(np.asarray(r.bearing_a, float), np.asarray(r.bearing_b, float), R) for r in pm.rolls]
    return Picture(Path(out) / "belt.xdmf", "belt", summary["belt_section"]["thickness_m"], case["pipe"]["pitch"],
                   rolls, "rolls")


def study_outputs(s: dict) -> list:
    """A pipe run's headline numbers for a study (coupler/study/): the sag and ovality at mid-span,
    the vertical roll load per pitch, and every roll's contact force with its SE (the rolls as the run
    names them: station s, roll r)."""
    from .. import StudyOutput

    m = s.get("metrics") or {}
    roll, rse = m.get("roll_contact_N") or {}, m.get("roll_contact_se_N") or {}
    out = [StudyOutput("sag_mid", "m", m.get("sag_mid_m"), m.get("sag_mid_se_m"), True, "mid-span sag [mm]", 1e3, 2,
                       headline=True),
           StudyOutput("ovality_mid", "-", m.get("ovality_mid"), m.get("ovality_mid_se"), True, "ovality at mid-span [-]",
                       1.0, 4),
           StudyOutput("vertical_roll_load_per_pitch", "N", m.get("vertical_roll_load_per_pitch_N"),
                       chart="vertical roll load per pitch [N]", decimals=1, headline=True)]
    for k in sorted(roll):
        station = k.split("_")[0].lstrip("s")
        out.append(StudyOutput(f"roll_contact_{k}", "N", roll[k], rse.get(k), True,
                               f"roll contact force, station {station} [N]", 1.0, 1))
    return out
