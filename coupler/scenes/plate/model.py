"""The plate's FE side: its line supports, and the closed form it is compared with."""
from __future__ import annotations

import numpy as np

from adapters.interfaces import KAPPA_SHEAR, Support


def supports(mesh, L):
    x = mesh.nodes[:, 0]
    tol = 1e-9 * L
    left = np.flatnonzero(np.abs(x) < tol)
    right = np.flatnonzero(np.abs(x - L) < tol)
    # Pinned line at x = 0, roller line at x = L: no membrane restraint, as in the closed form.
    return [Support(left, (0, 1, 2)), Support(right, (1, 2))]



def closed_form(x, case) -> np.ndarray:
    """Timoshenko beam (exact for the plate when poisson_ratio = 0) under the mean pressure:
    w(x) = q x (L^3 - 2 L x^2 + x^3) / (24 E I) + q x (L - x) / (2 kappa G A), q per unit width."""
    p = case["plate"]
    L, h, E, nu = p["length"], p["thickness"], p["youngs_modulus"], p["poisson_ratio"]
    D = E * h**3 / (12.0 * (1.0 - nu**2))  # per unit width; = E I / W for nu = 0
    G = E / (2.0 * (1.0 + nu))
    return lambda q: q * x * (L**3 - 2 * L * x**2 + x**3) / (24 * D) + q * x * (L - x) / (2 * KAPPA_SHEAR * G * h)
