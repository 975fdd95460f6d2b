"""Convergence accelerators: the displacement update between coupling iterations,
u_next = u + w (u_fe - u), behind one interface ``update(u, u_fe) -> (u_next, w)``
(room for IQN-ILS: it would keep past residuals the same way Aitken keeps one).

`constant` keeps w fixed; `aitken` adapts it from the last two residuals (Irons &
Tuck / Küttler & Wall), clipped to [W_MIN, W_MAX] so a noisy DEM load cannot drive the
update to zero or beyond the FE answer; ``clipped`` counts how often the safeguard acted
(reported in summary.json).
"""
from __future__ import annotations

import numpy as np

W_MIN, W_MAX = 0.05, 1.0


class ConstantRelaxation:
    kind = "constant"

    def __init__(self, factor: float):
        self.factor = factor
        self.clipped = 0

    def update(self, u: np.ndarray, u_fe: np.ndarray) -> tuple[np.ndarray, float]:
        return u + self.factor * (u_fe - u), self.factor


class AitkenRelaxation:
    kind = "aitken"

    def __init__(self, factor: float):
        self.first = factor
        self.factor = factor
        self.prev_residual = None
        self.clipped = 0

    def update(self, u: np.ndarray, u_fe: np.ndarray) -> tuple[np.ndarray, float]:
        r = (u_fe - u).ravel()
        if self.prev_residual is not None:
            dr = r - self.prev_residual
            denom = float(dr @ dr)
            if denom > 0.0:
                w = -self.factor * float(self.prev_residual @ dr) / denom
                if not (W_MIN <= w <= W_MAX):
                    self.clipped += 1
                self.factor = float(np.clip(w, W_MIN, W_MAX))
        self.prev_residual = r
        return u + self.factor * (u_fe - u), self.factor


ACCELERATORS = {"constant": ConstantRelaxation, "aitken": AitkenRelaxation}


def make(kind: str, factor: float):
    return ACCELERATORS[kind](factor)
