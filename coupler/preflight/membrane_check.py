"""Membrane compression of a troughed belt: where the shell's membrane force turns compressive.

The linear shell carries the pre-tension as a membrane prestress N0 = T / B along the belt
and adds the increment of the solve (``ShellModel.membrane_forces``). At low tension the
load's own membrane forces (the trough acting as a folded plate between idlers) exceed N0:
over the roll gap next to an idler (hogging) and at the wing edges in mid-span (sagging)
the force along the belt turns compressive; a real belt creases or wrinkles there, and the
model, linearised about N0 e1 (x) e1, no longer describes the membrane state it computes.

Rule (measured on the seed's scene, docs/stability/low_tension.md):
  * per cell, the principal membrane force acting along the belt (its direction within 45 deg
    of the belt axis): the take-up tension controls it;
  * warning when its minimum is below -FLOOR_FRACTION x N0 (compression smaller than that is
    read as zero);
  * StabilityError when it is below -ERROR_FRACTION x N0: the membrane force there is off the
    prestress the model is linearised about by twice that prestress.
Transverse compression (the principal force across the belt) is recorded, not judged: the
wing rolls of a three-roll set push the wings inward at every station, at every tension
(-2 kN/m at the seed's 10 kN), where the belt lies on the rolls.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import StabilityError

FLOOR_FRACTION = 0.01
ERROR_FRACTION = 1.0


def regions(centroid: np.ndarray, belt: dict) -> tuple[np.ndarray, np.ndarray]:
    """(region across, distance to the nearest idler station [m]) per cell centroid.

    Across, by the developed coordinate s of meshes.belt_geometry (the fold at
    l_M/2 + gap/2): 'centre roll', 'roll gap', 'wing', 'edge' (outside the DIN 22101
    usable width 0.9 B - 0.05 m, where no bulk lies)."""
    lM, gap, lam = belt["centre_roll"], belt["roll_gap"], math.radians(belt["troughing_angle_deg"])
    c = lM / 2 + gap / 2
    ay = np.abs(centroid[:, 1])
    s = np.where(ay <= c, ay, c + (ay - c) / math.cos(lam))
    usable = max(0.9 * belt["width"] - 0.05, lM + 2 * gap) / 2
    name = np.select([s <= lM / 2, s <= lM / 2 + gap, s <= usable], ["centre roll", "roll gap", "wing"], "edge")
    a = belt["pitch"]
    return name, np.abs(centroid[:, 0] - a * np.round(centroid[:, 0] / a))


def _where(i, mf, belt, name, dist):
    x, y, z = (float(v) for v in mf.centroid[i])
    at = "at an idler station" if dist[i] <= belt["idler_layer"] else "in the span"
    return {"x_m": x, "y_m": y, "z_m": z, "region": str(name[i]), "station_distance_m": float(dist[i]),
            "where": f"{name[i]}, {at} (x = {x:.3f} m, y = {y:+.3f} m)"}


def assess(mf, belt: dict) -> dict:
    """The membrane state of one solution: the smallest principal force overall, along the
    belt and across it, each with its cell and region, and the verdict of the rule."""
    along = np.abs(mf.angle_min) <= math.pi / 4  # n_min acts along the belt
    n_long = np.where(along, mf.n_min, mf.n_max)
    n_trans = np.where(along, mf.n_max, mf.n_min)
    name, dist = regions(mf.centroid, belt)
    N0 = mf.prestress
    out = {"prestress_N_per_m": N0, "floor_N_per_m": FLOOR_FRACTION * N0,
           "error_below_N_per_m": -ERROR_FRACTION * N0}
    for key, n in (("min_principal", mf.n_min), ("along_belt", n_long), ("across_belt", n_trans)):
        i = int(np.argmin(n))
        out[key] = {"N_per_m": float(n[i]), **_where(i, mf, belt, name, dist)}
    low = out["along_belt"]["N_per_m"]
    out["verdict"] = ("strongly compressive" if low < -ERROR_FRACTION * N0 else
                      "compressive" if low < -FLOOR_FRACTION * N0 else "tension")
    return out


def describe(state: dict, tension: float, shell_model: str = "linear") -> str:
    a = state["along_belt"]
    which = ("the linear shell, linearised about the pre-tension," if shell_model == "linear" else
             "the nonlinear shell, which has no wrinkling model,")
    return (f"the membrane force along the belt turns compressive: {a['N_per_m']:.0f} N/m at the "
            f"{a['where']}, against the pre-tension's {state['prestress_N_per_m']:.0f} N/m (belt.tension = "
            f"{tension:g} N); a belt creases or wrinkles there, and {which} does not describe that state")


def check(mf, belt: dict) -> dict:
    """``assess``, raising StabilityError when strongly compressive (the rule in the module doc)."""
    state = assess(mf, belt)
    if state["verdict"] == "strongly compressive":
        raise StabilityError(describe(state, belt["tension"], belt.get("shell_model", "linear")) + f". The compression exceeds "
                             f"{ERROR_FRACTION:g} x the pre-tension's membrane force: the answer would be wrong "
                             "there. Raise belt.tension (the seed's scene compresses below 8.9 kN, "
                             "docs/stability/low_tension.md) or reduce bulk.cross_section")
    return state
