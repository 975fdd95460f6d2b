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


def _with_wall(answer_m, answer_l2, last_factor, wall):
    """The displacement residual's noise (largest nodal, L2; m) from the answer's and the wall's:
    ``wall`` = (largest nodal, L2) as tracked adds in quadrature; without it the wall is taken as
    the steady relaxed average of a constant factor (var = w / (2 - w) of an answer's)."""
    if wall is not None:
        return float(np.hypot(answer_m, wall[0])), float(np.hypot(answer_l2, wall[1]))
    k = np.sqrt(2.0 / (2.0 - min(max(last_factor, 0.0), 1.0)))
    return answer_m * k, answer_l2 * k


def half_window_noise(f_halves, u_halves, f_mean, u_fe, half_samples=None, last_factor=1.0, wall=None,
                      old_load_noise=None):
    """Sampling noise of the two residuals from the FE answers to the two half-window loads.

    With n1 and n2 samples in the halves (m = n1 + n2) and per-sample variance s^2, the
    half difference d has var(d) = s^2 (1/n1 + 1/n2) and the full window's mean
    var = s^2 / m, so std(full) = |d| sqrt(n1 n2) / m (= |d| / 2 for equal halves).

    * load: the change between two independent full windows has std sqrt(2) std(full);
      with ``old_load_noise`` (N, L2: the noise of the load it is compared with, e.g. a
      start-up chunk shorter than a window) std = sqrt(std(full)^2 + old^2). Its L2 size
      relative to ||F|| is returned.
    * displacement: the residual u_fe - u_wall carries the noise of u_fe and that of the
      wall, which is a relaxed average of earlier answers. With ``wall`` = (largest nodal,
      L2) std of the wall in m, as tracked by ``relaxed_wall_noise``, the two add in
      quadrature; without it, var(u_wall) = w/(2 - w) var(u_fe) for a constant factor w
      (w = the last update's factor), so the residual's noise is std(u_fe) sqrt(2/(2 - w)).
      Returned: its largest nodal value (one realisation, the max over nodes, as the
      residual is), relative to max |u_fe|; ``answer_m`` / ``answer_l2`` are u_fe's own.

    The halves are long against the load's correlation time, so correlated samples are
    covered as far as the two halves are independent; a load still drifting inflates
    the estimate (steady state is not tested here)."""
    n1, n2 = half_samples if half_samples and all(half_samples) else (1, 1)
    c = np.sqrt(n1 * n2) / (n1 + n2)
    u_fe = np.asarray(u_fe, float)
    d_u = np.asarray(u_halves[0]) - np.asarray(u_halves[1])
    du = float(np.linalg.norm(d_u, axis=1).max(initial=0.0)) * c
    du_l2 = float(np.linalg.norm(d_u)) * c
    scale_u = max(float(np.linalg.norm(u_fe, axis=1).max(initial=0.0)), 1e-300)
    res_m, res_l2 = _with_wall(du, du_l2, last_factor, wall)
    dF = float(np.linalg.norm(np.asarray(f_halves[0]) - np.asarray(f_halves[1]))) * c
    load = dF * np.sqrt(2.0) if old_load_noise is None else float(np.hypot(dF, old_load_noise))
    return Noise(res_m / scale_u, load / max(float(np.linalg.norm(f_mean)), 1e-300), res_l2, du, du_l2, dF)


def relaxed_wall_noise(wall, w: float, answer_m: float, answer_l2: float):
    """The wall's noise after the update u_wall <- (1 - w) u_wall + w u_fe: the answers of
    independent windows add in quadrature, var' = (1 - w)^2 var + w^2 var(u_fe), for the
    largest nodal value and the L2 size (m). A start-up chunk shorter than a window gives
    an answer noisier than a window's, and the wall keeps part of it into iteration 1."""
    return (float(np.hypot((1.0 - w) * wall[0], w * answer_m)), float(np.hypot((1.0 - w) * wall[1], w * answer_l2)))


def held_wall_noise(u_fe, u_fe_prev, f_new, f_old, last_factor=1.0, wall=None):
    """The noise between windows, measured: two windows on one held wall differ by their
    sampling noise alone. The half windows of one window see only the fluctuations inside it;
    between windows the bed's contact network also rearranges (a resting bed's load field
    changed by 3-4 % between windows while its half windows agreed to 0.3-0.5 %,
    docs/stability.md map 4), which is what the criteria compare.

    * load: the change of the nodal forces between the two windows is one realisation of
      the quantity noise_load predicts: it is returned as it is.
    * displacement: one window's FE answer has nodal noise |u_k - u_k-1| / sqrt(2); the
      residual's carries the wall's part as in half_window_noise."""
    u_fe = np.asarray(u_fe, float)
    d = u_fe - np.asarray(u_fe_prev, float)
    scale = max(float(np.linalg.norm(u_fe, axis=1).max(initial=0.0)), 1e-300)
    one = float(np.linalg.norm(d, axis=1).max(initial=0.0)) / np.sqrt(2.0)
    one_l2 = float(np.linalg.norm(d)) / np.sqrt(2.0)
    res_m, res_l2 = _with_wall(one, one_l2, last_factor, wall)
    f_new = np.asarray(f_new, float)
    dF = float(np.linalg.norm(f_new - np.asarray(f_old, float))) / np.sqrt(2.0)
    return Noise(res_m / scale, load_change(f_new, f_old) or 0.0, res_l2, one, one_l2, dF)


@dataclass
class Noise:
    displacement: float  # largest nodal noise of the displacement residual / max |u_fe|
    load: float  # expected relative L2 change of the nodal forces between two windows
    residual_l2: float  # L2 size of the displacement residual's noise, m (for the accelerator)
    answer_m: float = 0.0  # largest nodal noise of the FE answer alone, m (what an update puts into the wall)
    answer_l2: float = 0.0  # its L2 size, m
    load_N: float = 0.0  # L2 noise of the window's mean nodal forces alone, N
