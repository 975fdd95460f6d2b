"""The conveyor's FE belt: the periodic belt mesh over its idler rolls, the rolls' supports, the
periodic ties of a single span, the structure model (linear or nonlinear shell), and the sag ratios
past which each shell model's answer is not trusted."""
from __future__ import annotations

import numpy as np

from adapters.interfaces import Support, Tie
from meshes.belt_geometry import belt_mesh, radial_direction

from ...baselines import shell_validity
from ...case.data import derived
from ..common import make_structure
from .schema import SHELL_MODELS

# Sag ratio up to which the linearised shell is within 1 % of the catenary (tension at the
# idlers, coupler/baselines/shell_validity.py): past it the run stops rather than report a wrong sag.
LINEAR_SAG_RATIO = shell_validity.sag_ratio_limit(0.01, "idler")
NONLINEAR_SAG_RATIO = shell_validity.NONLINEAR_SAG_RATIO


def section(case):
    """The belt's section (membrane, bending, shear stiffness) from [belt_section], resolved once per case."""
    return derived(case).belt_section


def periodic_ties(bm) -> list:
    """One span: the FE belt is periodic over its pitch, the nodes of its end x = a one point with
    those of x = 0 (equal translations and rotations); [] for two spans or more, whose end stations
    are mirror planes. A mirror plane at a single span's ends would also force the slope at the one
    idler to zero, which a moving bed's fore-aft load does not: measured on 6 beds each of the quick
    case, Fr2b -1.4 % (t = -4.2) and the indentation -2.1 % against two spans with mirror ends."""
    if bm.n_spans != 1:
        return []
    x = bm.mesh.nodes
    L = bm.pitch * bm.n_spans
    tol = 1e-9 * L
    ends = [np.flatnonzero(np.abs(x[:, 0] - x0) < tol) for x0 in (0.0, L)]
    key = [np.round(x[e, 1:] / tol).astype(np.int64) for e in ends]
    at0 = {tuple(k): n for k, n in zip(key[0], ends[0])}
    pairs = [(at0[tuple(k)], n) for k, n in zip(key[1], ends[1])]
    if len(pairs) != len(ends[0]) or len(ends[0]) != len(ends[1]):
        raise ValueError("the belt mesh's two ends do not match node for node (periodic cell)")
    return [Tie(np.array(pairs), (1.0, 0.0, 0.0), model="periodic")]


def supports(case, bm) -> list:
    b = case["belt"]
    sup = []
    periodic = bm.n_spans == 1
    for roll in bm.rolls:
        if periodic and roll.station == bm.n_spans:
            continue  # one span: x = a is x = 0 (periodic_ties), its idler is station 0's rolls
        # End stations are mirror planes of the endless chain: no rotation about y or z.
        rot = (1, 2) if roll.station in (0, bm.n_spans) and not periodic else ()
        if b["roll_support"] == "radial":
            # A roll on bearings pushes the belt along its radius only; the belt is free
            # along the roll's axis (the frictionless limit).
            sup.append(Support(roll.nodes, direction=radial_direction(roll), rotations=rot))
        elif b["roll_support"] == "friction":
            # Along its axis the roll holds the belt by friction: stick below mu x the radial
            # force, slide at it (Coulomb, solved inside each FE solve).
            sup.append(Support(roll.nodes, direction=radial_direction(roll), rotations=rot,
                               friction=b["roll_friction"], slide=roll.axis))
        else:
            # 'fixed': the roll also holds the belt along its axis (y, z both restrained).
            sup.append(Support(roll.nodes, (1, 2), rotations=rot))
    # The axial restraint: the middle station is a mirror plane of the symmetric cell (u_x = 0 on
    # its line); the tension stays a dead traction (take-up). One node there (the centre roll's
    # first, off the centre line) let the start-up's drag turn the belt about z: +-12 mm across
    # at the cell's ends on a fabric belt, which the walls then took (corpus case c09).
    sup.append(Support(bm.station_nodes(bm.n_spans // 2), (0,)))
    return sup


def build_model(case, workdir=None):
    """(BeltMesh, Structure) of the periodic belt: the FE side alone (calibration); ``workdir``: the FE
    engine process's folder (the run folder's fe/; None: a temporary one)."""
    b = case["belt"]
    bm = belt_mesh(b["width"], b["pitch"], b["spans"], b["troughing_angle_deg"], b["centre_roll"], gap=b["roll_gap"],
                   h=b["element_size"], layer=b["idler_layer"], cell_type=b["cell_type"])
    kind = b["shell_model"] if b["shell_model"] in SHELL_MODELS else "linear"  # auto's prediction: the linear one
    sup, extra = supports(case, bm), {}
    if kind != "linear":
        extra = {"take_up": kind == "nonlinear_take_up"}
        if extra["take_up"] and bm.n_spans > 1:  # the rolls hold the belt along x at every station
            sup += [Support(bm.station_nodes(k), (0,)) for k in (0, bm.n_spans)]
    model = make_structure(case, bm.mesh, section(case), sup, "linear" if kind == "linear" else "nonlinear",
                           workdir, tension=b["tension"], axis=(1, 0, 0), width=b["width"], ties=periodic_ties(bm),
                           **extra)
    return bm, model


def structure(case):
    """(mesh, Structure): the Scene's FE side alone (calibration)."""
    bm, model = build_model(case)
    return bm.mesh, model
