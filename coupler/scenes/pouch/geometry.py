"""The pouch's belt: its cross-section, the hanging belt's shape at the design fill
(coupler/baselines/hanging_belt.py), swept along the conveyor over ``spans`` spans between the
stations, meshed with quad9 cells, and the edge nodes the stations' roller pairs hold.

Axes: x along the belt (stations at x = 0, a, ..., spans a), y across, z up; the edges at
y = -+spacing/2, z = 0 on the reference; s the developed coordinate across, 0 at the left edge.
The cells' normals point into the pouch (the carrying side, where the bulk is).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adapters.interfaces import G
from meshes.shell_mesh import CellBlock, ShellMesh

from ...baselines.hanging_belt import HangingBelt, hanging_belt

SIDES = ("left", "right")


@dataclass
class PouchMesh:
    mesh: ShellMesh
    s: np.ndarray  # (N,) developed coordinate across of each node [m]
    cell_s: np.ndarray  # (M,) developed coordinate of each cell's centre [m]
    pitch: float
    n_spans: int
    width: float
    spacing: float
    roller_length: float
    reference: HangingBelt  # the shape's closed form (its fill, edge forces, tension)

    def station_nodes(self, i: int) -> np.ndarray:
        return np.flatnonzero(np.abs(self.mesh.nodes[:, 0] - i * self.pitch) < 1e-9 * self.pitch)

    def edge_nodes(self, i: int, side: str) -> np.ndarray:
        """The nodes of one edge a station's roller pair holds: within roller_length / 2 of the station."""
        s_edge = 0.0 if side == "left" else self.width
        x = self.mesh.nodes[:, 0]
        near = np.abs(x - i * self.pitch) <= self.roller_length / 2 + 1e-9 * self.pitch
        return np.flatnonzero(near & (np.abs(self.s - s_edge) < 1e-9 * self.width))

    def edge_tangent(self, side: str) -> np.ndarray:
        """Unit (y, z) of the reference belt's tangent at an edge, pointing out of the pouch (the way the
        belt pulls on its support, reversed)."""
        y, z, H, V = self.reference.shape(np.array([0.0 if side == "left" else self.width]))
        t = np.array([H[0], V[0]]) / math.hypot(H[0], V[0])  # along increasing s
        return -t if side == "left" else t


def axial_breaks(pitch: float, spans: int, h: float, layer: float) -> np.ndarray:
    """Element boundaries along the belt: h in the spans, layer / 4 within ``layer`` of each station
    (the edge rollers' forces enter there)."""
    out = [0.0]
    for i in range(spans):
        x0 = i * pitch
        for a, b, size in ((x0, x0 + layer, layer / 4), (x0 + layer, x0 + pitch - layer, h),
                           (x0 + pitch - layer, x0 + pitch, layer / 4)):
            n = max(1, math.ceil((b - a) / size - 1e-9))
            out += list(a + (b - a) * np.arange(1, n + 1) / n)
    return np.array(out)


def _quad9_grid(nx: int, ns: int) -> np.ndarray:
    """Cells of a quad9 grid over (2 nx + 1) x (2 ns + 1) nodes numbered i (2 ns + 1) + j: corners
    counter-clockwise in (x, s), so that the normal e_x x e_s points into the pouch."""
    m = 2 * ns + 1
    i, j = np.meshgrid(2 * np.arange(nx), 2 * np.arange(ns), indexing="ij")
    i, j = i.ravel(), j.ravel()
    at = lambda di, dj: (i + di) * m + (j + dj)  # noqa: E731
    return np.stack([at(0, 0), at(2, 0), at(2, 2), at(0, 2), at(1, 0), at(2, 1), at(1, 2), at(0, 1), at(1, 1)], 1)


def pouch_mesh(width: float, spacing: float, area: float, gamma: float, K: float, pitch: float, spans: int,
               h: float, layer: float, n_across: int, roller_length: float, belt_weight: float = 0.0) -> PouchMesh:
    """The pouch of developed ``width`` hung between edges ``spacing`` apart, its cross-section the hanging
    belt carrying ``area`` of bulk (gamma = bulk density g, lateral pressure ratio K, belt_weight the belt's
    weight per area [N/m^2]); ``n_across`` cells across (equal arcs), along x :func:`axial_breaks`."""
    ref = hanging_belt(width, spacing, area, gamma, K, belt_weight=belt_weight)
    xc = axial_breaks(pitch, spans, h, layer)
    sc = np.linspace(0.0, width, n_across + 1)
    # node rows: the corners and the midpoints between them (quad9's mid-side and centre nodes)
    xs = np.empty(2 * len(xc) - 1)
    xs[0::2], xs[1::2] = xc, 0.5 * (xc[1:] + xc[:-1])
    ss = np.empty(2 * len(sc) - 1)
    ss[0::2], ss[1::2] = sc, 0.5 * (sc[1:] + sc[:-1])
    y, z, _, _ = ref.shape(ss)
    X = np.repeat(xs, len(ss))
    nodes = np.stack([X, np.tile(y, len(xs)), np.tile(z, len(xs))], 1)
    cells = _quad9_grid(len(xc) - 1, n_across)
    s = np.tile(ss, len(xs))
    return PouchMesh(ShellMesh(nodes, [CellBlock("quad9", cells)]), s, s[cells[:, 8]], float(pitch), int(spans),
                     float(width), float(spacing), float(roller_length), ref)


def reference_curvature(pm: PouchMesh, eps: float = 1e-6) -> np.ndarray:
    """The forming curvature (k11, k22, 2 k12) [1/m] per cell of the flat belt bent to the reference
    shape, in the frame of each cell's right-hand normal (interfaces.input_cell_normals; here into the
    pouch): the cross-section's curvature d theta / ds at the cell's centre, negative because the
    normal points towards the centre of curvature (interfaces.cylinder_forming_curvature's convention:
    positive where the normal points away from it)."""
    d = eps * pm.width
    s = np.clip(pm.cell_s, d, pm.width - d)
    _, _, H0, V0 = pm.reference.shape(s - d)
    _, _, H1, V1 = pm.reference.shape(s + d)
    kappa = (np.unwrap(np.arctan2(V1, H1)) - np.unwrap(np.arctan2(V0, H0))) / (2 * d)  # > 0: the belt turns up
    out = np.zeros((len(s), 3))
    out[:, 1] = -kappa
    return out


def reference(case) -> HangingBelt:
    """The hanging belt of a case's keys: its cross-section at the design fill (bulk.cross_section at
    bulk.bulk_density, pouch.pressure_ratio, the belt's own weight); ValueError for an overfilled pouch."""
    b, p, m = case["belt"], case["pouch"], case["bulk"]
    return hanging_belt(b["width"], p["spacing"], m["cross_section"], m["bulk_density"] * G, p["pressure_ratio"],
                        belt_weight=b["mass_per_area"] * G)


def mesh_of(case) -> PouchMesh:
    """The pouch's belt of a case: the reference cross-section swept over the cell (a few ms for the
    closed form, the mesh itself numpy)."""
    b, p, m = case["belt"], case["pouch"], case["bulk"]
    return pouch_mesh(b["width"], p["spacing"], m["cross_section"], m["bulk_density"] * G, p["pressure_ratio"],
                      p["pitch"], p["spans"], p["element_size"], p["station_layer"], p["n_across"], p["roller_length"],
                      belt_weight=b["mass_per_area"] * G)
