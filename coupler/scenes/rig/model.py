"""The rig's FE belt: the belt mesh between the two end frames, bolted to both (the sliding frame free
along the belt), and the structure model."""
from __future__ import annotations

import numpy as np

from adapters.interfaces import Support
from meshes.belt_geometry import belt_mesh

from ...case.data import derived
from ..common import make_structure


def section(case):
    """The belt's section from [belt_section], resolved once per case."""
    return derived(case).belt_section


def frame_nodes(mesh, x) -> np.ndarray:
    return np.flatnonzero(np.abs(mesh.nodes[:, 0] - x) < 1e-9)


def supports(case, mesh) -> list:
    """Bolted to both frames: the end sections keep the trough shape and do not rotate; the
    fixed frame holds x too, the sliding one lets the belt move along x (its dead load is
    the pre-tension)."""
    L = case["rig"]["length"]
    return [Support(frame_nodes(mesh, 0.0), (0, 1, 2), rotations=(0, 1, 2)),
            Support(frame_nodes(mesh, L), (1, 2), rotations=(0, 1, 2))]


def build_model(case, workdir=None):
    """(BeltMesh, Structure) of the rig: the FE side alone (the empty belt, calibration); ``workdir``: the
    FE engine process's folder (None: a temporary one)."""
    r, b = case["rig"], case["belt"]
    bm = belt_mesh(b["width"], r["length"], 1, b["troughing_angle_deg"], b["centre_roll"], gap=b["roll_gap"],
                   h=b["element_size"], layer=b["idler_layer"], cell_type=b["cell_type"])
    model = make_structure(case, bm.mesh, section(case), supports(case, bm.mesh), workdir=workdir,
                           tension=b["tension"], axis=(1, 0, 0), width=b["width"])
    return bm, model



def structure(case):
    """(mesh, Structure): the Scene's FE side alone (calibration)."""
    bm, model = build_model(case)
    return bm.mesh, model
