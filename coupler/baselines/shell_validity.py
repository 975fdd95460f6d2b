"""Where the linearised, pre-tensioned shell stops being within 1 % (numpy only, SI units).

The shell is linearised about the flat/troughed pre-tensioned shape: sag w solves
T w'' = -q with the constant prestress T (string part), i.e. w_mid = q a^2 / (8 T).
The geometrically exact answer for a dead tension (take-up) and a load q per unit
length of belt is the elastic catenary; belt stretch does not change the tension under a
dead take-up load, so the catenary is the exact reference (bending makes the span
stiffer and the sag smaller, which only reduces the nonlinear share).

With H the constant horizontal tension component and beta = q a / (2 H):
T_idler = H cosh(beta), T_mid = H, sag = (H / q) (cosh(beta) - 1).
Series: sag / sag_lin - 1 = 7/12 beta^2 (T taken at the idlers) or 1/12 beta^2 (T taken
at mid-span), beta ~ 4 s with the sag ratio s = sag/a. So the linearised model is within
1 %: for sag ratios s <= 3.3 % if T is the belt tension at the idlers (take-up tension),
and s <= 8.7 % if T is the mid-span tension (the catenary, docs/analytic-baselines.md).

A third case is what a Lagrangian FE model with supports on material nodes and a dead
take-up traction computes (``tension_at="dead_end"``): the belt length a between the
supported material points is fixed (the sliding end moves in), the horizontal tension is
the dead T, so sag = (T / q) (sqrt(1 + beta0^2) - 1), beta0 = q a / (2 T) = 4 s, and
sag_lin / sag - 1 = (sqrt(1 + beta0^2) - 1) / 2 ~ 4 s^2: within 1 % for s <= 5.0 %.
:mod:`adapters.shell_nonlinear` reproduces this case (tests/test_shell_nonlinear.py).
"""
from __future__ import annotations

from .analytic import catenary_sag, string_sag

# The geometrically nonlinear shell (adapters/shell_nonlinear.py) follows the exact strings of its
# two boundary conditions (the dead end; the held ends with the take-up) within 2.4e-4 up to a sag
# of 10 % of the span (tests/test_shell_nonlinear.py): its tested range, past which a run stops.
NONLINEAR_SAG_RATIO = 0.10


def linearisation_error(sag_ratio: float, tension_at: str = "idler") -> float:
    """Relative error sag_lin / sag_exact - 1 of the linearised model at sag ratio q a/(8 T)."""
    a, q = 1.0, 1.0
    T = q * a / (8.0 * sag_ratio)
    return string_sag(q, a, T) / catenary_sag(q, a, T, tension_at) - 1.0


def sag_ratio_limit(tol: float = 0.01, tension_at: str = "idler") -> float:
    """Largest linearised sag ratio with |linearisation_error| <= tol (bisection)."""
    lo, hi = 1e-6, 0.2
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if abs(linearisation_error(mid, tension_at)) <= tol:
            lo = mid
        else:
            hi = mid
    return lo
