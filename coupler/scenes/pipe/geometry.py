"""The formed pipe belt on hexagonal idler stations, as a structured quad9 shell mesh (numpy only).

Coordinates (m): x along the pipe (travel), z up, y = z x x (to the LEFT looking along +x, as in
meshes/belt_geometry.py); the pipe axis is the line y = z = 0. Station i sits at x = i * pitch,
i = 0..n_spans. An angle is theta = atan2(z, y): the bottom is -pi/2, the top +pi/2, and angles
grow counter-clockwise about +x (right-hand rule: seen from +x looking back at the origin, i.e.
against the travel; from the bottom, growing angles go to the y > 0 side first).

``diameter`` D is the pipe's INNER diameter (the free cross-section the bulk fills, the size
catalogues name): the belt's carrying face lies on radius D/2, its mid-surface on
R = D/2 + t/2, its outer face (against the rolls) on R + t/2.

The belt (flat width W) is wound counter-clockwise as a spiral of unwrapped angle psi:
- psi in [th1, th1 + phi]: the INNER layer of the overlap (radius R), from its free edge at th1;
- psi in [th1 + phi, th1 + 2 pi - delta]: the single layer (radius R);
- psi in [th1 + 2 pi - delta, th1 + 2 pi]: the STEP, where the outer layer climbs one thickness
  over the inner layer's edge: r = R + t s(u), s(u) = 3u^2 - 2u^3 (tangent to both cylinders),
  over the arc ``step_length`` = R delta (default 4 t: a 20 deg mean slope);
- psi in [th1 + 2 pi, th1 + 2 pi + phi]: the OUTER layer of the overlap at R + t, so its inner
  face touches the inner layer's outer face; its free edge at th1 + phi + 2 pi.
The overlap is centred at the top: th1 = pi/2 - phi/2. phi is set so that the developed
length of the surface that keeps its length when the flat belt is formed -- the mid-surface of a
symmetric section, ``neutral_offset`` outside it for a layered one (which bends about its
neutral surface) -- is exactly W over the whole spiral; the overlap (arc on the inner layer,
R phi) is therefore a little shorter than W - 2 pi R (the outer layer at R + t and the step use
t phi + (step arc - R delta) more belt).

Cells are ordered so that the element (and node) normals point INTO the pipe, towards the axis,
everywhere: the carrying surface and DEM wall is ``meshes.facets.facets_from_mesh(mesh,
offset=+t/2)``. The outer overlap's cells (``layer_of_cell == 2``) lie behind the inner layer
and need not be in the DEM wall; no edge face is meshed, so at the inner layer's edge a wedge
pocket one thickness deep opens between the step and the edge.

``overlap_model="none"``: a seamless closed ring of width W = 2 pi R (``belt_width`` ignored),
its first and last node columns merged (the closed-form check that a uniformly bent closed
ring needs no contact force).

Rolls: station rolls are cylinders of length ``roll_length`` whose axes lie in the station
plane, tangent to the belt's outer face (see :class:`PipeRoll`). ``rolls_as_lines=True`` (the
plane-strain ring slice) turns each roll into a continuous line support along x: every node of
the outermost layer on the contact generatrix, gap 0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from meshes.shell_mesh import CellBlock, ShellMesh

N_ROLLS = 6
_GAUSS = np.polynomial.legendre.leggauss(32)


@dataclass
class PipeRoll:
    """One roll of a station and the belt nodes it may touch (m, rad).

    ``index`` 0 is the bottom roll (with ``hexagon_offset_deg = 0``), then growing ``angle``
    (the contact point's atan2(z, y), bottom -pi/2). ``nodes``: belt nodes of the outermost
    layer on the station line whose projection on the roll axis falls within the roll's length;
    ``gap`` per node: distance along ``normal`` from the belt's outer face (node + t/2 radially
    outward) to the roll's surface line, >= 0; the roll touches the belt where the belt reaches
    furthest out along its normal (gap 0 there: at the contact point on a single or an outer
    layer), so beside the contact point gap = R_out (1 - cos dtheta). ``normal``: unit, from the
    roll into the belt (towards the pipe axis): use as ``Support(nodes, direction=normal,
    unilateral=True, gap=gap)``. ``axis``: unit roll axis, the tangent e_theta at the contact
    point, from ``bearing_a`` to ``bearing_b``, the roll's ends on its axis (one roll radius
    outside the contact line). With ``rolls_as_lines`` the roll is the whole generatrix: nodes of
    every row, ``station`` 0, the ends drawn at x = 0."""
    station: int
    index: int
    angle: float
    nodes: np.ndarray
    gap: np.ndarray
    normal: np.ndarray
    axis: np.ndarray
    bearing_a: np.ndarray
    bearing_b: np.ndarray


@dataclass
class PipeMesh:
    """The formed belt and its rolls. ``overlap_pairs`` (P, 2): (inner node, outer node) on one
    radius and one x in the overlap (both edges included), ``pair_normal`` (P, 3) the unit radial
    direction from inner to outer (their distance is exactly ``thickness``). ``layer_of_cell``
    (n_cells,): 0 single layer (and the step), 1 inner overlap, 2 outer overlap. ``overlap``:
    arc length of the overlap on the inner layer's mid-surface, m (0 when seamless);
    ``overlap_angle`` phi, rad; ``node_psi`` (N,): each node's unwrapped angle along the spiral."""
    mesh: ShellMesh
    rolls: list[PipeRoll]
    overlap_pairs: np.ndarray
    pair_normal: np.ndarray
    diameter: float
    radius: float
    pitch: float
    n_spans: int
    belt_width: float
    overlap: float
    thickness: float
    layer_of_cell: np.ndarray
    overlap_angle: float = 0.0
    overlap_model: str = "overlap"
    node_psi: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def station_nodes(self, i: int) -> np.ndarray:
        """Every node on the station line x = i * pitch (all layers)."""
        return np.flatnonzero(np.abs(self.mesh.nodes[:, 0] - i * self.pitch) < 1e-9 * max(self.pitch, 1.0))

    def roll(self, station: int, index: int) -> PipeRoll:
        for r in self.rolls:
            if r.station == station and r.index == index:
                return r
        raise KeyError((station, index))


def roll_angles(hexagon_offset_deg: float = 0.0) -> np.ndarray:
    """Contact angles (rad, in (-pi, pi]) of the six rolls, index 0 = bottom at zero offset."""
    a = -math.pi / 2 + math.radians(hexagon_offset_deg) + np.arange(N_ROLLS) * math.pi / 3
    return np.angle(np.exp(1j * a))


def _smoothstep(u):
    u = np.clip(u, 0.0, 1.0)
    return 3 * u ** 2 - 2 * u ** 3, 6 * u - 6 * u ** 2


def _step_length(R, t, delta):
    """Developed mid-surface length of the step arc (Gauss quadrature, exact to round-off)."""
    xg, wg = _GAUSS
    u = 0.5 * (xg + 1.0)
    s, ds = _smoothstep(u)
    r, dr = R + t * s, t * ds / delta
    return float(0.5 * delta * np.sum(wg * np.hypot(r, dr)))


def _segments(breaks, h_arc, radius, min_elems=1):
    """Node psi values (2 per element + 1) over consecutive break points, uniform per segment."""
    out = [np.array([breaks[0]])]
    for a, b in zip(breaks[:-1], breaks[1:]):
        n = max(min_elems, math.ceil(radius * (b - a) / h_arc - 1e-9))
        out.append(np.linspace(a, b, 2 * n + 1)[1:])
    return np.concatenate(out)


def _inside(angles, lo, hi, tol=1e-12):
    """Angles (mod 2 pi) shifted into (lo, hi), strictly inside; sorted."""
    a = lo + np.mod(np.asarray(angles) - lo, 2 * math.pi)
    return np.sort(a[(a > lo + tol) & (a < hi - tol)])


def pipe_mesh(diameter: float = 0.25, belt_width: float = 1.0, thickness: float = 0.012,
              pitch: float = 1.5, n_spans: int = 2, roll_length: float = 0.16,
              roll_diameter: float = 0.108, hexagon_offset_deg: float = 0.0, h: float = 0.1,
              n_circ: int = 48, layer: float | None = None, h_layer: float | None = None,
              rolls_as_lines: bool = False, overlap_model: str = "overlap",
              step_length: float | None = None, neutral_offset: float = 0.0) -> PipeMesh:
    """Mesh the formed pipe belt (sizes in m, ``hexagon_offset_deg`` in degrees).

    ``h``: element size along x (``h_layer``, default layer/4, within ``layer`` of each station
    when ``layer`` is given); ``n_circ``: elements round the full circumference (the element arc
    2 pi R / n_circ; the overlap adds its own elements at that size; node columns fall on every
    roll's contact angle and on the overlap's ends). ``overlap_model``: "overlap" (the two edges
    lie on each other) or "none" (seamless ring, W = 2 pi R). ``neutral_offset``: how far outside the
    mid-surface (m, towards the rolls) lies the surface of the belt that keeps its length W when it is
    formed (0: the mid-surface, a symmetric section; a layered belt formed without membrane force:
    -(A^-1 B)_22 with +z into the pipe, run.forming_strain)."""
    D, W, t = float(diameter), float(belt_width), float(thickness)
    if not (D > 0 and t > 0 and pitch > 0 and n_spans >= 1 and h > 0 and n_circ >= 6):
        raise ValueError("pipe_mesh: diameter, thickness, pitch, h must be > 0, n_spans >= 1, n_circ >= 6")
    if overlap_model not in ("overlap", "none"):
        raise ValueError(f"pipe_mesh: overlap_model {overlap_model!r}; allowed: 'overlap', 'none'")
    if roll_length <= 0 or roll_diameter <= 0:
        raise ValueError("pipe_mesh: roll_length and roll_diameter must be > 0")
    R = D / 2 + t / 2
    h_arc = 2 * math.pi * R / n_circ
    angles = roll_angles(hexagon_offset_deg)

    # ---- the spiral: node psi, mid-surface radius, segment of every element column
    if overlap_model == "none":
        W = 2 * math.pi * R
        th1, phi, delta = math.pi / 2, 0.0, 0.0
        psi = _segments(np.concatenate([[th1], _inside(angles, th1, th1 + 2 * math.pi), [th1 + 2 * math.pi]]),
                        h_arc, R)
        r_node = np.full(len(psi), R)
        col_layer = np.zeros((len(psi) - 1) // 2, dtype=np.int64)
        n_in = 0
    else:
        sl = 4 * t if step_length is None else float(step_length)
        delta = sl / R
        e = float(neutral_offset)  # a curve offset by e is e x (the angle it turns) longer: the step turns by delta
        L_step = _step_length(R, t, delta) + e * delta
        phi = (W - (R + e) * (2 * math.pi - delta) - L_step) / (R + t + e)
        if phi <= 0:
            raise ValueError(f"pipe_mesh: belt width {W:g} m does not close the pipe: it needs more than "
                             f"{R * (2 * math.pi - delta) + L_step:g} m (2 pi R with R = D/2 + t/2 = {R:g} m, "
                             f"plus the step) before the edges overlap")
        if phi >= 2 * math.pi - delta - 1e-9:
            raise ValueError(f"pipe_mesh: the overlap ({R * phi:g} m) is not smaller than the rest of the "
                             f"circumference: belt width {W:g} m is more than two turns round D = {D:g} m")
        th1 = math.pi / 2 - phi / 2
        ov = np.concatenate([[th1], _inside(angles, th1, th1 + phi), [th1 + phi]])
        psi_in = _segments(ov, h_arc, R)
        single = np.concatenate([[th1 + phi], _inside(angles, th1 + phi, th1 + 2 * math.pi - delta),
                                 [th1 + 2 * math.pi - delta]])
        psi_s = _segments(single, h_arc, R)
        psi_step = _segments(np.concatenate([[th1 + 2 * math.pi - delta],
                                             _inside(angles, th1 + 2 * math.pi - delta, th1 + 2 * math.pi),
                                             [th1 + 2 * math.pi]]), h_arc, R, min_elems=2)
        psi_out = psi_in + 2 * math.pi  # the same angles: pairs on one radius
        psi = np.concatenate([psi_in, psi_s[1:], psi_step[1:], psi_out[1:]])
        u = (psi - (th1 + 2 * math.pi - delta)) / delta
        r_node = R + t * _smoothstep(u)[0]
        r_node[: len(psi_in)] = R
        n_in = len(psi_in)
        ne = [(len(p) - 1) // 2 for p in (psi_in, psi_s, psi_step, psi_out)]
        col_layer = np.concatenate([np.full(ne[0], 1), np.zeros(ne[1] + ne[2], dtype=np.int64), np.full(ne[3], 2)])

    # ---- rows along x
    L = n_spans * pitch
    if layer is not None:
        if not (0 < 2 * layer < pitch):
            raise ValueError("pipe_mesh: layer must be > 0 and < pitch/2")
        hl = layer / 4 if h_layer is None else h_layer
        xb = []
        for i in range(n_spans):
            xb += [(i * pitch, i * pitch + layer, hl), (i * pitch + layer, (i + 1) * pitch - layer, h),
                   ((i + 1) * pitch - layer, (i + 1) * pitch, hl)]
    else:
        xb = [(i * pitch, (i + 1) * pitch, h) for i in range(n_spans)]
    xs = [np.array([0.0])]
    for a, b, hh in xb:
        n = max(1, math.ceil((b - a) / hh - 1e-9))
        xs.append(np.linspace(a, b, 2 * n + 1)[1:])
    xs = np.concatenate(xs)
    xs[-1] = L
    for i in range(n_spans + 1):  # station rows exactly on i * pitch
        xs[np.argmin(np.abs(xs - i * pitch))] = i * pitch

    n_rows, n_cols = len(xs), len(psi)
    closed = overlap_model == "none"
    n_ucols = n_cols - 1 if closed else n_cols
    rows = np.arange(n_rows)[:, None]
    cols = np.arange(n_cols)[None, :] % n_ucols
    nid = rows * n_ucols + cols  # (n_rows, n_cols) node ids
    psi_u, r_u = psi[:n_ucols], r_node[:n_ucols]
    nodes = np.zeros((n_rows * n_ucols, 3))
    nodes[:, 0] = np.repeat(xs, n_ucols)
    nodes[:, 1] = np.tile(r_u * np.cos(psi_u), n_rows)
    nodes[:, 2] = np.tile(r_u * np.sin(psi_u), n_rows)

    # quad9 with xi along +x and eta along +psi: e_x x e_psi = -e_r, the normal points to the axis
    k0 = np.arange(0, n_rows - 1, 2)[:, None]
    c0 = np.arange(0, n_cols - 1, 2)[None, :]
    loc = [(0, 0), (2, 0), (2, 2), (0, 2), (1, 0), (2, 1), (1, 2), (0, 1), (1, 1)]
    cells = np.stack([nid[k0 + dk, c0 + dc] for dk, dc in loc], axis=-1).reshape(-1, 9)
    layer_of_cell = np.broadcast_to(col_layer[None, :], (k0.shape[0], c0.shape[1])).reshape(-1).copy()
    mesh = ShellMesh(nodes, [CellBlock("quad9", cells)])

    if closed:
        pairs = np.zeros((0, 2), dtype=np.int64)
    else:
        c_out = np.arange(n_cols - n_in, n_cols)
        pairs = np.stack([nid[:, :n_in].ravel(), nid[:, c_out].ravel()], axis=1)
    pn = nodes[pairs[:, 1]] - nodes[pairs[:, 0]] if len(pairs) else np.zeros((0, 3))
    if len(pn):
        pn /= np.linalg.norm(pn, axis=1, keepdims=True)

    # ---- rolls
    outer_cols = np.arange(n_in, n_cols) if not closed else np.arange(n_ucols)  # outermost layer
    rf_col = r_u[outer_cols % n_ucols] + t / 2
    psi_col = psi[outer_cols]
    rolls = []
    stations = [0] if rolls_as_lines else range(n_spans + 1)
    for st in stations:
        xst = st * pitch
        for k, th in enumerate(angles):
            e_r = np.array([0.0, math.cos(th), math.sin(th)])
            e_t = np.array([0.0, -math.sin(th), math.cos(th)])
            d = np.angle(np.exp(1j * (psi_col - th)))
            if rolls_as_lines:
                j = np.flatnonzero(np.abs(d) < 1e-9)
                if len(j) != 1:
                    raise ValueError(f"pipe_mesh: no single node column on roll {k}'s contact line")
                nd = nid[:, outer_cols[j[0]]]
                gap = np.zeros(len(nd))
                r_c = float(rf_col[j[0]])
            else:
                sel = np.flatnonzero((np.cos(d) > 0) & (np.abs(rf_col * np.sin(d)) <= roll_length / 2 + 1e-12))
                if len(sel) == 0:
                    raise ValueError(f"pipe_mesh: roll {k} (length {roll_length:g} m) touches no belt node")
                reach = rf_col[sel] * np.cos(d[sel])
                r_c = float(reach.max())
                row = int(np.flatnonzero(np.abs(xs - xst) < 1e-12)[0])
                nd = nid[row, outer_cols[sel]]
                gap = r_c - reach
            centre = np.array([xst, 0.0, 0.0]) + (r_c + roll_diameter / 2) * e_r
            rolls.append(PipeRoll(st, k, float(th), np.asarray(nd, dtype=np.int64), np.asarray(gap, float),
                                  -e_r, e_t, centre - roll_length / 2 * e_t, centre + roll_length / 2 * e_t))

    node_psi = np.tile(psi_u, n_rows)
    return PipeMesh(mesh, rolls, pairs, pn, D, R, float(pitch), int(n_spans), W, R * phi, t,
                    layer_of_cell, phi, overlap_model, node_psi)


def ring_mesh(diameter: float = 0.25, belt_width: float = 1.0, thickness: float = 0.012,
              length: float = 0.05, n_x: int = 1, n_circ: int = 48, overlap_model: str = "overlap",
              hexagon_offset_deg: float = 0.0, step_length: float | None = None,
              neutral_offset: float = 0.0) -> PipeMesh:
    """The plane-strain slice for the ring's closed form (coupler/scenes/pipe/ring.py): the same
    cross-section extruded over ``length`` (``n_x`` elements), the six rolls as continuous line
    supports along x (gap 0)."""
    return pipe_mesh(diameter, belt_width, thickness, pitch=length, n_spans=1, roll_length=1.0,
                     roll_diameter=0.1, hexagon_offset_deg=hexagon_offset_deg, h=length / n_x,
                     n_circ=n_circ, rolls_as_lines=True, overlap_model=overlap_model,
                     step_length=step_length, neutral_offset=neutral_offset)


def developed_width(pm: PipeMesh) -> float:
    """Developed mid-surface length of one node row along the spiral, m (Simpson's rule on each
    quad9 element's three nodes: the exact arc of the parabola through them to O(h^4))."""
    row = np.flatnonzero(pm.mesh.nodes[:, 0] == pm.mesh.nodes[:, 0].min())
    order = row[np.argsort(pm.node_psi[row])]
    p = pm.mesh.nodes[order][:, 1:]
    if pm.overlap_model == "none":
        p = np.vstack([p, p[:1]])
    total = 0.0
    for a in range(0, len(p) - 2, 2):
        p0, p1, p2 = p[a], p[a + 1], p[a + 2]
        # parabola x(s) = p0 N0 + p1 N1 + p2 N2 on s in [-1, 1]; length by Gauss quadrature
        xg, wg = _GAUSS
        dx = np.outer(xg - 0.5, p0) + np.outer(-2 * xg, p1) + np.outer(xg + 0.5, p2)
        total += float(np.sum(wg * np.linalg.norm(dx, axis=1)))
    return total
