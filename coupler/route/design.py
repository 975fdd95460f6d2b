"""The design-code answer along a route: DIN 22101's tension profile with its f (and ISO 5048's C),
CEMA's classic factors beside it, the minimum tensions of the sag limits, the drive force and power,
the take-up force, sag and static roll loads (VDI 2341) along both strands.

Where each force acts along the belt (the totals do not depend on it, the profile does):
- primary and gradient resistances along their flights (the carrying strand empty before the
  loading point), forward tilt along the tilted stretch;
- the loading point's acceleration, its skirts (in and beyond the acceleration zone: the skirts
  run a few metres, drawn as one point) and, in ISO 5048's form, the whole (C − 1) F_H at the
  loading point, where most of it arises;
- belt wrap and pulley bearings half at the tail, half at the head pulley; cleaners on the return
  strand just past the head; any other special resistance at the head of the carrying strand.
CEMA's profile changes only the primary resistance (K_x, K_y at each flight's mean DIN tension on the
carrying strand, its 0.015 W_b on the return); every other force is DIN's, so the two differ by
what the friction factors say. The formulas: coupler/baselines/din22101_resistances.py, the loop:
coupler/baselines/din22101_route.py.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adapters.interfaces import G

from ..baselines import analytic, cema
from ..baselines import din22101_resistances as din
from ..baselines.din22101_route import CARRYING, RETURN, Piece, PointForce, Profile, resistance_sums, tension_profile
from .load import Route

STEPS = 40  # nodes at least per strand: the profile is exact at any count, the table reads better


@dataclass(frozen=True)
class Masses:
    """Per metre of belt [kg/m] and the flows."""
    q_B: float
    q_G: float
    q_RO: float
    q_RU: float
    mass_flow: float  # kg/s
    volume_flow: float  # m³/s


@dataclass(frozen=True)
class Design:
    route: Route
    masses: Masses
    x_flights: np.ndarray  # route positions of the flights' ends [m], from 0
    z_flights: np.ndarray  # their elevations [m]
    din: Profile
    cema: Profile
    sums: dict  # resistance_sums of DIN's forces
    cema_sums: dict
    cema_notes: list  # where CEMA's table was left


def masses(r: Route) -> Masses:
    belt, bulk, idl = r["belt"], r["bulk"], r["idlers"]
    q_B = belt["mass_per_length"] if belt["mass_per_length"] is not None else belt["mass_per_area"] * belt["width"]
    rho, v = bulk["bulk_density"], belt["speed"]
    Q_m = bulk["capacity_t_per_h"] / 3.6 if bulk["capacity_t_per_h"] is not None else bulk["cross_section"] * v * rho
    return Masses(q_B, Q_m / v, idl["carry_rotating_mass"] / idl["carry_pitch"],
                  idl["return_rotating_mass"] / idl["return_pitch"], Q_m, Q_m / rho)


def flight_geometry(r: Route) -> tuple[np.ndarray, np.ndarray, list[float]]:
    """Ends of the flights along the belt [m], their elevations [m] and each flight's angle [°]."""
    x, z, angles = [0.0], [0.0], []
    for f in r.flights:
        if f["lift"] is not None:
            a = math.degrees(math.asin(f["lift"] / f["length"]))
        else:
            a = f["angle_deg"] or 0.0
        angles.append(a)
        x.append(x[-1] + f["length"])
        z.append(z[-1] + f["length"] * math.sin(math.radians(a)))
    return np.array(x), np.array(z), angles


def _stretches(r: Route, x_ends, breaks):
    """(flight index, x0, x1) of the stretches between the flights' ends and the extra ``breaks``,
    each at most 1/STEPS of the route long."""
    L = float(x_ends[-1])
    cuts = sorted({float(c) for c in (*x_ends, *breaks, *np.linspace(0.0, L, STEPS + 1)) if 0.0 <= c <= L})
    out = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        i = min(int(np.searchsorted(x_ends, 0.5 * (a + b)) - 1), len(r.flights) - 1)
        out.append((i, a, b))
    return out


def din_pieces(r: Route, m: Masses, primary_carry=None, primary_return=None):
    """The pieces of both strands. ``primary_carry(i, q_G, x0, x1)``, ``primary_return(i, x0, x1)``: the
    primary resistance per metre of flight i over the stretch x0..x1 [N/m] (default DIN's f; CEMA's for
    its profile; the coupled cells' at the stretch's tension, coupler/route/coupled.py)."""
    idl, sp, res = r["idlers"], r["special"], r["resistances"]
    x_ends, _, angles = flight_geometry(r)
    L = float(x_ends[-1])
    x_load = r["loading"]["position"]
    tilt_end = L if sp["tilt_length"] is None else sp["tilt_length"]
    f_of = [fl["f"] if fl["f"] is not None else res["f"] for fl in r.flights]
    if primary_carry is None:
        def primary_carry(i, q_G, *_):
            return din.primary_per_metre(f_of[i], m.q_RO, m.q_B, q_G, angles[i])
    if primary_return is None:
        def primary_return(i, *_):
            return din.primary_per_metre(f_of[i], m.q_RU, m.q_B, 0.0, angles[i])
    pieces = []
    for i, a, b in _stretches(r, x_ends, (x_load, tilt_end)):
        q_G = m.q_G if a >= x_load else 0.0
        d = angles[i]
        pieces += [Piece(CARRYING, a, b, primary_carry(i, q_G, a, b)),
                   Piece(CARRYING, a, b, din.gradient_per_metre(m.q_B, q_G, d), "gradient"),
                   Piece(RETURN, a, b, primary_return(i, a, b)),
                   # the return strand runs downhill where the route rises
                   Piece(RETURN, a, b, din.gradient_per_metre(m.q_B, 0.0, -d), "gradient")]
        if sp["tilt_deg"] > 0 and b <= tilt_end:
            pieces.append(Piece(CARRYING, a, b, din.forward_tilt_carrying(
                idl["troughing_angle_deg"], sp["tilt_friction"], 1.0, m.q_B, q_G, d, sp["tilt_deg"]), "tilt"))
        if sp["return_tilt_deg"] > 0:
            pieces.append(Piece(RETURN, a, b, din.forward_tilt_return(
                sp["tilt_friction"], 1.0, m.q_B, idl["return_v_angle_deg"], d, sp["return_tilt_deg"]), "tilt"))
    return pieces


def point_forces(r: Route, m: Masses, F_H: float) -> list[PointForce]:
    """The secondary and special resistances that act at a point (where: the module's docstring)."""
    belt, load, res, sp = r["belt"], r["loading"], r["resistances"], r["special"]
    L, x0, v, v0, rho = r.length, load["position"], belt["speed"], load["speed"], r["bulk"]["bulk_density"]
    out = []
    if res["secondary"] == "coefficient":
        C = res["coefficient_c"] if res["coefficient_c"] is not None else din.coefficient_c(L)
        out.append(PointForce(CARRYING, x0, (C - 1.0) * F_H, "secondary (C - 1) F_H"))
    else:
        out.append(PointForce(CARRYING, x0, din.loading_acceleration(m.volume_flow, rho, v, v0),
                              "acceleration at the loading point"))
        if load["skirt_width"] is not None and v0 < v:
            out.append(PointForce(CARRYING, x0, din.skirt_friction_acceleration(
                m.volume_flow, rho, v, v0, load["skirt_width"], load["belt_friction"], load["skirt_friction"]),
                "skirts in the acceleration zone"))
        for x in (0.0, L):
            out.append(PointForce(CARRYING, x, 0.5 * res["wrap_and_bearings"], "belt wrap and pulley bearings"))
    if load["skirt_length"] > 0:
        out.append(PointForce(CARRYING, x0, din.skirt_friction(m.volume_flow, rho, v, load["skirt_width"],
                                                               load["skirt_friction"], load["skirt_length"]),
                              "skirts beyond the acceleration zone"))
    if sp["cleaners"]:
        out.append(PointForce(RETURN, L, din.cleaner_friction(sp["cleaner_contact_area"], sp["cleaner_pressure"],
                                                              sp["cleaner_friction"], sp["cleaners"]),
                              "belt cleaners"))
    if sp["other"]:
        out.append(PointForce(CARRYING, L, sp["other"], "other special resistances"))
    return [f for f in out if f.force]


def min_tension(r: Route, m: Masses):
    """The sag limit's least tension on each strand [N] (DIN 22101: (q_B + q_G) g a / (8 h/a))."""
    idl, lim, x_load = r["idlers"], r["limits"], r["loading"]["position"]

    def T_min(strand, x):
        if strand == CARRYING:
            return analytic.din_min_tension(m.q_G if x >= x_load else 0.0, m.q_B, idl["carry_pitch"],
                                            lim["carry_sag_ratio"])
        return analytic.din_min_tension(0.0, m.q_B, idl["return_pitch"], lim["return_sag_ratio"])
    return T_min


def solve(r: Route, pieces, forces, m: Masses) -> Profile:
    drive, tu = r["drive"], r["take_up"]
    F_U = sum(p.per_metre * (p.x1 - p.x0) for p in pieces) + sum(f.force for f in forces)
    slack = (din.transmission_slack_tension(F_U, drive["pulley_friction"], drive["wrap_angle_deg"])
             if drive["pulley_friction"] is not None else 0.0)
    return tension_profile(r.length, pieces, forces, min_tension(r, m), drive["position"], tu["position"],
                           tu["force"], slack)


def design(r: Route) -> Design:
    m = masses(r)
    x_ends, z_ends, angles = flight_geometry(r)
    pieces = din_pieces(r, m)
    F_H = sum(p.per_metre * (p.x1 - p.x0) for p in pieces if p.what == "primary")
    forces = point_forces(r, m, F_H)
    din_profile = solve(r, pieces, forces, m)
    # CEMA: K_y by each flight's mean DIN tension on the carrying strand (the book's "average tension")
    idl, notes = r["idlers"], []
    carry = din_profile.strand == CARRYING

    def mean_T(i):
        on = carry & (din_profile.x >= x_ends[i]) & (din_profile.x <= x_ends[i + 1])
        return float(np.mean(din_profile.T[on]))

    def cema_carry(i, q_G, *_):
        c = cema.classic(m.q_B, q_G, idl["carry_pitch"], mean_T(i), idl["roll_diameter"])
        if c.note and c.note not in notes:
            notes.append(c.note)
        # the carrying idlers' K_x (its A_i is a carrying idler's) and the flexure of belt and load
        return c.idler_friction_N_per_m + c.belt_flexure_carrying_N_per_m + c.load_flexure_N_per_m

    def cema_return(i, *_):
        c = cema.classic(m.q_B, 0.0, idl["carry_pitch"], mean_T(i), idl["roll_diameter"])
        return c.belt_flexure_return_N_per_m  # the book's 0.015 W_b: belt flexure and return idlers

    cema_pieces = din_pieces(r, m, cema_carry, cema_return)
    cema_profile = solve(r, cema_pieces, forces, m)
    return Design(r, m, x_ends, z_ends, din_profile, cema_profile, resistance_sums(pieces, forces),
                  resistance_sums(cema_pieces, forces), notes)


def elevation(d: Design, x) -> np.ndarray:
    return np.interp(x, d.x_flights, d.z_flights)


def roll_loads(d: Design, strand: str, x) -> tuple[float, float]:
    """(centre, wing) static load on one roll [N] at route position x: VDI 2341's split on the carrying
    three-roll sets; the return's one flat roll (as centre) or each V roll (as wing)."""
    r, m = d.route, d.masses
    idl = r["idlers"]
    if strand == CARRYING:
        q_G = m.q_G if x >= r["loading"]["position"] else 0.0
        s = analytic.vdi_load_split(r["belt"]["width"], idl["centre_roll"], idl["troughing_angle_deg"], q_G, m.q_B,
                                    idl["carry_pitch"])
        return s.F_centre, s.F_wing
    W = m.q_B * G * idl["return_pitch"]
    return (W, 0.0) if idl["return_form"] == "flat" else (0.0, W / 2.0)


def sag_ratio(d: Design, strand: str, x, T: float) -> float:
    """String sag over pitch h/a = q a / (8 T) at tension T (coupler/baselines/analytic.py)."""
    r, m = d.route, d.masses
    idl = r["idlers"]
    if strand == CARRYING:
        q = (m.q_B + (m.q_G if x >= r["loading"]["position"] else 0.0)) * G
        return float(analytic.string_sag(q, idl["carry_pitch"], T)) / idl["carry_pitch"]
    return float(analytic.string_sag(m.q_B * G, idl["return_pitch"], T)) / idl["return_pitch"]
