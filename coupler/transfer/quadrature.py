"""Gauss rules on the unit triangle (collapsed Gauss-Legendre product, any order).

``triangle_rule(n)`` gives n*n points as barycentric weights (Q, 3) of the triangle's vertices
and weights (Q,) summing to 1/2 (the unit triangle's area). Exact for polynomials of total
degree 2n - 2 (the collapse adds one degree); n = 4 covers the degree-5 integrands of a
quadratic element's load and moment on a straight-sided planar element with margin.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=None)
def triangle_rule(n: int = 4):
    g, w = np.polynomial.legendre.leggauss(n)
    g, w = 0.5 * (g + 1.0), 0.5 * w  # on [0, 1]
    u, v = np.meshgrid(g, g, indexing="ij")
    wu, wv = np.meshgrid(w, w, indexing="ij")
    x = u.ravel()
    y = ((1.0 - u) * v).ravel()
    wt = (wu * wv * (1.0 - u)).ravel()
    bary = np.stack([1.0 - x - y, x, y], axis=1)
    bary.setflags(write=False)
    wt.setflags(write=False)
    return bary, wt
