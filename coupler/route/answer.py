"""What a designer reads of a route's design-code answer: route.csv (a row per node along both strands),
summary.json (the forces, the power, the take-up, the minimum tensions, where a limit is passed) and
route.png (tension, sag and elevation along the route), as coupler/reports/outputs.py objects for the
one writer."""
from __future__ import annotations

import math

import numpy as np

from ..baselines import analytic
from ..baselines.din22101_route import CARRYING, RETURN
from ..reports.outputs import Panel, PanelPlot, Rows
from .design import Design, elevation, roll_loads, sag_ratio

HEADER = ["position [m]", "strand", "elevation [m]", "tension DIN f [N]", "tension CEMA [N]",
          "minimum tension (sag limit) [N]", "sag ratio DIN f [-]", "sag ratio CEMA [-]",
          "centre roll load [N]", "wing roll load [N]"]


def rows(d: Design) -> Rows:
    """route.csv: the nodes in the belt's order (tail to head on the carrying strand, head to tail on
    the return; a point force gives two rows at one position, before and after it). Roll loads are
    static (VDI 2341 on the carrying sets; the return's flat roll as centre, each V roll as wing)."""
    p, c = d.din, d.cema
    out = []
    for x, s, T, Tc, Tm in zip(p.x, p.strand, p.T, c.T, p.T_min):
        centre, wing = roll_loads(d, s, x)
        out.append([f"{x:.6g}", s, f"{elevation(d, x):.6g}", f"{T:.6g}", f"{Tc:.6g}", f"{Tm:.6g}",
                    f"{sag_ratio(d, s, x, T):.5f}", f"{sag_ratio(d, s, x, Tc):.5f}", f"{centre:.5g}",
                    f"{wing:.5g}" if wing else ""])
    return Rows("route.csv", HEADER, out)


def _passed(d: Design, T, what: str) -> list[dict]:
    """The stretches of each strand where the tension ``T`` is below the sag limit's minimum."""
    p = d.din
    out = []
    for strand in (CARRYING, RETURN):
        on = p.strand == strand
        low = on & (T < p.T_min * (1.0 - 1e-9))
        if low.any():
            out.append({"strand": strand, "from_m": float(p.x[low].min()), "to_m": float(p.x[low].max()),
                        "lowest_N": float(T[low].min()), "what": what})
    return out


def _profile_summary(d: Design, prof, sums) -> dict:
    v = d.route["belt"]["speed"]
    return {"peripheral_force_N": prof.peripheral_force, "power_at_drive_pulley_W": prof.peripheral_force * v,
            "tight_side_N": prof.tight, "slack_side_N": prof.slack, "take_up_force_N": 2.0 * prof.take_up_tension,
            "take_up_governed_by": prof.governed_by,
            "lowest_tension_N": {s: float(prof.T[prof.strand == s].min()) for s in (CARRYING, RETURN)},
            "highest_tension_N": float(prof.T.max()),
            "primary_N": {s: sums.get(("primary", s), 0.0) for s in (CARRYING, RETURN)},
            "sag_limit_passed": _passed(d, prof.T, "sag")}


def summary(d: Design) -> dict:
    """summary.json's design-code part: DIN 22101's four kinds of resistance, each term, and CEMA's beside."""
    r, m, s = d.route, d.masses, d.sums
    F_H = s.get(("primary", CARRYING), 0.0) + s.get(("primary", RETURN), 0.0)
    terms = {k: v for k, v in s.items() if isinstance(k, str)}
    special = {k: v for k, v in terms.items() if k.startswith(("skirts beyond", "belt cleaners", "other"))}
    special["forward tilt"] = s.get(("tilt", CARRYING), 0.0) + s.get(("tilt", RETURN), 0.0)
    secondary = {k: v for k, v in terms.items() if k not in special}
    F_St = s.get(("gradient", CARRYING), 0.0) + s.get(("gradient", RETURN), 0.0)
    lim = r["limits"]
    rolls = [max(roll_loads(d, st, x)) for st, x in zip(d.din.strand, d.din.x)]
    judged = lim["roll_rating"]
    return {
        "route": r["route"]["name"], "description": r["route"]["description"], "source": r.path,
        "length_m": r.length, "lift_m": float(d.z_flights[-1]), "speed_m_per_s": r["belt"]["speed"],
        "masses_kg_per_m": {"q_B": m.q_B, "q_G": m.q_G, "q_RO": m.q_RO, "q_RU": m.q_RU},
        "mass_flow_kg_per_s": m.mass_flow, "capacity_t_per_h": m.mass_flow * 3.6, "volume_flow_m3_per_s":
            m.volume_flow,
        "din22101": {"f": r["resistances"]["f"], "F_H_N": F_H, "F_N_N": sum(secondary.values()),
                     "F_N_terms_N": secondary,
                     "F_St_N": F_St, "F_S_N": sum(special.values()), "F_S_terms_N": special,
                     **_profile_summary(d, d.din, s)},
        "cema": {**_profile_summary(d, d.cema, d.cema_sums), "in_table": not d.cema_notes, "notes": d.cema_notes,
                 "besides": "CEMA's classic K_x, K_y for the primary resistance only; every other force DIN's"},
        "minimum_tension_N": {"carrying": float(d.din.T_min[d.din.strand == CARRYING].max()),
                              "return": float(d.din.T_min[d.din.strand == RETURN].max()),
                              "carry_sag_ratio": lim["carry_sag_ratio"], "return_sag_ratio": lim["return_sag_ratio"]},
        "fill_of_din_cross_section": _fill(d),
        "roll_load_N": {"largest": float(max(rolls)), "rating": judged,
                        "rating_exceeded": bool(judged is not None and max(rolls) > judged)},
    }


def _fill(d: Design) -> float | None:
    """The load's cross-section over DIN 22101's theoretical one (bulk.surcharge_angle_deg given), else None."""
    r = d.route
    beta = r["bulk"]["surcharge_angle_deg"]
    if beta is None:
        return None
    idl = r["idlers"]
    A = analytic.din_cross_section(r["belt"]["width"], idl["centre_roll"], idl["troughing_angle_deg"], beta).A
    return d.masses.volume_flow / r["belt"]["speed"] / A


def plot(d: Design) -> PanelPlot:
    """route.png: tension (DIN's f, CEMA, the sag limit), sag ratio and elevation along the route."""
    p, c = d.din, d.cema
    curves, sags, styles = {}, {}, {}
    for strand, mark in ((CARRYING, "-"), (RETURN, "--")):
        on = p.strand == strand
        x = p.x[on]
        curves[f"{strand}, DIN f"] = (x, p.T[on] / 1e3)
        curves[f"{strand}, CEMA"] = (x, c.T[on] / 1e3)
        curves[f"{strand}, sag limit"] = (x, p.T_min[on] / 1e3)
        styles.update({f"{strand}, DIN f": "C0" + mark, f"{strand}, CEMA": "C1" + mark,
                       f"{strand}, sag limit": "C3" + mark})
        sags[f"{strand}, DIN f"] = (x, 100 * np.array([sag_ratio(d, strand, xi, T) for xi, T in zip(x, p.T[on])]))
    xs = np.asarray(d.x_flights)
    return PanelPlot("route.png", [Panel("belt tension [kN]", curves, styles),
                                   Panel("sag / pitch [%]", sags, {f"{CARRYING}, DIN f": "C0-",
                                                                   f"{RETURN}, DIN f": "C0--"}),
                                   Panel("elevation [m]", {"route": (xs, d.z_flights)}, {"route": "k-"})],
                     "position along the belt from the tail [m]",
                     f"{d.route['route']['name']}: design code (DIN 22101, CEMA beside)")


# ---------------------------------------------------------------------------- from the coupled cells
COUPLED_HEADER = ["tension coupled [N]", "tension coupled se [N]", "sag ratio coupled [-]", "sag ratio coupled se [-]",
                  "centre roll load coupled [N]", "centre roll load coupled se [N]", "wing roll load coupled [N]",
                  "wing roll load coupled se [N]", "main resistance coupled [N/m]", "main resistance coupled se [N/m]"]
NAMES = ("sag_ratio", "centre_roll", "wing_roll")  # the RouteCell names route.csv shows beside the tension


def _node_value(fits: dict, name: str, T: float, T_se: float):
    """(value, se) of a fitted quantity at T, the tension's own SE carried through d y/dT = -b/(T + T0)²."""
    f = fits.get(name)
    if f is None:
        return None, None
    return f(T), math.hypot(f.se_at(T), f.b / (T + f.T0) ** 2 * T_se)


def coupled_nodes(d: Design, c) -> list[dict]:
    """Per node of the coupled profile: tension, sag ratio, roll loads, main resistance per metre
    (the fit plus the idlers' K_x), each (value, se); the carrying strand before the loading point
    (empty: DIN's f there) has no cell values."""
    p, x_load = c.profile, d.route["loading"]["position"]
    out = []
    for x, s, T, se in zip(p.x, p.strand, p.T, c.tension_se):
        fits = c.carry if s == CARRYING else c.ret
        row = {"tension": (float(T), float(se))}
        cell = not (s == CARRYING and x < x_load)
        for n in NAMES:
            row[n] = _node_value(fits, n, T, se) if cell else (None, None)
        v, e = _node_value(fits, "resistance", T, se) if cell else (None, None)
        kx = c.kx[0] if s == CARRYING else c.kx[1]
        row["resistance"] = (None, None) if v is None else (v + kx, e)
        out.append(row)
    return out


def _fmt(v, spec=".6g"):
    return "" if v is None else format(v, spec)


def coupled_rows(d: Design, c) -> Rows:
    """route.csv with the coupled columns beside the design code's (the same nodes in the same order)."""
    base = rows(d)
    out = []
    for r, n in zip(base.rows, coupled_nodes(d, c)):
        cells = []
        for k in ("tension", *NAMES, "resistance"):
            v, e = n[k]
            cells += [_fmt(v), _fmt(e, ".3g")]
        out.append(r + cells)
    return Rows("route.csv", HEADER + COUPLED_HEADER, out)


def coupled_summary(d: Design, c) -> dict:
    """summary.json's 'coupled' block: the drive force and power ± SE beside DIN's and CEMA's, the take-up,
    the passes, the cells, the fits with their residuals, where the sag limit or a roll rating is passed."""
    v, p, lim = d.route["belt"]["speed"], c.profile, d.route["limits"]
    nodes = coupled_nodes(d, c)
    passed = []
    for strand, limit in ((CARRYING, lim["carry_sag_ratio"]), (RETURN, lim["return_sag_ratio"])):
        over = [(x, n["sag_ratio"][0]) for x, s, n in zip(p.x, p.strand, nodes)
                if s == strand and n["sag_ratio"][0] is not None and n["sag_ratio"][0] > limit]
        if over:
            passed.append({"strand": strand, "from_m": min(x for x, _ in over), "to_m": max(x for x, _ in over),
                           "largest_sag_ratio": max(s for _, s in over), "limit": limit})
    loads = [max(n["centre_roll"][0] or 0.0, n["wing_roll"][0] or 0.0) for n in nodes]
    rating = lim["roll_rating"]
    F, F_se = p.peripheral_force, c.peripheral_force_se
    return {
        "peripheral_force_N": F, "peripheral_force_se_N": F_se, "power_at_drive_pulley_W": F * v,
        "power_at_drive_pulley_se_W": F_se * v, "take_up_force_N": 2.0 * p.take_up_tension,
        "take_up_governed_by": p.governed_by, "tight_side_N": p.tight, "slack_side_N": p.slack,
        "peripheral_force_rubber_range_N": None if c.rubber_range is None else list(c.rubber_range),
        "power_rubber_range_W": None if c.rubber_range is None else [F_ * v for F_ in c.rubber_range],
        "rubber_range_meaning": "both strands' resistance at the ends of the rubber data's assumed range (E' 5-15 "
                                "MPa, tan delta 0.05-0.25, the carcass's loss): a systematic bound, not in the SE",
        "beside": {"din22101_f": {"f": d.route["resistances"]["f"], "peripheral_force_N": d.din.peripheral_force,
                                  "power_at_drive_pulley_W": d.din.peripheral_force * v},
                   "cema": {"peripheral_force_N": d.cema.peripheral_force,
                            "power_at_drive_pulley_W": d.cema.peripheral_force * v}},
        "lowest_tension_N": {s: float(p.T[p.strand == s].min()) for s in (CARRYING, RETURN)},
        "highest_tension_N": float(p.T.max()),
        "sag_limit_passed": passed,
        "roll_load_N": {"largest": max(loads), "rating": rating,
                        "rating_exceeded": bool(rating is not None and max(loads) > rating)},
        "idler_bearings_N_per_m": {"carrying": c.kx[0], "return": c.kx[1],
                                   "source": "CEMA's K_x (the cells do not model the idlers' bearings and seals)"},
        "fits": {"carrying": {n: f.as_dict(_UNITS.get(n, "")) for n, f in c.carry.items()},
                 "return": {n: f.as_dict(_UNITS.get(n, "")) for n, f in c.ret.items()}},
        "cells": [{"tension_N": T, "folder": folder, "load_kg_per_m": q, "converged": ok} for T, folder, q, ok in c.cells],
        "cells_not_converged_N": [T for T, _, _, ok in c.cells if ok is False],
        "passes": c.passes, "converged": c.converged, "stopped_because": c.why,
        "cell_identity": "a cell is every key of the [cells] base case (belt, section, shell model, idlers, bulk, "
                         "speed, DEM and coupling settings, seed; not its name, description or comments) with "
                         "belt.tension: one study per base content in the cells' folder, and a cell done there "
                         "is read, not rerun, by any route naming that folder",
    }


_UNITS = {"resistance": "N/m", "sag_ratio": "-", "centre_roll": "N", "wing_roll": "N", "resistance_low": "N/m",
          "resistance_high": "N/m"}


def coupled_plot(d: Design, c) -> PanelPlot:
    """route.png with the coupled answer: tension ± 2 SE, sag ratio, elevation, against DIN's and CEMA's."""
    p, q = d.din, c.profile
    nodes = coupled_nodes(d, c)
    curves, sags, styles, sag_styles = {}, {}, {}, {}
    for strand, mark in ((CARRYING, "-"), (RETURN, "--")):
        on = p.strand == strand
        x = p.x[on]
        se = c.tension_se[on]
        curves[f"{strand}, coupled"] = (x, q.T[on] / 1e3)
        curves[f"{strand}, coupled ± 2 SE"] = (np.concatenate([x, x[::-1]]),
                                               np.concatenate([q.T[on] + 2 * se, (q.T[on] - 2 * se)[::-1]]) / 1e3)
        curves[f"{strand}, DIN f"] = (x, p.T[on] / 1e3)
        curves[f"{strand}, CEMA"] = (x, d.cema.T[on] / 1e3)
        styles.update({f"{strand}, coupled": "k" + mark, f"{strand}, coupled ± 2 SE": "C7:",
                       f"{strand}, DIN f": "C0" + mark, f"{strand}, CEMA": "C1" + mark})
        sg = [(xi, n["sag_ratio"][0]) for xi, s, n in zip(p.x, p.strand, nodes) if s == strand
              and n["sag_ratio"][0] is not None]
        if sg:
            sags[f"{strand}, coupled"] = (np.array([a for a, _ in sg]), 100 * np.array([b for _, b in sg]))
            sag_styles[f"{strand}, coupled"] = "k" + mark
        sags[f"{strand}, string at DIN's T"] = (x, 100 * np.array([sag_ratio(d, strand, xi, T)
                                                                  for xi, T in zip(x, p.T[on])]))
        sag_styles[f"{strand}, string at DIN's T"] = "C0" + mark
    lim = d.route["limits"]
    for strand, key in ((CARRYING, "carry_sag_ratio"), (RETURN, "return_sag_ratio")):
        sags[f"{strand} limit"] = (np.array([0.0, d.route.length]), np.array([100 * lim[key]] * 2))
        sag_styles[f"{strand} limit"] = "C3" + (":" if strand == CARRYING else "-.")
    xs = np.asarray(d.x_flights)
    v = d.route["belt"]["speed"]
    rr = "" if c.rubber_range is None else \
        f" (rubber {c.rubber_range[0] * v / 1e3:.0f}-{c.rubber_range[1] * v / 1e3:.0f})"
    title = (f"{d.route['route']['name']}: coupled {q.peripheral_force * v / 1e3:.1f} ± "
             f"{c.peripheral_force_se * v / 1e3:.2f}{rr} kW, DIN f {p.peripheral_force * v / 1e3:.1f} kW, "
             f"CEMA {d.cema.peripheral_force * v / 1e3:.1f} kW")
    return PanelPlot("route.png", [Panel("belt tension [kN]", curves, styles),
                                   Panel("sag / pitch [%]", sags, sag_styles),
                                   Panel("elevation [m]", {"route": (xs, d.z_flights)}, {"route": "k-"})],
                     "position along the belt from the tail [m]", title)
