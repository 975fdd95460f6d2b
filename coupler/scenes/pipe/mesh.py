"""The formed tube of a pipe case (geometry.pipe_mesh from its keys) and the nodes its rolls
hold: what the run's supports (run.py) and the report's roll forces and pictures (report.py)
both read."""
from __future__ import annotations

import numpy as np

from ...case.data import derived
from .geometry import pipe_mesh


def mesh_of(case, coarse: bool = False):
    """The formed tube and its rolls (``coarse``: a mesh for the picture's roll positions only); the belt's
    width W is the developed length of its neutral surface (neutral_offset)."""
    b, p = case["belt"], case["pipe"]
    h = p["pitch"] / 2 if coarse else p["element_size"]
    return pipe_mesh(p["diameter"], b["width"], derived(case).belt_thickness, p["pitch"], p["spans"], p["roll_length"],
                     p["roll_diameter"], p["hexagon_offset_deg"], h, p["n_circ"],
                     layer=None if coarse else p["station_layer"],
                     neutral_offset=neutral_offset(derived(case).belt_section))


def neutral_offset(section) -> float:
    """How far outside the mid-surface (m, towards the rolls) the belt's hoop fibres keep their length when
    the flat belt is formed without membrane force (run.forming_strain): -(A^-1 B)_22, the section's +z (its
    top, the carrying side) into the pipe. 0 for a symmetric section; +1.42 mm for the EP800/4 preset, whose
    plies lie below the mid-surface (covers 5 + 2 mm)."""
    return float(-np.linalg.solve(section.A, section.B)[1, 1])


def roll_nodes(pm) -> list:
    """(nodes, gaps) of every roll, each node with one roll only: rolls longer than the outer radius
    both reach the node midway between their contact points (30 degrees from each, gap
    R (1 - cos 30)); it goes to the roll nearer to it (the smaller gap; the lower index on a tie)."""
    best = {}
    for i, r in enumerate(pm.rolls):
        for n, g in zip(r.nodes, r.gap):
            if int(n) not in best or g < best[int(n)][1]:
                best[int(n)] = (i, g)
    out = []
    for i, r in enumerate(pm.rolls):
        keep = np.array([best[int(n)][0] == i for n in r.nodes], dtype=bool)
        out.append((r.nodes[keep], r.gap[keep]))
    return out


def twist_hold(pm) -> int:
    """The node that holds the running pipe's turn about its axis: the bottom of the node row next
    to the middle station (frictionless rolls leave that rigid rotation free)."""
    X = pm.mesh.nodes
    row = np.setdiff1d(np.flatnonzero(X[:, 0] == next_row(pm)), pm.overlap_pairs.ravel())
    return int(row[np.argmin(X[row, 2])])


def next_row(pm) -> float:
    """x of the node row next to the middle station (the first after it), m."""
    X = pm.mesh.nodes
    x_mid = (pm.n_spans // 2) * pm.pitch
    rows = np.unique(X[:, 0])
    return float(rows[rows > x_mid + 1e-9 * pm.pitch].min())
