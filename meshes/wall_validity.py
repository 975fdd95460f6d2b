"""Is a deformed DEM wall still a wall LIGGGHTS can read? Judged against the undeformed one.

LIGGGHTS 3.8 drops, rejects or aborts on bad facets without saying which (reference notes:
a collapsed facet, two vertices 14 um apart, ended a run in MPI_ABORT with no ERROR line).
``meshes.facets.validate_facets`` catches what its mesh reader drops by rule (coincident
vertices to 1e-8 m, duplicates, outside the box); this module catches what a *swap* can do
to a wall that was valid when undeformed:

- **inverted**: a facet whose normal turned by more than ``MAX_TURN`` from its undeformed
  normal. The linear shell is refused past a sag of 3.3 % of the pitch (slopes ~0.13 rad);
  a facet turned by 60 deg is no belt deformation but a broken wall.
- **collapsed or sliver**: a facet whose shape quality q = 4 sqrt(3) A / (e1^2 + e2^2 + e3^2)
  (1 for an equilateral triangle, 0 for a degenerate one) or whose shortest edge fell below
  ``MIN_KEEP`` of its undeformed value. The belt strains by well under 1 %: a facet that lost
  half its quality has been folded, not stretched.
- **below the particle scale** (with ``radius``): a facet whose undeformed longest edge is shorter
  than the particle radius (the slivers of a roll gap, at the end of a roll's line support) is
  a detail no particle resolves: its folds are the shell's local answer at a support's end (a
  singular point of a line support), not a broken wall. It is judged by what the engine itself
  cannot take only: degenerate (shape quality below ``MIN_QUALITY_SMALL``, an edge below
  ``MIN_EDGE``: 3.8 aborted on one 14 um long; its mesh walls are two-sided, so a sliver folded
  over at a roll's end, facing away, is no problem for it: the heavy designed ore conveyor d00's
  first start-up swap turned one by 93 deg under particles of 32 mm radius).
- **outside the box**: any vertex (the reader would drop the facet and shift later ids).
- **seam open**: on a periodic axis, the wall's vertices at the lower end of the period and
  those at its upper end must be the same points but for the period: a step along the
  surface normal there is a ledge every particle crossing the seam hits; allowed is
  ``SEAM_TOL`` particle radii.

``close_seam`` closes the seam before the check: the FE cell's end stations are one idler
of the periodic DEM cell, but the FE answer there is not periodic (1.5 mm apart at the roll
gap of a fabric belt during its start-up), so both ends get the mean of the two.

The first problem found is returned as a ``WallProblem`` naming the facet, its parent
element and where it is; the caller turns it into the user's message.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .facets import FacetMesh

MAX_TURN = math.radians(60.0)  # rad; the linear shell's slopes stay below ~0.13 rad
MIN_KEEP = 0.5  # fraction of the undeformed quality / shortest edge a facet keeps at least
MIN_QUALITY_SMALL = 0.01  # shape quality a facet below the particle scale keeps at least (degenerate below)
MIN_EDGE = 1e-4  # m; the shortest edge any facet keeps (7 x the 14 um that made 3.8 abort)
SEAM_TOL = 0.05  # particle radii: a step at the periodic seam below a contact's overlap (~1-4 % r)


@dataclass(frozen=True)
class WallProblem:
    kind: str  # 'inverted', 'collapsed', 'outside', 'seam'
    facet: int  # -1 where no single facet is to blame
    parent: int
    where: tuple  # (x, y, z) of the facet's centroid (or the seam point), m
    detail: str


def quality(v: np.ndarray) -> np.ndarray:
    """(F,) shape quality 4 sqrt(3) A / sum(edge^2) of (F, 3, 3) triangles: 1 equilateral, 0 degenerate."""
    e2 = np.sum((v - np.roll(v, 1, axis=1)) ** 2, axis=(1, 2))
    area = 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(e2 > 0, 4.0 * math.sqrt(3.0) * area / e2, 0.0)


def _shortest_edge(v):
    return np.min(np.linalg.norm(v - np.roll(v, 1, axis=1), axis=2), axis=1)


def check_wall(wall: FacetMesh, reference: FacetMesh, box=None, periodic=(False, False, False),
               radius: float | None = None) -> WallProblem | None:
    """The first problem of ``wall`` (same facets as ``reference``, displaced), or None."""
    v, v0 = wall.vertices, reference.vertices
    if v.shape != v0.shape:
        raise ValueError("a wall is judged against the undeformed wall of the same facets")

    def problem(kind, i, detail):
        return WallProblem(kind, int(i), int(wall.parent[i]), tuple(float(c) for c in v[i].mean(axis=0)), detail)

    q, q0 = quality(v), quality(v0)
    e, e0 = _shortest_edge(v), _shortest_edge(v0)
    small = (np.max(np.linalg.norm(v0 - np.roll(v0, 1, axis=1), axis=2), axis=1) < radius if radius
             else np.zeros(len(v), bool))
    with np.errstate(invalid="ignore", divide="ignore"):
        keep = np.minimum(q / q0, e / e0)
    bad = np.where(small, (q < MIN_QUALITY_SMALL) | (e < MIN_EDGE), (keep < MIN_KEEP) | (e < MIN_EDGE))
    if bad.any():
        i = int(np.flatnonzero(bad)[np.argmin(keep[bad])])
        rule = (f"where a facet below the particle scale keeps a quality of {MIN_QUALITY_SMALL:g} and edges of "
                f"{1e3 * MIN_EDGE:g} mm" if small[i] else f"where at least {100 * MIN_KEEP:.0f} % is allowed")
        return problem("collapsed", i, f"its shortest edge is {1e3 * e[i]:.3g} mm (undeformed {1e3 * e0[i]:.3g} mm) "
                       f"and its shape quality {q[i]:.3g} (undeformed {q0[i]:.3g}): it kept {100 * keep[i]:.0f} % "
                       f"{rule}; {int(bad.sum())} such facet(s)")
    n, n0 = wall.normals(), reference.normals()
    cos = np.einsum("ij,ij->i", np.nan_to_num(n), np.nan_to_num(n0))
    turned = (cos < math.cos(MAX_TURN)) & ~small
    if turned.any():
        i = int(np.flatnonzero(turned)[np.argmin(cos[turned])])
        ang = math.degrees(math.acos(float(np.clip(cos[i], -1.0, 1.0))))
        return problem("inverted", i, f"its normal turned by {ang:.0f} deg from the undeformed wall's (at most "
                       f"{math.degrees(MAX_TURN):.0f} deg); {int(turned.sum())} such facet(s)")
    if box is not None:
        box = np.asarray(box, dtype=float).reshape(3, 2)
        out = np.any((v < box[:, 0]) | (v > box[:, 1]), axis=(1, 2))
        if out.any():
            i = int(np.flatnonzero(out)[0])
            return problem("outside", i, f"a vertex lies outside the DEM box {np.round(box, 4).tolist()}; "
                           f"{int(out.sum())} such facet(s)")
    if box is not None and radius:
        seam = seam_step(wall, reference, box, periodic)
        if seam is not None and seam[0] > SEAM_TOL * radius:
            step, at = seam
            return WallProblem("seam", -1, -1, tuple(float(c) for c in at),
                               f"the wall at the two ends of the periodic cell steps by {1e3 * step:.3g} mm along its normal there "
                               f"(at most {SEAM_TOL:g} particle radii = {1e3 * SEAM_TOL * radius:.3g} mm)")
    return None


def seam_pairs(reference: FacetMesh, box, periodic) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """Per periodic axis: (axis, vertex rows at the lower end, the same points' rows at the
    upper end) of the flattened (3F, 3) vertex array, matched on the undeformed wall (equal
    coordinates but for one period)."""
    box = np.asarray(box, dtype=float).reshape(3, 2)
    p0 = reference.vertices.reshape(-1, 3)
    out = []
    for ax, per in enumerate(periodic):
        if not per:
            continue
        lo, hi = box[ax]
        tol = 1e-9 * max(1.0, hi - lo)
        a, b = np.flatnonzero(np.abs(p0[:, ax] - lo) < tol), np.flatnonzero(np.abs(p0[:, ax] - hi) < tol)
        others = [k for k in range(3) if k != ax]
        key_a = {}
        for i in a:
            key_a.setdefault(tuple(np.round(p0[i, others] / 1e-7).astype(np.int64)), []).append(i)
        ia, ib = [], []
        for i in b:
            for j in key_a.get(tuple(np.round(p0[i, others] / 1e-7).astype(np.int64)), []):
                ia.append(j)
                ib.append(i)
        if ia:
            out.append((ax, np.array(ia), np.array(ib)))
    return out


def close_seam(wall: FacetMesh, pairs) -> float:
    """Give both ends of each seam point the mean of their positions (but for the axis):
    the FE cell's two end stations are one idler of the periodic DEM cell, but the FE answer
    there is not periodic (mirror conditions, a window's noise). Returns the largest distance
    closed, m."""
    p = wall.vertices.reshape(-1, 3)
    worst = 0.0
    for ax, ia, ib in pairs:
        others = [k for k in range(3) if k != ax]
        mean = 0.5 * (p[ia][:, others] + p[ib][:, others])
        worst = max(worst, float(np.linalg.norm(p[ia][:, others] - p[ib][:, others], axis=1).max(initial=0.0)))
        for rows in (ia, ib):
            for c, k in enumerate(others):
                p[rows, k] = mean[:, c]
    wall.vertices = p.reshape(-1, 3, 3)
    return worst


def seam_step(wall: FacetMesh, reference: FacetMesh, box, periodic) -> tuple[float, np.ndarray] | None:
    """(largest step along the surface normal, where) between wall vertices that are one
    point of the periodic seam; None without a periodic axis or matched points."""
    p = wall.vertices.reshape(-1, 3)
    # the step that matters is along the surface normal: a tangential shift of the seam's
    # vertices (a roll holds the belt radially only) leaves the two ends coplanar
    n0 = np.repeat(np.nan_to_num(reference.normals()), 3, axis=0)
    box = np.asarray(box, dtype=float).reshape(3, 2)
    worst = None
    for ax, ia, ib in seam_pairs(reference, box, periodic):
        shift = np.zeros(3)
        shift[ax] = box[ax, 1] - box[ax, 0]
        d = np.abs(np.einsum("ij,ij->i", p[ib] - p[ia] - shift, n0[ia]))
        j = int(np.argmax(d))
        if worst is None or d[j] > worst[0]:
            worst = (float(d[j]), p[ia[j]])
    return worst
