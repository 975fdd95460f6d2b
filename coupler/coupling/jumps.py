"""Split a belt shape change into swaps small enough for the particles.

LIGGGHTS walls are two-sided and re-imported whole: a jump of half a particle radius
into a bed launches particles (reference notes). Each swap moves the wall by at most
`max_jump` x radius.
"""
from __future__ import annotations

import math

import numpy as np


def stages(u_from: np.ndarray, u_to: np.ndarray, radius: float, max_jump: float) -> list[np.ndarray]:
    """Intermediate displacement fields from u_from (exclusive) to u_to (inclusive)."""
    jump = float(np.linalg.norm(np.asarray(u_to) - np.asarray(u_from), axis=1).max(initial=0.0))
    n = max(1, math.ceil(jump / (max_jump * radius)))
    return [u_from + (i / n) * (u_to - u_from) for i in range(1, n + 1)]
