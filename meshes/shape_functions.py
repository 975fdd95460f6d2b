"""Quadratic shell-element shape functions in gmsh/meshio node order, vectorised over points.

Reference elements:
- ``triangle6``: unit triangle, (xi, eta) >= 0, xi + eta <= 1; nodes v0 (0,0), v1 (1,0),
  v2 (0,1), m01, m12, m20.
- ``quad8`` (serendipity) and ``quad9`` (Lagrange): [-1, 1]^2; corners counter-clockwise
  from (-1,-1), then mid-sides m01, m12, m23, m30, then (quad9) the centre.

``shape(cell_type, xi)`` returns N with shape (P, k); ``shape_grad`` returns dN/dxi with
shape (P, k, 2) for points ``xi`` of shape (P, 2).
"""
from __future__ import annotations

import numpy as np

REF_NODES = {
    "triangle6": np.array([[0, 0], [1, 0], [0, 1], [0.5, 0], [0.5, 0.5], [0, 0.5]], dtype=float),
    "quad8": np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [0, -1], [1, 0], [0, 1], [-1, 0]], dtype=float),
    "quad9": np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [0, -1], [1, 0], [0, 1], [-1, 0], [0, 0]],
                      dtype=float),
}
N_CORNERS = {"triangle6": 3, "quad8": 4, "quad9": 4}
# reference-domain area: turns the sub-triangle Jacobian into an area fraction
REF_AREA = {"triangle6": 0.5, "quad8": 4.0, "quad9": 4.0}


def _split(xi):
    xi = np.asarray(xi, dtype=float)
    return xi[..., 0], xi[..., 1]


def shape(cell_type: str, xi: np.ndarray) -> np.ndarray:
    x, y = _split(xi)
    if cell_type == "triangle6":
        l0, l1, l2 = 1.0 - x - y, x, y
        return np.stack([l0 * (2 * l0 - 1), l1 * (2 * l1 - 1), l2 * (2 * l2 - 1),
                         4 * l0 * l1, 4 * l1 * l2, 4 * l2 * l0], axis=-1)
    if cell_type == "quad8":
        r = REF_NODES["quad8"]
        xc, yc = r[:4, 0], r[:4, 1]
        xs, ys = x[..., None], y[..., None]
        corners = 0.25 * (1 + xs * xc) * (1 + ys * yc) * (xs * xc + ys * yc - 1)
        mids = np.stack([0.5 * (1 - x * x) * (1 - y), 0.5 * (1 + x) * (1 - y * y),
                         0.5 * (1 - x * x) * (1 + y), 0.5 * (1 - x) * (1 - y * y)], axis=-1)
        return np.concatenate([corners, mids], axis=-1)
    if cell_type == "quad9":
        lx, ly = _lagrange3(x), _lagrange3(y)
        return _tensor9(lx, ly)
    raise ValueError(f"unknown cell type {cell_type!r}; allowed: {sorted(REF_NODES)}")


def shape_grad(cell_type: str, xi: np.ndarray) -> np.ndarray:
    x, y = _split(xi)
    if cell_type == "triangle6":
        l0, l1, l2 = 1.0 - x - y, x, y
        # dL/dxi = (-1, 1, 0), dL/deta = (-1, 0, 1)
        dx = np.stack([-(4 * l0 - 1), 4 * l1 - 1, 0 * x, 4 * (l0 - l1), 4 * l2, -4 * l2], axis=-1)
        dy = np.stack([-(4 * l0 - 1), 0 * x, 4 * l2 - 1, -4 * l1, 4 * l1, 4 * (l0 - l2)], axis=-1)
        return np.stack([dx, dy], axis=-1)
    if cell_type == "quad8":
        r = REF_NODES["quad8"]
        xc, yc = r[:4, 0], r[:4, 1]
        xs, ys = x[..., None], y[..., None]
        cdx = 0.25 * xc * (1 + ys * yc) * (2 * xs * xc + ys * yc)
        cdy = 0.25 * yc * (1 + xs * xc) * (xs * xc + 2 * ys * yc)
        mdx = np.stack([-x * (1 - y), 0.5 * (1 - y * y), -x * (1 + y), -0.5 * (1 - y * y)], axis=-1)
        mdy = np.stack([-0.5 * (1 - x * x), -y * (1 + x), 0.5 * (1 - x * x), -y * (1 - x)], axis=-1)
        return np.stack([np.concatenate([cdx, mdx], -1), np.concatenate([cdy, mdy], -1)], axis=-1)
    if cell_type == "quad9":
        lx, ly = _lagrange3(x), _lagrange3(y)
        dlx, dly = _dlagrange3(x), _dlagrange3(y)
        return np.stack([_tensor9(dlx, ly), _tensor9(lx, dly)], axis=-1)
    raise ValueError(f"unknown cell type {cell_type!r}; allowed: {sorted(REF_NODES)}")


def _lagrange3(s):
    """1D quadratic Lagrange basis on nodes -1, 0, 1 (last axis)."""
    return np.stack([0.5 * s * (s - 1), 1 - s * s, 0.5 * s * (s + 1)], axis=-1)


def _dlagrange3(s):
    return np.stack([s - 0.5, -2 * s, s + 0.5], axis=-1)


# (i, j) index of each quad9 node in the 1D bases (0 <-> -1, 1 <-> 0, 2 <-> +1)
_Q9_IJ = np.array([[0, 0], [2, 0], [2, 2], [0, 2], [1, 0], [2, 1], [1, 2], [0, 1], [1, 1]])


def _tensor9(lx, ly):
    return lx[..., _Q9_IJ[:, 0]] * ly[..., _Q9_IJ[:, 1]]


def surface_jacobian(cell_type: str, xi: np.ndarray, X: np.ndarray):
    """Point, tangents and area factor of the isoparametric map.

    ``xi`` (n, Q, 2) points per element, ``X`` (n, k, 3) element node coordinates.
    Returns x (n, Q, 3), x_xi (n, Q, 3), x_eta (n, Q, 3), J = |x_xi x x_eta| (n, Q).
    """
    n, q = xi.shape[:2]
    N = shape(cell_type, xi)  # (n, Q, k)
    dN = shape_grad(cell_type, xi)  # (n, Q, k, 2)
    x = np.einsum("nqk,nkd->nqd", N, X)
    t = np.einsum("nqkr,nkd->nqrd", dN, X)
    cr = np.cross(t[:, :, 0], t[:, :, 1])
    return x, t[:, :, 0], t[:, :, 1], np.sqrt(np.einsum("nqd,nqd->nq", cr, cr))
