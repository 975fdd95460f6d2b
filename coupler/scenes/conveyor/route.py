"""What a route (coupler/route/) reads of a conveyor cell: the carrying strand's quantities of one
finished run's summary.json, each with its standard error; the return strand's by the FE belt alone
(its own weight on flat return idlers, no DEM); and whether a cell's case is the route's conveyor.

The route's words (coupler/scenes/__init__.py RouteCell) and what they are here:
- ``resistance`` [N/m]: the carrying strand's main resistance per metre as the run sums it
  (indentation by the middle station's rolls, belt flexure, bulk flexure; not the idlers' bearings
  and seals), ± the SE of that sum;
- ``sag_ratio`` [-]: the mid-span sag on the centre line over the pitch;
- ``centre_roll``, ``wing_roll`` [N]: the radial load on one roll of the middle station (its two
  bearings' Table 1 loads added; the wing roll the mean of the two wings). The SE of a sum is taken
  as the sum of the SEs: the two bearings of a roll move together (an upper bound);
- ``resistance_low``, ``resistance_high`` [N/m]: the resistance at the ends of the rubber data's
  assumed range (E' 5-15 MPa, tan delta 0.05-0.25, the carcass's loss; energy.py), no SE:
  a systematic bound, not a statistical error.
"""
from __future__ import annotations

import math

import numpy as np

from ...errors import CaseError
from .report import idler_rolls, mid_sag

CARRY_NAMES = ("resistance", "sag_ratio", "centre_roll", "wing_roll", "resistance_low", "resistance_high")


def carrying(s: dict, pitch: float) -> dict:
    """{name: (value, se)} of a done run's summary.json (CARRY_NAMES; se None where the run has none);
    ``pitch`` the cell's idler pitch [m]."""
    mr, m = s.get("main_resistance") or {}, s.get("metrics") or {}
    F, se = s.get("bearing_loads_middle_station_N") or {}, s.get("bearing_loads_middle_station_se_N") or {}

    def add(keys, scale=1.0):
        if any(F.get(k) is None for k in keys):
            return None, None
        v = scale * sum(F[k] for k in keys)
        e = scale * sum(se[k] for k in keys) if all(se.get(k) is not None for k in keys) else None
        return v, e
    sag, sag_se = m.get("sag_mid_span_m"), m.get("sag_mid_span_se_m")
    return {"resistance": (mr.get("sum_N_per_m"), mr.get("sum_se_N_per_m")),
            "sag_ratio": (None if sag is None or not pitch else sag / pitch,
                          None if sag_se is None or not pitch else sag_se / pitch),
            "centre_roll": add(("Fr2a", "Fr2b")),
            "wing_roll": add(("Fr1a", "Fr1b", "Fr3a", "Fr3b"), 0.5),
            "resistance_low": ((mr.get("sum_rubber_range_N_per_m") or [None])[0], None),
            "resistance_high": ((mr.get("sum_rubber_range_N_per_m") or [None, None])[1], None)}


def load_per_metre(s: dict) -> float | None:
    """The bulk the run carried [kg/m] (its last window), for the route to set beside its own q_G."""
    return (s.get("main_resistance") or {}).get("q_G_bulk_kg_per_m")


def mismatches(case, want: dict) -> list[str]:
    """What of the route's conveyor ``want`` (width, carry_pitch, troughing_angle_deg, centre_roll,
    roll_diameter [m, °], belt_mass_per_length [kg/m], speed [m/s], bulk_density [kg/m³],
    load_cross_section [m²]) the cell's case has otherwise, one phrase each ('belt.pitch = 1.2, the
    route 1.0'). Equal to 1e-6 relative: the same number written twice."""
    b, m = case["belt"], case["bulk"]
    have = {"width": ("belt.width", b["width"]), "carry_pitch": ("belt.pitch", b["pitch"]),
            "troughing_angle_deg": ("belt.troughing_angle_deg", b["troughing_angle_deg"]),
            "centre_roll": ("belt.centre_roll", b["centre_roll"]),
            "roll_diameter": ("belt.roll_diameter", b["roll_diameter"]),
            "belt_mass_per_length": ("belt.mass_per_area x belt.width", b["mass_per_area"] * b["width"]),
            "speed": ("belt.speed", b["speed"]), "bulk_density": ("bulk.bulk_density", m["bulk_density"]),
            "load_cross_section": ("bulk.cross_section", m["cross_section"])}
    out = []
    for k, v in want.items():
        key, got = have[k]
        if not math.isclose(got, v, rel_tol=1e-6):
            out.append(f"{key} = {got:g}, the route {v:g}")
    return out


def return_strand(case, pitch: float, tensions, build_model, workdir=None) -> list[dict]:
    """The empty belt on flat return idlers at ``pitch`` [m] and each of ``tensions`` [N], by the FE belt
    alone (``build_model``: the scene's) under its own weight (no DEM: nothing lies on the return strand):
    the cell's belt and section, troughing 0 (the three rolls laid flat: a flat return roll with two
    gaps), one periodic span (the load is uniform: every span alike; two spans give the same sag to
    4e-4), the linear belt: the empty belt's sag (0.6 % at 14 kN over 3 m) is far inside its measured
    range (3.3 %), and the 'nonlinear' belt on one periodic span would hold the span's length and
    stretch (0.42 % instead of 0.62 % there), which a belt fed by its take-up does not. Per tension {name: (value, None)}: the
    resistance per metre (indentation of the roll's cover and belt flexure, the cell's rubber data: on
    the return the top cover meets the rolls, taken as the bottom's), the sag ratio, the load on the
    flat roll ('centre_roll') and 'wing_roll' None. Deterministic: no standard errors."""
    from .energy import LOSS_FACTOR_RANGE, STORAGE_MODULUS_RANGE, MainResistance

    out = []
    for T in tensions:
        c = case.replace(belt={"pitch": float(pitch), "troughing_angle_deg": 0.0, "spans": 1, "tension": float(T),
                               "shell_model": "linear"})
        bm, model = build_model(c, workdir)
        try:
            sol = model.solve(np.zeros_like(bm.mesh.nodes), self_weight=True)
            mr = MainResistance(c, bm, model)
            parts = mr.fe_parts(sol)
            if "indentation_N_per_m" not in parts or "belt_flexure_N_per_m" not in parts:
                raise CaseError(case.source, "belt_section", None, "the covers' thickness, storage modulus and "
                                "loss factors (the return strand's resistance needs them)", "none of them")
            roll = float(sum(sol.reactions[r.nodes, 2].sum() for r in idler_rolls(bm)))
            # the rubber data's range as the cell's summary has it (conveyor_energy.MainResistance.block)
            ind = [mr._indentation(sol, E, td)[0] / pitch for E in STORAGE_MODULUS_RANGE for td in LOSS_FACTOR_RANGE]
            bf = [mr._flexure(sol, td, w, False)["per_metre_N_per_m"] for td in LOSS_FACTOR_RANGE for w in (0, 2)]
            out.append({"resistance": (parts["indentation_N_per_m"] + parts["belt_flexure_N_per_m"], None),
                        "resistance_low": (min(ind) + min(bf), None), "resistance_high": (max(ind) + max(bf), None),
                        "sag_ratio": (mid_sag(bm.mesh, sol.u, pitch) / pitch, None),
                        "centre_roll": (roll, None), "wing_roll": (None, None)})
        finally:
            model.close()
    return out
