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

The nonlinear shell (Green-Lagrange membrane) computes the membrane state itself; there the
rule is the belt's, not a linearisation's: a compressed patch wrinkles when its compression
reaches the patch's critical force as a plate (coupler/baselines/wrinkling.py, checked on the
shell's own buckling: tests/test_wrinkling.py). A patch is a connected set of cells whose
force along the belt is compressive (beyond the floor), its length ``a`` along the belt and
width ``b`` across (developed) from the cells' extents, simply supported on its sides by the
tensioned belt around it, or free on one side where it reaches the belt's edge; the force is taken
at the plate's scale (the mean over the belt's thickness around each cell, patches at least twice
the thickness: a wrinkle is no shorter; the one-cell peak where a roll's line support ends is a
singular point of the model). Judged conservatively: the patch's peak compression against the critical force of a patch
compressed uniformly, and supports inside the patch (a roll under it) left out.
StabilityError when a patch's margin N_cr / |N| falls below 1: the belt wrinkles, which no
shell model here follows. Every run reports the margins, the roll-gap junction's first.
"""
from __future__ import annotations

import math

import numpy as np

from ...baselines.wrinkling import critical_compression
from ...errors import StabilityError

FLOOR_FRACTION = 0.01
ERROR_FRACTION = 1.0


def developed(centroid: np.ndarray, belt: dict) -> np.ndarray:
    """The signed developed coordinate s across the belt per centroid (meshes.belt_geometry: the
    fold at l_M/2 + gap/2, the wings unrolled), m."""
    c = belt["centre_roll"] / 2 + belt["roll_gap"] / 2
    ay = np.abs(centroid[:, 1])
    return np.where(ay <= c, ay, c + (ay - c) / math.cos(math.radians(belt["troughing_angle_deg"]))) * np.sign(centroid[:, 1])


def regions(centroid: np.ndarray, belt: dict) -> tuple[np.ndarray, np.ndarray]:
    """(region across, distance to the nearest idler station [m]) per cell centroid.

    Across, by the developed coordinate s of meshes.belt_geometry (the fold at
    l_M/2 + gap/2): 'centre roll', 'roll gap', 'wing', 'edge' (outside the DIN 22101
    usable width 0.9 B - 0.05 m, where no bulk lies)."""
    lM, gap = belt["centre_roll"], belt["roll_gap"]
    s = np.abs(developed(centroid, belt))
    usable = max(0.9 * belt["width"] - 0.05, lM + 2 * gap) / 2
    name = np.select([s <= lM / 2, s <= lM / 2 + gap, s <= usable], ["centre roll", "roll gap", "wing"], "edge")
    a = belt["pitch"]
    return name, np.abs(centroid[:, 0] - a * np.round(centroid[:, 0] / a))


def _where(i, mf, belt, name, dist):
    x, y, z = (float(v) for v in mf.centroid[i])
    at = "at an idler station" if dist[i] <= belt["idler_layer"] else "in the span"
    return {"x_m": x, "y_m": y, "z_m": z, "region": str(name[i]), "station_distance_m": float(dist[i]),
            "where": f"{name[i]}, {at} (x = {x:.3f} m, y = {y:+.3f} m)"}


def _component(i0: int, xy: np.ndarray, reach: float, period: float) -> np.ndarray:
    """Indices of the cells connected to cell i0 (rows of xy = (x, s)) through neighbours closer
    than ``reach``, x periodic over ``period``."""
    seen = np.zeros(len(xy), bool)
    seen[i0] = True
    front = [i0]
    while front:
        p = xy[front]
        dx = np.abs(xy[:, 0][None, :] - p[:, 0][:, None])
        dx = np.minimum(dx, period - dx)
        near = ((dx < reach) & (np.abs(xy[:, 1][None, :] - p[:, 1][:, None]) < reach)).any(axis=0) & ~seen
        seen |= near
        front = list(np.flatnonzero(near))
    return np.flatnonzero(seen)


def _circular_extent(x: np.ndarray, period: float) -> float:
    """Length of the shortest arc of a circle of ``period`` that holds every x."""
    x = np.sort(np.mod(x, period))
    gaps = np.diff(np.concatenate([x, [x[0] + period]]))
    return float(period - gaps.max())


LEVELS = (1.0, 0.8, 0.6, 0.4, 0.25, 0.1)  # of each compressed region's peak: the sets judged


def resolved(n: np.ndarray, xy: np.ndarray, area: np.ndarray, t: float, period: float) -> np.ndarray:
    """The force along the belt at the plate's scale: per cell the area-weighted mean over the cells
    within the belt's thickness t of it (along, x periodic, and across). A wrinkle is no shorter than
    about twice the thickness (plate theory ends there), so a peak on a smaller scale - the corner
    where a roll's line support ends is a singular point of the model, its one-cell peak growing with
    refinement - is not a patch that can wrinkle; the mean over its plate-sized neighbourhood is."""
    out = n.copy()
    rows = np.flatnonzero(n < 0)  # only compressed cells can lead a patch
    for k in range(0, len(rows), 256):
        i = rows[k:k + 256]
        dx = np.abs(xy[i, 0][:, None] - xy[:, 0][None, :])
        near = (np.minimum(dx, period - dx) <= t) & (np.abs(xy[i, 1][:, None] - xy[:, 1][None, :]) <= t)
        w = near * area[None, :]
        out[i] = (w @ n) / w.sum(axis=1)
    return out


def _patches(cells: np.ndarray, xy: np.ndarray, reach: float, period: float):
    """The connected components of ``cells`` (indices into xy), each an index array."""
    left = np.asarray(cells)
    while len(left):
        members = left[_component(0, xy[left], reach, period)]
        yield members
        left = np.setdiff1d(left, members, assume_unique=True)


def wrinkling(mf, belt: dict, section, n_long: np.ndarray, name: np.ndarray, limit: int = 8) -> dict:
    """The compressed patches along the belt (module doc), least margin first. A compression
    field is not uniform: for each compressed region and each level l of its peak (LEVELS), the
    connected set of cells compressed beyond l is a patch compressed by at least |l| everywhere;
    it wrinkles when |l| reaches its critical force. Per region its worst level's patch: peak force
    and where, level, length, width, free side, critical force and margin; the smallest margin;
    and the roll-gap junction's most compressive force with its region's margin."""
    N0 = mf.prestress
    c = mf.centroid
    _, dist = regions(c, belt)
    xy = np.column_stack([c[:, 0], developed(c, belt)])
    period = belt["pitch"] * belt["spans"]
    reach = 1.5 * belt["element_size"]  # neighbours: centroids of adjacent cells are closer than this
    size = np.sqrt(mf.area)
    t = float(section.thickness)
    raw, n_long = n_long, resolved(n_long, xy, mf.area, t, period)
    found = []
    for region in _patches(np.flatnonzero(n_long < -FLOOR_FRACTION * N0), xy, reach, period):
        i0 = int(region[np.argmin(n_long[region])])
        best = None
        for f in LEVELS:
            level = f * n_long[i0]
            for members in _patches(region[n_long[region] <= level], xy, reach, period):
                h = float(size[members].mean())
                a_len = min(max(_circular_extent(xy[members, 0], period) + h, 2 * t), period)
                b_wid = max(float(np.ptp(xy[members, 1])) + h, 2 * t)
                free = bool(np.abs(xy[members, 1]).max() + 1.5 * h >= belt["width"] / 2)
                ncr = critical_compression(section, a_len, b_wid, free_edge=free)
                if best is None or ncr / -level < best["margin"]:
                    best = {"level_N_per_m": float(level), "length_m": a_len, "width_m": b_wid, "free_edge": free,
                            "cells": int(len(members)), "critical_N_per_m": -ncr, "margin": ncr / -level}
        found.append({"N_per_m": float(n_long[i0]), **_where(i0, mf, belt, name, dist), **best, "region": region})
    found.sort(key=lambda p: p["margin"])
    out = {"rule": "every set of cells compressed beyond a level of its region's peak, against its critical force "
                   "as a plate (coupler/baselines/wrinkling.py)", "patches": found[:limit],
           "min_margin": found[0]["margin"] if found else None}
    gap_cells = np.flatnonzero(name == "roll gap")
    if len(gap_cells):
        j = int(gap_cells[np.argmin(raw[gap_cells])])
        hit = [p["margin"] for p in found if j in p["region"]]
        out["junction"] = {"N_per_m": float(raw[j]), "resolved_N_per_m": float(n_long[j]),
                           **_where(j, mf, belt, name, dist), "margin": hit[0] if hit else None}
    for p in found:
        del p["region"]
    return out


def assess(mf, belt: dict, section=None) -> dict:
    """The membrane state of one solution: the smallest principal force overall, along the
    belt and across it, each with its cell and region, and the verdict of the rule; with the
    belt's ``section``, the wrinkling margins of the compressed patches too."""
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
    if section is not None:
        out["wrinkling"] = wrinkling(mf, belt, section, n_long, name)
    return out


def describe(state: dict, tension: float, shell_model: str = "linear") -> str:
    a = state["along_belt"]
    head = (f"the membrane force along the belt turns compressive: {a['N_per_m']:.0f} N/m at the "
            f"{a['where']}, against the pre-tension's {state['prestress_N_per_m']:.0f} N/m (belt.tension = "
            f"{tension:g} N)")
    w = state.get("wrinkling")
    if shell_model != "linear" and w and w["patches"]:
        p = w["patches"][0]
        return (head + f"; the nonlinear shell carries it: that patch ({1e3 * p['length_m']:.0f} x "
                f"{1e3 * p['width_m']:.0f} mm) wrinkles at {p['critical_N_per_m']:.0f} N/m, margin "
                f"{p['margin']:.2f} (the smallest of {len(w['patches'])}: {w['min_margin']:.2f})")
    return head + ("; a belt creases or wrinkles there, and the linear shell, linearised about the "
                   "pre-tension, does not describe that state")


def wrinkles(state: dict, tension: float) -> str | None:
    """The message of a patch that wrinkles (margin below 1), or None."""
    w = state.get("wrinkling") or {}
    bad = [p for p in w.get("patches", []) if p["margin"] < 1]
    if not bad:
        return None
    p = min(bad, key=lambda p: p["margin"])
    side = "one side at the belt's free edge" if p["free_edge"] else "held on its four sides by the tensioned belt"
    return (f"the belt wrinkles: the membrane force along it reaches {p['N_per_m']:.0f} N/m at the {p['where']}, "
            f"beyond the {-p['critical_N_per_m']:.0f} N/m at which that compressed patch "
            f"({1e3 * p['length_m']:.0f} mm along x {1e3 * p['width_m']:.0f} mm across, {side}) buckles as a plate "
            f"of the belt's section (margin {p['margin']:.2f}; coupler/baselines/wrinkling.py). No shell model here "
            f"follows a wrinkled belt: raise belt.tension (now {tension:g} N), reduce bulk.cross_section, or choose "
            "a belt stiffer in bending ([belt_section])")


def check(mf, belt: dict, section=None) -> dict:
    """``assess``, raising StabilityError by the rule in the module doc: the linear shell's when
    strongly compressive, the nonlinear shell's (``section`` given) when a patch wrinkles."""
    linear = belt.get("shell_model", "linear") == "linear"
    state = assess(mf, belt, None if linear else section)  # the linear rule needs no patches: none per solve
    if not linear and section is not None:
        msg = wrinkles(state, belt["tension"])
        if msg:
            raise StabilityError(msg)
        return state
    if state["verdict"] == "strongly compressive":
        raise StabilityError(describe(state, belt["tension"], belt.get("shell_model", "linear")) + f". The compression exceeds "
                             f"{ERROR_FRACTION:g} x the pre-tension's membrane force: the answer would be wrong "
                             "there. Raise belt.tension (the seed's scene compresses below 8.9 kN, "
                             "docs/stability/low_tension.md), reduce bulk.cross_section, or set "
                             "belt.shell_model = 'nonlinear', which judges the compression by the belt's "
                             "wrinkling instead")
    return state
