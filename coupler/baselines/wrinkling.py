"""Local buckling (wrinkling) of a compressed patch of belt: the critical membrane compression.

A shell with bending stiffness carries some compression; where a troughed belt's membrane
force along the belt turns compressive (over the roll gap at a station, at the wing edges in
mid-span at low tension) it wrinkles only once that compression reaches the critical force of
the compressed patch as a plate. The patch: a rectangle of length ``a`` along the compression
and width ``b`` across, its sides held against deflection (simply supported) by the tensioned
belt around it, or with one side free when the patch reaches the belt's edge. Closed forms:

* four sides simply supported (Lekhnitskii's specially orthotropic plate; Whitney 1987,
  "Structural analysis of laminated anisotropic plates", ch. 5), buckling mode
  w = sin(m pi x / a) sin(pi y / b), alpha = m pi / a, beta = pi / b:
      N = [D11 alpha^4 + 2 (D12 + 2 D66) alpha^2 beta^2 + D22 beta^4] / alpha^2   (Kirchhoff)
* three sides simply supported, the side y = b free (Timoshenko & Gere 1961, "Theory of
  elastic stability", 9.5, orthotropic by the same Ritz mode w = sin(alpha x) y / b, exact
  for a long plate: k = 6 (1 - nu) / pi^2 = 0.426 isotropic at nu = 0.3):
      N = D11 alpha^2 + 12 D66 / b^2   (Kirchhoff)

each minimised over the half-wave number m. Both are evaluated for a Reissner-Mindlin plate,
as the belt shell is: the same modes with the rotations as unknowns of their own (transverse
shear stiffness S), a 3 x 3 stiffness per mode whose Schur complement on w is the critical
force - the Kirchhoff forms above in the limit S -> infinity. A rubber belt's S (about 10 kN/m)
is of the order of its plate buckling force over a 0.1 m patch, so this is not a detail.

An unsymmetric section (unequal covers: B != 0) bends about its neutral surface: D is
replaced by the reduced bending stiffness D* = D - B A^-1 B (Ashton's reduced bending
stiffness, Whitney 1987 5.4), exact when the membrane is free to strain, as it is here.

Checked against the belt shell's own linear buckling (``ShellModel.buckling_prestress``) of
flat plates with the belt presets' sections, simply supported on four and on three sides:
tests/test_wrinkling.py.
"""
from __future__ import annotations

import math

import numpy as np

HALF_WAVES = 40  # m = 1 .. HALF_WAVES: the minimum of a patch up to 40 times longer than wide


def reduced_bending(section) -> np.ndarray:
    """D* = D - B A^-1 B [N m]: the bending stiffness about the neutral surface."""
    return section.D - section.B @ np.linalg.solve(section.A, section.B)


def kirchhoff_four_sides(D, a: float, b: float, m: int) -> float:
    """Lekhnitskii's closed form (module doc) for m half-waves, N/m."""
    al, be = m * math.pi / a, math.pi / b
    return (D[0, 0] * al ** 4 + 2 * (D[0, 1] + 2 * D[2, 2]) * al ** 2 * be ** 2 + D[1, 1] * be ** 4) / al ** 2


def kirchhoff_one_side_free(D, a: float, b: float, m: int) -> float:
    """Timoshenko & Gere's form (module doc) for m half-waves, N/m: the Ritz mode w ~ y."""
    return D[0, 0] * (m * math.pi / a) ** 2 + 12 * D[2, 2] / b ** 2


_GAUSS = np.polynomial.legendre.leggauss(12)


def _mode_across(D, S, al: float, b: float, free_edge: bool) -> float:
    """Smallest N of the Mindlin plate's mode sin(al x) across the patch, by Ritz with polynomials
    in eta = y / b (w, psi_x: eta^k (1 - eta if held at y = b), k = 1..P; psi_y: eta^k, k = 0..P-1).

    x-averaged energy per unit length, with w = W(y) sin, psi_x = X(y) cos, psi_y = Y(y) sin:
      int D11 al^2 X^2 - 2 D12 al X Y' + D22 Y'^2 + D66 (X' + al Y)^2 + S11 (al W + X)^2
          + S22 (W' + Y)^2 dy   against the load's work  N al^2 int W^2 dy."""
    P = 6
    t, wq = (_GAUSS[0] + 1) / 2, _GAUSS[1] / 2  # quadrature on eta in (0, 1)
    k = np.arange(1, P + 1)[:, None]
    held = 1.0 if free_edge else 0.0
    f = t ** k * (1 - t) ** (1 - held)  # w and psi_x, zero at eta = 0 (and at 1 unless free)
    df = (k * t ** (k - 1) * (1 - t) ** (1 - held) - (1 - held) * t ** k) / b
    g = t ** (k - 1)  # psi_y, free at both sides
    dg = (k - 1) * t ** np.maximum(k - 2, 0) / b
    Z = np.zeros_like(f)
    # each strain as rows of coefficients on (W, X, Y), per quadrature point
    strains = {
        "kx": (Z, -al * f, Z), "ky": (Z, Z, dg), "kxy": (Z, df, al * g),
        "gx": (al * f, f, Z), "gy": (df, Z, g)}
    B = {n: np.vstack(v) for n, v in strains.items()}
    w = wq * b
    inner = lambda p, q: (p * w) @ q.T
    K = (D[0, 0] * inner(B["kx"], B["kx"]) + D[0, 1] * (inner(B["kx"], B["ky"]) + inner(B["ky"], B["kx"]))
         + D[1, 1] * inner(B["ky"], B["ky"]) + D[2, 2] * inner(B["kxy"], B["kxy"])
         + S[0, 0] * inner(B["gx"], B["gx"]) + S[1, 1] * inner(B["gy"], B["gy"]))
    Kc = K[:P, :P] - K[:P, P:] @ np.linalg.solve(K[P:, P:], K[P:, :P])  # rotations condensed out
    G = al ** 2 * inner(f, f)
    L = np.linalg.cholesky(G)
    Li = np.linalg.inv(L)
    return float(np.linalg.eigvalsh(Li @ Kc @ Li.T)[0])


def critical_compression(section, length: float, width: float, free_edge: bool = False,
                         kirchhoff: bool = False) -> float:
    """The critical membrane compression [N/m, > 0] of a ``length`` (along the force) x ``width``
    [m] patch of ``section`` (an adapters.interfaces.ShellSection, the belt's axes: 1 along),
    simply supported on four sides, or on three with the side across free (``free_edge``).
    ``kirchhoff``: without transverse shear flexibility (S -> infinity), for comparison."""
    if length <= 0 or width <= 0:
        raise ValueError(f"a patch needs a positive length and width (got {length!r}, {width!r})")
    D = reduced_bending(section)
    if kirchhoff:
        mode = kirchhoff_one_side_free if free_edge else kirchhoff_four_sides
        return min(mode(D, length, width, m) for m in range(1, HALF_WAVES + 1))
    S = np.asarray(section.S, float)
    return min(_mode_across(D, S, m * math.pi / length, width, free_edge) for m in range(1, HALF_WAVES + 1))
