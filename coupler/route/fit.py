"""A cell quantity against the belt tension: y(T) = a + b/(T + T0), fitted by weighted least squares.

Why this form (each quantity of a cell, at fixed belt, bulk, idlers and speed):
- a tensioned beam with clamped (periodic) supports sags between the string's q a²/(8T) and the
  beam's q a⁴/(384 EI); for small T a²/EI it is q a²/(9.6 T + 384 EI/a²), so q a²/(8 (T + T0)) with
  T0 ≈ 48 EI/a², the bending stiffness as an added tension, joins the two limits (an interpolation
  between them, not exact in between; the string is T0 = 0). The troughed belt's EI along the belt is
  the trough's, a channel's: T0 of some kN;
- belt flexure is the work of the belt's cyclic bending and stretching between the stations and
  bulk flexure the working of the bed; both follow the sag's curvature: b/(T + T0); the
  indentation of the bottom cover by the rolls depends on the roll load, not on T: the constant a;
- a roll's load is the weight over a pitch (a), redistributed between centre and wing rolls by how
  deep the belt sags between the stations (b/(T + T0)).
With four cells or more T0 is fitted (three parameters, at least one degree of freedom left to
judge the form by); with three, T0 = 0 (a + b/T: two parameters, one degree of freedom). Measured on
the route's cell (docs/route.md): over 6-48 kN a + b/T misses the cells' resistance by up to 15 SE
and their sag by 50 SE, a + b/(T + T0) by 1.7 and 1.4 SE (T0 5.4 and 9.6 kN).
The residuals are stated over each cell's own SE (chi² per degree of freedom): where it exceeds 1
the covariance of the parameters is scaled by it, so that the form's own misfit widens the error
bars rather than hiding in them. Cells without an SE (the FE-only return strand: deterministic) get
equal weights and the residuals are stated in the quantity's unit; their covariance is zero.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

FORM = "a + b/(T + T0)"
FREE_T0 = 4  # cells from which T0 is fitted (below: T0 = 0)
T0_MAX = 20.0  # x the largest cell tension: T0 beyond it is a + b/T's slope of nothing


@dataclass(frozen=True)
class Fit:
    a: float
    b: float
    T0: float  # N; 0 and not fitted with fewer than FREE_T0 cells
    cov: np.ndarray  # covariance of (a, b) or (a, b, T0), scaled by chi²/dof where > 1
    T: tuple  # the cells' tensions [N]
    y: tuple
    se: tuple  # the cells' SEs (None: deterministic)
    residuals: tuple  # y - fit at each cell
    chi2_per_dof: float | None  # None without SEs or without a degree of freedom left

    def __call__(self, T) -> float:
        return self.a + self.b / (T + self.T0)

    def gradient(self, T) -> np.ndarray:
        """d y / d(parameters) at T."""
        g = [1.0, 1.0 / (T + self.T0)]
        return np.array(g + ([-self.b / (T + self.T0) ** 2] if len(self.cov) == 3 else []))

    def se_at(self, T) -> float:
        """The fit's standard error at T (the parameters' covariance through their gradient)."""
        j = self.gradient(T)
        return float(math.sqrt(max(float(j @ self.cov @ j), 0.0)))

    def moved(self, d) -> Fit:
        """The same fit with its parameters moved by ``d`` (the drive force's finite differences)."""
        return Fit(self.a + d[0], self.b + d[1], self.T0 + (d[2] if len(d) == 3 else 0.0), self.cov, self.T, self.y,
                   self.se, self.residuals, self.chi2_per_dof)

    def as_dict(self, unit: str) -> dict:
        rel = [r / s if s else None for r, s in zip(self.residuals, self.se)]
        return {"form": FORM if len(self.cov) == 3 else "a + b/T (T0 = 0: fewer than four cells)", "unit": unit,
                "a": self.a, "b_N": self.b, "T0_N": self.T0, "cov": self.cov.tolist(),
                "cells_T_N": list(self.T), "cells_value": list(self.y), "cells_se": list(self.se),
                "residuals": list(self.residuals), "residuals_over_se": rel, "chi2_per_dof": self.chi2_per_dof}


def _linear(T, y, w, T0):
    """(a, b, weighted squared residuals) at a given T0."""
    A = np.column_stack([np.ones_like(T), 1.0 / (T + T0)])
    N = A.T @ (w[:, None] * A)
    a, b = np.linalg.solve(N, A.T @ (w * y))
    r = y - (a + b / (T + T0))
    return a, b, float(np.sum(w * r ** 2))


def fit(T, y, se=None) -> Fit:
    """Fit y = a + b/(T + T0) to cells at tensions ``T`` [N] with values ``y`` and SEs ``se`` (None or a None
    entry: no statistical error, equal weights); T0 = 0 below FREE_T0 cells. At least two distinct tensions."""
    T = np.asarray(T, float)
    y = np.asarray(y, float)
    if len(np.unique(T)) < 2:
        raise ValueError(f"a fit of {FORM} needs cells at two tensions at least, got {T.tolist()}")
    weighted = se is not None and all(s is not None and s > 0 for s in se)
    w = 1.0 / np.asarray(se, float) ** 2 if weighted else np.ones_like(T)
    free = len(np.unique(T)) >= FREE_T0
    T0 = 0.0
    if free:  # linear in (a, b) at each T0: a bounded one-dimensional search on T0
        T0 = float(minimize_scalar(lambda t: _linear(T, y, w, t)[2], bounds=(0.0, T0_MAX * T.max()),
                                   method="bounded", options={"xatol": 1e-6 * T.min()}).x)
    a, b, _ = _linear(T, y, w, T0)
    res = y - (a + b / (T + T0))
    n_par = 3 if free else 2
    dof = len(T) - n_par
    chi2 = float(np.sum(w * res ** 2) / dof) if weighted and dof > 0 else None
    J = np.column_stack([np.ones_like(T), 1.0 / (T + T0)] + ([-b / (T + T0) ** 2] if free else []))
    N = J.T @ (w[:, None] * J)
    cov = np.linalg.pinv(N) * max(1.0, chi2 or 1.0) if weighted else np.zeros((n_par, n_par))
    return Fit(float(a), float(b), T0, cov, tuple(map(float, T)), tuple(map(float, y)),
               tuple(float(s) if weighted else None for s in (se if se is not None else [None] * len(T))),
               tuple(map(float, res)), chi2)
