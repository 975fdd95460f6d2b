"""Belt over idler stations, meshed by gmsh with quadratic shells (no DOLFINx here).

Coordinate system (m): x along the belt (direction of travel), z up, y = z × x points to
the LEFT when looking along +x. Station i sits at x = i * pitch, i = 0..n_spans; the
belt runs from station 0 to station n_spans. The belt mid-surface is modelled as lying
on the rolls' generatrices (roll radius and belt half-thickness ignored).

Cross-section of a three-roll set (developed coordinate s across the belt, s = y on the
centre part): centre roll under |s| <= l_M/2; the belt folds at |s| = c = l_M/2 + gap/2
and rises at the troughing angle λ; the wing roll carries the belt for
c + gap/2 <= |s| <= c + gap/2 + l_W (cut off at the belt edge |s| = B/2). Roll 1 = left
wing (y > 0), 2 = centre, 3 = right wing (y < 0). ``rolls=1`` gives a flat belt on one
roll of length ``roll_length`` (default B) per station (test rig).

Mesh lines follow the station lines, the roll edges and the folds; along x each span is
split into a refined layer of length ``layer`` at each idler (element size ``h_layer``,
default layer/4) and a middle part of size ``h``; across, size ``h_cross`` (default h).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .gmsh_session import gmsh_model, surface_mesh
from .shell_mesh import ShellMesh


@dataclass
class RollLine:
    """The belt nodes resting on one roll and the roll's bearing geometry (m).

    ``axis`` is the unit roll axis oriented with a positive y component (so mirrored
    wing rolls give opposite axial forces); ``bearing_a`` / ``bearing_b`` are the outer /
    inner roll ends (for the centre roll: a = left end, y > 0), taken as the bearing
    positions."""
    station: int
    roll: int  # 1 left wing, 2 centre, 3 right wing
    nodes: np.ndarray
    axis: np.ndarray
    bearing_a: np.ndarray
    bearing_b: np.ndarray


def radial_direction(roll: RollLine, along=(1.0, 0.0, 0.0)) -> np.ndarray:
    """Unit radial direction (3,) of a roll at the belt: perpendicular to the roll axis
    and to the belt direction ``along``, pointing from the roll into the belt (upward,
    z >= 0). It is the belt normal on that roll; use it as
    ``Support(roll.nodes, direction=radial_direction(roll))`` (contact pushes along it
    only, no axial force)."""
    r = np.cross(np.asarray(along, float), np.asarray(roll.axis, float))
    n = np.linalg.norm(r)
    if n < 1e-12:
        raise ValueError("roll axis parallel to the belt direction")
    r /= n
    return -r if r[2] < 0 else r


@dataclass
class BeltMesh:
    mesh: ShellMesh
    rolls: list[RollLine] = field(default_factory=list)
    width: float = 0.0
    pitch: float = 0.0
    n_spans: int = 0

    def roll(self, station: int, roll: int) -> RollLine:
        for r in self.rolls:
            if r.station == station and r.roll == roll:
                return r
        raise KeyError((station, roll))

    def station_nodes(self, station: int) -> np.ndarray:
        return np.unique(np.concatenate([r.nodes for r in self.rolls if r.station == station]))


def belt_mesh(width: float = 0.8, pitch: float = 1.0, n_spans: int = 3, troughing_angle: float = 30.0,
              centre_roll: float = 0.315, wing_roll: float | None = None, gap: float = 0.01,
              rolls: int = 3, h: float = 0.05, h_cross: float | None = None, layer: float = 0.1,
              h_layer: float | None = None, cell_type: str = "quad9") -> BeltMesh:
    """Mesh a belt of ``width`` B over ``n_spans`` spans of ``pitch`` a (m, angle in degrees).

    ``cell_type`` is ``quad9`` or ``triangle6``. Returns the mesh and one :class:`RollLine`
    per roll and station.
    """
    B = float(width)
    h_cross = h if h_cross is None else h_cross
    h_layer = layer / 4.0 if h_layer is None else h_layer
    lam = math.radians(troughing_angle)
    if rolls == 3:
        lW = centre_roll if wing_roll is None else wing_roll
        c = centre_roll / 2.0 + gap / 2.0
        if c >= B / 2.0:
            raise ValueError("centre roll + gap wider than the belt")
        # roll ends (bearings) and the belt's contact range on each roll
        roll_end = {2: (-centre_roll / 2.0, centre_roll / 2.0),
                    1: (c + gap / 2.0, c + gap / 2.0 + lW),
                    3: (-(c + gap / 2.0 + lW), -(c + gap / 2.0))}
        roll_s = {k: (max(v[0], -B / 2.0), min(v[1], B / 2.0)) for k, v in roll_end.items()}
        breaks_s = [-B / 2, roll_s[3][0], roll_s[3][1], -c, roll_s[2][0], 0.0, roll_s[2][1], c,
                    roll_s[1][0], roll_s[1][1], B / 2]
    elif rolls == 1:
        lam, c = 0.0, B / 2.0
        L1 = B if wing_roll is None else wing_roll
        roll_end = {2: (-L1 / 2.0, L1 / 2.0)}
        roll_s = {2: (-min(L1, B) / 2.0, min(L1, B) / 2.0)}
        breaks_s = [-B / 2, roll_s[2][0], 0.0, roll_s[2][1], B / 2]
    else:
        raise ValueError("rolls must be 3 or 1")
    S = np.unique(np.round(breaks_s, 12))

    def profile(s):
        s = np.asarray(s, float)
        o = np.maximum(np.abs(s) - c, 0.0)
        return np.sign(s) * (np.minimum(np.abs(s), c) + o * math.cos(lam)), o * math.sin(lam)

    if 2 * layer >= pitch:
        raise ValueError("refined layers overlap: layer must be < pitch/2")
    X = []
    for i in range(n_spans):
        x0 = i * pitch
        X += [x0, x0 + layer, x0 + pitch - layer]
    X = np.array(X + [n_spans * pitch])

    with gmsh_model("belt") as gmsh:
        geo = gmsh.model.geo
        ys, zs = profile(S)
        P = [[geo.addPoint(float(x), float(y), float(z)) for y, z in zip(ys, zs)] for x in X]
        nx = [max(1, math.ceil((X[i + 1] - X[i]) / (h_layer if (i % 3) != 1 else h) - 1e-9))
              for i in range(len(X) - 1)]
        ns = [max(1, math.ceil((S[j + 1] - S[j]) / h_cross - 1e-9)) for j in range(len(S) - 1)]
        Lx = [[geo.addLine(P[i][j], P[i + 1][j]) for j in range(len(S))] for i in range(len(X) - 1)]
        Ls = [[geo.addLine(P[i][j], P[i][j + 1]) for j in range(len(S) - 1)] for i in range(len(X))]
        for i in range(len(X) - 1):
            for j in range(len(S)):
                geo.mesh.setTransfiniteCurve(Lx[i][j], nx[i] + 1)
        for i in range(len(X)):
            for j in range(len(S) - 1):
                geo.mesh.setTransfiniteCurve(Ls[i][j], ns[j] + 1)
        for i in range(len(X) - 1):
            for j in range(len(S) - 1):
                # counter-clockwise seen from above (+z): normal points up on the centre part
                loop = geo.addCurveLoop([Lx[i][j], Ls[i + 1][j], -Lx[i][j + 1], -Ls[i][j]])
                sf = geo.addPlaneSurface([loop])
                # mirrored diagonals on either side of y = 0 keep triangle meshes symmetric
                geo.mesh.setTransfiniteSurface(sf, "Left" if S[j] < 0 else "Right")
                if cell_type == "quad9":
                    geo.mesh.setRecombine(2, sf)
        geo.synchronize()
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 0)
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.removeDuplicateNodes()
        mesh = surface_mesh(gmsh, (cell_type,), drop_unused=True)

    # roll lines: nodes on x = station with developed coordinate inside the roll
    x = mesh.nodes
    yabs = np.abs(x[:, 1])
    s = np.where(yabs > c + 1e-12, np.sign(x[:, 1]) * (c + np.hypot(yabs - c, x[:, 2])), x[:, 1])
    tol = 1e-7 * max(B, pitch)
    out = []
    for st in range(n_spans + 1):
        on = np.abs(x[:, 0] - st * pitch) < tol
        for r, (s0, s1) in sorted(roll_s.items()):
            nd = np.where(on & (s >= s0 - tol) & (s <= s1 + tol))[0]
            s0, s1 = roll_end[r]
            ends = []
            for sv in (s0, s1):
                yv, zv = profile(sv)
                ends.append(np.array([st * pitch, float(yv), float(zv)]))
            e_ax = ends[1] - ends[0]
            e_ax /= np.linalg.norm(e_ax)  # from the s0 end to the s1 end: positive y component
            if r == 1:
                pa, pb = ends[1], ends[0]  # outer = larger s
            elif r == 3:
                pa, pb = ends[0], ends[1]
            else:
                pa, pb = ends[1], ends[0]  # centre: a = left end (y > 0)
            out.append(RollLine(st, r, nd, e_ax, pa, pb))
    return BeltMesh(mesh, out, B, pitch, n_spans)

