"""A cell quantity against the belt tension: y(T) = a + b/T, fitted by weighted least squares.

Why this form (each quantity of a cell, at fixed belt, bulk, idlers and speed):
- the sag of a string is q a²/(8T): 1/T, the belt's bending stiffness a small constant on top;
- belt flexure is the work of the belt's cyclic bending and stretching between the stations; its
  curvature follows the sag, so it falls as 1/T (benchmarks/main_resistance_study.py measures it);
  bulk flexure likewise follows the sag's working of the bed; the indentation of the bottom cover
  by the rolls depends on the roll load, not on T: the constant a;
- a roll's load is the weight over a pitch (a), redistributed between centre and wing rolls by how
  deep the belt sags between the stations (b/T).
Two parameters: with K >= 3 cells a residual is left to judge the form by. The residuals are stated
over each cell's own SE (chi² per degree of freedom): where it exceeds 1 the covariance of (a, b) is
scaled by it, so that the form's own misfit widens the error bars rather than hiding in them.
Cells without an SE (the FE-only return strand: deterministic) get equal weights and the
residuals are stated in the quantity's unit; their covariance is zero (no statistical error).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

FORM = "a + b/T"


@dataclass(frozen=True)
class Fit:
    a: float
    b: float
    cov: np.ndarray  # (2, 2) covariance of (a, b), scaled by chi²/dof where > 1
    T: tuple  # the cells' tensions [N]
    y: tuple
    se: tuple  # the cells' SEs (None: deterministic)
    residuals: tuple  # y - fit at each cell
    chi2_per_dof: float | None  # None without SEs or without a degree of freedom left

    def __call__(self, T) -> float:
        return self.a + self.b / T

    def se_at(self, T) -> float:
        """The fit's standard error at T (the covariance of a and b through d y/d(a, b) = (1, 1/T))."""
        j = np.array([1.0, 1.0 / T])
        return float(math.sqrt(max(float(j @ self.cov @ j), 0.0)))

    def as_dict(self, unit: str) -> dict:
        rel = [r / s if s else None for r, s in zip(self.residuals, self.se)]
        return {"form": FORM, "unit": unit, "a": self.a, "b_N": self.b, "cov_a_b": self.cov.tolist(),
                "cells_T_N": list(self.T), "cells_value": list(self.y), "cells_se": list(self.se),
                "residuals": list(self.residuals), "residuals_over_se": rel, "chi2_per_dof": self.chi2_per_dof}


def fit(T, y, se=None) -> Fit:
    """Fit y = a + b/T to cells at tensions ``T`` [N] with values ``y`` and SEs ``se`` (None or a None
    entry: no statistical error, equal weights). At least two distinct tensions."""
    T = np.asarray(T, float)
    y = np.asarray(y, float)
    if len(np.unique(T)) < 2:
        raise ValueError(f"a fit of {FORM} needs cells at two tensions at least, got {T.tolist()}")
    weighted = se is not None and all(s is not None and s > 0 for s in se)
    w = 1.0 / np.asarray(se, float) ** 2 if weighted else np.ones_like(T)
    A = np.column_stack([np.ones_like(T), 1.0 / T])
    N = A.T @ (w[:, None] * A)
    a, b = np.linalg.solve(N, A.T @ (w * y))
    res = y - (a + b / T)
    dof = len(T) - 2
    chi2 = float(np.sum(w * res ** 2) / dof) if weighted and dof > 0 else None
    cov = np.linalg.inv(N) * max(1.0, chi2 or 1.0) if weighted else np.zeros((2, 2))
    return Fit(float(a), float(b), cov, tuple(map(float, T)), tuple(map(float, y)),
               tuple(float(s) if weighted else None for s in (se if se is not None else [None] * len(T))),
               tuple(map(float, res)), chi2)
