"""Each particle-wall contact force applied at its contact point through N_k there.

Reference coordinates of a contact: barycentric coordinates of the contact point in its
facet (after projection onto the facet's plane) interpolate the facet's ``ref_coords``.
With ``project=True`` (default) a few Gauss-Newton steps then move xi to the foot of the
point on the parent's curved mid-surface, min |x(xi) - p|, because barycentric
interpolation alone is off wherever the isoparametric map is not affine on the facet
(any distorted quad, any curved element). The offset of the DEM wall (thickness/2) is
removed by the same projection.

What it preserves: total force exactly; the moment of each F_c acting at x(xi_c)
(``surface_points``), which is the contact point itself when it lies on the element's
surface (planar elements), and its normal projection otherwise: then moments differ from
those at the contact points by (p - x(xi)) x F, zero for forces along the normal.
"""
from __future__ import annotations

import numpy as np

from .linear_map import TransferOperator, block_selection, check_parents, concat
from meshes.shape_functions import shape, shape_grad


def reference_coords(mesh, facets, facet_ids, points, project: bool = True, iterations: int = 10,
                     tol: float = 1e-13):
    """xi (C, 2) of every contact in its parent element (the facet's parent)."""
    fid = np.asarray(facet_ids, dtype=np.int64).reshape(-1)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(fid) and (fid.min() < 0 or fid.max() >= len(facets)):
        raise ValueError(f"facet ids must lie in 0..{len(facets) - 1}")
    v = facets.vertices[fid]
    e1, e2, d = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0], p - v[:, 0]
    a, b, c = (np.einsum("nd,nd->n", e1, e1), np.einsum("nd,nd->n", e1, e2), np.einsum("nd,nd->n", e2, e2))
    r1, r2 = np.einsum("nd,nd->n", d, e1), np.einsum("nd,nd->n", d, e2)
    det = a * c - b * b
    l1, l2 = (c * r1 - b * r2) / det, (a * r2 - b * r1) / det
    ref = facets.ref_coords[fid]
    xi = (1 - l1 - l2)[:, None] * ref[:, 0] + l1[:, None] * ref[:, 1] + l2[:, None] * ref[:, 2]
    if not project:
        return xi
    parent = facets.parent[fid]
    for block, first, sel in block_selection(mesh, parent):
        X = mesh.nodes[block.cells[parent[sel] - first]]
        z, q = xi[sel], p[sel]
        Xt = X.transpose(0, 2, 1)  # (n, 3, k): batched matmul beats einsum here
        act = np.arange(len(z))  # iterate only the points not yet converged
        for _ in range(iterations):  # Gauss-Newton: quadratic convergence when planar
            za, Xa = z[act], Xt[act]
            x = (Xa @ shape(block.cell_type, za)[..., None])[..., 0]
            t = Xa @ shape_grad(block.cell_type, za)  # (n, 3, 2)
            tu, tv, r = t[..., 0], t[..., 1], q[act] - x
            a, b, c = (tu * tu).sum(1), (tu * tv).sum(1), (tv * tv).sum(1)
            g1, g2 = (tu * r).sum(1), (tv * r).sum(1)
            det = a * c - b * b
            dz = np.stack([(c * g1 - b * g2) / det, (a * g2 - b * g1) / det], axis=1)
            z[act] = za + dz
            act = act[np.abs(dz).max(axis=1) >= tol]
            if len(act) == 0:
                break
        xi[sel] = z
    return xi


def contact_operator(mesh, facets, facet_ids, points, project: bool = True) -> TransferOperator:
    fid = np.asarray(facet_ids, dtype=np.int64).reshape(-1)
    check_parents(mesh, facets.parent)
    xi = reference_coords(mesh, facets, fid, points, project)
    parent = facets.parent[fid]
    parts = []
    for block, first, sel in block_selection(mesh, parent):
        cells = block.cells[parent[sel] - first]
        N = shape(block.cell_type, xi[sel])
        parts.append((cells.ravel(), np.repeat(sel, cells.shape[1]), N.ravel()))
    return concat(parts, len(mesh.nodes), len(fid))


def surface_points(mesh, facets, facet_ids, points, project: bool = True) -> np.ndarray:
    """x(xi_c) (C, 3): where the contact method effectively applies each contact force."""
    fid = np.asarray(facet_ids, dtype=np.int64).reshape(-1)
    xi = reference_coords(mesh, facets, fid, points, project)
    parent = facets.parent[fid]
    out = np.zeros((len(fid), 3))
    for block, first, sel in block_selection(mesh, parent):
        X = mesh.nodes[block.cells[parent[sel] - first]]
        out[sel] = np.einsum("nk,nkd->nd", shape(block.cell_type, xi[sel]), X)
    return out
