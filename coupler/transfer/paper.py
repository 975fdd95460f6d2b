"""The seed's weight-factor method (Dratt et al. 2012, section 2, eqs. 2.11-2.15).

Facet forces are summed per element (the element "load vector" F_i) and spread to the
element's nodes with weight factors W_k (sum 1), shared nodes summed (Figure 2):

- triangle6: 0 at corners, 1/3 at mid-edge nodes, for any planar straight-sided shape
  (the paper: "the weight factors of the master triangle stay the same"); kept as the
  approximation for curved ones too.
- quad8 (undistorted: -1/12 corners, 1/3 mid-sides) and quad9 (our extension, undistorted
  1/36, 1/9, 4/9): through sub-areas, so that distorted and warped elements are covered.

Interpretation of eqs. 2.12-2.15 (their formulas are lost in the extracted text; what
survives: Figure 3 relates sub-areas A_i(k) to the element's centre S; "the sum of opposite
individual areas A_i(k) is half of the area A_i"; then the corner weights of opposite nodes
sum to -2/12 and the mid-side ones to 2/3; and the sub-area weights "match" the ones from
integrating eq. 2.11 on the distorted planar element). We take:

- S = x(0, 0), the image of the reference centre (the bimedian intersection of a
  straight-sided quad, node 8 of a quad9);
- sub-area A(k) of corner k: the quadrilateral (v_k, m_next, S, m_prev), i.e. S joined to
  the mid-side nodes. For a straight-sided quad it is exactly the image of the reference
  quadrant (iso-lines of a bilinear map are straight) and opposite pairs sum to A/2 for any
  S, the paper's statement; a mid-side node uses the half element on its side,
  H(m) = A(a) + A(b) of its edge's corners;
- weights linear in the area fractions, fitted so that they equal eq. 2.11 exactly
  (W_k = integral N_k dA / A, uniform load) on every planar straight-sided quad, where the
  Jacobian is linear in (xi, eta) and the quadrant areas carry its two slopes:
      quad8:  W_corner = -5/36 + (2/9) A(k)/A,  W_mid = 1/9 + (4/9) H(m)/A
      quad9:  W_corner = -1/36 + (2/9) A(k)/A,  W_mid = -1/9 + (4/9) H(m)/A,  W_centre = 4/9
  with A = sum of the A(k) (so sum W = 1 exactly on any shape).
  Check: undistorted A(k)/A = 1/4, H/A = 1/2 give -1/12, 1/3 and 1/36, 1/9, 4/9; opposite
  corners sum to -2/12 and opposite mid-sides to 2/3 on any shape, the paper's statement.
  (A triangle (S, v_a, v_b) per mid-side, a natural reading of Figure 3, is *not* exact:
  the reference diagonals map to curves; tested, it is off by several per cent.)
- sub-areas are signed, measured along the element normal at S, so warped ("wrapped") and
  curved elements use the same relations "automatically as an approximation".

What it preserves: the total force exactly (sum W = 1); the moment of F_i placed at
sum_k W_k x_k, which is the element's area centroid for planar straight-sided elements
and only approximately so otherwise. It never sees where inside an element the facet
forces act, so the moment of the actual facet forces is not preserved.
"""
from __future__ import annotations

import numpy as np

from .linear_map import TransferOperator, block_selection, check_parents, concat
from meshes.shape_functions import shape, shape_grad

_COEF = {  # (corner const, corner slope, mid const, mid slope, centre)
    "quad8": (-5 / 36, 2 / 9, 1 / 9, 4 / 9, None),
    "quad9": (-1 / 36, 2 / 9, -1 / 9, 4 / 9, 4 / 9),
}


def weight_factors(cell_type: str, X: np.ndarray) -> np.ndarray:
    """(M, k) weight factors of M elements with node coordinates X (M, k, 3)."""
    M = len(X)
    if cell_type == "triangle6":
        return np.tile([0, 0, 0, 1 / 3, 1 / 3, 1 / 3], (M, 1)).astype(float)
    c0, c1, m0, m1, cc = _COEF[cell_type]
    centre = np.zeros((1, 2))
    S = np.einsum("k,mkd->md", shape(cell_type, centre)[0], X)
    t = np.einsum("kr,mkd->mrd", shape_grad(cell_type, centre)[0], X)
    n = np.cross(t[:, 0], t[:, 1])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    v, m = X[:, :4], X[:, 4:8]

    def tri(a, b, c):  # signed area along n
        return 0.5 * np.einsum("md,md->m", np.cross(b - a, c - a), n)

    Ak = np.stack([tri(v[:, i], m[:, i], S) + tri(v[:, i], S, m[:, (i - 1) % 4]) for i in range(4)], 1)
    A = Ak.sum(1, keepdims=True)
    H = Ak + np.roll(Ak, -1, axis=1)  # mid-side i sits between corners i and i+1
    W = np.empty((M, X.shape[1]))
    W[:, :4] = c0 + c1 * Ak / A
    W[:, 4:8] = m0 + m1 * H / A
    if cc is not None:
        W[:, 8] = cc
    return W


def paper_operator(mesh, facets) -> TransferOperator:
    check_parents(mesh, facets.parent)
    parts = []
    for block, first, sel in block_selection(mesh, facets.parent):
        el = facets.parent[sel] - first
        used, inv = np.unique(el, return_inverse=True)
        W = weight_factors(block.cell_type, mesh.nodes[block.cells[used]])  # per element, once
        k = W.shape[1]
        parts.append((block.cells[used][inv].ravel(), np.repeat(sel, k), W[inv].ravel()))
    return concat(parts, len(mesh.nodes), len(facets))


def element_weight_centroids(mesh) -> np.ndarray:
    """(n_cells, 3) sum_k W_k x_k: where the paper method effectively puts each element load."""
    out = []
    for block in mesh.blocks:
        X = mesh.nodes[block.cells]
        out.append(np.einsum("mk,mkd->md", weight_factors(block.cell_type, X), X))
    return np.concatenate(out) if out else np.zeros((0, 3))
