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
  straight-sided quad, node 8 of a quad9). With this S, and only with it (not with the area
  centroid), *both* families of sub-areas below have opposite pairs summing to A/2;
- corner sub-area A(k): the quadrilateral (v_k, m_next, S, m_prev);
- mid-side sub-area T(m): the quadrilateral (S, v_a, m, v_b) of the edge's two corners;
  for straight sides that is the triangle (S, v_a, v_b);
- weights, linear in the area fractions, fitted so that they equal eq. 2.11 exactly
  (W_k = integral N_k dA / A) for every planar straight-sided (bilinear) quad:
      quad8:  W_corner = -5/36 + (2/9) A(k)/A_c,  W_mid = 1/6 + (2/3) T(m)/A_t
      quad9:  W_corner = -1/36 + (2/9) A(k)/A_c,  W_mid = -1/18 + (2/3) T(m)/A_t, W_centre = 4/9
  with A_c = sum of A(k), A_t = sum of T(m) (both = A for planar elements; normalising by
  each family's own sum keeps sum W = 1 exactly on warped ones).
  Check: undistorted A(k)/A = T(m)/A = 1/4 gives -1/12, 1/3 and 1/36, 1/9; opposite pairs
  give -2/12 and 2/3, the paper's statement.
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
from .shape_functions import shape, shape_grad

_COEF = {  # (corner const, corner slope, mid const, mid slope, centre)
    "quad8": (-5 / 36, 2 / 9, 1 / 6, 2 / 3, None),
    "quad9": (-1 / 36, 2 / 9, -1 / 18, 2 / 3, 4 / 9),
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
    Tm = np.stack([tri(S, v[:, i], m[:, i]) + tri(S, m[:, i], v[:, (i + 1) % 4]) for i in range(4)], 1)
    W = np.empty((M, X.shape[1]))
    W[:, :4] = c0 + c1 * Ak / Ak.sum(1, keepdims=True)
    W[:, 4:8] = m0 + m1 * Tm / Tm.sum(1, keepdims=True)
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
