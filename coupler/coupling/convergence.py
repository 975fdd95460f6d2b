"""Convergence criteria of the two-way iteration, judged on the true residuals.

* displacement: the unrelaxed FE answer minus the shape the DEM wall has now,
  max over nodes of |u_fe - u_wall|, relative to max |u_fe|. Judging the relaxed step
  instead (omega x residual) would call a run converged whenever omega is small.
* load: the change of the nodal-force field between iterations, relative L2,
  ||F_k - F_k-1|| / ||F_k||. The summed force stays near the bed weight in every
  iteration and would never test how the load is distributed.

Each is compared with its own tolerance; both must pass.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


# A residual within this many standard deviations of its sampling noise is noise: no
# number of iterations can push it lower (only a longer DEM window can).
NOISE_FACTOR = 2.0


@dataclass
class Residuals:
    displacement: float  # max_n |u_fe - u_wall| / max_n |u_fe|
    load: float | None  # ||F_k - F_{k-1}||_2 / ||F_k||_2; None in the first iteration
    noise_displacement: float | None = None  # std of the displacement residual from DEM sampling noise
    noise_load: float | None = None  # std of the load change between two windows from sampling noise

    def bounds(self, tol_u: float, tol_f: float) -> dict:
        """The bound each residual is held to: its tolerance, or NOISE_FACTOR x its noise when
        that is larger (a tolerance inside the noise cannot be met)."""
        nu = NOISE_FACTOR * (self.noise_displacement or 0.0)
        nf = NOISE_FACTOR * (self.noise_load or 0.0)
        return {"displacement": max(tol_u, nu), "load": max(tol_f, nf),
                "displacement_by": "noise" if nu > tol_u else "tolerance",
                "load_by": "noise" if nf > tol_f else "tolerance"}

    def passed(self, tol_u: float, tol_f: float) -> dict:
        """Which criteria pass: {'displacement': bool, 'load': bool}."""
        b = self.bounds(tol_u, tol_f)
        return {"displacement": self.displacement < b["displacement"],
                "load": self.load is not None and self.load < b["load"]}


def displacement_residual(u_fe: np.ndarray, u_wall: np.ndarray) -> float:
    u_fe = np.asarray(u_fe, float).reshape(-1, 3)
    r = u_fe - np.asarray(u_wall, float).reshape(-1, 3)
    scale = float(np.linalg.norm(u_fe, axis=1).max(initial=0.0))
    return float(np.linalg.norm(r, axis=1).max(initial=0.0)) / max(scale, 1e-300)


def load_change(f_new: np.ndarray, f_old: np.ndarray | None) -> float | None:
    if f_old is None:
        return None
    f_new = np.asarray(f_new, float)
    return float(np.linalg.norm(f_new - np.asarray(f_old, float))) / max(float(np.linalg.norm(f_new)), 1e-300)


def residuals(u_fe, u_wall, f_new, f_old, noise_u=None, noise_f=None) -> Residuals:
    return Residuals(displacement_residual(u_fe, u_wall), load_change(f_new, f_old), noise_u, noise_f)


def half_window_noise(f_halves, u_halves, f_mean, u_fe) -> tuple[float, float]:
    """Sampling noise of the two residuals from the two half-window answers.

    A half-window mean has twice the variance of the full window's, so the half
    difference d has var(d) = 4 var(full). Displacement: std of u_fe = |d_u| / 2 (max over
    nodes, relative to max |u_fe|). Load: the change between two independent full windows
    has var = 2 var(full) = var(d) / 2, so its expected L2 size is ||d_F|| / sqrt(2)
    (relative to ||F||). The halves are long against the load's correlation time, so this
    holds for correlated samples too, as far as the halves are independent."""
    u_fe = np.asarray(u_fe, float)
    du = np.linalg.norm(np.asarray(u_halves[0]) - np.asarray(u_halves[1]), axis=1).max(initial=0.0)
    scale_u = max(float(np.linalg.norm(u_fe, axis=1).max(initial=0.0)), 1e-300)
    dF = float(np.linalg.norm(np.asarray(f_halves[0]) - np.asarray(f_halves[1])))
    return float(du) / 2.0 / scale_u, dF / np.sqrt(2.0) / max(float(np.linalg.norm(f_mean)), 1e-300)
