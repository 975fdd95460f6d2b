"""Consistent nodal loads: f_k = integral of N_k t dA on the real (curved, distorted) element.

The traction is constant on each facet's image, t_f = F_f / A_f, where A_f is the area of
the facet's curved image (the facet's reference sub-triangle mapped through the parent's
isoparametric map), so the nodal forces of each facet sum to F_f exactly. Integrals use a
collapsed Gauss rule on the reference sub-triangle (``quadrature.triangle_rule``).

What it preserves: total force exactly; the moment of each F_f acting at the centroid of
the facet's curved image (``facet_images``), exactly for the quadrature used: the identity
sum_k x_k x f_k = sum_f integral x x t_f dA holds because sum_k N_k x_k = x (isoparametric).
The centroid itself is exact for planar straight-sided elements and converges with the
rule's order otherwise.
"""
from __future__ import annotations

import numpy as np

from .linear_map import TransferOperator, block_selection, check_parents, concat
from .quadrature import triangle_rule
from meshes.shape_functions import shape, shape_grad

# more distinct reference sub-triangles than this: evaluate per facet instead of per pattern
_MAX_PATTERNS = 64


def _image_integrals(cell_type, X, ref, order, want_moment):
    """Per facet: integral N_k dA (n, k), area (n,), integral x dA (n, 3) or None."""
    bary, w = triangle_rule(order)
    e1, e2 = ref[:, 1] - ref[:, 0], ref[:, 2] - ref[:, 0]
    det_sub = np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])  # (n,)
    pats, inv = _patterns(ref.reshape(len(ref), 6))
    n, k = X.shape[:2]
    Nint = np.empty((n, k))
    mom = np.empty((n, 3)) if want_moment else None
    if len(pats) <= _MAX_PATTERNS:
        groups = [(np.flatnonzero(inv == p), pats[p].reshape(1, 3, 2)) for p in range(len(pats))]
    else:
        groups = [(np.arange(n), ref)]
    for idx, r in groups:
        xi = np.einsum("qi,pid->pqd", bary, r)  # (1 or n, Q, 2)
        Q = xi.shape[1]
        N = shape(cell_type, xi.reshape(-1, 2)).reshape(len(r), Q, k)
        dN = shape_grad(cell_type, xi.reshape(-1, 2)).reshape(len(r), Q, k, 2)
        Xs = X[idx]  # (m, k, 3)
        if len(r) == 1:  # one pattern: a single (k, 2Q) matrix for all facets, BLAS does it
            t = (Xs.transpose(0, 2, 1) @ dN[0].transpose(1, 0, 2).reshape(k, Q * 2)).reshape(len(idx), 3, Q, 2)
            J = _cross_norm(t[:, :, :, 0], t[:, :, :, 1], axis=1)  # (m, Q)
            dA = J * (w * det_sub[idx, None])  # (m, Q)
            Nint[idx] = dA @ N[0]
            if want_moment:
                x = Xs.transpose(0, 2, 1) @ N[0].T  # (m, 3, Q)
                mom[idx] = np.einsum("mdq,mq->md", x, dA)
        else:
            t = np.einsum("nqkr,nkd->nqrd", dN, Xs)
            J = _cross_norm(t[:, :, 0], t[:, :, 1], axis=2)
            dA = J * (w * det_sub[idx, None])
            Nint[idx] = np.einsum("nqk,nq->nk", N, dA)
            if want_moment:
                mom[idx] = np.einsum("nqk,nkd,nq->nd", N, Xs, dA)
    area = Nint.sum(axis=1)  # partition of unity: sum_k N_k = 1
    return Nint, area, mom


def _cross_norm(a, b, axis):
    """|a x b| along ``axis`` (np.cross is slow on large strided arrays)."""
    a0, a1, a2 = (np.take(a, i, axis=axis) for i in range(3))
    b0, b1, b2 = (np.take(b, i, axis=axis) for i in range(3))
    return np.sqrt((a1 * b2 - a2 * b1) ** 2 + (a2 * b0 - a0 * b2) ** 2 + (a0 * b1 - a1 * b0) ** 2)


def _patterns(keys):
    """Distinct rows of ``keys`` and each row's pattern index.

    A 1D sort of a random projection is much faster than np.unique(axis=0); the grouping
    is then verified exactly and the slow path taken if two rows ever collide.
    """
    h = keys @ np.array([1.0, 0.7548776662, 0.5698402910, 0.3247179572, 0.2055694304, 0.1401019])
    _, first, inv = np.unique(h, return_index=True, return_inverse=True)
    inv = inv.reshape(-1)
    pats = keys[first]
    if np.array_equal(pats[inv], keys):
        return pats, inv
    pats, inv = np.unique(keys, axis=0, return_inverse=True)
    return pats, inv.reshape(-1)


def consistent_operator(mesh, facets, order: int = 4) -> TransferOperator:
    check_parents(mesh, facets.parent)
    parts = []
    for block, first, sel in block_selection(mesh, facets.parent):
        cells = block.cells[facets.parent[sel] - first]
        Nint, area, _ = _image_integrals(block.cell_type, mesh.nodes[cells], facets.ref_coords[sel], order,
                                         want_moment=False)
        if np.any(area <= 0):
            bad = sel[np.flatnonzero(area <= 0)[0]]
            raise ValueError(f"facet {bad} (element {facets.parent[bad]}): image area {area.min():g} <= 0")
        parts.append((cells.ravel(), np.repeat(sel, cells.shape[1]), (Nint / area[:, None]).ravel()))
    return concat(parts, len(mesh.nodes), len(facets))


def facet_images(mesh, facets, order: int = 4):
    """Area (F,) and centroid (F, 3) of every facet's curved image, with the same rule."""
    area = np.zeros(len(facets))
    cen = np.zeros((len(facets), 3))
    for block, first, sel in block_selection(mesh, facets.parent):
        cells = block.cells[facets.parent[sel] - first]
        _, a, m = _image_integrals(block.cell_type, mesh.nodes[cells], facets.ref_coords[sel], order,
                                   want_moment=True)
        area[sel], cen[sel] = a, m / a[:, None]
    return area, cen
