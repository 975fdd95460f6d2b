"""Convergence of the two-way iteration: change of deflection and of load between
iterations, both relative, both below their tolerance."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Change:
    displacement: float  # max |u_k - u_{k-1}| / max |u_k|
    load: float  # |F_k - F_{k-1}| / |F_k| of the total force vector

    def converged(self, tol_u: float, tol_f: float) -> bool:
        return self.displacement < tol_u and self.load < tol_f


def change(u_new, u_old, f_new, f_old) -> Change:
    scale = max(float(np.abs(u_new).max()), 1e-300)
    du = float(np.abs(np.asarray(u_new) - np.asarray(u_old)).max()) / scale
    fn = float(np.linalg.norm(f_new))
    df = float(np.linalg.norm(np.asarray(f_new) - np.asarray(f_old))) / max(fn, 1e-300)
    return Change(du, df)
